"""The plant's components (PyFlyt-style): rotors, wheels and sensors on a shared body state.

Each takes the run's one ``numpy.random.Generator``; :class:`~rollocli.plant.Plant` wires them.
"""

from __future__ import annotations

from rollocli.plant.components import base, rotors, sensors, wheels
from rollocli.plant.components.base import *  # noqa: F403
from rollocli.plant.components.rotors import *  # noqa: F403
from rollocli.plant.components.sensors import *  # noqa: F403
from rollocli.plant.components.wheels import *  # noqa: F403

# The public names are each module's own ``__all__``: a name is exported by the one list
# beside its definition.
__all__ = base.__all__ + rotors.__all__ + sensors.__all__ + wheels.__all__
