# Anchors and merge keys, as a user keeping route settings in one place would write them.
name: anchored
places:
  a: {x: 0, y: 0}
  b: {x: 3, y: 4}
  c: {x: 0, y: 4}
routes:
  - &slow {from: a, to: b, speed: 0.2, procedure: clothoid}
  - {<<: *slow, from: b, to: c}
  - {<<: *slow, from: c, to: a, speed: 0.4}
