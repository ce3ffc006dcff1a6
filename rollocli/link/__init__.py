"""The MAVLink link: rollo's pipeline on a PX4 or ArduPilot autopilot (only pymavlink user).

- :class:`Link` (``rollocli.link.connection``): a :class:`~rollocli.vehicle.Vehicle` over MAVLink.
- :class:`Supervisor`: the failsafe state machine, pure; :class:`FlightSession`: both together.
- :func:`run_preflight` / :class:`PreflightReport`, and :data:`PARAM_ADVICE` for the README.

pymavlink itself is imported only when a connection is opened, so this package (and the
supervisor the autonomy may use) imports without it.
"""

from rollocli.link.connection import CommandResult, Link, ShadowRecord, check_url
from rollocli.link.errors import (
    BadUrlError,
    CommandRefusedError,
    NoHeartbeatError,
    PreflightRefusedError,
)
from rollocli.link.preflight import (
    PARAM_ADVICE,
    Check,
    ParamAdvice,
    PreflightInputs,
    PreflightReport,
    Severity,
    advice_markdown,
    gather_inputs,
    run_preflight,
)
from rollocli.link.protocol import Autopilot, FlightMode, LandedState
from rollocli.link.session import FlightSession
from rollocli.link.signing import load_signing_key
from rollocli.link.sources import (
    ExternalPose,
    PointCloudSource,
    PoseSource,
    UdpJsonPoseSource,
)
from rollocli.link.status import LinkStatus
from rollocli.link.supervisor import Action, Decision, Failsafe, Phase, Supervisor, SupervisorConfig

__all__ = [
    "PARAM_ADVICE",
    "Action",
    "Autopilot",
    "BadUrlError",
    "Check",
    "CommandRefusedError",
    "CommandResult",
    "Decision",
    "ExternalPose",
    "Failsafe",
    "FlightMode",
    "FlightSession",
    "LandedState",
    "Link",
    "LinkStatus",
    "NoHeartbeatError",
    "ParamAdvice",
    "Phase",
    "PointCloudSource",
    "PoseSource",
    "PreflightInputs",
    "PreflightRefusedError",
    "PreflightReport",
    "Severity",
    "ShadowRecord",
    "Supervisor",
    "SupervisorConfig",
    "UdpJsonPoseSource",
    "advice_markdown",
    "check_url",
    "gather_inputs",
    "load_signing_key",
    "run_preflight",
]
