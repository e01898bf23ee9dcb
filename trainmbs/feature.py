"""What a part of a run (vehicles' contact with the rails, a wheel–rail model, moving forces,
car-body sensors …) does in the run: the small interface the assembly composes and the simulation
drives, so the per-step hook is the list of the features' updates, not code that knows every model.
"""
from __future__ import annotations

from typing import Callable

import exudyn as exu
import numpy as np

from .histories import RawHistories

#: a sensor's stored rows on the run's output grid (nt × columns, time column dropped)
Rows = Callable[[int], np.ndarray]


class Feature:
    """A feature of a run. Every method has a do-nothing default."""

    def update(self, t: float, static: bool) -> None:
        """Before each step (PreStep: ``t`` is the end of the coming step, exudyn notes §2), and
        before each static solution (``static``: t = 0, the run's start state)."""

    def add_sensors(self, mbs: exu.MainSystem) -> None:
        """Add the Exudyn sensors this feature's histories come from."""

    def collect(self, raw: RawHistories, rows: Rows) -> None:
        """Put this feature's histories into ``raw`` (called in feature order)."""

    def check(self, t: float, step: int) -> None:
        """After each step's update: raise :class:`Derailment` when a wheel is off its rail."""


class Derailment(RuntimeError):
    """A wheel left its rail: the run ends with the verdict "derailed". ``record`` holds the time
    [s], the contact label, the lift [m] and, where known, the lateral position [m]."""

    def __init__(self, message: str, record: dict) -> None:
        super().__init__(message)
        self.record = record
