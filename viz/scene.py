"""Plain, typed description of what a run recording draws: vehicle bodies, the bridge and the
time-series groups. No simulation imports: a runner builds a :class:`Scene` from its model and
hands it to :class:`viz.recorder.RunRecorder`.

Conventions (SI units throughout):

* World frame: x along the track, y to the left, z up (right-handed, z up).
* **The origin is local**: x = 0 at the bridge start (first deck station), z = 0 on the deck's
  centroid axis. rerun stores translations as float32 (~7 significant digits), so absolute
  chainages or map coordinates would lose millimetres; pass positions relative to the bridge start.
* Entity names are ``/``-separated paths of ``[A-Za-z0-9_.-]`` parts, e.g. ``"train/car0/body"``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

_PART = r"[A-Za-z0-9_.\-]+"
_PATH_RE = re.compile(rf"^{_PART}(/{_PART})*$")

BODY_KINDS = ("box", "cylinder")


def check_path(name: str, what: str) -> str:
    """Return ``name`` if it is a valid relative entity path, else raise ``ValueError``."""
    if not isinstance(name, str) or not _PATH_RE.match(name):
        raise ValueError(f"{what} {name!r}: expected '/'-separated parts of [A-Za-z0-9_.-]")
    return name


def _check_no_prefix(names: list[str], what: str) -> None:
    """Entity paths must not nest: a transform logged on ``a`` would also move ``a/b``."""
    s = sorted(names)
    for a, b in zip(s, s[1:]):
        if a == b:
            raise ValueError(f"duplicate {what} {a!r}")
        if b.startswith(a + "/"):
            raise ValueError(f"{what} {b!r} is nested under {a!r}; entity paths must not nest")


@dataclass(frozen=True)
class BodyGeometry:
    """One rigid body drawn at the pose given per frame.

    Attributes
    ----------
    name:
        Entity name below ``world/``, e.g. ``"train/car0/body"``, ``"train/car0/bogie1"``,
        ``"train/car0/ws2"``. Names must not nest (``a`` and ``a/b`` both bodies is refused).
    kind:
        ``"box"`` or ``"cylinder"``; a cylinder's axis is the body's local y axis (a wheelset).
    half_sizes:
        Box: half sizes along local x, y, z [m]. Cylinder: ``(radius, half_length, radius)`` [m].
    color:
        RGB, 0–255.
    """

    name: str
    kind: str
    half_sizes: tuple[float, float, float]
    color: tuple[int, int, int] = (160, 160, 160)

    def __post_init__(self) -> None:
        check_path(self.name, "body name")
        if self.kind not in BODY_KINDS:
            raise ValueError(f"body {self.name!r}: kind {self.kind!r} not in {BODY_KINDS}")
        h = np.asarray(self.half_sizes, dtype=float)
        if h.shape != (3,) or not np.all(np.isfinite(h)) or np.any(h <= 0):
            raise ValueError(f"body {self.name!r}: half_sizes must be 3 positive numbers [m], got {self.half_sizes}")
        if self.kind == "cylinder" and self.half_sizes[0] != self.half_sizes[2]:
            raise ValueError(f"body {self.name!r}: cylinder half_sizes are (radius, half_length, radius)")
        c = np.asarray(self.color)
        if c.shape != (3,) or np.any(c < 0) or np.any(c > 255):
            raise ValueError(f"body {self.name!r}: color must be 3 integers in 0..255")


@dataclass(frozen=True)
class BridgeGeometry:
    """The deck, its piers, the rails and the approach track.

    Attributes
    ----------
    x:
        Stations along the deck [m], strictly increasing, local (first station usually 0). The
        recorder's per-frame ``deck_uz`` is given at these stations.
    width:
        Deck width [m] (drawn as a rectangle ``width`` × (``z_top`` − ``z_bottom``)).
    z_top, z_bottom:
        Top surface and soffit height relative to the centroid axis (z = 0) [m]; ``z_top > z_bottom``.
    piers:
        ``(x, height below the soffit)`` per pier or abutment [m].
    rails:
        ``(y, z)`` of each rail line relative to the centroid axis [m], e.g. ``((0.75, 0.9), (-0.75, 0.9))``.
    approach:
        ``(x_start, x_end)`` [m] of the drawn track; the ground track is drawn from ``x_start`` to
        the first station and from the last station to ``x_end``.
    """

    x: np.ndarray
    width: float
    z_top: float
    z_bottom: float
    piers: tuple[tuple[float, float], ...] = ()
    rails: tuple[tuple[float, float], ...] = ()
    approach: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        x = np.array(self.x, dtype=np.float64)  # own, read-only copy: the dataclass is frozen
        if x.ndim != 1 or x.size < 2 or not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0):
            raise ValueError("bridge x: need ≥ 2 finite, strictly increasing stations [m]")
        x.setflags(write=False)
        object.__setattr__(self, "x", x)
        if not (self.width > 0 and self.z_top > self.z_bottom):
            raise ValueError("bridge: need width > 0 and z_top > z_bottom [m]")
        for p in self.piers:
            if len(p) != 2 or not p[1] > 0:
                raise ValueError(f"bridge pier {p}: expected (x, height > 0) [m]")
        for r in self.rails:
            if len(r) != 2:
                raise ValueError(f"bridge rail {r}: expected (y, z) [m]")
        if self.approach is not None and not (self.approach[0] <= x[0] and self.approach[1] >= x[-1]):
            raise ValueError(f"bridge approach {self.approach}: must enclose the deck [{x[0]}, {x[-1]}] m")


@dataclass(frozen=True)
class TrackDrawing:
    """A flexible track segment (rails on pads, sleepers and ballast): rail stations ``x`` [m] (local,
    strictly increasing; the recorder's per-frame rail displacements are given there), ``rails`` the
    (y, z) of its two rail tops [m], ``sleepers`` their x [m] (empty: a slab), drawn as boxes of
    ``sleeper_half`` sizes [m] under the rails."""

    x: np.ndarray
    rails: tuple[tuple[float, float], tuple[float, float]]
    sleepers: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sleeper_half: tuple[float, float, float] = (0.15, 1.3, 0.1)

    def __post_init__(self) -> None:
        x = np.array(self.x, dtype=np.float64)
        if x.ndim != 1 or x.size < 2 or not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0):
            raise ValueError("track x: need ≥ 2 finite, strictly increasing stations [m]")
        x.setflags(write=False)
        object.__setattr__(self, "x", x)
        sl = np.array(self.sleepers, dtype=np.float64).ravel()
        sl.setflags(write=False)
        object.__setattr__(self, "sleepers", sl)
        if len(self.rails) != 2 or any(len(r) != 2 for r in self.rails):
            raise ValueError(f"track rails {self.rails}: expected two (y, z) [m]")

    @property
    def sleeper_z(self) -> float:
        """Height of the sleepers' centres [m]: under the lower rail top by a rail height (0.17 m, 60E1)
        and half a sleeper."""
        return min(z for _, z in self.rails) - 0.172 - self.sleeper_half[2]


@dataclass(frozen=True)
class Scene:
    """Everything static a recording needs to know.

    Attributes
    ----------
    bodies:
        Bodies in the order of the rows of ``positions``/``quaternions`` given to
        :meth:`RunRecorder.frame`.
    bridge:
        The bridge, or ``None`` (no deck drawn, ``deck_uz`` must be ``None``).
    series:
        Time-series groups → series names, e.g.
        ``{"deck/displacement": ["span0 mid"], "wheel/Q": ["car0 ws0 L", "car0 ws0 R"]}``. Each group is
        one entity ``series/<group>`` and one plot panel; group names must not nest.
        Units belong in the group name (e.g. ``"wheel/Q_kN"``) — rerun stores none.
    tracks:
        Flexible track segments drawn deformed (:class:`TrackDrawing`); each frame then gives their rail
        and sleeper displacements.
    """

    bodies: tuple[BodyGeometry, ...] = ()
    bridge: BridgeGeometry | None = None
    series: dict[str, list[str]] = field(default_factory=dict)
    tracks: tuple[TrackDrawing, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "bodies", tuple(self.bodies))
        _check_no_prefix([b.name for b in self.bodies], "body name")
        series = {}
        for g, names in self.series.items():
            check_path(g, "series group")
            names = [str(n) for n in names]
            if not names:
                raise ValueError(f"series group {g!r} has no series")
            series[g] = names
        _check_no_prefix(list(series), "series group")
        object.__setattr__(self, "series", series)


def deck_outline(bridge: BridgeGeometry, uz: np.ndarray | None = None, scale: float = 1.0) -> np.ndarray:
    """Four longitudinal edges of the deck section (top-left, top-right, bottom-right, bottom-left),
    shape ``(4, n_x, 3)`` [m], displaced vertically by ``scale * uz`` (``uz`` at ``bridge.x`` [m])."""
    x = bridge.x
    hw = 0.5 * bridge.width
    out = np.empty((4, x.size, 3))
    out[:, :, 0] = x
    for k, (y, z) in enumerate(((hw, bridge.z_top), (-hw, bridge.z_top), (-hw, bridge.z_bottom), (hw, bridge.z_bottom))):
        out[k, :, 1] = y
        out[k, :, 2] = z
    if uz is not None:
        out[:, :, 2] += scale * np.asarray(uz)
    return out


def deck_mesh(bridge: BridgeGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Closed box-section surface of the undeformed deck: vertices ``(4 n_x, 3)`` [m] and triangle
    indices ``(m, 3)`` (four faces along the deck plus the two end caps)."""
    edges = deck_outline(bridge)  # (4, n, 3)
    n = bridge.x.size
    verts = edges.reshape(-1, 3)
    tris = []
    for k in range(4):
        a = k * n + np.arange(n - 1)
        b = ((k + 1) % 4) * n + np.arange(n - 1)
        tris.append(np.stack([a, b, a + 1], axis=1))
        tris.append(np.stack([a + 1, b, b + 1], axis=1))
    for j in (0, n - 1):  # end caps
        c = np.array([0, 1, 2, 3]) * n + j
        tris.append(np.array([[c[0], c[1], c[2]], [c[0], c[2], c[3]]]))
    return verts, np.concatenate(tris).astype(np.uint32)
