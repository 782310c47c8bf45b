# A 0.6 m door in the outer wall, narrower than the 0.8 m robot.
name: door-narrow
places:
  west: {x: 2, y: 3}
  east: {x: 8, y: 3}
routes:
  - {from: west, to: east}
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 3.3]]
  - [[0, 2.7], [0, 0]]
doors:
  hatch: {segment: [[0, 2.7], [0, 3.3]]}
