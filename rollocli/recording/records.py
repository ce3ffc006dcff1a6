"""Typed channel records: one frozen dataclass per message kind, its JSON Schema generated from it.

This follows the pattern of mcap's own ``mcap/records.py``, where each record is a dataclass that
knows how to write and read itself: here a :class:`Record` knows its schema name, its JSON Schema
(generated from the dataclass's fields and type hints, so the schema and the writer cannot drift
apart), how to become a JSON payload and how to come back from one. The reader types the columns
it returns from the same fields (:func:`columns`), so ``rollo analyse`` and ``rollo tune`` read a
channel by the fields its record declares, not by guessing from the values.

Field types map to JSON Schema as follows (every field is required; an unknown value is ``null``
where the type says ``| None``):

* ``float`` → number, ``int`` → integer, ``bool`` → boolean, ``str`` → string;
* ``Literal["a", "b"]`` → string with an ``enum``;
* ``tuple[float, float, float]`` → array of exactly 3 numbers (a vector whose length is fixed);
* ``tuple[X, ...]`` → array of X (any of the above, or another such tuple);
* a field annotated with :class:`Spread` (type ``Mapping[str, float | None]``) is written as
  extra top-level keys (``additionalProperties``), for channels of named numbers.

A field's description is the string in its ``Annotated[...]`` hint:
``p_world_m: Annotated[Vec3, "position, ENU world, m"]``.

Importing this module needs neither mcap nor zstandard: the autonomy and the tuner build records
without the MCAP writer.
"""

from __future__ import annotations

import copy
import dataclasses
import enum
import json
import types
import typing
from collections.abc import Callable, Iterable, Mapping
from typing import Annotated, Any, ClassVar, Literal, Self, Union, get_args, get_origin

import numpy as np
from numpy.typing import NDArray

from rollocli.errors import RecordingError

__all__ = ["Record", "Spread", "columns", "schema_text"]

_DRAFT = "https://json-schema.org/draft/2020-12/schema"


@dataclasses.dataclass(frozen=True, slots=True)
class Spread:
    """Marks a ``Mapping[str, X]`` field whose items are written as top-level payload keys."""

    description: str


@dataclasses.dataclass(frozen=True, slots=True)
class _Kind:
    """What the reader makes of a field: ``number``, ``integer``, ``boolean``, ``string``,
    ``vector`` (fixed width) or ``object`` (kept as Python values)."""

    name: str
    width: int = 0


