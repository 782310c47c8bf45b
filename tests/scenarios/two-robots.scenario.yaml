# Two robots in the same building, each in its own namespace and its own simulated world:
# r1 surveys the west wing from corridor-1 (planned 32.5 m by 00:02:15), r2 goes from the
# dock to office-4 (6.8 m, planned arrival 00:00:29) and holds there.
name: two robots, two missions
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      survey west-wing during 00:00:00-00:08:00
    expect: {t1: success}
  - name: r2
    start: dock
    mission: |
      be at office-4 during 00:01:00-00:02:00
    expect: {t1: success}
