"""Strict construction of frozen parameter dataclasses from TOML mappings.

Fields declare their unit and allowed range with :func:`spec`; ``check(self)`` in ``__post_init__``
enforces the ranges for Python users (every number finite unless its field documents ``inf`` or NaN
as meaningful with ``inf_ok`` / ``nan_ok``), and :func:`from_mapping` builds nested dataclasses from a TOML
table, rejecting unknown keys (with a did-you-mean hint) and prefixing every error with the field path.
"""
from __future__ import annotations

import codecs
import dataclasses
import difflib
import functools
import math
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin, get_type_hints

from .errors import DefinitionError

T = TypeVar("T")


def spec(default: Any = dataclasses.MISSING, *, unit: str = "", gt: float | None = None,
         ge: float | None = None, lt: float | None = None, le: float | None = None,
         doc: str = "", default_factory: Any = dataclasses.MISSING, allow_empty: bool = False,
         inf_ok: bool = False, nan_ok: bool = False) -> Any:
    """A dataclass field with unit and range metadata (bounds apply to numbers and number tuples;
    a bounded tuple must not be empty unless ``allow_empty``). Numbers must be finite; ``inf_ok``
    lets +inf through whatever the upper bound (e.g. a rigid bearing), ``nan_ok`` lets NaN through
    (e.g. "unused")."""
    meta = {"unit": unit, "gt": gt, "ge": ge, "lt": lt, "le": le, "doc": doc, "allow_empty": allow_empty,
            "inf_ok": inf_ok, "nan_ok": nan_ok}
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _range_text(meta: typing.Mapping[str, Any]) -> str:
    parts = []
    if meta.get("gt") is not None:
        parts.append(f"> {meta['gt']:g}")
    if meta.get("ge") is not None:
        parts.append(f">= {meta['ge']:g}")
    if meta.get("lt") is not None:
        parts.append(f"< {meta['lt']:g}")
    if meta.get("le") is not None:
        parts.append(f"<= {meta['le']:g}")
    unit = f" {meta['unit']}" if meta.get("unit") else ""
    text = " and ".join(p + unit for p in parts) if parts else "a finite number"
    if meta.get("inf_ok"):
        text += ", or inf"
    if meta.get("nan_ok"):
        text += ", or nan"
    return text


def _check_number(name: str, value: Any, meta: typing.Mapping[str, Any]) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DefinitionError(name, f"expected a number, got {value!r}", _range_text(meta))
    if isinstance(value, float) and math.isnan(value) and meta.get("nan_ok"):
        return
    if value == math.inf and meta.get("inf_ok"):
        return
    if isinstance(value, float) and not math.isfinite(value):
        raise DefinitionError(name, f"{value!r} is not finite", _range_text(meta))
    bad = ((meta.get("gt") is not None and not value > meta["gt"])
           or (meta.get("ge") is not None and not value >= meta["ge"])
           or (meta.get("lt") is not None and not value < meta["lt"])
           or (meta.get("le") is not None and not value <= meta["le"]))
    if bad:
        raise DefinitionError(name, f"{value!r} is out of range", _range_text(meta))


def field_spec(cls: type, name: str) -> typing.Mapping[str, Any]:
    """The :func:`spec` metadata (unit, bounds) of field ``name`` of dataclass ``cls``, so that a
    check outside the dataclass (a command-line grid, say) uses the same range."""
    return next(f.metadata for f in dataclasses.fields(cls) if f.name == name)


def check_number(name: str, value: Any, *, unit: str = "", gt: float | None = None, ge: float | None = None,
                 lt: float | None = None, le: float | None = None) -> None:
    """Raise unless ``value`` is a finite number in the given range (for values outside dataclasses,
    e.g. command-line options)."""
    _check_number(name, value, {"unit": unit, "gt": gt, "ge": ge, "lt": lt, "le": le})


def _check_value(name: str, value: Any, meta: typing.Mapping[str, Any]) -> None:
    if isinstance(value, (tuple, list)):
        if not value and not meta.get("allow_empty"):
            raise DefinitionError(name, "must not be empty", _range_text(meta))
        for i, v in enumerate(value):
            _check_value(f"{name}[{i}]", v, meta)
    else:
        _check_number(name, value, meta)


def check(obj: Any) -> None:
    """Check every field of a dataclass instance: :func:`spec` fields are finite numbers in their
    range, then every field typed ``Literal[...]`` (or ``Literal | None``, ``tuple[Literal, ...]``)
    holds one of its Literal's values — the type is the one statement of the choices."""
    for f in dataclasses.fields(obj):
        if "unit" not in f.metadata:          # not a spec field
            continue
        value = getattr(obj, f.name)
        if value is not None:
            _check_value(f.name, value, f.metadata)
    for name, choices, optional, many in _literal_fields(type(obj)):
        value = getattr(obj, name)
        if value is None and optional:
            continue
        if many and isinstance(value, (tuple, list)):
            for i, v in enumerate(value):
                check_choice(f"{name}[{i}]", v, choices)
        else:
            check_choice(name, value, choices)


