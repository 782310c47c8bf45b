name: twice
places:
  hall: {x: 0, y: 0}
  hall: {x: 5, y: 0}
