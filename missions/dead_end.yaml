# Two corridors round a central block under a cover (no flying over the walls): the north one is
# the short way to the goal, the south one the long way round. The prior map shows the north
# corridor open, but a wall (`prior: false`) closes it halfway: only the lidar finds it.
# Decision it forces: the global plan first goes north (8 m), and must change to the south loop
# (about 15 m) once the lidar sees the wall after the turn into the north corridor. The wall
# reaches the cover, so it cannot be hopped.
#
#   y 3.7 +----------------------------------------+
#         |      north corridor   #   G            |
#     2.5 |    +---------------------------+       |
#         | S  |        central block      |       |
#     1.2 |    +---------------------------+       |
#         |      south corridor                    |
#       0 +----------------------------------------+
#         x 0  1.2          5.0            8.8    10
schema: rollo.mission/1
name: dead_end
description: The short corridor is closed by a wall absent from the prior map; replan the long way.
mobility: hybrid
known_map: true
time_limit_s: 180.0
tolerance_m: 0.3

world:
  x_m: [-0.3, 10.3]
  y_m: [-0.3, 4.0]
  height_m: 2.0
  ceiling_m: 1.5
  walls:
    - {from_m: [-0.05, -0.05], to_m: [10.05, -0.05], height_m: 1.5}
    - {from_m: [10.05, -0.05], to_m: [10.05, 3.75], height_m: 1.5}
    - {from_m: [10.05, 3.75], to_m: [-0.05, 3.75], height_m: 1.5}
    - {from_m: [-0.05, 3.75], to_m: [-0.05, -0.05], height_m: 1.5}
    # the hidden wall across the north corridor at x 5
    - {from_m: [5.0, 2.5], to_m: [5.0, 3.7], height_m: 1.5, prior: false}
  boxes:
    - {center_m: [5.0, 1.85], size_m: [7.6, 1.3], height_m: 1.5}   # the central block

start: {x_m: 0.6, y_m: 1.85, yaw_deg: 90.0}     # west end, facing north
goals:
  - {x_m: 7.5, y_m: 3.1}
