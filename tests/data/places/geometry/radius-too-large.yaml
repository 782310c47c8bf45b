# A place whose radius, 50 m, is larger than its room: the nearest wall is 2 m away.
name: radius-too-large
places:
  west: {x: 2, y: 3, radius: 50}
  east: {x: 8, y: 3}
routes:
  - {from: west, to: east}
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
