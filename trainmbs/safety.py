"""Running-safety indices from per-wheel contact forces: derailment quotient Y/Q, wheel unloading
ΔQ/Q, axle lateral force H vs Prud'homme, wheel lift and flange climb, car-body accelerations.

Conventions: Q [N] is the vertical wheel–rail force on a wheel (positive in compression), Y [N] the
lateral force in a track frame common to all wheels; Y/Q is kept signed and assessed on |Y/Q| (the
conservative reading of the per-wheel EN 14363 criterion).  H = Y_left + Y_right per axle.

Sliding means (EN 14363 "2 m sliding mean", UIC 518) are distance-weighted means over the trailing
window [s − L, s] evaluated at every sample (EN 14363 steps the window along the track; a
sample-by-sample window is at least as strict).  They are NaN until a full window has been travelled.
Limits and their sources live in ``trainmbs/data/criteria.toml`` ([safety]).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from bridges.base.errors import DefinitionError
from bridges.base.schema import check, from_mapping, load_toml, spec
from bridges.base.units import labelled_mapping


@dataclass(frozen=True)
class SafetyLimits:
    """Configurable running-safety limits (defaults and sources in ``data/criteria.toml``)."""

    derailment_quotient: float = spec(0.8, gt=0, doc="(Y/Q)_2m limit, EN 14363 / UIC 518")
    sliding_window: float = spec(2.0, unit="m", gt=0, doc="sliding-mean window, EN 14363")
    wheel_unloading: float = spec(0.6, gt=0, le=1, doc="ΔQ/Q limit, TB 10621")
    lateral_force_factor: float = spec(0.85, gt=0, doc="Prud'homme factor on 10 kN + P0/3")
    flange_angle: float = spec(70.0, unit="deg", gt=0, lt=90, doc="flange angle for Nadal")
    flange_friction: float = spec(0.36, ge=0, doc="wheel–rail friction for Nadal")
    flange_climb_duration: float = spec(0.05, unit="s", ge=0, doc="min. time above Nadal")
    lift_threshold: float = spec(0.0, unit="N", ge=0, doc="Q at or below which a wheel is lifted")
    carbody_vertical: float = spec(1.3, unit="m/s^2", gt=0, doc="peak car-body vertical acc.")
    carbody_lateral: float = spec(1.0, unit="m/s^2", gt=0, doc="peak car-body lateral acc.")

    def __post_init__(self) -> None:
        check(self)

    @property
    def nadal(self) -> float:
        """Nadal flange-climb limit for ``flange_angle`` and ``flange_friction``."""
        return nadal_limit(math.radians(self.flange_angle), self.flange_friction)


def _criteria_path() -> Path:
    return Path(str(resources.files("trainmbs") / "data" / "criteria.toml"))


@lru_cache(maxsize=1)
def _default_limits() -> SafetyLimits:
    return from_mapping(SafetyLimits, load_toml(_criteria_path()).get("safety", {}), "safety")


def load_safety_limits(path: str | Path | None = None) -> SafetyLimits:
    """Safety limits from the ``[safety]`` table of a criteria TOML (default: the packaged one)."""
    if path is None:
        return _default_limits()
    return from_mapping(SafetyLimits, load_toml(path).get("safety", {}), "safety")


# ----------------------------------------------------------------------------- formulas

def nadal_limit(flange_angle: Any, mu: Any) -> Any:
    """Nadal flange-climb limit Y/Q = (tan α − μ)/(1 + μ tan α) for flange angle α [rad] and
    friction μ [-] (Nadal 1908; EN 14363 background; data.md §4)."""
    t = np.tan(np.asarray(flange_angle, float))
    out = (t - np.asarray(mu, float)) / (1.0 + np.asarray(mu, float) * t)
    return float(out) if np.ndim(out) == 0 else out


def prudhomme_limit(P0: Any, factor: float = 0.85) -> Any:
    """Prud'homme axle lateral force limit H_lim = factor·(10 kN + P0/3) [N] for the static axle
    load P0 [N] (Prud'homme 1970; TB 10621; data.md §4)."""
    out = factor * (10.0e3 + np.asarray(P0, float) / 3.0)
    return float(out) if np.ndim(out) == 0 else out


def en14363_sum_y_limit(Q0: Any, alpha: float = 1.0) -> Any:
    """EN 14363 track-shift limit (ΣY)_2m,lim = α·(10 kN + 2Q0/3) [N] for the static wheel load
    Q0 [N]; α = 1.0 passenger/locomotive, 0.85 freight (data.md §4, [M])."""
    out = alpha * (10.0e3 + 2.0 * np.asarray(Q0, float) / 3.0)
    return float(out) if np.ndim(out) == 0 else out


def japan_yq_limit(duration: Any) -> Any:
    """Japanese Y/Q limit: 0.8 for durations ≥ 0.05 s, 0.04/t below (data.md §4, [M])."""
    t = np.asarray(duration, float)
    with np.errstate(divide="ignore"):
        out = np.where(t >= 0.05, 0.8, 0.04 / np.maximum(t, 1e-300))
    return float(out) if np.ndim(out) == 0 else out


def derailment_quotient(Y: Any, Q: Any, q_min: float = 0.0) -> np.ndarray:
    """Instantaneous Y/Q per wheel [-] (signed); NaN where Q ≤ q_min [N] (wheel unloaded)."""
    Y = np.asarray(Y, float)
    Q = np.asarray(Q, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(Q > q_min, Y / np.where(Q > q_min, Q, 1.0), np.nan)


def wheel_unloading(Q: Any, Q_static: Any) -> np.ndarray:
    """Wheel unloading ΔQ/Q = (Q_static − Q)/Q_static [-] per sample and wheel (EN 14363 /
    TB 10621); Q (nt, nw) or (nt,), Q_static (nw,) or scalar [N]."""
    Qs = np.asarray(Q_static, float)
    if np.any(Qs <= 0):
        raise DefinitionError("Q_static", "static wheel loads must be positive", "> 0 N")
    return (Qs - np.asarray(Q, float)) / Qs


def axle_lateral_force(Y_left: Any, Y_right: Any) -> np.ndarray:
    """Axle (track-shifting) lateral force H = Y_left + Y_right [N] (common lateral axis)."""
    return np.asarray(Y_left, float) + np.asarray(Y_right, float)


def travelled_distance(t: Any, speed: Any) -> np.ndarray:
    """Distance s(t) [m] from the speed [m/s] (scalar or per sample) by trapezoidal integration."""
    t = np.asarray(t, float)
    v = np.broadcast_to(np.asarray(speed, float), t.shape)
    return np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])


