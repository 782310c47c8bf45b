name: broken
places:
  hall: {x: 0, y: 0, radius: -1}
  door-a: {x: "six", y: 0}
  office-1: {y: 4}
routes:
  - {from: hall, to: door-b}
  - {from: hall, to: hall}
  - {from: hall, to: door-a, procedure: zigzag, speed: 0}
regions:
  east-wing: [door-a, ofice-1]
walls:
  - [[0, 0]]
colour: blue
