# An arena after the 2013 Singapore Amazing Flying Machine Competition, category D2 (thesis
# section 9.4, Figs. 9.10-9.12): take off, fly through a window into the second half of the
# arena, and drop a payload on a target. The walls run at multiples of 45 deg (chamfered
# corners, a diagonal baffle, a pillar turned by 45 deg), the case of section 9.2.1 with a
# constant wall angle of 45 deg. The four stationary test positions of Table 9.4 are goals
# `station_1` .. `station_4`; the map origin is the take-off point.
# NED: x north, y east; heights above the floor; metres and degrees.
name: safmc2013
description: SAFMC 2013 arena with 45 deg walls, a window to fly through and a payload drop target (thesis section 9.4)
wall_angle_deg: 45
bounds: {x: [-3.7, 13.7], y: [-6.7, 7.7], height: [0.0, 2.8]}
floor_texture: {seed: 53, cell: 0.25}
wall_texture: {color: [0.82, 0.72, 0.55]}
walls:
  # The arena boundary: a closed polyline of centre lines (faces 0.1 m inside) spanning
  # x = -4 .. 14, y = -7 .. 8, its four corners cut off at 45 deg.
  - points:
      - [-4.0, -5.0]
      - [-2.0, -7.0]
      - [12.0, -7.0]
      - [14.0, -5.0]
      - [14.0, 6.0]
      - [12.0, 8.0]
      - [-2.0, 8.0]
      - [-4.0, 6.0]
      - [-4.0, -5.0]
    thickness: 0.2
    height: 3.0
  # The partition across the arena at x = 5 (faces x = 4.9 and 5.1). Its only passage is a
  # window 1.5 m wide at y = 2.25 .. 3.75 (offset from the first point, y = -7), sill 0.9 m,
  # top 2.1 m: pass it at 1.5 m with 0.6 m to spare above, below and on each side.
  - points: [[5.0, -7.0], [5.0, 8.0]]
    thickness: 0.2
    height: 3.0
    openings:
      - {segment: 0, offset: 9.25, width: 1.5, bottom: 0.9, top: 2.1, kind: window}
  # A diagonal baffle (45 deg) between the window and the drop target.
  - points: [[7.0, -1.0], [9.0, 1.0]]
    thickness: 0.2
    height: 3.0
pillars:
  # A square pillar turned by 45 deg in the take-off half.
  - {name: pillar, shape: box, center: [1.0, -3.0], size: [0.6, 0.6], yaw_deg: 45, height: 3.0}
obstacles:
  # The payload target: a round mat 1 m across, 2 cm thick, on the floor.
  - {name: drop_target, shape: cylinder, center: [10.0, -2.0], radius: 0.5, z: [0.0, 0.02]}
starts:
  # The take-off point, hovering at 1 m and facing north, towards the partition.
  default: {position: [0.0, 0.0], height: 1.0, yaw_deg: 0}
  # The same point on the floor, for the take-off of the mission (QuadSAFMC-v0): the
  # quadrotor's CG is 0.175 m up when it stands on the floor (collision cylinder 0.35 m tall).
  takeoff: {position: [0.0, 0.0], height: 0.18, yaw_deg: 0}
goals:
  # Release the payload 1.5 m above the centre of the target mat.
  drop_target: {position: [10.0, -2.0], height: 1.5}
  # Where to land after the drop, 1.6 m south-east of the mat's centre, clear of the mat.
  landing: {position: [11.0, -3.2], height: 1.5}
  # The stationary test positions of Table 9.4, at 1 m.
  station_1: {position: [-2.0, -4.0], height: 1.0}
  station_2: {position: [2.0, -5.0], height: 1.0}
  station_3: {position: [11.0, -3.0], height: 1.0}
  station_4: {position: [1.0, 6.0], height: 1.0}
waypoints:
  # The mission at 1.5 m: climb, line up with the window, fly through it, go round the
  # baffle's north end and stop over the target.
  mission:
    - [0.0, 0.0, 1.5]
    - [3.5, 3.0, 1.5]
    - [6.5, 3.0, 1.5]
    - [10.5, 1.5, 1.5]
    - [10.0, -2.0, 1.5]
