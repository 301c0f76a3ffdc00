# A classroom of 9 m (north) by 7 m (east), the kind of small room in which the 4 m URG-04LX
# laser sees walls from everywhere (thesis sections 6.2.1 and 9.2). Six student tables, a
# teacher's desk, a tall cabinet, a wall column, a door and two windows. The tables are bare
# table tops (legs omitted) from 0.70 m to 0.75 m: a horizontal laser at 1 m passes over them,
# a downward one sees them, which is the case of the height estimation of section 9.2.2.
# NED: x north (towards the front of the class), y east; heights above the floor; metres, degrees.
name: lab_room
description: A 9 m x 7 m classroom with tables, a door and windows, sized for the 4 m laser
wall_angle_deg: 90
bounds: {x: [0.2, 8.8], y: [0.2, 6.8], height: [0.0, 2.8]}
ceiling: 3.0
floor_texture: {seed: 37, cell: 0.2}
wall_texture: {color: [0.9, 0.9, 0.85]}
walls:
  # One closed polyline of centre lines 0.1 m outside the faces: inner faces x = 0 (back),
  # x = 9 (front), y = 0 (west, corridor side) and y = 7 (east, windows).
  - points: [[-0.1, -0.1], [9.1, -0.1], [9.1, 7.1], [-0.1, 7.1], [-0.1, -0.1]]
    thickness: 0.2
    height: 3.0
    openings:
      # Segment 0 is the west wall, from x = -0.1 northwards: the door spans x = 7.4 .. 8.3.
      - {segment: 0, offset: 7.5, width: 0.9, bottom: 0.0, top: 2.0, kind: door}
      # Segment 2 is the east wall, from x = 9.1 southwards: windows at x = 6.0 .. 7.6 and
      # x = 1.4 .. 3.0, sill 0.9 m, top 2.1 m. A laser at 1 m sees through them.
      - {segment: 2, offset: 1.5, width: 1.6, bottom: 0.9, top: 2.1, kind: window}
      - {segment: 2, offset: 6.1, width: 1.6, bottom: 0.9, top: 2.1, kind: window}
pillars:
  # A structural column standing 0.3 m out of the east wall between the windows: a convex
  # and two concave corners for corner-based localization.
  - {name: wall_column, shape: box, center: [4.5, 6.85], size: [0.5, 0.3], height: 3.0}
obstacles:
  # Student tables in three rows of two (tops only: 0.6 m deep, 1.2 m wide).
  - {name: table_1, shape: box, center: [2.8, 2.6], size: [0.6, 1.2], z: [0.70, 0.75]}
  - {name: table_2, shape: box, center: [2.8, 4.4], size: [0.6, 1.2], z: [0.70, 0.75]}
  - {name: table_3, shape: box, center: [4.2, 2.6], size: [0.6, 1.2], z: [0.70, 0.75]}
  - {name: table_4, shape: box, center: [4.2, 4.4], size: [0.6, 1.2], z: [0.70, 0.75]}
  - {name: table_5, shape: box, center: [5.6, 2.6], size: [0.6, 1.2], z: [0.70, 0.75]}
  - {name: table_6, shape: box, center: [5.6, 4.4], size: [0.6, 1.2], z: [0.70, 0.75]}
  # The teacher's desk at the front.
  - {name: teacher_desk, shape: box, center: [8.2, 3.5], size: [0.6, 1.4], z: [0.70, 0.75]}
  # A 1.9 m cabinet against the back wall (it reaches 5 cm into the wall so that the two
  # merge into one outline); at 1 m it is a line feature, unlike the tables.
  - {name: cabinet, shape: box, center: [0.2, 5.5], size: [0.5, 2.0], z: [0.0, 1.9]}
starts:
  # The back-left corner of the waypoint rectangle, facing the front of the class.
  default: {position: [1.5, 1.2], height: 1.0, yaw_deg: 0}
  # The hover task's start (QuadHover-v0, CoaxialHover-v0): 1.2 m above the middle of table_3
  # (x 3.9-4.5, y 2.0-3.2, top 0.75 m), facing the front. The hover start is perturbed by up to
  # 0.5 m, so the table is under the vehicle or beside it: the height case of section 9.2.2.
  hover: {position: [4.2, 2.6], height: 1.2, yaw_deg: 0}
goals:
  # Hover 0.75 m above the teacher's desk (the height laser then sees the desk top).
  over_desk: {position: [8.2, 3.5], height: 1.5}
  far_corner: {position: [7.0, 5.8], height: 1.0}
  # The point the hover task holds: its start, over table_3.
  hover_point: {position: [4.2, 2.6], height: 1.2}
waypoints:
  # A rectangle around the tables at a constant 1 m, at least 0.8 m from every table edge.
  rectangle: [[1.5, 1.2, 1.0], [7.0, 1.2, 1.0], [7.0, 5.8, 1.0], [1.5, 5.8, 1.0], [1.5, 1.2, 1.0]]
