# The be-at task of be-at.scenario.yaml (corridor-1 to office-3, planned arrival
# 00:00:49), but the supervisor is killed at 20 s, in the corridor. Without its heartbeat
# the vehicle stops at 21.1 s and says so. The replacement joins at 23 s, resumes the
# mission from the run's journal (the route to office-3 under way) and drives on from
# where the robot stopped; the robot is at office-3 through the window.
name: supervisor killed on the way
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-3 during 00:01:30-00:02:30
    expect: {t1: success}
    contacts: 0
world:
  - {at: 20, kill: supervisor}
