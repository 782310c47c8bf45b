# A 20 x 20 m walled arena with nothing inside: room to drive the robot in any direction.
name: arena
frame: arena
places:
  centre: {x: 10, y: 10, heading: 0}
  north: {x: 10, y: 16}
  east: {x: 16, y: 10}
routes:
  - {from: centre, to: north}
  - {from: centre, to: east}
walls:
  - [[0, 0], [20, 0], [20, 20], [0, 20], [0, 0]]
doors:
  gate: {segment: [[8, 20], [12, 20]], open: false}
beacons:
  b1: {x: 0, y: 10}
