# office-4 is 27 m from corridor-1: the earliest arrival is 00:01:06, after the window starts,
# so the planner must refuse the mission before anything runs.
name: too early to reach office-4
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-4 during 00:00:20-00:00:50
expect_infeasible: true
