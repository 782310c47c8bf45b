# The be-at task of be-at.scenario.yaml (corridor-1 to office-3, planned arrival
# 00:00:49), but the supervisor is killed at 20 s, in the corridor. Without its heartbeat
# the vehicle stops at 21.1 s and says so. The replacement joins at 23 s and, with no
# journal to resume from, flies the mission again from its start: it dispatches the
# route's first leg again, drives back to corridor-1 and arrives at office-3 at about
# 109 s, after the window opened (00:01:30). The task fails until a restarted supervisor
# resumes its mission.
name: supervisor killed on the way
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-3 during 00:01:30-00:02:30
    expect: {t1: failure}
world:
  - {at: 20, kill: supervisor}
