# Survey the east wing from corridor-3. Planned: its seven places visited in 39.6 m by
# 00:02:49; the window leaves the robot nearly three times as long.
name: survey the east wing
places: demo
robots:
  - name: r1
    start: corridor-3
    mission: |
      survey east-wing during 00:00:00-00:08:00
    expect: {t1: success}
