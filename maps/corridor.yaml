# A plain corridor, 30 m long (north) and 2.5 m wide (east), closed at both ends. It is the
# degenerate case of thesis section 6.2.1: away from the ends a horizontal laser sees only two
# parallel straight lines, so scan matching (ICP) and line-based localization cannot tell how
# far the vehicle has moved along the corridor; with the 4 m URG-04LX the end walls stay out
# of range for the 22 m in the middle, with the 30 m UTM-30LX they come into view.
# NED: x north, y east; heights above the floor; metres and degrees.
name: corridor
description: A 30 m x 2.5 m corridor, the degenerate single-line case of scan matching (thesis section 6.2.1)
wall_angle_deg: 90
# The vehicle's centre must stay 0.2 m off the wall faces; the top of the flight volume is
# 0.2 m below the ceiling.
bounds: {x: [0.2, 29.8], y: [0.2, 2.3], height: [0.0, 2.8]}
ceiling: 3.0
floor_texture: {seed: 23, cell: 0.25}
wall_texture: {color: [0.88, 0.86, 0.78]}
walls:
  # One closed polyline of wall centre lines 0.1 m outside the faces, so that the inner faces
  # are x = 0 (south end), x = 30 (north end), y = 0 (west side) and y = 2.5 (east side).
  # No doors or windows: a gap would break the single line.
  - points: [[-0.1, -0.1], [30.1, -0.1], [30.1, 2.6], [-0.1, 2.6], [-0.1, -0.1]]
    thickness: 0.2
    height: 3.0
starts:
  # On the centre line 2 m from the south end, facing north along the corridor.
  default: {position: [2.0, 1.25], height: 1.0, yaw_deg: 0}
  # The same 2 m from the north end, facing south.
  north_end: {position: [28.0, 1.25], height: 1.0, yaw_deg: 180}
goals:
  far_end: {position: [28.0, 1.25], height: 1.0}
waypoints:
  # Straight down the centre line and back at a constant height.
  centre_line: [[2.0, 1.25, 1.0], [28.0, 1.25, 1.0], [2.0, 1.25, 1.0]]
