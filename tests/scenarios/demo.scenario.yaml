# The bundled demo: the night round of lifia-lab from the dock while a visitor crosses the
# vision lab, every task a success, and the robot's body never touches anything.
name: the demo's night round
places: demo
robots:
  - name: r1
    start: dock
    mission_file: ../../ronde/demo/lab.mission
    contacts: 0
world:
  - at: "00:01:50"
    intruder: {name: visitor, path: [[25.0, 1.0], [25.0, 5.0], [27.0, 5.0]], speed: 0.5, radius: 0.25}
