"""The speed-profile law in Exudyn symbolic expressions (compiled user functions).

:class:`trainmbs.consist.SpeedProfile` writes v(t) and s(t) once against a small operations
namespace (:class:`trainmbs.consist.TravelOps`); :data:`SYMBOLIC` is that namespace for
``exudyn.symbolic``, so the guidance and creep laws compiled by Exudyn follow exactly the travel
the numpy side uses for the contact positions and results.
"""
from __future__ import annotations

import math
from typing import Any

import exudyn as exu

from .consist import SpeedProfile, TravelOps

esym = exu.symbolic

UNBOUNDED = 1e12
"""Stand-in for ±inf in symbolic constants [s or m/s] (an endless ramp: accelerating without a
target speed; 10¹² s ≈ 30 000 years is beyond any run, and keeps inf out of the compiled code)."""


def _real(x: float) -> Any:
    """A symbolic constant; ±inf becomes ±:data:`UNBOUNDED`."""
    return esym.Real(float(x) if math.isfinite(x) else math.copysign(UNBOUNDED, x))


SYMBOLIC = TravelOps(min=esym.min, max=esym.max, const=_real, full=lambda x, t: x + 0.0 * t)
"""The speed-profile law on Exudyn symbolic expressions of time."""


def symbolic_travel(profile: SpeedProfile, t: Any) -> tuple[Any, Any]:
    """(distance travelled [m] since t = 0, speed [m/s]) of ``profile`` as symbolic expressions of
    the symbolic time ``t`` [s] — the law of :meth:`SpeedProfile.distance` and
    :meth:`SpeedProfile.velocity`."""
    return profile.distance_law(t, SYMBOLIC), profile.speed_law(t, SYMBOLIC)
