# Two perpendicular walls meeting at the origin, for the corner hover of thesis section 4.7:
# the vehicle holds a point 2 m from both walls. NED: x north, y east; heights above the floor.
name: corner
description: Two perpendicular walls for corner hover, 2 m from each (thesis section 4.7)
wall_angle_deg: 90
bounds: {x: [0.2, 6.0], y: [0.2, 6.0], height: [0.0, 3.0]}
floor_texture: {seed: 11, cell: 0.2}
wall_texture: {color: [0.85, 0.85, 0.8]}
walls:
  # One L-shaped polyline of centre lines at x = -0.1 and y = -0.1, so that the inner faces
  # are the lines x = 0 (south wall) and y = 0 (west wall, on the left when facing north).
  - points: [[6.0, -0.1], [-0.1, -0.1], [-0.1, 6.0]]
    thickness: 0.2
    height: 3.0
starts:
  hover: {position: [2.0, 2.0], height: 1.0, yaw_deg: 0}
goals:
  hover_point: {position: [2.0, 2.0], height: 1.0}
