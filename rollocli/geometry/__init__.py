"""Frames, rotations and angle maths.

Conventions (fixed; see the README's design notes):

* World frame ENU (x east, y north, z up); body frame FLU (x forward, y left, z up).
* NED/FRD exist only at the MAVLink boundary and are converted in :mod:`rollocli.geometry.frames`.
* Quaternions inside rollo are **x, y, z, w** (scalar last, as scipy, pybullet and Foxglove use);
  MAVLink's are **w, x, y, z**. Every name says which: ``q_wb_xyzw`` rotates body vectors into the
  world frame.
* The paper's rolling frame r (z along the ground normal, yaw only) is :class:`RollingFrame`.
"""

from rollocli.geometry import angles, frames, shapes
from rollocli.geometry.angles import *  # noqa: F403
from rollocli.geometry.frames import *  # noqa: F403
from rollocli.geometry.shapes import *  # noqa: F403

# The public names are each module's own ``__all__``: a name is exported by the one list
# beside its definition.
__all__ = angles.__all__ + frames.__all__ + shapes.__all__
