# A scenario with a mistake in nearly every field.
name: many errors
places: ../../data/places/office.yaml
robots:
  - name: r1
    start: hal
    mission: |
      be at door-a during 00:00:30-00:01:00
      survey east-wing durin +2m-+5m
  - name: r1
    start: hall
    mission: |
      be at office-2 during 00:00:30-00:01:00
      survey west-wing during +2m-+5m
    expect: {t1: sucess, t3: failure}
  - name: robot one
    start: hall
    mission_file: nowhere.mission
seeds: []
world:
  - {at: 10, door: d2, open: true}
timeout: 0
colour: blue
