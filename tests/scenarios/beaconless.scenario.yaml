# A night round of the museum floor (tests/data/places/museum.yaml), which has no beacons:
# the robot localizes from the sonar readings of its walls alone. Each seed's robot is
# calibrated first, as `ronde calibrate` measures it, and its estimate must stay within
# 5 cm rms and 15 cm of the truth over the whole round.
name: night round without beacons
places: ../data/places/museum.yaml
robots:
  - name: r1
    start: entrance
    mission: |
      survey east during 00:00:00-00:06:00
      survey west during 00:06:00-00:12:00
    calibrated: true
    localization: {rms: 0.05, max: 0.15}
seeds: [0, 1, 2]
