# The bundled demo building: one floor of a robotics laboratory, 30 x 15 m, in the frame
# `lab` (metres, headings in degrees counter-clockwise from +x; origin at the south-west
# corner).
#
#        x=0       7.5       15        22.5      30
#  y=15  +---------+---------+---------+---------+
#        | office-1| office-2| office-3| office-4|   offices: 1.6 m openings
#  y=9   +---  ----+---  ----+---  ----+---  ----+
#        | corridor-1 .. corridor-4        dock  |   corridor: 3 m wide, charging dock at its end
#  y=6   +-------------==----+---==--------------+   doors d-robotics, d-vision: 1.6 m wide
#        | lab-robotics      |       lab-vision  |
#        |                                       |   a 1.6 m opening between the labs
#        |                   |                   |
#  y=0   +-------------------+-------------------+
#
# Places sit at least 1.5 m from every wall, so the robot (0.8 x 1.2 m, origin on the wheel
# axis 0.3 m from its rear) can turn in place anywhere; routes keep at least 0.8 m from every
# wall and door jamb. The corridor runs along y = 7.5 with a waypoint across from every
# room. The door thresholds (robotics-door, vision-door) are just inside the labs, facing in.
# Traffic from the robotics lab into the vision lab uses the inner opening one way; the way
# back is through the vision lab's door and the corridor.
# The west wing is everything west of x = 15, the east wing everything east of it.
name: lifia-lab
frame: lab

places:
  corridor-1:    {x: 3.75, y: 7.5}
  corridor-2:    {x: 11.25, y: 7.5}
  corridor-3:    {x: 18.75, y: 7.5}
  corridor-4:    {x: 26.25, y: 7.5}
  dock:          {x: 28.5, y: 7.5, heading: 0, radius: 0.2}
  office-1:      {x: 3.75, y: 12.0, surveillance: [turn]}
  office-2:      {x: 11.25, y: 12.0, surveillance: [turn]}
  office-3:      {x: 18.75, y: 12.0, surveillance: [turn]}
  office-4:      {x: 26.25, y: 12.0, surveillance: [turn]}
  robotics-door: {x: 11.25, y: 4.5, heading: -90, radius: 0.3}
  vision-door:   {x: 18.75, y: 4.5, heading: -90, radius: 0.3}
  lab-robotics:  {x: 7.5, y: 3.0, surveillance: [turn, watch]}
  lab-vision:    {x: 22.5, y: 3.0, surveillance: [turn, watch]}

routes:
  # the corridor, patrolled while watching
  - {from: corridor-1, to: corridor-2, speed: 0.5, surveillance: [watch]}
  - {from: corridor-2, to: corridor-3, speed: 0.5, surveillance: [watch]}
  - {from: corridor-3, to: corridor-4, speed: 0.5, surveillance: [watch]}
  - {from: corridor-4, to: dock, speed: 0.3}
  # into the offices through their openings
  - {from: corridor-1, to: office-1, speed: 0.4}
  - {from: corridor-2, to: office-2, speed: 0.4}
  - {from: corridor-3, to: office-3, speed: 0.4}
  - {from: corridor-4, to: office-4, speed: 0.4}
  # through the lab doors, slowly, then curving into the labs
  - {from: corridor-2, to: robotics-door, speed: 0.3}
  - {from: corridor-3, to: vision-door, speed: 0.3}
  - {from: robotics-door, to: lab-robotics, procedure: clothoid, speed: 0.4}
  - {from: vision-door, to: lab-vision, procedure: clothoid, speed: 0.4}
  # from lab to lab through the inner opening, west to east only
  - {from: lab-robotics, to: lab-vision, speed: 0.6, surveillance: [watch], oneway: true}

regions:
  west-wing: [corridor-1, corridor-2, office-1, office-2, robotics-door, lab-robotics]
  east-wing: [corridor-3, corridor-4, dock, office-3, office-4, vision-door, lab-vision]

walls:
  # the outer boundary, closed
  - [[0, 0], [30, 0], [30, 15], [0, 15], [0, 0]]
  # the corridor's north wall, open in front of each office
  - [[0, 9], [2.95, 9]]
  - [[4.55, 9], [10.45, 9]]
  - [[12.05, 9], [17.95, 9]]
  - [[19.55, 9], [25.45, 9]]
  - [[27.05, 9], [30, 9]]
  # between the offices
  - [[7.5, 9], [7.5, 15]]
  - [[15, 9], [15, 15]]
  - [[22.5, 9], [22.5, 15]]
  # the corridor's south wall, with the two lab doorways
  - [[0, 6], [10.45, 6]]
  - [[12.05, 6], [17.95, 6]]
  - [[19.55, 6], [30, 6]]
  # between the labs, with an opening
  - [[15, 0], [15, 2.2]]
  - [[15, 3.8], [15, 6]]

doors:
  d-robotics: {segment: [[10.45, 6], [12.05, 6]], open: true}
  d-vision:   {segment: [[17.95, 6], [19.55, 6]], open: true}

beacons:                # on walls; the robot sees one within 8 m in every room and the corridor
  b-west: {x: 0.0, y: 7.5, sigma: 0.02}
  b-mid:  {x: 15.0, y: 9.0, sigma: 0.02}
  b-east: {x: 30.0, y: 7.5, sigma: 0.02}
  b-robotics: {x: 7.5, y: 0.0, sigma: 0.02}
  b-vision: {x: 22.5, y: 0.0, sigma: 0.02}
  b-office-1: {x: 3.75, y: 15.0, sigma: 0.02}
  b-office-2: {x: 11.25, y: 15.0, sigma: 0.02}
  b-office-3: {x: 18.75, y: 15.0, sigma: 0.02}
  b-office-4: {x: 26.25, y: 15.0, sigma: 0.02}
