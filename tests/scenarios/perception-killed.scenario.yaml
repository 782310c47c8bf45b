# The be-at task of be-at.scenario.yaml (corridor-1 to office-3, 19.5 m, planned arrival
# 00:00:49), but perception is killed at 20 s, in the corridor. The vehicle goes on on
# odometry, its covariance growing, for the 3 s until perception's replacement joins the
# lockstep; the new perception corrects the pose from the walls again, and the robot is at
# office-3 through the window. The run restarts perception once.
name: perception killed on the way
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-3 during 00:01:30-00:02:30
    expect: {t1: success}
    contacts: 0
world:
  - {at: 20, kill: perception}
