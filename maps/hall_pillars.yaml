# An indoor hall of 30 m (north) by 20 m (east) with pillars and a protruding corner, like the
# hall of the wall-following flight test (thesis chapter 7, Figs. 7.7-7.14) and the FastSLAM
# runs of chapter 8 (Fig. 8.10). Sized for the 30 m UTM-30LX.
#
# The wall follower of chapter 7 keeps 1.4 m from the wall on its left (section 4.7). From the
# `wall_follow` start it flies north along the west wall, passes a steel column standing 3 m
# out from that wall (the "avoid a pillar" of Fig. 7.9), meets the north wall ahead (Fig. 7.11),
# follows it east, turns south along the face of the block in the north-east corner, goes round
# the block's protruding corner (Fig. 7.12), meets the east wall (Fig. 7.13) and follows it
# (Fig. 7.14), and so on round the hall: the `wall_loop` waypoints trace that route. Every
# pillar stands at least 3 m from every wall, so the route is never blocked.
# NED: x north, y east; heights above the floor; metres and degrees.
name: hall_pillars
description: A 30 m x 20 m hall with pillars and a protruding corner for wall following and SLAM (thesis chapters 7-8)
wall_angle_deg: 90
bounds: {x: [0.2, 29.8], y: [0.2, 19.8], height: [0.0, 4.0]}
floor_texture: {seed: 41, cell: 0.3}
wall_texture: {color: [0.78, 0.78, 0.74]}
walls:
  # The hall outline as one closed polyline of centre lines 0.15 m outside the faces. Inner
  # faces: x = 0 (south), y = 0 (west), x = 30 (north), y = 20 (east), and the block in the
  # north-east corner (x > 22, y > 14) with faces y = 14 and x = 22 and its protruding corner
  # at (22, 14). No doors: the hall is closed, so the outside of the block is never seen.
  - points:
      - [-0.15, -0.15]
      - [30.15, -0.15]
      - [30.15, 14.15]
      - [22.15, 14.15]
      - [22.15, 20.15]
      - [-0.15, 20.15]
      - [-0.15, -0.15]
    thickness: 0.3
    height: 5.0
pillars:
  # A row of square concrete pillars 6.2 m from the west wall.
  - {name: pillar_a1, shape: box, center: [6.0, 6.5], size: [0.6, 0.6], height: 5.0}
  - {name: pillar_a2, shape: box, center: [12.0, 6.5], size: [0.6, 0.6], height: 5.0}
  - {name: pillar_a3, shape: box, center: [18.0, 6.5], size: [0.6, 0.6], height: 5.0}
  - {name: pillar_a4, shape: box, center: [24.0, 6.5], size: [0.6, 0.6], height: 5.0}
  # A row of round pillars 6.2 m from the east wall; the fourth would stand in the block.
  - {name: pillar_b1, shape: cylinder, center: [6.0, 13.5], radius: 0.3, height: 5.0}
  - {name: pillar_b2, shape: cylinder, center: [12.0, 13.5], radius: 0.3, height: 5.0}
  - {name: pillar_b3, shape: cylinder, center: [18.0, 13.5], radius: 0.3, height: 5.0}
  # A steel column 3.0 m out from the west wall, 1.6 m from the wall follower's path.
  - {name: steel_column, shape: box, center: [15.0, 3.25], size: [0.5, 0.5], height: 5.0}
magnetic_disturbances:
  # The steel column bends the magnetic field: the magnetometer-aided yaw is off by up to
  # 20 deg near it, fading to zero 3.5 m away (the "artificial magnetic field" of section 6.1.2).
  - {center: [15.0, 3.25], radius: 3.5, yaw_error_deg: 20.0}
starts:
  # 1.4 m from the west wall (on the left), 2 m from the south wall, facing north along it.
  wall_follow: {position: [2.0, 1.4], height: 1.0, yaw_deg: 0}
  # In the open between the two pillar rows.
  default: {position: [10.0, 10.0], height: 1.0, yaw_deg: 0}
goals:
  north_end: {position: [27.0, 10.0], height: 1.0}
  # Past the protruding corner, out of sight from the start.
  behind_corner: {position: [19.0, 17.5], height: 1.0}
waypoints:
  # The wall follower's loop, 1.4 m from the walls, at 1 m (clockwise seen from above).
  wall_loop:
    - [2.0, 1.4, 1.0]
    - [28.6, 1.4, 1.0]
    - [28.6, 12.6, 1.0]
    - [20.6, 12.6, 1.0]
    - [20.6, 18.6, 1.0]
    - [1.4, 18.6, 1.0]
    - [1.4, 1.4, 1.0]
    - [2.0, 1.4, 1.0]
  # A rectangle round the row of round pillars at 1.5 m, at least 1.7 m from every pillar.
  rectangle: [[3.0, 10.0, 1.5], [20.0, 10.0, 1.5], [20.0, 17.0, 1.5], [3.0, 17.0, 1.5], [3.0, 10.0, 1.5]]
