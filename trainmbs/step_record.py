"""Per-step records of a run's state on the solver's step times, read back on the output grid.

A feature records at the start of every step (PreStep: the last converged state) and once after
the solve; a step the solver retries with a smaller size starts from the same state again, so its
earlier record is replaced. :meth:`StepRecord.rows` samples the records at the output times.
"""
from __future__ import annotations

import numpy as np


class StepRecord:
    """Named arrays recorded per step, with their times [s]."""

    def __init__(self, *names: str) -> None:
        self.t: list[float] = []
        self._data: dict[str, list[np.ndarray]] = {n: [] for n in names}
        self._stacked: dict[str, tuple[int, np.ndarray]] = {}

    def append(self, t: float, **arrays: np.ndarray) -> None:
        """Record ``arrays`` (every name) at time t [s], dropping records at or after t (a retry)."""
        while self.t and t <= self.t[-1]:
            self.t.pop()
            for v in self._data.values():
                v.pop()
        self.t.append(float(t))
        for n, v in self._data.items():
            v.append(np.array(arrays[n], copy=True))

    def rows(self, t: np.ndarray, name: str) -> np.ndarray:
        """The records of ``name`` on the time grid t [s] (nt × …; NaN where none was made then)."""
        rt = np.array(self.t)
        data = self._data[name]
        if not len(rt):
            return np.full((len(t), 0), np.nan)
        cached = self._stacked.get(name)
        if cached is None or cached[0] != len(rt):
            cached = self._stacked[name] = (len(rt), np.array(data))
        k = np.clip(np.searchsorted(rt, np.asarray(t) - 1e-9), 0, len(rt) - 1)
        out = cached[1][k].astype(float)
        out[np.abs(rt[k] - t) > 1e-7] = np.nan
        return out
