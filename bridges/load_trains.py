"""Moving-load trains: EN 1991-2 HSLM-A/HSLM-B, a library of real trains, and user CSV axle lists.

A :class:`LoadTrain` is a list of axle forces [N] at positions [m] behind the first axle. The data the
user may edit (the HSLM tables, real trains) is kept in TOML files under ``bridges/data/trains/``; every
file names its source and says how far each value can be trusted.

Real-train TOML files hold ``name``, ``source``, ``description``, optional ``aliases`` and exactly one
of the following axle descriptions:

* ``[[axles]]`` with ``position_m`` [m] and ``load_N`` [N] for each axle;
* ``[[cars]]``: cars on two bogies of their own, coupled in order. Each entry has ``count``,
  ``front_overhang_m`` (car front end to front bogie centre), ``bogie_centres_m``, ``rear_overhang_m``,
  ``wheelbase_m`` [m], and ``axle_load_N`` [N] or ``mass_kg`` (whole car, shared by its 4 axles) [kg];
* ``[[bogies]]``: a chain of two-axle bogies (articulated sets). Each entry has ``count``, ``spacing_m``
  (centre distance from the previous bogie centre; the first is ignored), ``wheelbase_m`` [m], and
  ``axle_load_N`` [N] or ``mass_kg`` (mass carried by the bogie, shared by its 2 axles) [kg].

Masses become forces with the file's ``gravity_m_s2`` [m/s²].
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from .base.errors import DefinitionError
from .base.schema import load_toml, read_text

_HSLM_FILE = "hslm.toml"
_CSV_HEADERS = (("position_m", "load_N"), ("position", "load"))


@dataclass(frozen=True)
class LoadTrain:
    """A train of vertical axle forces (EN 1991-2 6.4.6.1 moving-load models).

    ``positions`` are axle positions behind the first axle [m] (first = 0, non-decreasing);
    ``loads`` are the axle forces [N] (> 0); ``source`` cites where the data comes from.
    """

    name: str
    positions: tuple[float, ...]
    loads: tuple[float, ...]
    source: str

    def __post_init__(self) -> None:
        positions = tuple(float(p) for p in self.positions)
        loads = tuple(float(f) for f in self.loads)
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "loads", loads)
        if not positions:
            raise DefinitionError("positions", "a load train needs at least one axle", ">= 1 axle")
        if len(positions) != len(loads):
            raise DefinitionError("loads", f"{len(loads)} loads for {len(positions)} positions",
                                  "one load per axle position")
        for i, p in enumerate(positions):
            if not math.isfinite(p):
                raise DefinitionError(f"positions[{i}]", f"{p!r} is not finite", "finite numbers [m]")
        if positions[0] != 0.0:
            raise DefinitionError("positions[0]", f"first axle at {positions[0]!r} m", "0 m (first axle)")
        for i in range(1, len(positions)):
            if positions[i] < positions[i - 1]:
                raise DefinitionError(f"positions[{i}]",
                                      f"{positions[i]!r} m is ahead of the previous axle at "
                                      f"{positions[i - 1]!r} m", "non-decreasing positions [m]")
        for i, f in enumerate(loads):
            if not (math.isfinite(f) and f > 0.0):
                raise DefinitionError(f"loads[{i}]", f"axle force {f!r} N", "finite and > 0 N")

    @property
    def length(self) -> float:
        """Distance from the first to the last axle [m]."""
        return self.positions[-1]

    @property
    def n_axles(self) -> int:
        """Number of axles [-]."""
        return len(self.positions)

    @property
    def total_load(self) -> float:
        """Sum of all axle forces [N]."""
        return float(sum(self.loads))

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(positions [m], loads [N])`` as float arrays (copies)."""
        return np.array(self.positions, dtype=float), np.array(self.loads, dtype=float)


# --------------------------------------------------------------------------------------------------
# HSLM (EN 1991-2:2003 6.4.6.1.1)
# --------------------------------------------------------------------------------------------------

def _data_dir() -> Any:
    return resources.files("bridges") / "data" / "trains"


@lru_cache(maxsize=1)
def _hslm_data() -> dict[str, Any]:
    with resources.as_file(_data_dir() / _HSLM_FILE) as path:
        return load_toml(path)


def _hslm_a_names() -> list[str]:
    return list(_hslm_data()["hslm_a"]["trains"])


