# Clothoid routes of 0.5 m at one speed: the turn at the corner is drawn at a quarter of its
# size to fit them, and would need more angular acceleration than the vehicle accepts.
name: turn-too-tight
places:
  a: {x: 2, y: 2}
  b: {x: 2.5, y: 2}
  c: {x: 2.5, y: 2.5}
routes:
  - {from: a, to: b, procedure: clothoid}
  - {from: b, to: c, procedure: clothoid}
walls:
  - [[0, 0], [5, 0], [5, 5], [0, 5], [0, 0]]
