# Both lab doors close at 1 s, and the labs have no other way in: the robot tries the
# vision door, then the robotics door, then the vision door again (three attempts), and
# gives lab-vision up; the task fails, and `--explain` says why its wait and hold never ran.
name: both lab doors locked
places: demo
robots:
  - name: r1
    start: corridor-2
    mission: |
      be at lab-vision during 00:01:00-00:01:30
    expect: {t1: failure}
world:
  - {at: 1, door: d-vision, open: false}
  - {at: 1, door: d-robotics, open: false}
