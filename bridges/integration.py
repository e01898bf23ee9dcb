"""Exudyn dynamic solves shared by the bridge solvers and the train simulator: the time-integration
settings and the sensor histories a solve stores.

Generalized-α with modified Newton and the sparse solver on a fixed step (exudyn notes §5); the
output grid is the sensors' write period. Exudyn's step-size control stays on (its default): a step
whose Newton iterations fail is retried with smaller steps, down to ``minimum_step``, and the output
stays on the fixed grid. Sensors may write the initial state twice at t = 0; the reader drops
repeated time rows.
"""
from __future__ import annotations

from typing import Protocol

import exudyn as exu
import numpy as np


def dynamic_settings(step: float, end_time: float, *, spectral_radius: float, relative_tolerance: float,
                     absolute_tolerance: float | None = None, write_period: float | None = None,
                     minimum_step: float | None = None) -> exu.SimulationSettings:
    """Settings of a dynamic solve with time step ``step`` [s] to ``end_time`` [s] (rounded to whole
    steps, at least one), generalized-α spectral radius ρ∞ ``spectral_radius`` [-] (1: trapezoidal
    rule), Newton ``relative_tolerance`` [-] and ``absolute_tolerance`` (None: Exudyn's 1e-10),
    sensors written every ``write_period`` [s] (None: every step) and adaptive steps no smaller than
    ``minimum_step`` [s] (None: Exudyn's 1e-8 s)."""
    s = exu.SimulationSettings()
    n = max(1, int(round(end_time / step)))
    ti = s.timeIntegration
    ti.numberOfSteps = n
    ti.endTime = n * step
    ti.generalizedAlpha.spectralRadius = spectral_radius
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = relative_tolerance
    if absolute_tolerance is not None:
        ti.newton.absoluteTolerance = absolute_tolerance
    ti.verboseMode = 0
    ti.adaptiveStep = True
    if minimum_step is not None:
        ti.minimumStepSize = minimum_step
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    s.solution.file.write = False
    s.solution.sensors.writePeriod = step if write_period is None else write_period
    s.show.computationTime = False
    return s


class StoredSensors(Protocol):
    """What :class:`SensorHistories` reads: an Exudyn MainSystem (or a stand-in in tests)."""

    def GetSensorStoredData(self, sensorNumber: int) -> np.ndarray: ...


def unique_time_rows(data: np.ndarray) -> np.ndarray:
    """Stored sensor rows (time [s], values…) with repeated time rows dropped (the first kept), in
    time order; an empty store gives an empty (0 × 2) array."""
    d = np.asarray(data, float)
    if not d.size:
        return np.zeros((0, 2))
    d = d.reshape(-1, d.shape[-1])
    _, keep = np.unique(d[:, 0], return_index=True)
    return d[keep]


class SensorHistories:
    """The stored histories of one solve on the time grid ``t`` [s] of a reference sensor.

    ``self(k)`` gives sensor k's values (nt × m, without the time column) after dropping its
    repeated time rows, row by row on that grid and padded with NaN where the sensor stored fewer
    rows (a solve stopped between two sensors' writes)."""

    def __init__(self, mbs: StoredSensors, reference: int) -> None:
        self.mbs = mbs
        self.t = unique_time_rows(mbs.GetSensorStoredData(reference))[:, 0]

    def __call__(self, sensor: int) -> np.ndarray:
        d = unique_time_rows(self.mbs.GetSensorStoredData(sensor))
        n = min(len(d), len(self.t))
        out = np.full((len(self.t), d.shape[1] - 1), np.nan)
        out[:n] = d[:n, 1:]
        return out
