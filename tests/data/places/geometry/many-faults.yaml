# A museum floor with one of each fault, written in block style: every one is reported.
name: museum
places:
  entrance:
    x: 1
    y: 1
  hall:
    x: 9
    y: 1
    radius: 50
  gallery:
    x: 9
    y: 5
  alcove:
    x: 0.2
    y: 5
  corner:
    x: 14
    y: 5
routes:
  - from: entrance
    to: hall
    speed: 40
  - {from: hall, to: gallery, procedure: clothoid}
  - {from: gallery, to: alcove, procedure: clothoid}
  - {from: alcove, to: entrance}
  - {from: gallery, to: corner, procedure: follow-wall}
  - {from: hall, to: corner}
walls:
  - - [0, 0]
    - [15, 0]
    - [15, 6]
    - [0, 6]
    - [0, 0]
  - [[5, 0], [5, 2]]
  - [[8.45, 4.45], [7, 3]]
doors:
  gate: {segment: [[5, 2], [5, 2.5]], open: false}
  service: {segment: [[12, 0], [12, 6]], open: false}
