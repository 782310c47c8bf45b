# A warehouse loop patrolled one way round, nothing like the lab: no walls or doors, only
# a ring of aisles with one-way routes and a two-way spur to the charging bay.
name: warehouse
places:
  bay: {x: -10, y: -10, heading: 180}
  aisle-n: {x: 0, y: 20}
  aisle-e: {x: 20, y: 0}
  aisle-s: {x: 0, y: -20}
  aisle-w: {x: -20, y: 0}
routes:
  - {from: aisle-n, to: aisle-e, oneway: true, procedure: clothoid, speed: 1.2}
  - {from: aisle-e, to: aisle-s, oneway: true, procedure: clothoid, speed: 1.2}
  - {from: aisle-s, to: aisle-w, oneway: true, procedure: clothoid, speed: 1.2}
  - {from: aisle-w, to: aisle-n, oneway: true, procedure: clothoid, speed: 1.2}
  - {from: bay, to: aisle-w}
beacons:
  pillar: {x: 0, y: 0}
