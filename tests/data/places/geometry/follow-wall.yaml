# A route by the follow-wall procedure, which the supervisor does not drive.
name: follow-wall
places:
  west: {x: 2, y: 3}
  east: {x: 8, y: 3}
routes:
  - {from: west, to: east, procedure: follow-wall}
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