def hslm_a(k: int) -> LoadTrain:
    """HSLM-A``k`` (k = 1..10), EN 1991-2:2003 6.4.6.1.1, Figure 6.12 and Table 6.3.

    Power-car axles at 0, 3, 14, 17 m, the first end-coach axle 3.525 m further and the next one d
    behind it. N + 1 Jacobs bogies have their centres at 17 + 3.525/2 + j·D (j = 1..N+1) and axles at
    ±d/2. The rear half mirrors the front, so there are 2N + 14 axles, all of force P [N], and the
    last axle is at 2·(17 + 3.525/2) + (N + 2)·D [m].
    """
    names = _hslm_a_names()
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= len(names):
        raise DefinitionError("k", f"unknown HSLM-A number {k!r}", f"integer 1 .. {len(names)}")
    data = _hslm_data()["hslm_a"]
    name = f"HSLM-A{int(k)}"
    row = data["trains"][name]
    n, coach, d, force = int(row["N"]), float(row["D"]), float(row["d"]), float(row["P"])
    power = [float(x) for x in data["power_car_axles_m"]]
    joint = power[-1] + float(data["power_car_to_end_coach_m"]) / 2.0  # coupling point [m]
    front = power + [power[-1] + float(data["power_car_to_end_coach_m"])]
    front.append(front[-1] + d)
    total = 2.0 * joint + (n + 2) * coach
    jacobs = []
    for j in range(1, n + 2):
        centre = joint + j * coach
        jacobs += [centre - d / 2.0, centre + d / 2.0]
    positions = front + jacobs + [total - x for x in reversed(front)]
    return LoadTrain(name, tuple(positions), (force,) * len(positions), str(data["source"]))


def hslm_a_all() -> list[LoadTrain]:
    """HSLM-A1 .. HSLM-A10 (EN 1991-2:2003 6.4.6.1.1, Table 6.3)."""
    return [hslm_a(k) for k in range(1, len(_hslm_a_names()) + 1)]


def hslm_b(span_length: float, n_forces: int | None = None, spacing: float | None = None) -> LoadTrain:
    """HSLM-B for a span ``span_length`` < 7 m [m]: N forces of 170 kN at spacing d [m].

    EN 1991-2:2003 6.4.6.1.1, Figures 6.13 and 6.14. N and d come from the Figure 6.14 labels in
    ``hslm.toml`` when the span is a labelled span. Otherwise pass ``n_forces`` (integer 10..20) and
    ``spacing`` (2.5..3.5 m) read from the figure. trainmbs does not interpolate between labels,
    because the standard gives no rule for it.
    """
    data = _hslm_data()["hslm_b"]
    max_span = float(data["max_span_m"])
    n_lo, n_hi = (int(x) for x in data["n_range"])
    d_lo, d_hi = (float(x) for x in data["d_range_m"])
    if isinstance(span_length, bool) or not isinstance(span_length, (int, float, np.floating)) \
            or not math.isfinite(span_length) or not 0.0 < span_length < max_span:
        raise DefinitionError("span_length", f"HSLM-B needs a span, got {span_length!r}",
                              f"0 < L < {max_span:g} m (EN 1991-2 Table 6.4)")
    labels = [(float(l), int(n), float(d)) for l, n, d in data["figure_6_14"]]
    label = next(((n, d) for l, n, d in labels if abs(l - span_length) < 1e-9), None)
    if (n_forces is None) != (spacing is None):
        raise DefinitionError("n_forces" if n_forces is None else "spacing",
                              "give both n_forces and spacing, or neither",
                              "both read from EN 1991-2 Figure 6.14")
    if n_forces is None:
        if label is None:
            spans = ", ".join(f"{l:g}" for l, _, _ in labels)
            raise DefinitionError("span_length",
                                  f"L = {span_length:g} m is not a labelled span of EN 1991-2 Figure 6.14"
                                  " in hslm.toml; pass n_forces and spacing read from the figure",
                                  f"labelled spans {spans} m, or explicit N {n_lo}..{n_hi} and "
                                  f"d {d_lo:g}..{d_hi:g} m")
        n_forces, spacing = label
    if isinstance(n_forces, bool) or not isinstance(n_forces, (int, np.integer)) \
            or not n_lo <= n_forces <= n_hi:
        raise DefinitionError("n_forces", f"N = {n_forces!r}", f"integer {n_lo} .. {n_hi}")
    assert spacing is not None
    if not (isinstance(spacing, (int, float, np.floating)) and d_lo <= float(spacing) <= d_hi):
        raise DefinitionError("spacing", f"d = {spacing!r} m", f"{d_lo:g} .. {d_hi:g} m")
    if label is not None and (int(n_forces), float(spacing)) != label:
        raise DefinitionError("n_forces", f"N = {n_forces}, d = {spacing:g} m differ from Figure 6.14 at "
                              f"L = {span_length:g} m", f"N = {label[0]}, d = {label[1]:g} m")
    force = float(data["force_N"])
    positions = tuple(i * float(spacing) for i in range(int(n_forces)))
    return LoadTrain(f"HSLM-B (L = {span_length:g} m)", positions, (force,) * len(positions),
                     str(data["source"]))


