# A trolley left across the corridor between corridor-2 and corridor-3 (only 40 cm free on
# either side of it): perception sees the route blocked, the robot stops short and goes
# round through the labs (the robotics door, the inner opening, the vision door), touching
# nothing on the way.
name: box across the corridor
places: demo
robots:
  - name: r1
    start: corridor-1
    mission: |
      be at corridor-4 during 00:04:00-00:04:30
    contacts: 0
world:
  - {at: 0, box: {x: 15.0, y: 7.5, width: 0.6, height: 2.2}}
