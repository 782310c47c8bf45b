# A route at 40 m/s: the vehicle moves at 1.5 m/s at most.
name: too-fast
places:
  west: {x: 2, y: 3}
  east: {x: 8, y: 3}
routes:
  - {from: west, to: east, speed: 40}
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
