# The robot drives to corridor-4 (planned arrival 00:00:33) and watches the east wing from
# there. At 00:01:30 an intruder steps into the corridor 4 m west of the robot, within its
# sonars' 5 m, and walks east along the corridor's north side at 0.5 m/s, passing 0.45 m
# from the robot's flank, and leaves near the dock at 00:01:44. Both windows hold it.
name: intruder in the east corridor
places: demo
robots:
  - name: r1
    start: corridor-2
    mission: |
      be at corridor-4 during 00:01:00-00:03:00
      signal intruder within east-wing during 00:01:00-00:03:00
    expect: {t1: success, t2: success}
world:
  - at: "00:01:30"
    intruder: {name: i1, path: [[22.0, 8.6], [29.0, 8.6]], speed: 0.5, radius: 0.25}
