"""The vehicle's collision envelope, computed once from the profile for every consumer.

The global planner, the local planner and the mission checks all read this one object, so that
what the checks call reachable, what A* plans through and what the motion primitives fly through
are the same vehicle. The shape is a **flat vertical cylinder** about the centre of mass:

* ``radius_m``: the horizontal reach at any heading: the propeller discs (arm + prop radius, the
  tips of a rotating prop sweep that circle), the wheels' rims (track/2 + width/2 across, a wheel
  radius fore and aft), and the body's half diagonal; the largest. 0.39 m for the Rollocopter.
* ``half_height_m``: half the vertical extent, symmetric about the centre: the wheels' radius
  (the axle is the centre of mass), the rotor plane above it, the body box; plus a margin for
  the frame's attitude (a 10° tilt lifts the far prop tip by 0.07 m; the margin is a third of
  that, the rest comes out of the map's voxel rounding). 0.225 m for the Rollocopter: 0.45 m
  tall.

A sphere that holds the vehicle is 0.78 m tall as well as wide; the cylinder flies a 0.75 m window
the sphere cannot enter. ``half_width_m`` is the reach across the direction of travel (the wheels
or the props along the body axes): 0.325 m, half the 0.65 m the vehicle is across.

**Why the planners need the turning radius, and the one passage rule.** The global lattice has
no heading: a node is a position only, and any node may be left in any of its 8 directions, so
a node is usable only where the vehicle fits *at every heading* (it may turn on the spot there):
the horizontal distance to the nearest obstacle voxel must be at least ``radius_m``, not
``half_width_m``. Added to that come the map's rounding (a box fills every 0.1 m voxel it
overlaps, and distances are measured voxel centre to voxel face) and the lattice's spacing (a
node every ``LATTICE_STRIDE`` voxels: the free band must hold one). :meth:`passage_width_m`
turns these into the narrowest straight passage the lattice is sure to plan through (1.10 m for
the Rollocopter), and the mission checks (``config/mission.py``) rasterise the mission with half
of it: what they accept, the planner can plan; what it cannot, they refuse (roll-only: exit 2).
A heading-aware lattice (x, y, yaw nodes, the vehicle's rectangle per heading) would let the
0.65 m wide vehicle roll a 0.75 m straight corridor and turn only where the full circle fits;
that needs a 3-D search per layer and motion primitives between headings, not done here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rollocli.config.bounds import MAP_RESOLUTION_M
from rollocli.config.profile import Profile

__all__ = ["LATTICE_STRIDE", "TILT_MARGIN_M", "VehicleEnvelope"]

#: The global lattice's node spacing in map voxels (``planning/lattice.py`` ``LatticeOptions``
#: takes its default from here, so the passage rule and the planner use the same spacing).
LATTICE_STRIDE = 2

#: Added to the half height for the frame's attitude in flight.
TILT_MARGIN_M = 0.025
#: Added above the wheels' diameter for the headroom a rolling vehicle needs (its pitch).
ROLLING_HEADROOM_MARGIN_M = 0.05


@dataclass(frozen=True)
class VehicleEnvelope:
    """Collision sizes of the vehicle, metres (see the module docstring).

    Attributes:
        radius_m: horizontal radius of the cylinder (any heading).
        half_height_m: half its height, about the centre of mass.
        half_width_m: reach across the direction of travel (a necessary gap).
        wheel_radius_m: the axle (centre of mass) height above the surface when rolling; for a
            vehicle without wheels, half the body's height (resting on it).
        rolling_height_m: headroom rolling needs above its surface.
        resting_height_m: from the lowest point to the top when resting on the ground.
    """

    radius_m: float
    half_height_m: float
    half_width_m: float
    wheel_radius_m: float
    rolling_height_m: float
    resting_height_m: float

    @classmethod
    def from_profile(cls, profile: Profile) -> VehicleEnvelope:
        """Derive the envelope from the profile's frame, rotors and wheels."""
        frame, rotors = profile.frame, profile.rotors
        prop_reach = frame.arm_length_m + rotors.prop_diameter_m / 2.0
        body_half_diag = 0.5 * math.hypot(frame.body_size_m[0], frame.body_size_m[1])
        across = max(
            frame.arm_length_m / math.sqrt(2.0) + rotors.prop_diameter_m / 2.0,
            frame.body_size_m[1] / 2.0,
        )
        body_half_h = frame.body_size_m[2] / 2.0
        if profile.has_wheels:
            w = profile.wheels
            half_track = w.track_m / 2.0 + w.width_m / 2.0
            radius = max(prop_reach, math.hypot(half_track, w.radius_m), body_half_diag)
            half_height = max(w.radius_m, frame.rotor_height_m, body_half_h) + TILT_MARGIN_M
            return cls(
                radius_m=radius,
                half_height_m=half_height,
                half_width_m=max(across, half_track),
                wheel_radius_m=w.radius_m,
                rolling_height_m=2.0 * w.radius_m + ROLLING_HEADROOM_MARGIN_M,
                resting_height_m=max(frame.body_size_m[2], 2.0 * w.radius_m),
            )
        half_height = max(frame.rotor_height_m, body_half_h) + TILT_MARGIN_M
        return cls(
            radius_m=max(prop_reach, body_half_diag),
            half_height_m=half_height,
            half_width_m=across,
            wheel_radius_m=body_half_h,
            rolling_height_m=frame.body_size_m[2],
            resting_height_m=frame.body_size_m[2],
        )

    def passage_width_m(
        self, resolution_m: float = MAP_RESOLUTION_M, stride: int = LATTICE_STRIDE
    ) -> float:
        """Narrowest straight passage (between faces, axis-aligned) the lattice surely plans.

        A box occupies every voxel it overlaps, so a passage ``W`` wide keeps at least
        ``floor(W / res) - 1`` whole free voxels ``N``. A node (at a voxel centre, one in every
        ``stride``) is usable when its centre is ``radius_m`` from the free band's faces (the
        distance maps measure centre to the obstacle voxel's face, which is the band's face);
        the voxel centres that qualify are the integers ``j`` in ``[r/res - 1/2, N - r/res -
        1/2]``, and ``stride`` consecutive ones hold a node whatever the alignment. The width is
        ``(N_min + 1) · res`` for the least such ``N``: 1.10 m for r = 0.39 m, res 0.1, stride 2.
        """
        ratio = self.radius_m / resolution_m
        # Closed form (no loop: a fuzzed profile's radius may be huge): the count is at least
        # ``stride`` when N >= stride - 1 + ceil(ratio - 1/2) + ratio + 1/2.
        n = math.ceil(stride - 1 + math.ceil(ratio - 0.5 - 1e-9) + ratio + 0.5 - 1e-9)
        return (n + 1) * resolution_m

    def flight_band_m(self, resolution_m: float = MAP_RESOLUTION_M) -> float:
        """Height of the map layers a flight node's cylinder is checked against, metres.

        The map-based planners check the cylinder on whole voxel layers: those within
        ``half_height_m`` of the node's voxel (``mapping/distance.py`` ``band_distance_m``),
        ``2 · ceil(H / res - 1/2) + 1`` of them, centred on the node: 0.5 m for the 0.45 m
        Rollocopter at 0.1 m. A node's band starts and ends on voxel faces, so a solid blocks it
        exactly when it overlaps the band, however the solid's faces fall in their voxels: the
        mission checks use this band to say where the planner can fly.
        """
        reach = max(0, math.ceil(self.half_height_m / resolution_m - 0.5 - 1e-9))
        return (2 * reach + 1) * resolution_m

    @property
    def rolling_radius_m(self) -> float:
        """Horizontal radius on the ground: turning on the spot sweeps the whole cylinder."""
        return self.radius_m

    @property
    def flying_radius_m(self) -> float:
        """Horizontal radius in flight (the same cylinder)."""
        return self.radius_m
