# A 6 m straight on an open floor: no walls, no ceiling, no obstacles. For quick tests.
# Decision it forces: none — the energy-optimal plan rolls the whole way and never takes off.
schema: rollo.mission/1
name: open_floor
description: A 6 m straight on an open floor, nothing in the way (quick tests).
mobility: hybrid
known_map: true
time_limit_s: 60.0
tolerance_m: 0.3

world:
  x_m: [-1.5, 7.5]
  y_m: [-2.0, 2.0]
  height_m: 3.0

start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0}
goals:
  - {x_m: 6.0, y_m: 0.0}
