# The attic's ladder only leads down: the robot can never get up there.
name: house
places:
  hall: {x: 0, y: 0}
  attic: {x: 0, y: 3}
routes:
  - {from: attic, to: hall, oneway: true}
