# The be-at task of be-at.scenario.yaml (corridor-1 to office-3, planned arrival
# 00:00:49), but every sonar drops out for 15 s from 10 s on, in the corridor, and the
# left-hand ring (sensors 6 to 12) for 60 s more from 30 s: perception hears no wall to
# correct the pose from, the vehicle goes on on odometry, the beacons still correct it,
# and the robot is at office-3 through the window.
name: sonars drop out on the way
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-3 during 00:01:30-00:02:30
    expect: {t1: success}
    contacts: 0
world:
  - {at: 10, sonar-dropout: {for: 15}}
  - {at: 30, sonar-dropout: {for: 60, sensors: [6, 7, 8, 9, 10, 11, 12]}}
