"""Per-step records of a run's state on the solver's step times, read back on the output grid (the
train element's, the contacts' and the track layer's).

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
        self._stacked: dict[str, np.ndarray] = {}

    def append(self, t: float, **arrays: np.ndarray) -> None:
        """Record ``arrays`` (every name) at time t [s], dropping records at or after t (a retry)."""
        while self.t and t <= self.t[-1]:
            self.t.pop()
            for v in self._data.values():
                v.pop()
        self.t.append(float(t))
        for n, v in self._data.items():
            v.append(np.array(arrays[n], copy=True))
        self._stacked.clear()

    def rows(self, t: np.ndarray, name: str) -> np.ndarray:
        """The records of ``name`` on the time grid t [s] (nt × …; NaN where none was made then)."""
        rt = np.array(self.t)
        if not len(rt):
            return np.full((len(t), 0), np.nan)
        # the stacked records, made once per append (every output of a collect reads them)
        if name not in self._stacked:
            self._stacked[name] = np.array(self._data[name])
        k = np.clip(np.searchsorted(rt, np.asarray(t) - 1e-9), 0, len(rt) - 1)
        out = self._stacked[name][k].astype(float)
        out[np.abs(rt[k] - t) > 1e-7] = np.nan
        return out
