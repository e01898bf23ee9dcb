"""EN 1991-2 §6.4 and EN 1990 Annex A2.4.4 rules for the dynamic analysis of railway bridges.

Pure functions; SI units (m, s, Hz, m/s, m/s²). Damping is returned as a ratio (0.01 = 1 %).
Values are those of EN 1991-2:2003 and EN 1990:2002/A1:2005 (recommended values; the National
Annex may change them).
"""
from __future__ import annotations

import math
from typing import Iterable

import numpy as np

from .base.errors import DefinitionError

# EN 1991-2 Table 6.6: (zeta [%] for L >= 20 m, slope [% per m] below 20 m).
_TABLE_6_6: dict[str, tuple[float, float]] = {
    "steel_composite": (0.5, 0.125),
    "prestressed_concrete": (1.0, 0.07),
    "reinforced_concrete": (1.5, 0.07),
    "filler_beam": (1.5, 0.07),
}
_TABLE_6_6_SPAN = 20.0          # [m] change-over span of Table 6.6
_ADDITIONAL_DAMPING_SPAN = 30.0  # [m] 6.4.6.3.1(3): additional damping only for L < 30 m
# EN 1990 A2.4.4.2.1(4)P recommended peak deck acceleration limits [m/s^2].
_ACCELERATION_LIMITS = {"ballasted": 3.5, "direct_fastening": 5.0}
_MIN_CUTOFF = 30.0               # [Hz] EN 1990 A2.4.4.2.1(4)P
SPEED_FACTOR = 1.2              # EN 1991-2 6.4.6.2(1): speeds up to 1.2 x maximum line speed


def _positive(name: str, value: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value) or not value > 0:
        raise DefinitionError(name, f"{value!r} is not a positive finite number", f"> 0 {unit}".strip())
    return float(value)


def damping_ratio(deck_type: str, span: float) -> float:
    """Lower-bound damping ratio ζ [-] for a deck of span ``span`` [m], EN 1991-2 Table 6.6.

    For L < 20 m: steel/composite ζ = 0.5 + 0.125(20 − L) %, prestressed concrete 1.0 + 0.07(20 − L) %,
    reinforced concrete and filler beam 1.5 + 0.07(20 − L) %; for L ≥ 20 m 0.5, 1.0 and 1.5 %.
    """
    if deck_type not in _TABLE_6_6:
        raise DefinitionError("deck_type", f"unknown deck type {deck_type!r}", ", ".join(_TABLE_6_6))
    span = _positive("span", span, "m")
    base, slope = _TABLE_6_6[deck_type]
    percent = base + slope * max(0.0, _TABLE_6_6_SPAN - span)
    return percent / 100.0


def additional_damping(span: float) -> float:
    """Additional damping Δζ [-] for vehicle–bridge interaction, EN 1991-2 6.4.6.3.1(3), Eq. (6.13).

    Δζ = (0.0187 L − 0.00064 L²) / (1 − 0.0441 L − 0.0044 L² + 0.000255 L³) % for L < 30 m [m];
    0 for L ≥ 30 m.
    """
    span = _positive("span", span, "m")
    if span >= _ADDITIONAL_DAMPING_SPAN:
        return 0.0
    percent = (0.0187 * span - 0.00064 * span**2) / (
        1.0 - 0.0441 * span - 0.0044 * span**2 + 0.000255 * span**3)
    return percent / 100.0


def acceleration_cutoff(f1: float, f3: float) -> float:
    """Highest frequency [Hz] to include in deck acceleration checks, EN 1990 A2.4.4.2.1(4)P.

    The greater of 30 Hz, 1.5·f1 (first mode of the member) and f3 (third mode) [Hz].
    """
    f1 = _positive("f1", f1, "Hz")
    f3 = _positive("f3", f3, "Hz")
    return max(_MIN_CUTOFF, 1.5 * f1, f3)


def acceleration_limit(track: str) -> float:
    """Peak deck acceleration limit [m/s²], EN 1990 A2.4.4.2.1(4)P.

    Recommended γ_bt = 3.5 m/s² for ballasted track, γ_df = 5.0 m/s² for direct fastening.
    """
    if track not in _ACCELERATION_LIMITS:
        raise DefinitionError("track", f"unknown track type {track!r}", ", ".join(_ACCELERATION_LIMITS))
    return _ACCELERATION_LIMITS[track]


def _orders(orders: Iterable[int]) -> np.ndarray:
    values = list(orders)
    if not values or any(isinstance(i, bool) or not isinstance(i, (int, np.integer)) or i < 1
                         for i in values):
        raise DefinitionError("orders", f"{values!r}", "non-empty list of integers >= 1")
    return np.asarray(values, dtype=float)


def resonance_speeds(frequency: float, spacing: float, orders: Iterable[int] = (1, 2, 3)) -> np.ndarray:
    """Resonance speeds v_i = f·d/i [m/s], EN 1991-2 6.4.6.2, Eq. (6.9) with λ_i = d/i.

    ``frequency`` f is the natural frequency [Hz]; ``spacing`` d the regular axle-group spacing [m].
    """
    f = _positive("frequency", frequency, "Hz")
    d = _positive("spacing", spacing, "m")
    return f * d / _orders(orders)


def cancellation_spans(spacing: float, orders: Iterable[int] = (1, 2, 3)) -> np.ndarray:
    """Spans L_i = (i − ½)·d [m] at which the first-mode resonance under loads at spacing d [m] cancels.

    This is not an EN clause. It is the cancellation condition for a simply supported beam at the
    first resonance speed v = f·d (Yang, Yau & Hsu 1997, Eng. Struct. 19(11); ERRI D214 RP9).
    """
    d = _positive("spacing", spacing, "m")
    return (_orders(orders) - 0.5) * d


def speed_range(min_speed: float, design_speed: float, step: float) -> np.ndarray:
    """Speeds [m/s] from ``min_speed`` up to 1.2·``design_speed`` inclusive, every ``step`` [m/s].

    EN 1991-2 6.4.6.2(1): check a series of speeds up to 1.2 × the maximum line speed. If the step
    does not land on 1.2·design_speed exactly, that speed is added as the last one.
    """
    v0 = _positive("min_speed", min_speed, "m/s")
    v_max = SPEED_FACTOR * _positive("design_speed", design_speed, "m/s")
    dv = _positive("step", step, "m/s")
    if v0 > v_max:
        raise DefinitionError("min_speed", f"{v0:g} m/s is above 1.2 x design speed = {v_max:g} m/s",
                              f"0 < min_speed <= {v_max:g} m/s")
    n = int(math.floor((v_max - v0) / dv + 1e-9))
    speeds = v0 + dv * np.arange(n + 1)
    if v_max - speeds[-1] > 1e-9 * max(1.0, v_max):
        speeds = np.append(speeds, v_max)
    else:
        speeds[-1] = v_max
    return speeds
