# A place written on the dividing wall: it and the route leaving it are in the wall.
name: place-on-wall
places:
  west: {x: 2.5, y: 3}
  niche: {x: 5, y: 1}
routes:
  - {from: west, to: niche}
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
  - [[5, 0], [5, 2.2]]
  - [[5, 3.8], [5, 6]]
doors:
  lab-door: {segment: [[5, 2.2], [5, 3.8]]}
