# An open room with a raised platform 0.5 m high, 1.5 m wide and 4 m long; the goal is on the
# platform's far end, under a low roof 0.6 m above the platform top (a shelf).
# Decision it forces: take off, land on the open near end of the platform and roll along it
# under the roof to the goal. Roll-only cannot climb the platform; no take-off or landing fits
# under the roof (a take-off needs 0.8 m above its support), so the landing is on the open end,
# and landing early is also the energy-optimal choice. Fly-only (overriding mobility) flies
# under the roof at 0.75 m, the envelope 0.025 m over the platform and 0.125 m under the roof.
schema: rollo.mission/1
name: platform
description: Fly onto a 0.5 m platform, land, and roll along it under a low roof to the goal.
mobility: hybrid
known_map: true
time_limit_s: 120.0
tolerance_m: 0.3

world:
  x_m: [0.0, 10.0]
  y_m: [0.0, 4.0]
  height_m: 3.0
  platforms:
    - {center_m: [5.0, 2.0], size_m: [4.0, 1.5], height_m: 0.5}      # x 3..7, y 1.25..2.75
  boxes:
    # the roof over the platform's far part: x 4.5..7.2, y 1.1..2.9, underside 1.1 m
    - {center_m: [5.85, 2.0], size_m: [2.7, 1.8], base_m: 1.1, height_m: 0.2}

start: {x_m: 1.0, y_m: 2.0, yaw_deg: 0.0}
goals:
  - {x_m: 6.2, y_m: 2.0, z_m: 0.5}
