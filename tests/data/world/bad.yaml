# Three mistakes: a misspelt door, a box without a height, an intruder standing still.
- {at: 5, door: d-vison, open: false}
- {at: 10, box: {x: 5, y: 3, width: 0.6}}
- {at: 20, intruder: {name: i1, path: [[24, 8], [24, 8]]}}
