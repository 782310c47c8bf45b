# The be-at task of be-at.scenario.yaml (corridor-1 to office-3, planned arrival
# 00:00:49, then it waits there for the window, 00:01:30-00:02:30), but at 60 s the robot
# is carried 1 m east and turned 15 degrees, as it waits. Nothing tells the vehicle; its
# estimate stays at office-3's centre. Perception detects the kidnap at 64.8 s (the
# sightings of b-office-3 fail their gate, three ring turns running), reports it as a
# "kidnap" event, and relocalizes at once: the last two ring turns of sonar ranges are
# explained against the map's walls from 1 m east and 15 degrees left of the estimate, and
# by no other pose as well, so the vehicle is reset there ("relocalized"). Waiting at
# office-3, the robot is now 1 m off it and drives back before the window opens; it holds
# office-3 through the window. The task succeeds.
name: kidnapped while waiting
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-3 during 00:01:30-00:02:30
    expect: {t1: success}
world:
  - {at: 60, kidnap: {dx: 1.0, dy: 0.0, dtheta: 15}}
