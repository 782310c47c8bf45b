# Two rooms split by a wall at x = 5 with a door at y in [2.2, 3.8]; the route between
# them runs at y = 1.2, through the wall below the door.
name: wall-crossed
places:
  west: {x: 2.5, y: 1.2}
  east: {x: 7.5, y: 1.2}
routes:
  - {from: west, to: east}
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
  - [[5, 0], [5, 2.2]]
  - [[5, 3.8], [5, 6]]
doors:
  lab-door: {segment: [[5, 2.2], [5, 3.8]]}
