"""The ``[solver]`` scenario section: time step, integrator and output rates, derailment lift
(pure data; the Exudyn settings are made from it by :func:`trainmbs.simulation.exudyn_settings`)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from bridges.base.schema import check, spec

MovingLoadSolver = Literal["exudyn", "modal"]
"""Solvers of moving-load runs and sweeps: the Exudyn FFRF body with moving contact points, or the
modal fast path (here so that the command line offers the same choices without loading a scenario)."""


@dataclass(frozen=True)
class SolverSettings:
    """Time step [s], generalized-α spectral radius ρ∞ [-], Newton relative tolerance [-], output
    rate of the time series [Hz], rate of the rerun recording [Hz], and the wheel lift [m] at which a
    wheel counts as off the rail (default the S1002 flange height, 28 mm): the run then ends with
    the verdict "derailed" and its time."""

    step: float = spec(1e-3, unit="s", ge=1e-6, le=0.01)        # 1 µs: far below any contact period
    spectral_radius: float = spec(0.8, ge=0, le=1)
    relative_tolerance: float = spec(1e-4, gt=0, lt=1)
    output_rate: float = spec(1000.0, unit="Hz", gt=0, le=1e5)  # ≤ 1/(10 µs); memory grows with it
    recording_rate: float = spec(100.0, unit="Hz", gt=0, le=1e4)
    derailment_lift: float = spec(0.028, unit="m", gt=0, le=0.5)  # the wheel is far off the rail by then

    def __post_init__(self) -> None:
        check(self)