# --------------------------------------------------------------------------------------------------
# Real trains (TOML library) and user files
# --------------------------------------------------------------------------------------------------

def _number(table: dict[str, Any], key: str, where: str, *, positive: bool = True,
            allow_zero: bool = False) -> float:
    if key not in table:
        raise DefinitionError(f"{where}.{key}", "missing", "a number")
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise DefinitionError(f"{where}.{key}", f"expected a finite number, got {value!r}", "a number")
    if positive and not (value > 0 or (allow_zero and value == 0)):
        raise DefinitionError(f"{where}.{key}", f"{value!r} is out of range", ">= 0" if allow_zero else "> 0")
    return float(value)


def _axle_force(entry: dict[str, Any], where: str, n_axles: int, gravity: float | None) -> float:
    if ("axle_load_N" in entry) == ("mass_kg" in entry):
        raise DefinitionError(where, "give exactly one of axle_load_N and mass_kg",
                              "axle_load_N [N] or mass_kg [kg]")
    if "axle_load_N" in entry:
        return _number(entry, "axle_load_N", where)
    if gravity is None:
        raise DefinitionError("gravity_m_s2", "needed to turn mass_kg into axle forces", "> 0 m/s^2")
    return _number(entry, "mass_kg", where) * gravity / n_axles


def _count(entry: dict[str, Any], where: str) -> int:
    count = entry.get("count", 1)
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise DefinitionError(f"{where}.count", f"{count!r}", "integer >= 1")
    return count


def _expand(data: dict[str, Any], origin: str) -> tuple[list[float], list[float]]:
    kinds = [k for k in ("axles", "cars", "bogies") if k in data]
    if len(kinds) != 1:
        raise DefinitionError(origin, f"found {kinds or 'no'} axle description",
                              "exactly one of [[axles]], [[cars]], [[bogies]]")
    kind = kinds[0]
    entries = data[kind]
    if not isinstance(entries, list) or not entries:
        raise DefinitionError(kind, "must be a non-empty array of tables", f"[[{kind}]] entries")
    gravity = _number(data, "gravity_m_s2", origin) if "gravity_m_s2" in data else None
    positions: list[float] = []
    loads: list[float] = []
    if kind == "axles":
        for i, axle in enumerate(entries):
            where = f"axles[{i}]"
            positions.append(_number(axle, "position_m", where, positive=False))
            loads.append(_number(axle, "load_N", where))
    elif kind == "cars":
        front = 0.0
        for i, car in enumerate(entries):
            where = f"cars[{i}]"
            fo = _number(car, "front_overhang_m", where, allow_zero=True)
            bc = _number(car, "bogie_centres_m", where)
            ro = _number(car, "rear_overhang_m", where, allow_zero=True)
            wb = _number(car, "wheelbase_m", where)
            force = _axle_force(car, where, 4, gravity)
            for _ in range(_count(car, where)):
                for centre in (front + fo, front + fo + bc):
                    positions += [centre - wb / 2.0, centre + wb / 2.0]
                    loads += [force, force]
                front += fo + bc + ro
    else:
        centre = 0.0
        for i, bogie in enumerate(entries):
            where = f"bogies[{i}]"
            spacing = _number(bogie, "spacing_m", where, allow_zero=True)
            wb = _number(bogie, "wheelbase_m", where)
            force = _axle_force(bogie, where, 2, gravity)
            for j in range(_count(bogie, where)):
                if positions or j > 0:
                    centre += spacing
                positions += [centre - wb / 2.0, centre + wb / 2.0]
                loads += [force, force]
    first = positions[0]
    return [p - first for p in positions], loads


def _train_from_mapping(data: dict[str, Any], origin: str) -> LoadTrain:
    for key in ("name", "source"):
        if not isinstance(data.get(key), str) or not data[key].strip():
            raise DefinitionError(key, "missing or empty", "a non-empty string").with_prefix(origin)
    try:
        positions, loads = _expand(data, origin)
        return LoadTrain(data["name"], tuple(positions), tuple(loads), data["source"])
    except DefinitionError as exc:
        raise exc.with_prefix(origin) from None


def read_toml(path: str | Path) -> LoadTrain:
    """Load a train TOML file (module docstring format) [m, N]."""
    path = Path(path)
    return _train_from_mapping(load_toml(path), path.name)


