name: one-room
places:
  room: {x: 1, y: 2}
