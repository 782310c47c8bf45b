# The bundled demo world: while the robot surveys the vision lab, someone crosses it.
- at: "00:01:50"
  intruder: {name: visitor, path: [[25.0, 1.0], [25.0, 5.0], [27.0, 5.0]], speed: 0.5, radius: 0.25}
