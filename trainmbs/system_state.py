"""The Exudyn system's coordinate vectors, read once per step.

During a step hook every feature (contact placement, the train element's force vector, the
profile contact's explicit state, the histories) reads the state the step starts from; each read
of Exudyn's vectors copies the whole system (~600 coordinates), so the hook reads them once
(:meth:`SystemState.frozen`) and every reader shares the copies.
"""
from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator

import exudyn as exu
import numpy as np


class SystemState:
    """Coordinates, velocities and accelerations of ``mbs`` (Current configuration), cached while
    :meth:`frozen` is active, read afresh otherwise."""

    def __init__(self, mbs: exu.MainSystem) -> None:
        self.mbs = mbs
        self._cache: dict[str, np.ndarray] | None = None

    @contextmanager
    def frozen(self) -> Iterator[None]:
        """Within the block the vectors are read once and shared."""
        self._cache = {}
        try:
            yield
        finally:
            self._cache = None

    def _get(self, key: str, configuration) -> np.ndarray:
        sd = self.mbs.systemData
        read = {"q": sd.GetODE2Coordinates, "qt": sd.GetODE2Coordinates_t, "qdd": sd.GetODE2Coordinates_tt}[key]
        if self._cache is None or configuration != exu.ConfigurationType.Current:
            return np.asarray(read(configuration=configuration))
        if key not in self._cache:
            self._cache[key] = np.asarray(read())
        return self._cache[key]

    def q(self, configuration=exu.ConfigurationType.Current) -> np.ndarray:
        """The ODE2 coordinates [m, rad, modal]."""
        return self._get("q", configuration)

    def qt(self, configuration=exu.ConfigurationType.Current) -> np.ndarray:
        """Their rates."""
        return self._get("qt", configuration)

    def qdd(self, configuration=exu.ConfigurationType.Current) -> np.ndarray:
        """Their accelerations."""
        return self._get("qdd", configuration)
