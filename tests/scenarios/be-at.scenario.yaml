# One be-at task in the demo building. Planned: corridor-1 to office-3 (19.5 m) by 00:00:49,
# then wait and hold through the window.
name: be at office-3
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at office-3 during 00:01:30-00:02:30
    expect: {t1: success}
seeds: [0, 1]
