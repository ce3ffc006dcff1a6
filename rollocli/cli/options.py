"""Options shared by several commands, as decorators (the pip-tools pattern), and value types.

The value types (:data:`POSITIVE`, :func:`output_file`, :func:`input_file`) refuse bad values
while click parses the command line, and they refuse them in one line: ``error: --timeout:
expected a positive finite number, got nan`` and exit 2, not click's four-line usage block (the
promise for bad input everywhere in rollo).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any, TypeVar

import click

from rollocli.config import DEFAULT_PROFILE

__all__ = [
    "AUTOPILOTS",
    "FINITE",
    "FOLDER",
    "OUTPUTS_META_KEY",
    "POSITIVE",
    "FiniteFloat",
    "InputFile",
    "OneLineBadParameter",
    "OutputFile",
    "PositiveFloat",
    "Seed",
    "autopilot_option",
    "input_file",
    "json_option",
    "mobility_option",
    "obstacles_option",
    "out_option",
    "output_file",
    "profile_option",
    "seed_option",
]


_F = TypeVar("_F", bound=Callable[..., Any])

#: ``click.Context.meta`` key listing the files the command's :class:`OutputFile` options name.
OUTPUTS_META_KEY = "rollo.output_files"


class OneLineBadParameter(click.BadParameter):
    """A bad option value shown as one ``error: …`` line (exit 2), without the usage block."""

    def format_message(self) -> str:
        name = self.param_hint if isinstance(self.param_hint, str) else None
        if name is None and self.param is not None:
            name = "/".join(getattr(self.param, "opts", []) or [self.param.name or ""])
        return f"{name}: {self.message}" if name else self.message

    def show(self, file: IO[Any] | None = None) -> None:
        click.echo(f"error: {self.format_message()}", err=True, file=file)


def _fail(param: click.Parameter | None, message: str) -> OneLineBadParameter:
    hint = None
    if param is not None:
        opts = [o for o in getattr(param, "opts", []) if o.startswith("--")]
        hint = opts[0] if opts else (param.human_readable_name or param.name or "").upper()
    return OneLineBadParameter(message, param=param, param_hint=hint)


class FiniteFloat(click.ParamType[float]):
    """A finite number of either sign (NaN and inf are refused)."""

    name = "number"
    #: What the error says was expected.
    expected = "a finite number"

    def accepts(self, number: float) -> bool:
        """Whether a parsed number is in range."""
        return math.isfinite(number)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        try:
            number = float(value) if isinstance(value, float) else float(str(value).strip())
        except ValueError:
            raise _fail(param, f"expected a number, got {value!r}") from None
        if not self.accepts(number):
            raise _fail(param, f"expected {self.expected}, got {value}")
        return number


#: A finite number: a step that may go either way.
FINITE = FiniteFloat()

#: A folder rollo reads or fills (it need not exist yet; a file of that name is refused).
FOLDER = click.Path(file_okay=False, path_type=Path)


class PositiveFloat(FiniteFloat):
    """A finite number > 0 (NaN, inf, 0 and negative numbers are refused)."""

    expected = "a positive finite number"

    def accepts(self, number: float) -> bool:
        """Finite and above zero."""
        return math.isfinite(number) and number > 0


#: A finite number > 0: seconds, watts, kilograms.
POSITIVE = PositiveFloat()


class Seed(click.ParamType[int]):
    """A seed numpy accepts: an integer from 0 to 2**63 - 1."""

    name = "integer"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        try:
            number = value if isinstance(value, int) else int(str(value).strip())
        except ValueError:
            raise _fail(param, f"expected a whole number, got {value!r}") from None
        if not 0 <= number < 2**63:
            raise _fail(param, f"expected a whole number from 0 to 2**63 - 1, got {value}")
        return number


seed_option = click.option(
    "--seed", default=0, show_default=True, type=Seed(), help="Seed of every random generator."
)


class OutputFile(click.ParamType[Path]):
    """A file rollo will write, checked before any work: not a folder, parent writable, suffix.

    The parent folder may not exist yet (it is created), but nothing on the way may be a file,
    and the nearest existing folder must be writable. ``suffixes`` (``(".png", ".pdf")``) are the
    formats the writer knows; a name without one of them is refused rather than silently renamed
    (a device such as ``/dev/null`` is taken as it is).
    """

    name = "file"

    def __init__(self, suffixes: Sequence[str] = ()) -> None:
        self.suffixes = tuple(s.lower() for s in suffixes)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        path = Path(value)
        if path.is_dir():
            raise _fail(param, f"{path} is a directory, not a file")
        device = path.exists() and not path.is_file()  # /dev/null: written as it is
        if self.suffixes and not device and path.suffix.lower() not in self.suffixes:
            got = f"{path.suffix!r}" if path.suffix else "no extension"
            raise _fail(
                param, f"expected a file name ending in {', '.join(self.suffixes)}; got {got}"
            )
        parent = path.parent
        while not parent.exists():
            if parent == parent.parent:
                break
            parent = parent.parent
        if parent.exists() and not parent.is_dir():
            raise _fail(param, f"cannot write {path}: {parent} is a file, not a folder")
        writable = os.access(path if path.exists() else parent, os.W_OK)
        if not writable:
            where = path if path.exists() else parent
            raise _fail(param, f"cannot write {path}: {where} is not writable (permission denied)")
        if ctx is not None:
            # For the error boundary: an OSError without a file name (disk full) names these.
            ctx.meta.setdefault(OUTPUTS_META_KEY, []).append(str(path))
        return path


def output_file(*suffixes: str) -> OutputFile:
    """An :class:`OutputFile` accepting ``suffixes`` (none: any name)."""
    return OutputFile(suffixes)


class InputFile(click.ParamType[Path]):
    """An existing, readable file (not a folder)."""

    name = "file"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        path = Path(value)
        if path.is_dir():
            raise _fail(param, f"{path} is a directory, not a file")
        if not path.exists():
            raise _fail(param, f"{path}: no such file")
        if not os.access(path, os.R_OK):
            raise _fail(param, f"{path}: cannot read (permission denied)")
        return path


def input_file() -> InputFile:
    """An :class:`InputFile`."""
    return InputFile()


profile_option = click.option(
    "--profile",
    "profile_name",
    default=DEFAULT_PROFILE,
    show_default=True,
    metavar="P",
    help="Vehicle profile: a YAML path or a bundled name (rollocopter, quad-no-wheels).",
)

json_option = click.option(
    "--json", "as_json", is_flag=True, help="Print one JSON document for machines, nothing else."
)


def out_option(default: str, help_text: str) -> object:
    """An ``--out`` option with a per-command default."""
    return click.option("--out", "out", default=default, show_default=True, help=help_text)


obstacles_option = click.option(
    "--obstacles/--no-obstacles",
    default=None,
    help="Removable obstacles in or out (default: the mission's).",
)

mobility_option = click.option(
    "--mobility",
    type=click.Choice(["hybrid", "roll-only", "fly-only"]),
    default=None,
    help="Override the mission's mobility.",
)

#: The flight stacks rollo speaks MAVLink with (:class:`rollocli.mavlink.Autopilot`'s values,
#: spelled out here so that parsing a command line does not load pymavlink).
AUTOPILOTS = ("px4", "ardupilot")


def autopilot_option(
    name: str, help_text: str, *, default: str | None = None
) -> Callable[[_F], _F]:
    """An option naming one of :data:`AUTOPILOTS` (``--autopilot``, ``--physics-for``)."""
    return click.option(
        name,
        type=click.Choice(AUTOPILOTS),
        default=default,
        show_default=default is not None,
        help=help_text,
    )