def _literal_choices(tp: Any) -> tuple[tuple[Any, ...], bool, bool] | None:
    """(choices, None allowed, a tuple of choices) of a ``Literal``, ``Literal | None`` or
    ``tuple[Literal, ...]`` type; None for any other type."""
    origin = get_origin(tp)
    if origin is Literal:
        return get_args(tp), False, False
    if origin in (typing.Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        inner = _literal_choices(args[0]) if len(args) == 1 else None
        return None if inner is None else (inner[0], True, inner[2])
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis and get_origin(args[0]) is Literal:
            return get_args(args[0]), False, True
    return None


@functools.lru_cache(maxsize=None)
def _literal_fields(cls: type) -> tuple[tuple[str, tuple[Any, ...], bool, bool], ...]:
    """(name, choices, None allowed, tuple of choices) of every Literal-typed field of ``cls``."""
    hints = _hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        found = _literal_choices(hints.get(f.name))
        if found is not None:
            out.append((f.name, *found))
    return tuple(out)


def check_choice(name: str, value: str, choices: typing.Iterable[str]) -> None:
    """Raise unless ``value`` is one of ``choices`` (for choices that are not a dataclass field's
    ``Literal`` type — those :func:`check` validates; give a Literal alias's ``get_args``)."""
    choices = tuple(choices)
    if value not in choices:
        raise DefinitionError(name, f"unknown value {value!r}", ", ".join(repr(c) for c in choices))


def _unknown_key(key: str, known: typing.Iterable[str], path: str) -> DefinitionError:
    known = sorted(known)
    close = difflib.get_close_matches(key, known, n=1)
    hint = f"unknown key {key!r}" + (f"; did you mean {close[0]!r}?" if close else "")
    return DefinitionError(f"{path}.{key}" if path else key, hint, ", ".join(known))


def _convert(tp: Any, value: Any, path: str) -> Any:
    origin = get_origin(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if value is None:
            return None
        errors = []
        for a in args:
            try:
                return _convert(a, value, path)
            except DefinitionError as exc:
                errors.append(exc)
        raise errors[0]
    if origin is Literal:
        check_choice(path, value, get_args(tp))
        return value
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise DefinitionError(path, f"expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{path}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise DefinitionError(path, f"expected {len(args)} values, got {len(value)}")
        return tuple(_convert(a, v, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if origin is dict:
        if not isinstance(value, dict):
            raise DefinitionError(path, f"expected a table, got {value!r}")
        _, vt = get_args(tp)
        return {k: _convert(vt, v, f"{path}.{k}") for k, v in value.items()}
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, dict):
            raise DefinitionError(path, f"expected a table, got {value!r}")
        return from_mapping(tp, value, path)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise DefinitionError(path, f"expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise DefinitionError(path, f"expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise DefinitionError(path, f"expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise DefinitionError(path, f"expected a string, got {value!r}")
        return value
    return value


@functools.lru_cache(maxsize=None)
def _hints(cls: type) -> dict[str, Any]:
    """Resolved field types of a dataclass (cached: resolving them dominates loading a scenario)."""
    return get_type_hints(cls)


def from_mapping(cls: type[T], data: typing.Mapping[str, Any], path: str = "") -> T:
    """Build dataclass ``cls`` from ``data``; unknown keys and bad values raise :class:`DefinitionError`."""
    hints = _hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in names:
            raise _unknown_key(key, names, path)
    kwargs = {}
    for name, value in data.items():
        kwargs[name] = _convert(hints[name], value, f"{path}.{name}" if path else name)
    try:
        return cls(**kwargs)
    except DefinitionError as exc:
        raise exc.with_prefix(path) from None
    except TypeError as exc:  # missing required fields
        raise DefinitionError(path or cls.__name__, str(exc)) from None


def to_mapping(obj: Any) -> Any:
    """Plain-data (TOML/JSON-ready) form of a dataclass tree; used for hashing and summaries."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_mapping(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (tuple, list)):
        return [to_mapping(v) for v in obj]
    if isinstance(obj, dict):
        return {k: to_mapping(v) for k, v in obj.items()}
    return obj


MAX_INPUT_BYTES = 256 << 20
"""Largest input file read [bytes] (a 1000 s record at 1 kHz in three components is ≈ 50 MB of text)."""


def quote(text: str, n: int = 40) -> str:
    """A short, printable quote of user text for error messages (at most ``n`` characters)."""
    text = "".join(c if c.isprintable() else "?" for c in text.strip())
    return repr(text[:n] + ("…" if len(text) > n else ""))


def read_text(path: str | Path, strict: bool = True) -> str:
    """The text of an input file, or a :class:`DefinitionError` naming the path: missing, a folder,
    unreadable, larger than :data:`MAX_INPUT_BYTES`, binary (NUL bytes), UTF-16/32, or — when
    ``strict`` — not UTF-8 (a UTF-8 byte-order mark is accepted; not strict: bad bytes replaced)."""
    path = Path(path)
    try:
        if path.is_dir():
            raise DefinitionError(str(path), "is a folder, not a file", "a file")
        size = path.stat().st_size
        if size > MAX_INPUT_BYTES:
            raise DefinitionError(str(path), f"{size / 2**20:.0f} MiB is too large for an input file",
                                  f"<= {MAX_INPUT_BYTES >> 20} MiB")
        data = path.read_bytes()
    except FileNotFoundError:
        raise DefinitionError(str(path), "file not found") from None
    except OSError as exc:
        raise DefinitionError(str(path), f"cannot be read: {exc.strerror or exc}") from None
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        raise DefinitionError(str(path), "is UTF-16 (or UTF-32) text", "UTF-8 text: save the file as UTF-8")
    if b"\x00" in data:
        raise DefinitionError(str(path), "is a binary file, not text", "UTF-8 text")
    try:
        return data.decode("utf-8-sig", errors="strict" if strict else "replace")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise DefinitionError(str(path), f"is not UTF-8 text (byte {exc.start}, line {line})",
                              "UTF-8 text: save the file as UTF-8") from None


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning unreadable files and syntax errors into a :class:`DefinitionError`
    naming the file (a key or table given twice says so)."""
    path = Path(path)
    try:
        return tomllib.loads(read_text(path))
    except tomllib.TOMLDecodeError as exc:
        text = str(exc)
        if text.startswith(("Cannot overwrite a value", "Cannot declare")):
            text = f"a key or table is given twice ({text})"
        raise DefinitionError(str(path), f"malformed TOML: {text}") from None
