# For a short run of the demo building: someone crosses the corridor, a door closes.
- at: 2
  intruder: {name: i1, path: [[22.0, 8.6], [23.0, 8.6]], speed: 0.5, radius: 0.25}
- {at: 3, door: d-vision, open: false}
