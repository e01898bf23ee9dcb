"""Moving vertical axle loads on a modal bridge: the load case and the position-dependent modal
forces and static influence lines both solvers share (Yang–Yau–Wu §2.6).

An axle load P on a track acts as P/2 downward on each of the track's two rail lines, interpolated
with the element's own shape functions along the line (:meth:`Line.locate_exact`: cubic on the
beam spine, quadratic on Hex20 faces), exactly as the Exudyn moving forces apply it. The same
sums serve any point forces on rail lines given as plain arrays (:func:`point_modal_forces`,
:func:`point_static`: the train simulator's contact forces).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .base.errors import DefinitionError
from .modal_basis import Line, ModalBasis

SAMPLES_PER_PERIOD = 40.0
"""Default time steps per period of the highest mode [-] (enough for the exact modal integration)."""
MAX_STEP = 1e-3
"""Largest automatic time step [s]."""
FMAX_WITHOUT_MODES = 30.0
"""Highest frequency [Hz] assumed by the step rule for a basis without modes (EN 1990 A2.4.4.2.1
default cut-off)."""


@dataclass(frozen=True)
class MovingLoadCase:
    """A train of axle loads crossing the bridge at constant ``speed`` [m/s] on ``track``.

    ``positions`` [m] are the axles' distances behind the first axle, ``loads`` [N] their forces.
    The first axle is at the bridge start x = 0 at t = 0; the run lasts until the last axle has
    left the bridge plus ``tail`` [s] of free vibration. ``dt`` [s] is the output/integration step
    (0 = automatic: 1/(40 f_max), at most 1 ms).
    """

    positions: tuple[float, ...]
    loads: tuple[float, ...]
    speed: float
    track: int = 0
    dt: float = 0.0
    tail: float = 1.0
    name: str = ""

    def __post_init__(self) -> None:
        if not self.speed > 0 or not np.isfinite(self.speed):
            raise DefinitionError("speed", f"{self.speed!r} m/s", "> 0 m/s")
        if len(self.positions) != len(self.loads) or not self.positions:
            raise DefinitionError("loads", "positions and loads must be non-empty and of equal length")
        if self.dt < 0 or self.tail < 0:
            raise DefinitionError("dt" if self.dt < 0 else "tail", "must not be negative", ">= 0 s")

    def time_step(self, basis: ModalBasis, per_period: float = SAMPLES_PER_PERIOD) -> float:
        """The step [s]: ``dt`` or 1/(per_period·f_max) capped at 1 ms. The fast path integrates
        exactly (40 samples per period resolve the peaks); the trapezoidal Exudyn path asks for
        100 (its period error at 40 reached 3 % of a peak acceleration, BENCHMARKS.md §3)."""
        if self.dt > 0:
            return self.dt
        fmax = float(np.max(basis.frequencies)) if basis.n_modes else FMAX_WITHOUT_MODES
        return min(MAX_STEP, 1.0 / (per_period * fmax))

    def duration(self, basis: ModalBasis) -> float:
        """Run length [s]: until the last axle has left the bridge, plus ``tail``."""
        lines = basis.rail_lines()
        end = max(ln.end for ln in lines)
        return (end + max(self.positions)) / self.speed + self.tail

    def times(self, basis: ModalBasis, per_period: float = SAMPLES_PER_PERIOD) -> np.ndarray:
        """Output times [s] starting at 0."""
        dt = self.time_step(basis, per_period)
        n = int(np.ceil(self.duration(basis) / dt)) + 1
        return np.arange(n) * dt


def track_lines(basis: ModalBasis, track: int) -> tuple[Line, Line]:
    """The two rail lines of ``track``; a clear error if the bridge has no such track."""
    n_tracks = len(basis.rail_lines()) // 2
    if not 0 <= track < n_tracks:
        raise DefinitionError("track", f"track {track} does not exist", f"0 … {n_tracks - 1}")
    return basis.rail_line(track, 0), basis.rail_line(track, 1)


def _point_sum(table: np.ndarray, lines: Sequence[Line | None], s: np.ndarray, Q: np.ndarray,
               exact: bool) -> np.ndarray:
    """Σ_j Q_j · Σ_k w_jk · table[p_jk] (nt × c): point values ``table`` (P × c) interpolated at
    the positions s[:, j] [m] on ``lines[j]`` and weighted with Q[:, j]; None lines add nothing."""
    s, Q = np.asarray(s, float), np.asarray(Q, float)
    out = np.zeros((s.shape[0], table.shape[1]))
    for j, line in enumerate(lines):
        if line is None:
            continue
        idx, w, _ = line.locate_exact(s[:, j]) if exact else line.locate(s[:, j])
        out += Q[:, j:j + 1] * np.einsum("tk,tkc->tc", w, table[idx])
    return out


def point_modal_forces(basis: ModalBasis, lines: Sequence[Line | None], s: np.ndarray, Q: np.ndarray,
                       exact: bool = True) -> np.ndarray:
    """Generalised modal forces (nt × n) of vertical point forces Q [N] (nt × k, downward positive)
    at positions s [m] (nt × k) along ``lines`` (one rail line per column; None for a force that
    is not on the bridge, e.g. on the rigid track); zero where a position is off its line.

    ``exact``: interpolate with the element's own shape functions (:meth:`Line.locate_exact`, as
    :class:`~bridges.moving_contact.MovingRailForce` applies a force); False: with the 3-node
    quadratic of :meth:`Line.locate` (as the train's contact element applies a contact force at a
    rail point, ``trainmbs.contact_kernel``)."""
    return -_point_sum(basis.shape_z(), lines, s, Q, exact)


def point_static(basis: ModalBasis, lines: Sequence[Line | None], s: np.ndarray, Q: np.ndarray,
                 names: list[str], exact: bool = True) -> np.ndarray:
    """Exact static responses (nt × r) of ``names`` to the point forces of
    :func:`point_modal_forces` (same arguments), from the responses' static influence values."""
    table = (np.stack([basis.responses[n].static for n in names], axis=1) if names
             else np.zeros((len(basis.points), 0)))
    return _point_sum(table, lines, s, Q, exact)


