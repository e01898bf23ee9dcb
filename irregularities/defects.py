"""Deterministic (isolated) track defects with exact value and slope.

Every defect is a function r(s) [m] of the track position s [m] with its exact derivative r′(s) [m/m],
applied to the vertical (z, up) or lateral (y, to the left) position of the left, right or both rails.
Superpose them on a random profile with :meth:`irregularities.profiles.TrackIrregularity.with_defects`
or :func:`combine`; they are evaluated analytically at every query position, not sampled.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol, Union, get_args

import numpy as np

from bridges.base.errors import DefinitionError
from bridges.base.schema import check, spec

Direction = Literal["vertical", "lateral"]
"""Which rail position a defect changes: vertical (z, up) or lateral (y, to the left)."""
Rail = Literal["both", "left", "right"]
"""Which rail a defect applies to."""
DIRECTIONS: tuple[str, ...] = get_args(Direction)
RAIL_CHOICES: tuple[str, ...] = get_args(Rail)


class Defect(Protocol):
    """What a defect provides: where it applies and r(s), r′(s)."""

    direction: str
    rail: str

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


class _Checked:
    """Validation shared by the defects: field ranges (``spec``) and the direction/rail choices
    (their ``Literal`` types)."""

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class Sinusoid(_Checked):
    """Harmonic irregularity r = A·sin(2π(s − start)/λ + phase) for start ≤ s ≤ start + length, 0
    elsewhere (``length`` = inf: everywhere from ``start``). Value and slope jump at the ends unless
    the phase and length make them vanish; use for steady-state (frequency-response) checks."""

    amplitude: float = spec(unit="m")
    wavelength: float = spec(unit="m", gt=0)
    start: float = spec(0.0, unit="m")
    length: float = spec(math.inf, unit="m", gt=0, inf_ok=True)
    phase: float = spec(0.0, unit="rad")
    direction: Direction = "vertical"
    rail: Rail = "both"

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(r [m], r′ [m/m]) at positions s [m]."""
        s = np.asarray(s, dtype=float)
        k = 2.0 * math.pi / self.wavelength
        arg = k * (s - self.start) + self.phase
        inside = (s >= self.start) & (s <= self.start + self.length)
        return (np.where(inside, self.amplitude * np.sin(arg), 0.0),
                np.where(inside, self.amplitude * k * np.cos(arg), 0.0))


@dataclass(frozen=True)
class CosineDip(_Checked):
    """Rail-joint dip r = −(depth/2)·(1 + cos(2π(s − position)/length)) for |s − position| ≤ length/2,
    0 elsewhere: lowest (−depth) at ``position``, value and slope 0 at both ends (C¹). Positive
    ``depth`` lowers the rail; scenario files accept 0 … 0.1 m only (config.DefectConfig)."""

    depth: float = spec(unit="m")
    length: float = spec(unit="m", gt=0)
    position: float = spec(unit="m")
    direction: Direction = "vertical"
    rail: Rail = "both"

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(r [m], r′ [m/m]) at positions s [m]."""
        s = np.asarray(s, dtype=float)
        k = 2.0 * math.pi / self.length
        u = s - self.position
        inside = np.abs(u) <= 0.5 * self.length
        return (np.where(inside, -0.5 * self.depth * (1.0 + np.cos(k * u)), 0.0),
                np.where(inside, 0.5 * self.depth * k * np.sin(k * u), 0.0))


@dataclass(frozen=True)
class Step(_Checked):
    """Step of ``height`` at ``position``, smoothed by a half-cosine over ``smoothing`` metres centred
    on it: r = (h/2)(1 − cos(π(s − position + L/2)/L)) inside, 0 before, h after (C¹, slope ≤ πh/2L)."""

    height: float = spec(unit="m")
    position: float = spec(unit="m")
    smoothing: float = spec(0.05, unit="m", gt=0)
    direction: Direction = "vertical"
    rail: Rail = "both"

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(r [m], r′ [m/m]) at positions s [m]."""
        s = np.asarray(s, dtype=float)
        L = self.smoothing
        t = np.clip((s - self.position + 0.5 * L) / L, 0.0, 1.0)
        inside = (t > 0.0) & (t < 1.0)
        value = 0.5 * self.height * (1.0 - np.cos(math.pi * t))
        slope = np.where(inside, 0.5 * self.height * math.pi / L * np.sin(math.pi * t), 0.0)
        return value, slope


AnyDefect = Union[Sinusoid, CosineDip, Step]

RAIL_ROWS = {("vertical", "both"): (0, 1), ("vertical", "left"): (0,), ("vertical", "right"): (1,),
             ("lateral", "both"): (2, 3), ("lateral", "left"): (2,), ("lateral", "right"): (3,)}
"""Rows of the (z_left, z_right, y_left, y_right) rail arrays a defect adds to."""


def rail_contribution(defects: tuple[Defect, ...], s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sum of the defects on the four rail signals: (values, slopes), each of shape (4, *s.shape)."""
    s = np.asarray(s, dtype=float)
    values = np.zeros((4,) + s.shape)
    slopes = np.zeros((4,) + s.shape)
    for d in defects:
        try:
            rows = RAIL_ROWS[(d.direction, d.rail)]
        except KeyError:
            raise DefinitionError("defect", f"unknown target {d.direction!r}/{d.rail!r}",
                                  f"direction {'|'.join(map(repr, DIRECTIONS))}, "
                                  f"rail {'|'.join(map(repr, RAIL_CHOICES))}") from None
        v, p = d.evaluate(s)
        for r in rows:
            values[r] += v
            slopes[r] += p
    return values, slopes


def combine(track, *defects: Defect):
    """``track`` (a TrackIrregularity) with ``defects`` superposed (same as ``track.with_defects``)."""
    return track.with_defects(*defects)