def sliding_mean_distance(values: Any, s: Any, window: float = 2.0) -> np.ndarray:
    """Distance-weighted trailing sliding mean of ``values`` over ``window`` [m] of travel
    (EN 14363 2 m sliding mean).  ``s`` [m] must be non-decreasing along axis 0 (shape (nt,) or the
    same as ``values``).  Linear variation between samples is assumed (trapezoidal rule);
    NaN before a full window and wherever a NaN value lies inside the window."""
    x = np.asarray(values, float)
    s = np.asarray(s, float)
    if window <= 0:
        raise DefinitionError("window", f"{window!r} is out of range", "> 0 m")
    if x.ndim == 0 or x.shape[0] < 2:
        raise DefinitionError("values", "need at least two samples")
    flat = x.reshape(x.shape[0], -1)
    ss = s.reshape(s.shape[0], -1) if s.ndim > 1 else np.repeat(s[:, None], flat.shape[1], axis=1)
    if ss.shape != flat.shape:
        raise DefinitionError("s", f"shape {s.shape} does not match values {x.shape}")
    if np.any(np.diff(ss, axis=0) < 0):
        raise DefinitionError("s", "positions must be non-decreasing in time")
    out = np.full(flat.shape, np.nan)
    for j in range(flat.shape[1]):
        sj, xj = ss[:, j], flat[:, j]
        bad = np.isnan(xj)
        xz = np.where(bad, 0.0, xj)
        I = np.concatenate([[0.0], np.cumsum(0.5 * (xz[1:] + xz[:-1]) * np.diff(sj))])
        nbad = np.concatenate([[0], np.cumsum(bad[1:] | bad[:-1])])  # segments touching a NaN
        start = sj - window
        ok = start >= sj[0]
        # integral up to start: locate segment, interpolate the value linearly inside it
        k = np.clip(np.searchsorted(sj, start, side="right") - 1, 0, len(sj) - 2)
        ds = sj[k + 1] - sj[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.where(ds > 0, (start - sj[k]) / np.where(ds > 0, ds, 1.0), 0.0)
        xs = xz[k] + w * (xz[k + 1] - xz[k])
        I_start = I[k] + 0.5 * (xz[k] + xs) * (start - sj[k])
        mean = (I - I_start) / window
        dirty = (nbad - nbad[k]) > 0
        out[:, j] = np.where(ok & ~dirty, mean, np.nan)
    return out.reshape(x.shape)


def find_intervals(mask: Any, t: Any) -> list[tuple[float, float]]:
    """Contiguous runs of True in ``mask`` as (t_start, t_end) [s]; t_end is the time of the last
    True sample plus one sample step (so a single sample lasts one step)."""
    m = np.asarray(mask, bool)
    t = np.asarray(t, float)
    if m.shape != t.shape:
        raise DefinitionError("mask", f"shape {m.shape} does not match t {t.shape}")
    if not m.any():
        return []
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    edges = np.diff(np.r_[0, m.astype(np.int8), 0])
    starts = np.nonzero(edges == 1)[0]
    ends = np.nonzero(edges == -1)[0]
    return [(float(t[a]), float(t[b - 1] + dt)) for a, b in zip(starts, ends)]


def wheel_lift_intervals(Q: Any, t: Any, threshold: float = 0.0) -> list[tuple[float, float]]:
    """Intervals [s] where one wheel's vertical force Q [N] is at or below ``threshold``."""
    return find_intervals(np.asarray(Q, float) <= threshold, t)


def flange_climb_intervals(yq: Any, t: Any, limit: float,
                           min_duration: float = 0.05) -> list[tuple[float, float]]:
    """Intervals [s] in which |Y/Q| of one wheel stays above ``limit`` (e.g. Nadal) for at least
    ``min_duration`` [s] — the flange-climb indicator.  NaN samples (wheel lifted, reported by
    :func:`wheel_lift_intervals`) do not count as above."""
    v = np.asarray(yq, float)
    with np.errstate(invalid="ignore"):
        above = np.abs(v) > limit
    return [(a, b) for a, b in find_intervals(above, t) if b - a >= min_duration - 1e-12]


# ----------------------------------------------------------------------------- assessment

def _num(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _nanmax_abs(x: np.ndarray) -> float:
    x = np.abs(np.asarray(x, float))
    return float(np.nanmax(x)) if np.any(np.isfinite(x)) else math.nan


def _verdict(value: float, limit: float) -> dict[str, Any]:
    ok = bool(value <= limit) if math.isfinite(value) else None
    return {"value": _num(value), "limit": _num(limit), "pass": ok}


def evaluate(t: Any, Y: Any, Q: Any, Q_static: Any, *, s: Any = None, speed: Any = None,
             labels: Sequence[str] | None = None,
             axles: Sequence[tuple[int, int]] | None = None, P0: Sequence[float] | None = None,
             carbody_vertical: Any = None, carbody_lateral: Any = None,
             limits: SafetyLimits | None = None) -> dict[str, Any]:
    """Running-safety assessment of one run as a JSON-ready dict (values, limits, pass/fail).

    t (nt,) [s]; Y, Q (nt, nw) [N] per wheel; Q_static (nw,) [N]; position ``s`` [m] (nt,) or
    (nt, nw), or ``speed`` [m/s] (scalar or (nt,)) to integrate it; ``axles`` index pairs
    (left, right) into the wheel columns with static axle loads ``P0`` [N] (default: sum of the two
    static wheel loads); optional car-body accelerations (nt,) or (nt, ncar) [m/s²].
    Criteria: (Y/Q)_2m and ΔQ/Q (EN 14363, TB 10621), H_2m vs Prud'homme, wheel lift, flange climb
    (|Y/Q| above Nadal for ≥ ``flange_climb_duration``), car-body peak accelerations.
    A verdict's ``pass`` is null when no value could be formed (e.g. run shorter than the window).
    Keys carry their unit (bridges.base.units): forces ``_N``, intervals ``_s``, accelerations ``_m_s2``.
    """
    lim = limits if limits is not None else _default_limits()
    t = np.asarray(t, float)
    Y = np.asarray(Y, float)
    Q = np.asarray(Q, float)
    if Y.ndim == 1:
        Y, Q = Y[:, None], Q[:, None]
    if Y.shape != Q.shape or Y.shape[0] != t.shape[0]:
        raise DefinitionError("Y, Q", f"shapes {Y.shape}, {Q.shape} do not match t {t.shape}")
    nw = Y.shape[1]
    Qs = np.broadcast_to(np.asarray(Q_static, float), (nw,))
    if s is None:
        if speed is None:
            raise DefinitionError("s", "give the position s(t) or the speed", "s or speed")
        s = travelled_distance(t, speed)
    s = np.asarray(s, float)
    labels = list(labels) if labels is not None else [f"w{i}" for i in range(nw)]
    if len(labels) != nw:
        raise DefinitionError("labels", f"{len(labels)} labels for {nw} wheels")

    yq = derailment_quotient(Y, Q, lim.lift_threshold)
    yq2 = sliding_mean_distance(yq, s, lim.sliding_window)
    dq = wheel_unloading(Q, Qs)
    nadal = lim.nadal
    wheels = []
    for i, lab in enumerate(labels):
        lifts = wheel_lift_intervals(Q[:, i], t, lim.lift_threshold)
        climbs = flange_climb_intervals(yq[:, i], t, nadal, lim.flange_climb_duration)
        wheels.append({"label": lab, "yq_max": _num(_nanmax_abs(yq[:, i])),
                       "yq_2m_max": _num(_nanmax_abs(yq2[:, i])),
                       "dq_q_max": _num(np.nanmax(dq[:, i])),
                       "lift_s": [[a, b] for a, b in lifts], "flange_climb_s": [[a, b] for a, b in climbs]})
    out: dict[str, Any] = {"limits": labelled_mapping(lim), "nadal_limit": nadal, "wheels": wheels}
    out["derailment_quotient_2m"] = _verdict(_nanmax_abs(yq2), lim.derailment_quotient)
    out["wheel_unloading"] = _verdict(float(np.nanmax(dq)), lim.wheel_unloading)
    n_lift = sum(len(w["lift_s"]) for w in wheels)
    n_climb = sum(len(w["flange_climb_s"]) for w in wheels)
    out["wheel_lift"] = {"events": n_lift, "pass": n_lift == 0}
    out["flange_climb"] = {"events": n_climb, "limit": nadal, "pass": n_climb == 0}

    if axles:
        ax_out, worst = [], -math.inf
        s_cols = s if s.ndim == 1 else None
        for k, (il, ir) in enumerate(axles):
            p0 = float(P0[k]) if P0 is not None else float(Qs[il] + Qs[ir])
            H = axle_lateral_force(Y[:, il], Y[:, ir])
            sa = s_cols if s_cols is not None else 0.5 * (s[:, il] + s[:, ir])
            H2 = sliding_mean_distance(H, sa, lim.sliding_window)
            hlim = prudhomme_limit(p0, lim.lateral_force_factor)
            h2 = _nanmax_abs(H2)
            ax_out.append({"wheels": [labels[il], labels[ir]], "P0_N": p0, "H_max_N": _num(_nanmax_abs(H)),
                           "H_2m_max_N": _num(h2), "H_limit_N": hlim, "ratio": _num(h2 / hlim)})
            if math.isfinite(h2):
                worst = max(worst, h2 / hlim)
        out["axles"] = ax_out
        out["lateral_force_2m"] = _verdict(worst if math.isfinite(worst) else math.nan, 1.0)
        out["lateral_force_2m"]["note"] = "value is max H_2m / H_lim (Prud'homme)"

    checks = ["derailment_quotient_2m", "wheel_unloading", "wheel_lift", "flange_climb"]
    if axles:
        checks.append("lateral_force_2m")
    for key, acc, limit in (("carbody_vertical_m_s2", carbody_vertical, lim.carbody_vertical),
                            ("carbody_lateral_m_s2", carbody_lateral, lim.carbody_lateral)):
        if acc is not None:
            out[key] = _verdict(_nanmax_abs(np.asarray(acc, float)), limit)
            checks.append(key)
    verdicts = [out[c]["pass"] for c in checks]
    out["passed"] = None if any(v is None for v in verdicts) else all(verdicts)
    return out