@lru_cache(maxsize=1)
def _library() -> dict[str, tuple[str, str]]:
    """Upper-case name or alias → (canonical name, file name) of the shipped real trains."""
    out: dict[str, tuple[str, str]] = {}
    for entry in sorted(_data_dir().iterdir(), key=lambda e: e.name):
        if not entry.name.endswith(".toml") or entry.name == _HSLM_FILE:
            continue
        with resources.as_file(entry) as path:
            data = load_toml(path)
        name = str(data.get("name", Path(entry.name).stem))
        for key in [name, Path(entry.name).stem, *data.get("aliases", [])]:
            out.setdefault(str(key).upper(), (name, entry.name))
    return out


def _library_train(file_name: str) -> LoadTrain:
    with resources.as_file(_data_dir() / file_name) as path:
        return read_toml(path)


def read_csv(path: str | Path) -> LoadTrain:
    """Read a user axle list [m, N] from a CSV file.

    Header ``position_m,load_N``, or ``position,load`` with loads in N too. Then one axle a line,
    positions non-decreasing; lines that are blank or start with ``#`` are skipped. Positions are
    shifted so that the first axle is at 0 m. The train is named after the file stem.
    """
    path = Path(path)
    text = read_text(path)
    rows = [(i, row) for i, row in enumerate(csv.reader(io.StringIO(text, newline="")), start=1)
            if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")]
    allowed = " or ".join(",".join(h) for h in _CSV_HEADERS)
    if not rows:
        raise DefinitionError(str(path), "empty CSV file", f"header {allowed} and one axle a line")
    line, header = rows[0]
    if tuple(c.strip() for c in header) not in _CSV_HEADERS:
        raise DefinitionError(f"{path.name}:{line}", f"bad header {','.join(header)!r}", allowed)
    positions: list[float] = []
    loads: list[float] = []
    for line, row in rows[1:]:
        where = f"{path.name}:{line}"
        if len(row) != 2:
            raise DefinitionError(where, f"expected 2 values, got {len(row)}", "position,load")
        try:
            p, f = float(row[0]), float(row[1])
        except ValueError:
            raise DefinitionError(where, f"non-numeric value in {','.join(row)!r}",
                                  "two numbers: position [m], load [N]") from None
        if not (math.isfinite(p) and math.isfinite(f)):
            raise DefinitionError(where, f"non-finite value in {','.join(row)!r}", "finite numbers")
        if f < 0:
            raise DefinitionError(where, f"negative load {f:g} N", "load > 0 N")
        if f == 0:
            raise DefinitionError(where, "zero load", "load > 0 N")
        if positions and p < positions[-1]:
            raise DefinitionError(where, f"position {p:g} m is before the previous axle at "
                                  f"{positions[-1]:g} m", "non-decreasing positions [m]")
        positions.append(p)
        loads.append(f)
    if not positions:
        raise DefinitionError(str(path), "no axles after the header", "at least one axle line")
    first = positions[0]
    return LoadTrain(path.stem, tuple(p - first for p in positions), tuple(loads), f"user CSV {path}")


def available_trains() -> list[str]:
    """Names accepted by :func:`load_train` (besides file paths)."""
    names = _hslm_a_names() + ["HSLM-B"]
    return names + sorted({name for name, _ in _library().values()})


def load_train(name: str, span_length: float | None = None, *, n_forces: int | None = None,
               spacing: float | None = None) -> LoadTrain:
    """A train by name or file path [m, N].

    ``"HSLM-A1"`` .. ``"HSLM-A10"``; ``"HSLM-B"`` (needs ``span_length`` [m], and ``n_forces``/``spacing``
    for a span without a Figure 6.14 label); a name or alias of the shipped TOML library
    (case-insensitive); or a path to a ``.csv`` or ``.toml`` file.
    """
    if not isinstance(name, str) or not name.strip():
        raise DefinitionError("train", f"expected a train name, got {name!r}", _allowed_text())
    key = name.strip().upper()
    hslm_a_names = [n.upper() for n in _hslm_a_names()]
    if key in hslm_a_names:
        return hslm_a(hslm_a_names.index(key) + 1)
    if key == "HSLM-B":
        if span_length is None:
            raise DefinitionError("span_length", "HSLM-B needs the span length", "0 < L < 7 m")
        return hslm_b(span_length, n_forces, spacing)
    if key in _library():
        return _library_train(_library()[key][1])
    suffix = Path(name).suffix.lower()
    if suffix == ".csv":
        return read_csv(name)
    if suffix == ".toml":
        return read_toml(name)
    raise DefinitionError("train", f"unknown train {name!r}", _allowed_text())


def _allowed_text() -> str:
    names: Iterable[str] = available_trains()
    return ", ".join(names) + ", or a .csv/.toml path"
