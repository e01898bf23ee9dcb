"""Wheel and rail profiles as analytic curves (SI units: metres, radians).

Wheel profiles are functions ``z(y)``: the radius increase over the tape circle (r = r0 + z) at the
lateral position ``y`` on the wheel, measured from the tape circle towards the field side (the flange is
at negative y). S1002 follows the closed-form piecewise definition of EN 13715 (H. Netter, DLR); a
conical profile has a straight tread of given conicity and no flange.

Rail profiles are functions ``z(u)`` of the rail's own lateral coordinate ``u`` (head centreline, crown
top at z = 0, z up): 60E1 (EN 13674-1) from its tangent arcs R300 / R80 / R13 and the 1:20 head flank.
:class:`TrackSpec` places the two rails with inclination, gauge (measured ``gauge_depth`` below the
running surface) in the track frame: Y lateral positive to the LEFT, Z up, origin on the track centreline
at the rail-top level.

Parameters come from the TOML files in ``trainmbs/data/profiles`` (each citing its source).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal, Union

import numpy as np

from bridges.base.errors import DefinitionError
from bridges.base.schema import check, check_choice, load_toml, spec

MM = 1e-3  # m per mm
SectionKind = Literal["poly", "arc_lower", "arc_upper"]
SECTION_KINDS = ("poly", "arc_lower", "arc_upper")


class _AnalyticProfile:
    """z, dz/dy and d²z/dy² of a profile from its ``_eval`` (value, first and second derivative at
    lateral positions [m]; NaN outside the profile), and a sampled :class:`ProfileCurve`."""

    def _eval(self, y: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def z(self, y: Any) -> np.ndarray:
        """Profile height [m] at lateral position ``y`` [m] (NaN outside)."""
        return self._eval(y)[0]

    def slope(self, y: Any) -> np.ndarray:
        """dz/dy [-] (analytic)."""
        return self._eval(y)[1]

    def d2z(self, y: Any) -> np.ndarray:
        """d²z/dy² [1/m] (analytic)."""
        return self._eval(y)[2]

    def _curve(self, y: np.ndarray) -> ProfileCurve:
        return ProfileCurve(y, *self._eval(y))


@dataclass(frozen=True)
class ProfileCurve:
    """A sampled profile: positions ``y`` [m], heights ``z`` [m], slope dz/dy [-] and curvature
    d²z/dy² [1/m] (analytic, not finite differences)."""

    y: np.ndarray
    z: np.ndarray
    slope: np.ndarray
    d2z: np.ndarray

    @property
    def curvature(self) -> np.ndarray:
        """Signed curvature of the curve, d²z/dy² / (1 + (dz/dy)²)^{3/2} [1/m]."""
        return self.d2z / (1.0 + self.slope ** 2) ** 1.5


# ----------------------------------------------------------------------------------------- wheels
@dataclass(frozen=True)
class ProfileSection:
    """One section of a piecewise wheel profile, in the source's millimetres.

    ``poly``: F = Σ c[k]·S^k; ``arc_lower``: F = a − √(R² − (S + c)²); ``arc_upper``:
    F = a + √(R² − (S + c)²), valid for ``s_from`` ≤ S ≤ ``s_to`` [mm] (EN 13715 S1002 closed form).
    """

    name: str
    kind: SectionKind
    s_from: float
    s_to: float
    c: tuple[float, ...] = ()
    a: float = 0.0
    R: float = 0.0
    c0: float = 0.0  # the arc's centre offset ("c" in the source: centre at S = -c0)

    def __post_init__(self) -> None:
        check_choice(f"section {self.name}.kind", self.kind, SECTION_KINDS)
        if not self.s_to > self.s_from:
            raise DefinitionError(f"section {self.name}.s_to", "must exceed s_from", f"> {self.s_from}")
        if self.kind == "poly" and not self.c:
            raise DefinitionError(f"section {self.name}.c", "a polynomial needs coefficients")
        if self.kind != "poly":
            if not self.R > 0:
                raise DefinitionError(f"section {self.name}.R", "arc radius must be positive", "> 0 mm")
            lo, hi = -self.c0 - self.R, -self.c0 + self.R
            if self.s_from < lo - 1e-9 or self.s_to > hi + 1e-9:
                raise DefinitionError(f"section {self.name}", "section extends beyond its arc",
                                      f"S within [{lo:g}, {hi:g}] mm")

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """F [mm], dF/dS [-], d²F/dS² [1/mm] at ``s`` [mm]."""
        if self.kind == "poly":
            c = np.asarray(self.c)
            f = np.polynomial.polynomial.polyval(s, c)
            d1 = np.polynomial.polynomial.polyval(s, np.polynomial.polynomial.polyder(c)) if len(c) > 1 \
                else np.zeros_like(s)
            d2 = np.polynomial.polynomial.polyval(s, np.polynomial.polynomial.polyder(c, 2)) \
                if len(c) > 2 else np.zeros_like(s)
            return f, d1, d2
        x = s + self.c0
        root = np.sqrt(np.maximum(self.R ** 2 - x ** 2, 1e-300))
        sign = -1.0 if self.kind == "arc_lower" else 1.0
        with np.errstate(divide="ignore", over="ignore"):
            return self.a + sign * root, -sign * x / root, -sign * self.R ** 2 / root ** 3


@dataclass(frozen=True)
class PiecewiseWheelProfile(_AnalyticProfile):
    """Wheel profile defined by analytic sections (EN 13715 S1002 closed form).

    ``tape_circle_offset`` [m]: flange back to tape circle; ``y_min``/``y_max`` [m]: lateral extent
    relative to the tape circle (flange back at ``-tape_circle_offset``). ``z(y)`` is the radius
    increase over the tape circle [m].
    """

    name: str
    sections: tuple[ProfileSection, ...]
    tape_circle_offset: float = spec(0.070, unit="m", gt=0)
    y_min: float = spec(-0.070, unit="m", lt=0)
    y_max: float = spec(0.060, unit="m", gt=0)
    source: str = ""
    has_flange: bool = True

    def __post_init__(self) -> None:
        check(self)
        if not self.sections:
            raise DefinitionError("section", "a wheel profile needs at least one section")

    def _eval(self, y: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.asarray(y, dtype=float) / MM
        f = np.full(s.shape, np.nan)
        d1 = np.full(s.shape, np.nan)
        d2 = np.full(s.shape, np.nan)
        for sec in self.sections:
            m = (s >= sec.s_from) & (s <= sec.s_to)
            if np.any(m):
                a, b, c = sec.evaluate(s[m])
                f[m], d1[m], d2[m] = a, b, c
        return f * MM, d1, d2 / MM

    def breaks(self) -> np.ndarray:
        """Section boundaries [m] (interior ones), sorted."""
        edges = sorted({sec.s_from for sec in self.sections} | {sec.s_to for sec in self.sections})
        return np.asarray(edges[1:-1]) * MM

    def sample(self, n: int = 1301, y_min: float | None = None, y_max: float | None = None) -> ProfileCurve:
        """Uniformly sampled profile curve."""
        return self._curve(np.linspace(self.y_min if y_min is None else y_min, self.y_max if y_max is None else y_max, n))


@dataclass(frozen=True)
class ConicalWheelProfile(_AnalyticProfile):
    """Conical tread z = −conicity·y (radius decreasing towards the field side), no flange.

    The profile has NO flange: it is meant for kinematic (Klingel) and linear studies; a wheelset on it
    is not laterally guided. ``tape_circle_offset`` places the tape circle as for S1002 (70 mm).
    """

    conicity: float = spec(0.05, unit="-", ge=0, lt=1)
    tape_circle_offset: float = spec(0.070, unit="m", gt=0)
    y_min: float = spec(-0.060, unit="m", lt=0)
    y_max: float = spec(0.060, unit="m", gt=0)
    name: str = "conical"
    has_flange: bool = False

    def __post_init__(self) -> None:
        check(self)

    def _eval(self, y: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        y = np.asarray(y, dtype=float)
        m = (y >= self.y_min) & (y <= self.y_max)
        return np.where(m, -self.conicity * y, np.nan), np.where(m, -self.conicity, np.nan), np.where(m, 0.0, np.nan)

    def sample(self, n: int = 1201, y_min: float | None = None, y_max: float | None = None) -> ProfileCurve:
        """Uniformly sampled profile curve."""
        return self._curve(np.linspace(self.y_min if y_min is None else y_min, self.y_max if y_max is None else y_max, n))


WheelProfile = Union[PiecewiseWheelProfile, ConicalWheelProfile]


# ------------------------------------------------------------------------------------------ rails
@dataclass(frozen=True)
class RailProfile(_AnalyticProfile):
    """Symmetric rail head from tangent arcs (EN 13674-1 60E1: R300, R80, R13) and a straight flank.

    ``arc_radii`` [m] from the crown outwards; the first arc is centred on the head centreline
    (crown top at u = 0, z = 0); ``arc_end_u`` [m] ends all arcs but the last, which ends where its
    tangent reaches the flank (``flank_inclination`` lateral per vertical, widening downwards), or at
    ``last_arc_end_u`` if there is no flank (``flank_inclination`` None). The flank runs down to
    ``flank_depth`` [m] below the crown. ``z(u)`` is the head height [m] (crown top = 0), NaN beyond
    the head.
    """

    name: str
    arc_radii: tuple[float, ...] = spec(unit="m", gt=0)
    arc_end_u: tuple[float, ...] = spec((), unit="m", gt=0, allow_empty=True)
    flank_inclination: float | None = spec(0.05, unit="-", gt=0, lt=1)
    flank_depth: float = spec(0.035, unit="m", gt=0)
    last_arc_end_u: float | None = spec(None, unit="m", gt=0)
    source: str = ""

    def __post_init__(self) -> None:
        check(self)
        if len(self.arc_end_u) != len(self.arc_radii) - 1:
            raise DefinitionError("arc_end_u", f"needs {len(self.arc_radii) - 1} values (one per arc "
                                  "but the last)", "len(arc_radii) - 1 increasing lateral positions")
        if any(b <= a for a, b in zip(self.arc_end_u, self.arc_end_u[1:])):
            raise DefinitionError("arc_end_u", "must increase", "increasing lateral positions in m")
        if self.flank_inclination is None and self.last_arc_end_u is None:
            raise DefinitionError("last_arc_end_u", "needed when there is no flank", "> 0 m")
        self._arcs()  # validates that every arc reaches its end point

    @lru_cache(maxsize=None)  # noqa: B019 - frozen, hashable instances
    def _arcs(self) -> tuple[tuple[float, float, float, float, float], ...]:
        """(u_from, u_to, centre_u, centre_z, R) per arc, in m (right half, u ≥ 0)."""
        arcs = []
        cu, cz, u0 = 0.0, -self.arc_radii[0], 0.0
        for i, R in enumerate(self.arc_radii):
            if i > 0:  # tangent continuation at (u0, z0): move the centre along the common normal
                R_prev = self.arc_radii[i - 1]
                pu, pz = u0, cz + math.sqrt(R_prev ** 2 - (u0 - cu) ** 2)
                nu_, nz_ = (pu - cu) / R_prev, (pz - cz) / R_prev
                cu, cz = pu - R * nu_, pz - R * nz_
            if i < len(self.arc_end_u):
                u1 = self.arc_end_u[i]
            elif self.flank_inclination is not None:
                s = self.flank_inclination
                u1 = cu + R / math.sqrt(1 + s * s)  # outward normal (1, s)/√(1+s²)
            else:
                u1 = float(self.last_arc_end_u)
            if not (u0 < u1 <= cu + R + 1e-12):
                raise DefinitionError(f"arc_radii[{i}]", f"arc of radius {R:g} m cannot reach u = {u1:g} m",
                                      "tangent arcs that widen the head outwards")
            arcs.append((u0, u1, cu, cz, R))
            u0 = u1
        return tuple(arcs)

    @property
    def flank_top(self) -> tuple[float, float]:
        """(u, z) [m] where the last arc meets the flank (the head's half width at the flank top)."""
        u0, u1, cu, cz, R = self._arcs()[-1]
        return u1, cz + math.sqrt(max(R * R - (u1 - cu) ** 2, 0.0))

    @property
    def u_max(self) -> float:
        """Outer end of the modelled head [m]."""
        u_e, z_e = self.flank_top
        if self.flank_inclination is None:
            return u_e
        return u_e + self.flank_inclination * (self.flank_depth + z_e)

    def _eval(self, u: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = np.asarray(u, dtype=float)
        a = np.abs(u)
        sg = np.where(u < 0, -1.0, 1.0)
        z = np.full(a.shape, np.nan)
        d1 = np.full(a.shape, np.nan)
        d2 = np.full(a.shape, np.nan)
        for u0, u1, cu, cz, R in self._arcs():
            m = (a >= u0) & (a <= u1)
            x = a[m] - cu
            root = np.sqrt(np.maximum(R * R - x * x, 1e-300))
            z[m], d1[m], d2[m] = cz + root, -x / root, -R * R / root ** 3
        if self.flank_inclination is not None:
            u_e, z_e = self.flank_top
            m = (a > u_e) & (a <= self.u_max)
            k = 1.0 / self.flank_inclination
            z[m], d1[m], d2[m] = z_e - k * (a[m] - u_e), -k, 0.0
        return z, sg * d1, d2

    def half_width_at(self, depth: float) -> float:
        """Half width [m] of the head at ``depth`` [m] below the crown (by bisection on the profile)."""
        lo, hi = 0.0, self.u_max
        if not -float(self.z(hi)) >= depth:
            raise DefinitionError("depth", f"{depth:g} m is below the modelled head",
                                  f"<= {-float(self.z(hi)):g} m")
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if -float(self.z(mid)) < depth else (lo, mid)
        return 0.5 * (lo + hi)

    def sample(self, n: int = 2001) -> ProfileCurve:
        """Sampled head profile across its full width."""
        return self._curve(np.linspace(-self.u_max, self.u_max, n))


# --------------------------------------------------------------------------------- track placement
@dataclass(frozen=True)
class TrackSpec:
    """Two rails of one profile laid with ``inclination`` (tangent, 1:40 = 0.025, 1:20 = 0.05,
    heads tilted towards the track centre) and ``gauge`` [m] measured ``gauge_depth`` [m] below the
    running surface (data.md §3.4; EN 13848-1)."""

    rail: RailProfile
    gauge: float = spec(1.435, unit="m", gt=0.5, lt=2.0)
    gauge_depth: float = spec(0.014, unit="m", ge=0)
    inclination: float = spec(0.025, unit="-", ge=0, lt=0.2)

    def __post_init__(self) -> None:
        check(self)

    @lru_cache(maxsize=None)  # noqa: B019
    def _left(self, du: float = 5e-6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Left-rail surface in the track frame as a function Z(Y): (Y, Z, u) samples, Y increasing."""
        n = int(round(2 * self.rail.u_max / du)) + 1
        u = np.linspace(-self.rail.u_max, self.rail.u_max, n)
        v = self.rail.z(u)
        th = math.atan(self.inclination)
        c, s = math.cos(th), math.sin(th)
        Y = u * c - v * s       # rotation towards the centre (−Y) of the head normal
        Z = u * s + v * c
        Z = Z - Z.max()
        # gauge point: gauge side (u < 0 of the left rail) at gauge_depth below the rail top
        itop = int(np.argmax(Z))
        Yg, Zg = Y[:itop + 1], Z[:itop + 1]
        if not Zg[0] <= -self.gauge_depth:
            raise DefinitionError("gauge_depth", "below the modelled rail head",
                                  f"<= {-Zg[0]:g} m for {self.rail.name}")
        y_gauge = float(np.interp(-self.gauge_depth, Zg, Yg))
        Y = Y + (0.5 * self.gauge - y_gauge)
        # Z(Y) single valued: keep the points seen from above, i.e. left of every later point (drops
        # an undercut gauge flank when the inclination exceeds the flank's, e.g. 1:20 on a 1:20 flank)
        later_min = np.minimum.accumulate(Y[::-1])[::-1]
        keep = np.append(Y[:-1] < later_min[1:] - 1e-12, True)
        Y, Z, u = Y[keep], Z[keep], u[keep]
        for arr in (Y, Z, u):
            arr.setflags(write=False)
        return Y, Z, u

    def rail_surface(self, side: Literal["left", "right"]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Y, Z, u) samples [m] of one rail's running surface in the track frame, Y increasing;
        u is the rail's own lateral coordinate (positive towards the field side)."""
        check_choice("side", side, ("left", "right"))
        Y, Z, u = self._left()
        if side == "left":
            return Y, Z, u
        return -Y[::-1], Z[::-1], u[::-1]

    @property
    def rail_top_y(self) -> float:
        """|Y| [m] of the highest point of a rail head (the running-surface crest) in the track frame."""
        Y, Z, _ = self._left()
        return float(Y[int(np.argmax(Z))])


# --------------------------------------------------------------------------------------- loaders
def _data_dir() -> Path:
    return Path(str(resources.files("trainmbs") / "data" / "profiles"))


def _resolve(name_or_path: str | Path) -> Path:
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        return p
    cand = _data_dir() / f"{str(name_or_path).lower()}.toml"
    if not cand.exists():
        known = sorted(q.stem for q in _data_dir().glob("*.toml"))
        raise DefinitionError("profile", f"no profile file named {name_or_path!r}", ", ".join(known))
    return cand


def _num(d: dict, key: str, path: str) -> float:
    if key not in d:
        raise DefinitionError(f"{path}.{key}" if path else key, "missing")
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise DefinitionError(f"{path}.{key}" if path else key, f"expected a number, got {v!r}")
    return float(v)


@lru_cache(maxsize=None)
def load_wheel_profile(name_or_path: str = "s1002") -> PiecewiseWheelProfile:
    """Piecewise wheel profile from ``trainmbs/data/profiles/<name>.toml`` (millimetres in the file)."""
    path = _resolve(name_or_path)
    d = load_toml(path)
    allowed_top = {"name", "source", "tape_circle_offset", "flange_height", "s_min", "s_max", "section"}
    for k in d:
        if k not in allowed_top:
            raise DefinitionError(f"{path.name}:{k}", "unknown key", ", ".join(sorted(allowed_top)))
    secs = []
    for i, s in enumerate(d.get("section", [])):
        p = f"{path.name}:section[{i}]"
        allowed = {"name", "kind", "s_from", "s_to", "c", "a", "R"}
        for k in s:
            if k not in allowed:
                raise DefinitionError(f"{p}.{k}", "unknown key", ", ".join(sorted(allowed)))
        kind = s.get("kind", "")
        try:
            if kind == "poly":
                secs.append(ProfileSection(s.get("name", str(i)), "poly", _num(s, "s_from", p),
                                           _num(s, "s_to", p), c=tuple(float(x) for x in s.get("c", ()))))
            else:
                secs.append(ProfileSection(s.get("name", str(i)), kind, _num(s, "s_from", p),
                                           _num(s, "s_to", p), a=_num(s, "a", p), R=_num(s, "R", p),
                                           c0=_num(s, "c", p)))
        except DefinitionError as exc:
            raise exc.with_prefix(p) from None
    try:
        return PiecewiseWheelProfile(name=str(d.get("name", path.stem)), sections=tuple(secs),
                                     tape_circle_offset=_num(d, "tape_circle_offset", "") * MM,
                                     y_min=_num(d, "s_min", "") * MM, y_max=_num(d, "s_max", "") * MM,
                                     source=str(d.get("source", "")))
    except DefinitionError as exc:
        raise exc.with_prefix(path.name) from None


@lru_cache(maxsize=None)
def load_rail_profile(name_or_path: str = "60e1") -> RailProfile:
    """Rail head from ``trainmbs/data/profiles/<name>.toml`` (millimetres in the file)."""
    path = _resolve(name_or_path)
    d = load_toml(path)
    allowed = {"name", "source", "arc_radii", "arc_end_u", "flank_inclination", "flank_depth",
               "head_width", "last_arc_end_u"}
    for k in d:
        if k not in allowed:
            raise DefinitionError(f"{path.name}:{k}", "unknown key", ", ".join(sorted(allowed)))
    try:
        fi = d.get("flank_inclination")
        last = d.get("last_arc_end_u")
        return RailProfile(name=str(d.get("name", path.stem)),
                           arc_radii=tuple(float(r) * MM for r in d.get("arc_radii", ())),
                           arc_end_u=tuple(float(u) * MM for u in d.get("arc_end_u", ())),
                           flank_inclination=None if fi is None else float(fi),
                           flank_depth=_num(d, "flank_depth", "") * MM,
                           last_arc_end_u=None if last is None else float(last) * MM,
                           source=str(d.get("source", "")))
    except DefinitionError as exc:
        raise exc.with_prefix(path.name) from None


@lru_cache(maxsize=None)
def track_defaults() -> dict[str, float]:
    """Default gauge, gauge depth, inclination, flange-back spacing and wheel radius [m, -] from
    ``trainmbs/data/profiles/track.toml``."""
    d = load_toml(_data_dir() / "track.toml")
    return {k: float(v) for k, v in d.items()}


def s1002() -> PiecewiseWheelProfile:
    """The EN 13715 S1002 wheel profile."""
    return load_wheel_profile("s1002")


def rail_60e1() -> RailProfile:
    """The EN 13674-1 60E1 (UIC60) rail head."""
    return load_rail_profile("60e1")


def standard_track(inclination: float | None = None, rail: RailProfile | None = None,
                   gauge: float | None = None) -> TrackSpec:
    """60E1 track with the defaults of ``track.toml`` (1435 mm gauge at 14 mm, 1:40)."""
    t = track_defaults()
    return TrackSpec(rail=rail or rail_60e1(), gauge=t["gauge"] if gauge is None else gauge,
                     gauge_depth=t["gauge_depth"],
                     inclination=t["inclination"] if inclination is None else inclination)
