# A world script for the demo building: a door closes, a box appears, an intruder walks.
- {at: 5, door: d-vision, open: false}
- {at: "00:00:10", box: {x: 22.5, y: 3.0, width: 0.6, height: 0.6}}
- at: +1m
  intruder:
    name: i1
    path: [[22.0, 8.6], [29.0, 8.6]]
    speed: 0.5
    radius: 0.25
- {at: 90, door: d-vision, open: true}
