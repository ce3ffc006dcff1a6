"""The Vehicle interface and the state and set-point types shared by the plant and the link."""

from rollocli.vehicle import interface, types
from rollocli.vehicle.interface import *  # noqa: F403
from rollocli.vehicle.types import *  # noqa: F403

# The public names are each module's own ``__all__``: a name is exported by the one list
# beside its definition.
__all__ = interface.__all__ + types.__all__
