# A small office floor: a hall, a door and one office, with every section of the format.
name: small-office
frame: office
places:
  hall: {x: 0.0, y: 0.0}
  door-a: {x: 6.0, y: 0.0, heading: 90, radius: 0.3, surveillance: [watch]}
  office-1: {x: 6.0, y: 4.0}
routes:
  - {from: hall, to: door-a, procedure: straight, speed: 0.5, surveillance: [watch]}
  - {from: door-a, to: office-1, procedure: clothoid, speed: 0.3, length: 4.5}
regions:
  east-wing: [door-a, office-1]
walls:
  - [[-1, -1], [8, -1]]
  - [[-1, 1], [5.5, 1], [5.5, 5]]
doors:
  d1: {segment: [[5.5, 1], [6.5, 1]], open: true}
beacons:
  b1: {x: 7.5, y: 4.5, sigma: 0.05}
