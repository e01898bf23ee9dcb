"""Bogie-frame accelerations [m/s²] at each frame's centre of gravity: the quantity of the EN 14363
running-behaviour checks on bogie frames (lateral: instability, vertical: ride of the bogie)."""
from __future__ import annotations

from typing import Any

import exudyn as exu
import numpy as np

from ..feature import Rows
from ..histories import RawHistories
from ..vehicle_kinds import Role
from .base import Output, OutputHistory


class BogieAcceleration(Output):
    """Acceleration (x, y, z) of every bogie frame of the run (none: no output)."""

    name = "bogie_acceleration"

    def add_sensors(self, mbs: exu.MainSystem) -> None:
        self.bogies = [b for b in self.model.bodies if b.role is Role.BOGIE]

    def collect(self, raw: RawHistories, rows: Rows) -> None:
        if not self.bogies:
            return
        acc = [self.model.stepper.body_rows(b.body, raw.t) for b in self.bogies]
        raw.outputs[self.name] = OutputHistory(
            ("time", "bogie", "axis"), np.stack(acc, axis=1), "m/s²",
            "bogie-frame acceleration at the CoG", {"bogie": [b.name for b in self.bogies], "axis": ["x", "y", "z"]})

    @classmethod
    def summary(cls, history: OutputHistory) -> dict[str, Any]:
        a = np.abs(history.values)
        return {"lateral_max_m_s2": float(np.max(a[:, :, 1])) if a.size else 0.0,
                "vertical_max_m_s2": float(np.max(a[:, :, 2])) if a.size else 0.0}
