# A 1.2 m corridor with 1.5 m walls and an open top: first a 0.4 m obstacle across it, then a 2 m
# tunnel whose roof is 0.6 m above the floor, then the goal.
# Decision it forces: hop the obstacle (flying is allowed), then land BEFORE the tunnel and roll
# through it. The roof leaves room to roll (the vehicle is 0.4 m tall + 0.1 m buffer) but not to
# take off or fly (a take-off needs 0.8 m). The obstacle is not removable, so the landing is
# always forced. The tunnel is the only way on the ground (the roof gives a warning); fly-only
# (overriding mobility) flies over the roof, whose top is 1.5 m in a 3 m world.
schema: rollo.mission/1
name: low_tunnel
description: Hop an obstacle, then land and roll through a 0.6 m tunnel too low to fly in.
mobility: hybrid
obstacles: true
known_map: true
time_limit_s: 120.0
tolerance_m: 0.3

world:
  x_m: [-0.3, 10.3]
  y_m: [-0.4, 1.6]
  height_m: 3.0
  walls:
    - {from_m: [-0.05, -0.05], to_m: [10.05, -0.05], height_m: 1.5}
    - {from_m: [-0.05, 1.25], to_m: [10.05, 1.25], height_m: 1.5}
    - {from_m: [-0.05, -0.05], to_m: [-0.05, 1.25], height_m: 1.5}
    - {from_m: [10.05, -0.05], to_m: [10.05, 1.25], height_m: 1.5}
  boxes:
    # the tunnel's roof: x 5..7, over the corridor and its walls, underside 0.6 m, top 1.5 m
    - {center_m: [6.0, 0.6], size_m: [2.0, 1.4], base_m: 0.6, height_m: 0.9}
  obstacles:
    - {center_m: [2.5, 0.6], size_m: [0.2, 1.2], height_m: 0.4, removable: false}

start: {x_m: 0.6, y_m: 0.6, yaw_deg: 0.0}
goals:
  - {x_m: 9.4, y_m: 0.6}