def _unit_axle(basis: ModalBasis, track: int, s: np.ndarray) -> tuple[tuple[Line, Line], np.ndarray, np.ndarray]:
    """A unit axle load at positions s [m] on ``track`` as two point-force columns of ½ N."""
    s = np.atleast_1d(np.asarray(s, float))
    return track_lines(basis, track), np.column_stack([s, s]), np.full((len(s), 2), 0.5)


def unit_load_modal_force(basis: ModalBasis, track: int, s: np.ndarray) -> np.ndarray:
    """Generalised modal forces (m × n) of a unit downward axle load at positions s [m] on
    ``track`` (half on each rail); zero off the bridge."""
    return point_modal_forces(basis, *_unit_axle(basis, track, s))


def unit_load_static(basis: ModalBasis, track: int, s: np.ndarray, names: list[str]) -> np.ndarray:
    """Exact static responses (m × r) to a unit downward axle load at positions s [m]."""
    return point_static(basis, *_unit_axle(basis, track, s), names)


def axle_sum(unit: np.ndarray, grid_step: float, positions: np.ndarray, loads: np.ndarray,
             n_out: int) -> np.ndarray:
    """Σ_k P_k·g(s_n − d_k) for all n: the response of a whole train from a unit-load history g
    sampled at grid spacing ``grid_step`` [m] (g[n] at s = n·grid_step), by FFT convolution of g
    with the axle comb (each axle split linearly onto the two nearest grid points)."""
    from scipy.signal import fftconvolve

    pos = np.asarray(positions, float) / grid_step
    i0 = np.floor(pos).astype(int)
    frac = pos - i0
    comb = np.zeros(int(i0.max()) + 2)
    np.add.at(comb, i0, np.asarray(loads) * (1 - frac))
    np.add.at(comb, i0 + 1, np.asarray(loads) * frac)
    out = fftconvolve(unit, comb[:, None], axes=0)[:n_out]
    if len(out) < n_out:                         # the train has left: the rest is zero
        out = np.vstack([out, np.zeros((n_out - len(out), out.shape[1]))])
    return out


def _grid(basis: ModalBasis, case: MovingLoadCase, t: np.ndarray) -> tuple[float, np.ndarray]:
    """Load-position grid step ds = v·dt [m] and the grid over the bridge only (the unit-load
    histories vanish beyond its end, so the convolution needs no more)."""
    ds = case.speed * (t[1] - t[0])
    end = max(ln.end for ln in track_lines(basis, case.track))
    n = min(len(t), int(np.ceil(end / ds)) + 2)
    return ds, np.arange(n) * ds


def train_modal_forces(basis: ModalBasis, case: MovingLoadCase, t: np.ndarray) -> np.ndarray:
    """Modal forces (nt × n) of the whole train at times t [s] (uniformly spaced from 0)."""
    ds, s = _grid(basis, case, t)
    g = unit_load_modal_force(basis, case.track, s)
    return axle_sum(g, ds, np.array(case.positions), np.array(case.loads), len(t))


def train_static(basis: ModalBasis, case: MovingLoadCase, t: np.ndarray, names: list[str]) -> np.ndarray:
    """Exact static responses (nt × r) of the whole train at times t [s] (crawling train)."""
    ds, s = _grid(basis, case, t)
    g = unit_load_static(basis, case.track, s, names)
    return axle_sum(g, ds, np.array(case.positions), np.array(case.loads), len(t))
