"""The raw histories of a train run, self-describing: every array with the labels of what it
holds (contact points with their track and rail, cars, wheelsets), so the results
(:func:`trainmbs.metrics.analyse`) need only these and the bridge's modal basis."""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


@dataclass
class RawHistories:
    """Histories of one run at the output times ``t`` [s]: modal coordinates ``q`` and
    accelerations ``qdd`` (nt × n), contact normal forces ``Q`` [N] (nt × n_contacts, compression
    positive) and gaps [m] (positive = wheel above the rail), contact positions ``s`` along the
    track [m], car-body accelerations [m/s²] (nt × n_cars × 3), lateral wheel–rail forces ``Y``
    [N] (rail on the wheel towards +y positive: the guidance spring, half the wheelset's creep
    force, or the wheel's own contact force). ``status`` is "completed" or "stopped" with
    ``cause`` and ``stop_time`` [s].

    Labels: ``contacts`` (contact-point labels), ``tracks`` and ``rails`` (the track index and
    rail 0 left / 1 right of each contact), ``cars`` (car names, the columns of ``car_acc``);
    moving forces of moving-force cars: ``loads`` (labels), their positions ``load_s`` [m] (nt ×
    m), downward forces ``load_P`` [N], ``load_tracks`` and ``load_rails``;
    ``flange_clearance`` [m] of the wheel–rail model (None: no lateral wheel model). ``extra``
    holds model histories with their own time axis first (``wheelset_lateral`` [m], nt × n_ws,
    relative to the actual rails) and the ``derailment`` record; ``outputs`` the registered outputs'
    histories (``trainmbs.outputs``: name → OutputHistory)."""

    t: np.ndarray
    q: np.ndarray | None
    qdd: np.ndarray | None
    Q: np.ndarray
    gap: np.ndarray
    s: np.ndarray
    car_acc: np.ndarray
    Y: np.ndarray | None = None
    status: str = "completed"
    cause: str = ""
    stop_time: float = 0.0
    wall_seconds: float = 0.0
    steps: int = 0
    extra: dict = field(default_factory=dict)
    contacts: tuple[str, ...] = ()
    tracks: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    rails: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    cars: tuple[str, ...] = ()
    flange_clearance: float | None = None
    loads: tuple[str, ...] = ()
    load_s: np.ndarray | None = None
    load_P: np.ndarray = field(default_factory=lambda: np.zeros(0))
    load_tracks: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    load_rails: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    outputs: dict = field(default_factory=dict)

    def truncated(self, n: int) -> "RawHistories":
        """The first ``n`` output times."""
        cut = lambda a: None if a is None else a[:n]  # noqa: E731
        extra = {k: v[:n] if isinstance(v, np.ndarray) and v.ndim and len(v) == len(self.t) else v
                 for k, v in self.extra.items()}
        return replace(self, t=self.t[:n], q=cut(self.q), qdd=cut(self.qdd), Q=self.Q[:n], gap=self.gap[:n],
                       s=self.s[:n], car_acc=self.car_acc[:n], Y=cut(self.Y), load_s=cut(self.load_s),
                       extra=extra, outputs={k: v.truncated(n) for k, v in self.outputs.items()})
