"""Parameters: read and set the autopilot's, with typed results (MAVSDK's Param plugin).

PX4 sends integer parameters bytewise, ArduPilot as a C cast (:func:`~rollocli.link.protocol.
decode_param_value`); a set is checked against the PARAM_VALUE the autopilot echoes.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from rollocli.errors import LinkError
from rollocli.link.connection import Connection
from rollocli.link.dryrun import DryRun, LinkPart
from rollocli.link.protocol import decode_param_value, encode_param_value

__all__ = ["ParamResult", "ParamStatus", "Params"]


class ParamStatus(enum.Enum):
    """How a PARAM_SET ended."""

    SET = "set"  # the echo has the value asked for
    DIFFERENT = "different"  # the echo has another value (the autopilot clamped or refused it)
    NO_ANSWER = "no answer"  # no PARAM_VALUE came back
    DRY_RUN = "dry run"  # nothing was sent


@dataclass(frozen=True)
class ParamResult:
    """The outcome of setting one parameter.

    Attributes:
        name: the parameter.
        asked: the value sent.
        got: the value the autopilot echoed (None without an echo).
        status: how it ended.
    """

    name: str
    asked: float
    got: float | int | None
    status: ParamStatus

    @property
    def ok(self) -> bool:
        """Whether the autopilot now has the value asked for."""
        return self.status is ParamStatus.SET


class Params(LinkPart):
    """The autopilot's parameters."""

    def __init__(self, connection: Connection, dry_run: DryRun) -> None:
        super().__init__(connection, dry_run)
        self._values: dict[str, tuple[float | int, int]] = {}
        connection.subscribe("PARAM_VALUE", self._on_value)

    def _on_value(self, msg: Any, rx_s: float) -> None:
        del rx_s
        name = msg.param_id.decode() if isinstance(msg.param_id, bytes) else msg.param_id
        value = decode_param_value(self._c.autopilot, msg.param_value, msg.param_type)
        self._values[name] = (value, msg.param_type)

    def read(
        self, names: Iterable[str], *, timeout_s: float = 0.9, retries: int = 2
    ) -> dict[str, float | int | None]:
        """Read parameters with PARAM_REQUEST_READ; a parameter that never answers is None."""
        c = self._c
        wanted = list(dict.fromkeys(names))
        system, component = c.target
        with c.lock:
            for name in wanted:
                self._values.pop(name, None)
        for _ in range(retries + 1):
            with c.lock:
                missing = [n for n in wanted if n not in self._values]
            if not missing:
                break

            def request(m: Any, names: list[str] = missing) -> None:
                for name in names:
                    m.param_request_read_send(system, component, name.encode(), -1)

            c.send(request)
            deadline = c.clock() + timeout_s / (retries + 1)
            with c.lock:
                while any(n not in self._values for n in wanted):
                    left = deadline - c.clock()
                    if left <= 0:
                        break
                    c.changed.wait(left)
        with c.lock:
            return {n: self._values[n][0] if n in self._values else None for n in wanted}

    def cached(self, name: str) -> float | int | None:
        """The value the autopilot last sent for ``name`` (PARAM_VALUE), or None."""
        with self._c.lock:
            entry = self._values.get(name)
        return None if entry is None else entry[0]

    def send_set(self, name: str, value: float) -> bool:
        """Send PARAM_SET without waiting; the echo updates :meth:`cached`.

        For the cycle that must not block (the set-point stream goes on): the parameter must
        have been read before (its type is needed). Returns False when it was not (nothing sent).
        """
        with self._c.lock:
            entry = self._values.get(name)
        if entry is None:
            return False
        if self._dry.enabled:
            self._dry.record("command", f"set {name} = {value:g}")
            return True
        c = self._c
        encoded = encode_param_value(c.autopilot, value, entry[1])
        system, component = c.target
        kind = entry[1]
        c.send(lambda m: m.param_set_send(system, component, name.encode(), encoded, kind))
        return True

    def set(self, name: str, value: float, *, param_type: int | None = None) -> ParamResult:
        """Set a parameter (PARAM_SET) and check the autopilot's PARAM_VALUE echo.

        Args:
            param_type: MAV_PARAM_TYPE; None reads the parameter first to learn it.

        Raises:
            LinkError: the autopilot has no such parameter (``param_type`` None only).
        """
        if self._dry.enabled:
            self._dry.record("command", f"set {name} = {value:g}")
            return ParamResult(name, value, None, ParamStatus.DRY_RUN)
        c = self._c
        if param_type is None:
            if self.read([name]).get(name) is None:
                msg = f"the autopilot has no parameter {name}"
                raise LinkError(msg)
            with c.lock:
                param_type = self._values[name][1]
        encoded = encode_param_value(c.autopilot, value, param_type)
        system, component = c.target
        with c.lock:
            self._values.pop(name, None)
        kind = param_type
        c.send(lambda m: m.param_set_send(system, component, name.encode(), encoded, kind))
        got = self.read([name]).get(name)
        if got is None:
            return ParamResult(name, value, None, ParamStatus.NO_ANSWER)
        same = math.isclose(float(got), float(value), abs_tol=1e-6)
        return ParamResult(name, value, got, ParamStatus.SET if same else ParamStatus.DIFFERENT)
