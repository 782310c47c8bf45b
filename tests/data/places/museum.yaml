# A museum floor without beacons, 30 x 20 m (frame `museum`, metres; origin at the
# south-west corner): an entrance hall with a gallery behind a door to its north, a
# 2.4 m corridor east from the hall with an office off its north side, and an east room at
# its end. The robot localizes from the walls alone.
#
#  y=20 +----------+
#       | gallery  |
#  y=9.2|          |   +------+
#  y=8  +---==-----+   |office|
#       |          |   |      |                +-----------+ y=10
#  y=5.2|  hall    +---+--==--+----------------+           |
#       |           corridor                  ==  east room |
#  y=2.8|          +---------------------------+           |
#  y=0  +----------+                           +-----------+
#      x=0        x=10 x=14   x=18             x=22        x=30
name: museum
frame: museum

places:
  entrance:     {x: 5.0, y: 3.0}
  hall-east:    {x: 8.0, y: 4.0}
  hall-north:   {x: 4.8, y: 6.3}
  gallery-door: {x: 4.8, y: 9.6}
  gallery:      {x: 5.0, y: 14.0}
  corridor-w:   {x: 12.0, y: 4.0}
  corridor-mid: {x: 16.0, y: 4.0}
  corridor-e:   {x: 20.0, y: 4.0}
  office:       {x: 16.0, y: 7.2}
  east-door:    {x: 23.6, y: 4.0}
  east-room:    {x: 26.0, y: 5.0}

routes:
  - {from: entrance, to: hall-east, speed: 0.4}
  - {from: hall-east, to: corridor-w, speed: 0.4}
  - {from: corridor-w, to: corridor-mid, speed: 0.5}
  - {from: corridor-mid, to: corridor-e, speed: 0.5}
  - {from: corridor-e, to: east-door, speed: 0.3}
  - {from: east-door, to: east-room, speed: 0.4}
  - {from: corridor-mid, to: office, speed: 0.3}
  - {from: entrance, to: hall-north, speed: 0.4}
  - {from: hall-north, to: gallery-door, speed: 0.3}
  - {from: gallery-door, to: gallery, speed: 0.4}

regions:
  west: [entrance, hall-east, hall-north, gallery-door, gallery]
  east: [corridor-w, corridor-mid, corridor-e, office, east-door, east-room]

walls:
  # the hall and the gallery, open to the corridor at x = 10, y 2.8 to 5.2
  - [[10, 5.2], [10, 20], [0, 20], [0, 0], [10, 0], [10, 2.8]]
  # between the hall and the gallery, with its door
  - [[0, 8], [4, 8]]
  - [[5.6, 8], [10, 8]]
  # the corridor
  - [[10, 2.8], [22, 2.8]]
  - [[10, 5.2], [15.2, 5.2]]
  - [[16.8, 5.2], [22, 5.2]]
  # the office north of it
  - [[14, 5.2], [14, 9.2], [18, 9.2], [18, 5.2]]
  # the east room, its door at the corridor's end
  - [[22, 3.2], [22, 0], [30, 0], [30, 10], [22, 10], [22, 4.8]]

doors:
  d-gallery: {segment: [[4, 8], [5.6, 8]], open: true}
  d-office:  {segment: [[15.2, 5.2], [16.8, 5.2]], open: true}
  d-east:    {segment: [[22, 3.2], [22, 4.8]], open: true}
