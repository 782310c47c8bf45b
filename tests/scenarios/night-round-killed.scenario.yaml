# The demo's night round (demo.scenario.yaml) with perception killed at 40 s and the
# supervisor at 2 min 30 s, during the survey of the east wing. The vehicle goes on on
# odometry for the 3 s until perception's replacement joins; it stops 1 s after the
# supervisor goes, and the supervisor's replacement resumes the round from the run's
# journal. Every task still succeeds without a touch.
name: night round with perception and the supervisor killed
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
  - {at: "00:02:30", kill: supervisor}
