# The be-at task of be-at.scenario.yaml (corridor-1 to office-3, planned arrival
# 00:00:49) with perception stalled twice on the way: for 0.5 s at 10 s, too short to be
# lost (it is stopped, then continued, and takes part again as it was), and for 30 s at 25 s:
# silent for 1 s, it is lost at 26 s and killed, and its replacement joins at 29 s. The
# vehicle drives on odometry meanwhile and the robot is at office-3 through the window.
name: perception stalled on the way
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-3 during 00:01:30-00:02:30
    expect: {t1: success}
    contacts: 0
world:
  - {at: 10, stall: {node: perception, for: 0.5}}
  - {at: 25, stall: {node: perception, for: 30}}
