"""Turn parsed YAML into frozen dataclasses, with one-line errors that name the field.

Every config type in rollo is a frozen dataclass whose fields carry their constraint in
``metadata["check"]``. :func:`build` walks a mapping against such a class, so unknown keys, missing
keys, wrong types and impossible values all fail the same way:
``profiles/x.yaml: controller.rolling.pitch.kp: expected a positive number, got -3``.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any, Literal, TypeVar, get_args, get_origin, get_type_hints

from rollocli.errors import ConfigError

__all__ = ["Check", "build", "fraction", "nonneg", "positive", "spec", "within"]

T = TypeVar("T")

#: Largest integer a field takes (an int64); larger ones are refused before float() overflows.
_LARGEST_INT = 2**63 - 1

#: A check returns ``None`` when the value is fine, else the "expected …" phrase.
Check = Callable[[float], str | None]


def positive(value: float) -> str | None:
    """Require ``value > 0``."""
    return None if value > 0 else "a positive number"


def nonneg(value: float) -> str | None:
    """Require ``value >= 0``."""
    return None if value >= 0 else "a number >= 0"


def fraction(value: float) -> str | None:
    """Require ``0 <= value <= 1``."""
    return None if 0 <= value <= 1 else "a number between 0 and 1"


def within(lo: float, hi: float) -> Check:
    """Require ``lo <= value <= hi``."""

    def check(value: float) -> str | None:
        return None if lo <= value <= hi else f"a number between {lo:g} and {hi:g}"

    return check


def spec(check: Check | None = None, default: Any = dataclasses.MISSING, doc: str = "") -> Any:
    """Declare a config field with an optional numeric check, default and doc string."""
    metadata = {"check": check, "doc": doc}
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=metadata)
    if isinstance(default, list | dict | tuple):
        return dataclasses.field(default_factory=lambda: default, metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def _describe(value: Any) -> str:
    if isinstance(value, str):
        return repr(value) if len(value) <= 40 else f"{value[:37]!r}… ({len(value)} characters)"
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**20:
        return f"an integer of {len(str(abs(value)))} digits"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if value is None:
        return "nothing (null)"
    return str(value)


def _convert(tp: Any, value: Any, path: str, where: str, check: Check | None) -> Any:
    origin = get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = get_args(tp)
        if value is None and type(None) in options:
            return None
        inner = [o for o in options if o is not type(None)]
        return _convert(inner[0], value, path, where, check)
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if not isinstance(value, Mapping):
            raise ConfigError(path, where, f"expected a mapping, got {_describe(value)}")
        return build(tp, value, path, where)
    if origin is Literal:
        allowed = get_args(tp)
        if value not in allowed:
            names = " | ".join(str(a) for a in allowed)
            raise ConfigError(path, where, f"expected one of {names}, got {_describe(value)}")
        return value
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        try:
            return tp(value)
        except ValueError:
            names = " | ".join(str(m.value) for m in tp)
            raise ConfigError(
                path, where, f"expected one of {names}, got {_describe(value)}"
            ) from None
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, list | tuple):
            raise ConfigError(path, where, f"expected a list, got {_describe(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(
                _convert(args[0], v, path, f"{where}[{i}]", check) for i, v in enumerate(value)
            )
        if len(value) != len(args):
            raise ConfigError(
                path, where, f"expected a list of {len(args)} values, got {len(value)}"
            )
        return tuple(
            _convert(a, v, path, f"{where}[{i}]", check)
            for i, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(path, where, f"expected true or false, got {_describe(value)}")
        return value
    if tp is float or tp is int:
        if isinstance(value, bool) or not isinstance(value, int | float):
            kind = "an integer" if tp is int else "a number"
            raise ConfigError(path, where, f"expected {kind}, got {_describe(value)}")
        if tp is int and not isinstance(value, int):
            raise ConfigError(path, where, f"expected an integer, got {_describe(value)}")
        if isinstance(value, int) and abs(value) > _LARGEST_INT:
            # float() of a 400-digit integer overflows; no rollo field needs more than 2**63.
            raise ConfigError(path, where, f"expected a finite number, got {_describe(value)}")
        number = tp(value)
        if not math.isfinite(number):
            raise ConfigError(path, where, f"expected a finite number, got {_describe(value)}")
        if check is not None:
            expected = check(number)
            if expected is not None:
                raise ConfigError(path, where, f"expected {expected}, got {value:g}")
        return number
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(path, where, f"expected a string, got {_describe(value)}")
        return value
    msg = f"unsupported config type {tp!r} at {where}"
    raise TypeError(msg)


@functools.cache
def _schema(cls: type) -> tuple[dict[str, Any], dict[str, dataclasses.Field[Any]]]:
    """The resolved type hints and the init fields of a config class, worked out once per class.

    ``typing.get_type_hints`` evaluates every annotation string again on each call; a 64-tile
    mission builds the same wall class 700 times.
    """
    hints = get_type_hints(cls)
    return hints, {f.name: f for f in dataclasses.fields(cls) if f.init}


def build(cls: type[T], data: Mapping[str, Any], path: str, prefix: str = "") -> T:
    """Build the frozen dataclass ``cls`` from ``data``, validating every field.

    Args:
        cls: a dataclass whose fields use :func:`spec` for checks and defaults.
        data: the parsed YAML mapping.
        path: the file name to put in errors.
        prefix: dotted field path of ``data`` inside the file.

    Raises:
        ConfigError: on the first unknown key, missing key, wrong type or failed check.
    """
    assert dataclasses.is_dataclass(cls)
    hints, fields = _schema(cls)
    for key in data:
        if key not in fields:
            where = f"{prefix}.{key}" if prefix else str(key)
            known = ", ".join(sorted(fields))
            raise ConfigError(path, where, f"unknown key (expected one of: {known})")
    values: dict[str, Any] = {}
    for name, f in fields.items():
        where = f"{prefix}.{name}" if prefix else name
        if name not in data:
            has_default = (
                f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
            )
            if has_default:
                continue
            raise ConfigError(path, where, "missing (required)")
        values[name] = _convert(hints[name], data[name], path, where, f.metadata.get("check"))
    try:
        obj = cls(**values)
    except ConfigError:
        raise
    validate = getattr(obj, "_validate", None)
    if validate is not None:
        validate(path, prefix)
    return obj
