# The demo's night round (demo.scenario.yaml) with perception killed twice on the way, at
# 40 s and at 2 min 30 s: each time the vehicle goes on on odometry for the 3 s until the
# replacement joins, and every task still succeeds without a touch.
name: night round with perception killed
places: demo
robots:
  - name: r1
    start: dock
    mission_file: ../../ronde/demo/lab.mission
    contacts: 0
world:
  - at: "00:01:50"
    intruder: {name: visitor, path: [[25.0, 1.0], [25.0, 5.0], [27.0, 5.0]], speed: 0.5, radius: 0.25}
  - {at: 40, kill: perception}
  - {at: "00:02:30", kill: perception}
