# The route between the two rooms goes through the middle of a door the map says is closed.
name: door-closed
places:
  west: {x: 2.5, y: 3}
  east: {x: 7.5, y: 3}
routes:
  - {from: west, to: east}
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
  - [[5, 0], [5, 2.2]]
  - [[5, 3.8], [5, 6]]
doors:
  lab-door: {segment: [[5, 2.2], [5, 3.8]], open: false}
