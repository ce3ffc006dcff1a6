"""The plant closed with rollo's control loop on the scheduler, recorded to MCAP.

This is the glue that ``rollo tune`` and ``rollo sim`` share: it knows the plant (for ground truth
and motor thrusts, which a real vehicle does not expose) but the control loop it runs sees only the
:class:`~rollocli.vehicle.Vehicle` interface.
"""

from rollocli.simulation.session import SimSession, Trace

__all__ = ["SimSession", "Trace"]
