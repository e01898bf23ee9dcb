"""Track irregularities of a run: one seeded two-rail profile per track, covering every position
any wheel reaches (approaches and bridge alike), as the contact hook r(s), r′(s).

Positions are track coordinates s [m] (``trainmbs.track_geometry``; x on today's straight tracks). The
irregular section of a track starts at the front axle of the trains running towards +s and ends at
the front axle of those running towards −s, with the scenario's cosine ramp at each end, so every
train starts (from static equilibrium) on ideal track and runs into the irregularity gradually.
Track i uses the scenario's seed + 1000·i, so parallel tracks are independent realisations.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from irregularities import TrackIrregularity, build
from irregularities.config import IrregularityConfig

from .consist import Train

#: margin added before the first and after the last wheel position [m]
MARGIN = 5.0


def covered_range(trains: list[Train], end_time: float) -> tuple[float, float]:
    """[s_min, s_max] [m] of the track coordinate swept by every axle of every train during [0, end_time] s."""
    lo, hi = np.inf, -np.inf
    for tr in trains:
        a = tr.axle_positions()
        travel = tr.direction * float(tr.profile.distance(end_time))
        lo = min(lo, a.min(), a.min() + travel)
        hi = max(hi, a.max(), a.max() + travel)
    return lo - MARGIN, hi + MARGIN


def irregular_section(trains: list[Train], track: int, end_time: float) -> tuple[float, float, bool, bool]:
    """[s_a, s_b] [m] of the irregular section of ``track`` and whether it is ramped in at s_a (a
    train starts there towards +s) and ramped out at s_b (a train starts there towards −s)."""
    lo, hi = covered_range(trains, end_time)
    fwd = [tr.axle_positions().max() for tr in trains if tr.track == track and tr.direction > 0]
    back = [tr.axle_positions().min() for tr in trains if tr.track == track and tr.direction < 0]
    return (max(fwd) if fwd else lo), (min(back) if back else hi), bool(fwd), bool(back)


def _ramp_out(prof: TrackIrregularity, ramp: float) -> TrackIrregularity:
    """Mirror of TrackIrregularity.with_ramp: taper the last ``ramp`` metres to zero."""
    if ramp <= 0:
        return prof
    t = np.clip((prof.x[-1] - prof.x) / ramp, 0.0, 1.0)
    w = 0.5 * (1.0 - np.cos(np.pi * t))
    dw = np.where(t < 1.0, -0.5 * np.pi / ramp * np.sin(np.pi * t), 0.0)
    slopes = None if prof.slopes is None else prof.slopes * w + prof.rails * dw
    return TrackIrregularity(prof.x, prof.rails * w, slopes, prof.defects, prof.source)


def track_profiles(config: IrregularityConfig, trains: list[Train], end_time: float,
                   base: Path | None = None) -> dict[int, TrackIrregularity]:
    """The irregularity of each track used by ``trains`` (empty for kind "none" without defects)."""
    if config.kind == "none" and not config.defects:
        return {}
    out = {}
    for track in sorted({tr.track for tr in trains}):
        x_a, x_b, ramp_in, ramp_out = irregular_section(trains, track, end_time)
        cfg = dataclasses.replace(config, seed=config.seed + 1000 * track, ramp=config.ramp if ramp_in else 0.0)
        prof = build(cfg, max(x_b - x_a, 2 * config.dx), x_a, base)
        out[track] = _ramp_out(prof, config.ramp) if ramp_out else prof
    return out


class IrregularityHook:
    """The model's rail-irregularity hook: vertical rail elevation r [m] and slope r′ [-], lateral
    position ry [m] and its slope ry′ [-] at positions s [m] of rail 0 (left) or 1 (right)."""

    def __init__(self, profiles: dict[int, TrackIrregularity]) -> None:
        self.profiles = profiles

    def __call__(self, track: int, rail: int, s: np.ndarray) -> tuple[np.ndarray, ...]:
        prof = self.profiles.get(track)
        if prof is None:
            z = np.zeros(len(s))
            return z, z, z, z
        values, slopes = prof.at(s)
        return values[rail], slopes[rail], values[2 + rail], slopes[2 + rail]