@typing.dataclass_transform(frozen_default=True)
@dataclasses.dataclass(frozen=True)
class Record:
    """Base of every rollo channel's message.

    A subclass is made a frozen dataclass when it is defined, and its schema name follows from
    its class name: ``class StateRecord(Record)`` is ``rollo.State.v1``. A message changes only
    by a new schema name, ``class StateRecord2(Record, name="State", version=2)`` →
    ``rollo.State.v2``: readers rely on the field names. The docstring's first paragraph is the
    schema's description.

    Attributes:
        t_s: the run clock (simulated or vehicle time) of the sample, seconds.
    """

    SCHEMA_NAME: ClassVar[str] = ""

    def __init_subclass__(cls, *, name: str = "", version: int = 1, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.SCHEMA_NAME = f"rollo.{name or cls.__name__.removesuffix('Record')}.v{version}"
        dataclasses.dataclass(frozen=True)(cls)

    t_s: Annotated[float, "run clock of the sample, seconds (log time = clock zero + t_s)"]

    def to_json(self) -> dict[str, Any]:
        """The JSON payload: one key per field (tuples become arrays when serialised)."""
        payload: dict[str, Any] = {}
        for name, is_spread in _layout(type(self)):
            value = getattr(self, name)
            if is_spread:
                for key, item in value.items():
                    if key not in payload:
                        payload[key] = item
            else:
                payload[name] = value
        return payload

    @classmethod
    def from_json(cls, payload: Mapping[str, Any]) -> Self:
        """Rebuild a record from its JSON payload (lists become tuples).

        Raises:
            KeyError: a field is missing from the payload.
        """
        values: dict[str, Any] = {}
        named = {name for name, is_spread in _layout(cls) if not is_spread}
        for name, is_spread in _layout(cls):
            if is_spread:
                values[name] = {k: v for k, v in payload.items() if k not in named}
            else:
                values[name] = _tuples(payload[name])
        return cls(**values)

    @classmethod
    def of(cls, t_s: float, *values: Any) -> Self:
        """The record at ``t_s`` from the values at hand, in field order, each made what its field
        declares: a fixed-width vector (any array-like) a tuple of that many floats, a number a
        float (or int), ``X | None`` None or X, a flag a bool, a ``Literal`` an enum's value or
        one of the strings. The writer's calls need not restate a width or a type.

        Raises:
            RecordingError: a vector of another length, a value not among the ``Literal``'s.
            TypeError: not one value per field.
        """
        coerce = _coercers(cls)
        if len(values) != len(coerce):
            msg = f"{cls.__name__}.of takes {len(coerce)} values after t_s, got {len(values)}"
            raise TypeError(msg)
        return cls(t_s, *(c(v) for c, v in zip(coerce, values, strict=True)))

    @classmethod
    def json_schema(cls) -> dict[str, Any]:
        """The JSON Schema (draft 2020-12) of this record's payload, generated from its fields."""
        return copy.deepcopy(_schema(cls))

    @classmethod
    def kinds(cls) -> dict[str, _Kind]:
        """Column kind of each (non-spread) field, for the reader."""
        return _kinds(cls)


def _tuples(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    return value


@dataclasses.dataclass(frozen=True)
class _Field:
    name: str
    hint: Any  # the type without its Annotated description
    description: str
    spread: bool


_FIELDS: dict[type[Record], tuple[_Field, ...]] = {}
_COERCERS: dict[type[Record], tuple[Callable[[Any], Any], ...]] = {}
_SCHEMAS: dict[type[Record], dict[str, Any]] = {}
_KINDS: dict[type[Record], dict[str, _Kind]] = {}


def _fields(cls: type[Record]) -> tuple[_Field, ...]:
    """The record's fields with their types and descriptions (computed once per class)."""
    known = _FIELDS.get(cls)
    if known is not None:
        return known
    hints = typing.get_type_hints(cls, include_extras=True)
    out = []
    for f in dataclasses.fields(cls):
        hint, description, is_spread = hints[f.name], "", False
        if get_origin(hint) is Annotated:
            hint, *extras = get_args(hint)
            for extra in extras:
                if isinstance(extra, Spread):
                    description, is_spread = extra.description, True
                elif isinstance(extra, str):
                    description = extra
        out.append(_Field(f.name, hint, description, is_spread))
    _FIELDS[cls] = tuple(out)
    return _FIELDS[cls]


def _floats(values: Any, n: int, name: str) -> tuple[float, ...]:
    """``values`` as a tuple of ``n`` floats."""
    array = np.asarray(values, dtype=float).reshape(-1)
    if array.shape != (n,):
        msg = f"{name}: expected {n} numbers, got shape {np.shape(values)}"
        raise RecordingError(msg)
    return tuple(array.tolist())


def _coercer(f: _Field) -> Callable[[Any], Any]:
    """How :meth:`Record.of` makes a value into what field ``f`` declares."""
    inner, nullable = _strip_none(f.hint)
    kind = _kind_of(inner)
    convert: Callable[[Any], Any]
    if kind.name == "vector":
        width, name = kind.width, f.name
        convert = lambda v: _floats(v, width, name)  # noqa: E731
    elif kind.name == "number":
        convert = float
    elif kind.name == "integer":
        convert = int
    elif kind.name == "boolean":
        convert = bool
    elif get_origin(inner) is Literal:
        allowed, name = get_args(inner), f.name

        def convert(v: Any) -> Any:
            text = v.value if isinstance(v, enum.Enum) else v
            if text not in allowed:
                msg = f"{name}: expected one of {', '.join(map(str, allowed))}, got {text!r}"
                raise RecordingError(msg)
            return text

    else:
        return lambda v: v
    if nullable:
        strict = convert
        return lambda v: None if v is None else strict(v)
    return convert


def _coercers(cls: type[Record]) -> tuple[Callable[[Any], Any], ...]:
    known = _COERCERS.get(cls)
    if known is None:
        known = _COERCERS[cls] = tuple(_coercer(f) for f in _fields(cls)[1:])  # after t_s
    return known


def _layout(cls: type[Record]) -> tuple[tuple[str, bool], ...]:
    return tuple((f.name, f.spread) for f in _fields(cls))


def _strip_none(hint: Any) -> tuple[Any, bool]:
    """``X | None`` → (X, True); anything else → (hint, False)."""
    if get_origin(hint) in (Union, types.UnionType):
        args = [a for a in get_args(hint) if a is not type(None)]
        if len(args) == 1 and len(get_args(hint)) == 2:
            return args[0], True
    return hint, False


def _type_schema(hint: Any, where: str) -> dict[str, Any]:
    inner, nullable = _strip_none(hint)
    schema: dict[str, Any]
    if inner is float:
        schema = {"type": "number"}
    elif inner is bool:
        schema = {"type": "boolean"}
    elif inner is int:
        schema = {"type": "integer"}
    elif inner is str:
        schema = {"type": "string"}
    elif get_origin(inner) is Literal:
        values = list(get_args(inner))
        if not all(isinstance(v, str) for v in values):
            msg = f"{where}: only string literals are supported"
            raise TypeError(msg)
        schema = {"type": "string", "enum": values}
    elif get_origin(inner) is tuple:
        args = get_args(inner)
        if len(args) == 2 and args[1] is Ellipsis:
            schema = {"type": "array", "items": _type_schema(args[0], where)}
        elif args and all(a is float for a in args):
            schema = {
                "type": "array",
                "items": {"type": "number"},
                "minItems": len(args),
                "maxItems": len(args),
            }
        else:
            msg = f"{where}: a fixed tuple must hold floats only"
            raise TypeError(msg)
    else:
        msg = f"{where}: no JSON Schema for type {inner!r}"
        raise TypeError(msg)
    if nullable:
        if "enum" in schema:
            schema["enum"] = [*schema["enum"], None]
        schema["type"] = [schema["type"], "null"]
    return schema


def _schema(cls: type[Record]) -> dict[str, Any]:
    known = _SCHEMAS.get(cls)
    if known is not None:
        return known
    if not cls.SCHEMA_NAME:
        msg = f"{cls.__name__} has no SCHEMA_NAME"
        raise TypeError(msg)
    properties: dict[str, Any] = {}
    extra: dict[str, Any] | None = None
    for f in _fields(cls):
        where = f"{cls.__name__}.{f.name}"
        if f.spread:
            args = get_args(f.hint)
            if get_origin(f.hint) not in (Mapping, dict) or len(args) != 2 or args[0] is not str:
                msg = f"{where}: a spread field must be Mapping[str, X]"
                raise TypeError(msg)
            extra = {**_type_schema(args[1], where), "description": f.description}
            continue
        properties[f.name] = {**_type_schema(f.hint, where), "description": f.description}
    summary = (cls.__doc__ or "").strip().split("\n\n")[0]
    schema: dict[str, Any] = {
        "$schema": _DRAFT,
        "title": cls.SCHEMA_NAME,
        "description": " ".join(summary.split()),
        "type": "object",
        "properties": properties,
        "required": list(properties),
    }
    if extra is not None:
        schema["additionalProperties"] = extra
    _SCHEMAS[cls] = schema
    return schema


def _kind_of(hint: Any) -> _Kind:
    inner, _ = _strip_none(hint)
    if inner is float:
        return _Kind("number")
    if inner is int:
        return _Kind("integer")
    if inner is bool:
        return _Kind("boolean")
    if inner is str or get_origin(inner) is Literal:
        return _Kind("string")
    if get_origin(inner) is tuple:
        args = get_args(inner)
        if args and all(a is float for a in args):
            return _Kind("vector", len(args))
    return _Kind("object")


def _kinds(cls: type[Record]) -> dict[str, _Kind]:
    known = _KINDS.get(cls)
    if known is None:
        known = {
            ("*" if f.spread else f.name): _kind_of(get_args(f.hint)[1] if f.spread else f.hint)
            for f in _fields(cls)
        }
        _KINDS[cls] = known
    return known


def _column(values: list[Any], kind: _Kind) -> NDArray[Any]:
    try:
        if kind.name in ("number", "integer"):
            return np.array(values, dtype=float)
        if kind.name == "boolean":
            return np.array([bool(v) for v in values], dtype=bool)
        if kind.name == "string":
            return np.array(["" if v is None else str(v) for v in values], dtype=str)
        if kind.name == "vector":
            rows = [[np.nan] * kind.width if v is None else v for v in values]
            return np.array(rows, dtype=float).reshape(len(values), kind.width)
    except (ValueError, TypeError):
        pass  # a value that does not fit its declared kind: keep the values as they are
    array = np.empty(len(values), dtype=object)
    array[:] = values
    return array


def columns(record: type[Record], messages: Iterable[Mapping[str, Any]]) -> dict[str, NDArray[Any]]:
    """Columns of a channel's decoded payloads, typed by the record's fields.

    Numbers become float arrays (null → NaN), fixed-length vectors (N, k) float arrays, booleans
    bool arrays, strings str arrays (``""`` for null), anything else object arrays. A spread
    field's keys become number columns. Every declared field has a column, even when no message
    had it (NaN / ``""``), so a reader can rely on the record's names.
    """
    rows = list(messages)
    kinds = record.kinds()
    out: dict[str, NDArray[Any]] = {}
    for name, kind in kinds.items():
        if name != "*":
            out[name] = _column([m.get(name) for m in rows], kind)
    extra = kinds.get("*")
    if extra is not None:
        keys: dict[str, None] = {}
        for m in rows:
            keys.update(dict.fromkeys(k for k in m if k not in kinds))
        for key in keys:
            out[key] = _column([m.get(key) for m in rows], extra)
    return out


def schema_text(schema: Mapping[str, Any]) -> bytes:
    """Serialise a JSON Schema the way it is stored in the MCAP schema record."""
    return json.dumps(dict(schema), separators=(",", ":"), ensure_ascii=False).encode()
