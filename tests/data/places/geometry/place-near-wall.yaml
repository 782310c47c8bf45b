# A place 0.3 m from the west wall: closer than half the robot's width (0.4 m). The route
# to it ends there, as close.
name: place-near-wall
places:
  centre: {x: 2.5, y: 3}
  nook: {x: 0.3, y: 3}
routes:
  - {from: centre, to: nook}
walls:
  - [[0, 0], [5, 0], [5, 6], [0, 6], [0, 0]]
