# The route between the two rooms goes through the open door, but 0.3 m from its lower
# jamb: the robot's body (0.4 m each side of the route) would scrape the wall.
name: jamb-grazed
places:
  west: {x: 2.5, y: 2.5}
  east: {x: 7.5, y: 2.5}
routes:
  - {from: west, to: east}
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
  - [[5, 0], [5, 2.2]]
  - [[5, 3.8], [5, 6]]
doors:
  lab-door: {segment: [[5, 2.2], [5, 3.8]]}
