# Every field of a scenario, in the small office of tests/data/places (read, not flown).
name: office round
places: ../../data/places/office.yaml
robots:
  - name: r1
    start: hall
    mission: "be at door-a during 00:00:30-00:01:00"
    expect: {t1: failure}
  - name: r2
    start: office-1
    mission_file: office.mission
    expect: {t2: failure}
    contacts: 0
seeds: [3, 4]
world:
  - {at: 10, door: d1, open: false}
  - {at: "00:00:20", box: {x: 3.0, y: -0.5, width: 0.4, height: 0.4}}
  - at: +30s
    intruder: {name: visitor, path: [[0, -0.5], [7, -0.5]], speed: 1.0, radius: 0.3}
timeout: 300
expect_infeasible: false
