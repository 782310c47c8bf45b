# The be-at task of be-at.scenario.yaml (corridor-1 to office-3, planned arrival
# 00:00:49), but the floor is slippery for 5 s from 10 s on: the robot moves 90 % of what
# its wheels turn, and the encoders count the turns. The odometry believes it is up to
# 0.2 m further than it is; perception's wall and beacon corrections pull the estimate
# back, and the robot is at office-3 through the window.
name: wheels slip on the way
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-3 during 00:01:30-00:02:30
    expect: {t1: success}
    contacts: 0
world:
  - {at: 10, slip: {for: 5, factor: 0.9}}
