"""Test helper: the undamped eigenfrequencies of a modal basis as an Exudyn FFRF body (frame held by
its generic joint), to compare with the basis' own FE frequencies."""
from __future__ import annotations

import exudyn as exu
import numpy as np

from bridges.ffrf import add_bridge


def ffrf_frequencies(basis, n: int) -> np.ndarray:
    """The ``n`` lowest nonzero eigenfrequencies [Hz] of ``basis`` built as an FFRF body."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    add_bridge(mbs, basis)
    mbs.Assemble()
    values, _ = mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=False, useAbsoluteValues=True)
    f = np.sqrt(np.abs(values)) / (2 * np.pi)
    return np.sort(f[f > 0.1])[:n]
