"""MAVLink for rollo: one vocabulary (from pymavlink's dialect) and one way to open a connection.

- :mod:`~rollocli.mavlink.vocabulary`: enums, constants and the PX4/ArduCopter mode tables.
- :mod:`~rollocli.mavlink.transport`: :func:`check_url`, :func:`open_mavlink`.

Both :mod:`rollocli.link` (rollo as the companion computer) and :mod:`rollocli.sitl` (rollo's
plant as the autopilot) build on this package and on nothing of each other.
"""

from rollocli.mavlink import transport, vocabulary
from rollocli.mavlink.transport import *  # noqa: F403
from rollocli.mavlink.vocabulary import *  # noqa: F403

# The public names are each module's own ``__all__``: a name is exported by the one list
# beside its definition.
__all__ = transport.__all__ + vocabulary.__all__
