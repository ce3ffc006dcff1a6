# The paper's test course (section "Test Environment"): an enclosed maze with a covered top,
# corridors 1.2 m wide, frequent 180° hairpins, walls 1.5 m high, about 18 m per lap and three
# removable obstacles 0.4 m high (the paper's figure shows the layout only as a sketch, so this is
# a faithful reconstruction, not a copy).
#
# Decision it forces: roll the corridors, and — with the obstacles in — hop each obstacle and land
# again; the obstacles span the corridor, so rolling round them is impossible. Run it three ways
# (the paper's experiments) with the loader's overrides: obstacles false (it never flies), as is
# (hybrid), mobility fly-only.
#
# Layout (x east, y north; inner faces of the outer walls at x 0 / 4.4, y 0 / 5.1; walls 0.1 m):
#
#   y 5.1 +-------------------------------+
#         | <------ corridor 4 ---------- |   centre line y 4.5
#     3.9 |   +-------------------+       |
#         | ^ | ---- corridor 3 ----->    |   centre line y 3.2, hairpin east
#     2.6 | | |        +------------------+
#         | | | <--- corridor 2 ------    |   centre line y 1.9, hairpin west
#     1.2 | | +-------------------+       |
#         | S ---- corridor 1 ----->      |   centre line y 0.6, hairpin east
#       0 +-------------------------------+
#         x 0  1.2                3.2     4.4
#
# The return corridor x 0..1.2 closes the loop. Centre line: 3.2 + 1.3 + 1.9 + 1.3 + 1.9 + 1.3
# + 3.2 + 3.9 = 18.0 m per lap. Obstacles: across corridor 1, corridor 3 and the return corridor.
schema: rollo.mission/1
name: test_course
description: The paper's test course, an enclosed maze (1.2 m corridors, 1.5 m walls, ~18 m lap).
mobility: hybrid
obstacles: true
known_map: true           # the maze is known; the planner maps it again with the lidar anyway
time_limit_s: 240.0       # 18 m at the paper's 0.3 m/s is 60 s, plus hops and turns
tolerance_m: 0.3
safety_buffer_m: 0.1

world:
  x_m: [-0.3, 4.7]
  y_m: [-0.3, 5.4]
  height_m: 2.0
  ceiling_m: 1.5          # the cover rests on the 1.5 m walls
  walls:
    # outer walls (centre lines 0.05 m outside the inner faces)
    - {from_m: [-0.05, -0.05], to_m: [4.45, -0.05], height_m: 1.5}   # south
    - {from_m: [4.45, -0.05], to_m: [4.45, 5.15], height_m: 1.5}     # east
    - {from_m: [4.45, 5.15], to_m: [-0.05, 5.15], height_m: 1.5}     # north
    - {from_m: [-0.05, 5.15], to_m: [-0.05, -0.05], height_m: 1.5}   # west
    # the spine between the return corridor and the serpentine (faces x 1.2 / 1.3, y 1.2..3.9)
    - {from_m: [1.25, 1.25], to_m: [1.25, 3.85], height_m: 1.5}
    # corridor 1 | corridor 2: from the spine to x 3.2 (a 1.2 m gap for the east hairpin)
    - {from_m: [1.25, 1.25], to_m: [3.15, 1.25], height_m: 1.5}
    # corridor 2 | corridor 3: from x 2.5 (a 1.2 m gap for the west hairpin) to the east wall
    - {from_m: [2.55, 2.55], to_m: [4.45, 2.55], height_m: 1.5}
    # corridor 3 | corridor 4: from the spine to x 3.2 (east hairpin)
    - {from_m: [1.25, 3.85], to_m: [3.15, 3.85], height_m: 1.5}
  obstacles:              # removable (the paper's red lines), 0.2 m deep, across the corridor
    - {center_m: [2.2, 0.6], size_m: [0.2, 1.2], height_m: 0.4}     # corridor 1
    - {center_m: [2.85, 3.2], size_m: [0.2, 1.2], height_m: 0.4}    # corridor 3
    - {center_m: [0.6, 2.55], size_m: [1.2, 0.2], height_m: 0.4}    # return corridor

start: {x_m: 0.6, y_m: 0.6, yaw_deg: 0.0}   # south-west corner, facing east along corridor 1

laps:
  count: 1
  waypoints:              # the corners of the centre line; the last is the start
    - {x_m: 3.8, y_m: 0.6}
    - {x_m: 3.8, y_m: 1.9}
    - {x_m: 1.9, y_m: 1.9}
    - {x_m: 1.9, y_m: 3.2}
    - {x_m: 3.8, y_m: 3.2}
    - {x_m: 3.8, y_m: 4.5}
    - {x_m: 0.6, y_m: 4.5}
    - {x_m: 0.6, y_m: 0.6}
