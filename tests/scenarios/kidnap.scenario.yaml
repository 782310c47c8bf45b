# The be-at task of be-at.scenario.yaml (corridor-1 to office-3, planned arrival
# 00:00:49, then it waits there for the window, 00:01:30-00:02:30), but at 60 s the robot
# is carried 1 m east and turned 15 degrees, as it waits. Nothing tells the vehicle; its
# estimate stays at office-3's centre. Perception detects the kidnap at 64.8 s (the
# sightings of b-office-3 fail their gate, three ring turns running) and reports it as a
# "kidnap" event, but it does not relocalize yet and the supervisor does not act on it:
# the estimate is still 1.0 m and 15 degrees from the truth at the end, and the robot
# holds 1 m from office-3's centre, outside its 0.5 m, through the window. The task fails.
name: kidnapped while waiting
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-3 during 00:01:30-00:02:30
    expect: {t1: failure}
world:
  - {at: 60, kidnap: {dx: 1.0, dy: 0.0, dtheta: 15}}
