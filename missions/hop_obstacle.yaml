# A straight corridor 1.2 m wide with 1.5 m walls and an open top, blocked across its whole width
# by a 0.4 m box halfway along.
# Decision it forces: take off, hop the obstacle, land and roll on. There is no way round on the
# ground (roll-only cannot reach the goal: override mobility to roll-only for the error), and
# flying the whole 7 m costs about 5× the power of rolling it. The obstacle is removable, so
# overriding obstacles to false gives the all-rolling run to compare with.
schema: rollo.mission/1
name: hop_obstacle
description: A 1.2 m corridor blocked across by a 0.4 m obstacle that must be hopped.
mobility: hybrid
obstacles: true
known_map: true
time_limit_s: 90.0
tolerance_m: 0.3

world:
  x_m: [-0.3, 8.3]
  y_m: [-0.4, 1.6]
  height_m: 3.0
  walls:
    - {from_m: [-0.05, -0.05], to_m: [8.05, -0.05], height_m: 1.5}   # south face y 0
    - {from_m: [-0.05, 1.25], to_m: [8.05, 1.25], height_m: 1.5}     # north face y 1.2
    - {from_m: [-0.05, -0.05], to_m: [-0.05, 1.25], height_m: 1.5}   # west end
    - {from_m: [8.05, -0.05], to_m: [8.05, 1.25], height_m: 1.5}     # east end
  obstacles:
    - {center_m: [4.0, 0.6], size_m: [0.2, 1.2], height_m: 0.4}

start: {x_m: 0.6, y_m: 0.6, yaw_deg: 0.0}
goals:
  - {x_m: 7.4, y_m: 0.6}
