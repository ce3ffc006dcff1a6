"""The one error root of rollo.

Core code raises subclasses of :class:`RolloError`; only ``rollocli.cli`` turns them into a
one-line message and an exit code. Each class carries the offending values so that tests can check
them without parsing text.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "LinkError",
    "LogError",
    "RecordingError",
    "RolloError",
    "UsageError",
]


class RolloError(Exception):
    """Root of every error rollo raises on purpose.

    ``exit_code`` is what the CLI exits with: 2 for bad input or usage, 1 for a failure at run time.
    """

    exit_code: int = 1


class UsageError(RolloError):
    """A command was asked for something it cannot do (or does not do yet)."""

    exit_code = 2


class ConfigError(RolloError):
    """A profile or mission file is unusable: missing, unparsable, or a field is invalid.

    Args:
        path: the file, as the user named it.
        field: dotted path of the field (``controller.rolling.pitch.kp``), or ``""`` for the file.
        message: what was expected and what came, e.g. ``expected a positive number, got -3``.
    """

    exit_code = 2

    def __init__(self, path: str, field: str, message: str) -> None:
        self.path = path
        self.field = field
        self.message = message
        where = f"{path}: {field}" if field else path
        super().__init__(f"{where}: {message}")


class LogError(RolloError):
    """A log cannot be read: unknown format, empty, corrupt, or without the data asked for."""

    exit_code = 2

    def __init__(self, path: str, message: str) -> None:
        self.path = path
        self.message = message
        super().__init__(f"{path}: {message}")


class RecordingError(RolloError):
    """An MCAP recording cannot be written or read back."""

    exit_code = 2


class LinkError(RolloError):
    """The MAVLink link failed: no heartbeat, dead link, refused command."""

    exit_code = 1
