# The planner's route to lab-vision goes through d-vision (corridor-2, corridor-3,
# vision-door: 14.5 m, planned arrival 00:00:45), but the door closes at 5 s. Perception
# hears it closed from the corridor; the robot stops short and goes the other way, from
# where it stands: back to corridor-2, through robotics-door and lab-robotics, then the
# one-way inner opening into lab-vision (about 22 m more); the window leaves time for it.
# It never touches the door.
name: door closed on the route
places: demo
robots:
  - name: r1
    start: corridor-2
    mission: |
      be at lab-vision during 00:05:00-00:06:00
    expect: {t1: success}
    contacts: 0
world:
  - {at: 5, door: d-vision, open: false}
