# Two clothoid routes at one speed meet at a corner: the robot does not stop there but
# cuts it on a clothoid turn, and a wall stands inside the corner, clear of both routes'
# straight lines (0.55 m) but not of the curve.
name: corner-cut
places:
  south: {x: 9, y: 1}
  corner: {x: 9, y: 5}
  west: {x: 1, y: 5}
routes:
  - {from: south, to: corner, procedure: clothoid}
  - {from: corner, to: west, procedure: clothoid}
walls:
  - [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
  - [[8.45, 4.45], [7, 3]]
