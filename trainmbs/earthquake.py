"""The ``[earthquake]`` scenario section: which ground motion, how strong, and when it starts
(Yang–Yau–Wu ch. 11: a train standing on, or running over, a bridge shaken by an earthquake).

The quake starts at ``start_time`` [s] or when the head of the first train reaches
``trigger_position`` [m]; the record is scaled to ``pga`` [m/s²] (largest horizontal component, or
the vertical one for vertical-only input) and applied uniformly to the bridge supports and the
approach track. The record is tapered and baseline corrected first
(:meth:`bridges.ground_motion.GroundMotion.processed`), so the ground is at rest before the quake
and stands still, without a jolt, after it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from bridges.base.errors import DefinitionError
from bridges.ground_motion import GroundMotion, from_at2, from_csv, from_fema_p695, synthetic
from bridges.base.schema import check, spec
from bridges.ground_drive import GroundDrive

from .consist import Train


@dataclass(frozen=True)
class EarthquakeConfig:
    """``kind`` "none", "synthetic" (Clough–Penzien, seeded; ``duration`` [s], soil ``omega_g``
    [rad/s], ``zeta_g``, envelope ``t1``, ``t2`` [s], ``c`` [1/s], component weights
    ``components`` x, y, z), "at2" (PEER files ``x``/``y``/``z``), "csv" (``file`` with t,ax,ay,az)
    or "fema" (``record`` name or number of the FEMA P695 ``record_set``, optional package);
    ``window`` (start, length) [s] of the record to use; ``pga`` [m/s²] (0 = as recorded);
    ``start_time`` [s] or ``trigger_position`` [m] (NaN = unused); ``wave_speed`` [m/s] > 0: wave
    passage — each bearing line gets the record delayed by x/c; ``support_files``: one CSV record
    (t,ax,ay,az) per bearing line instead (both need a Craig–Bampton bridge basis)."""

    kind: Literal["none", "synthetic", "at2", "csv", "fema"] = "none"
    pga: float = spec(0.0, unit="m/s²", ge=0, le=30)
    start_time: float = spec(0.0, unit="s", ge=0, le=600)          # within the longest run
    trigger_position: float = spec(math.nan, unit="m", ge=-1e5, le=1e5, nan_ok=True)   # as start_position
    duration: float = spec(20.0, unit="s", gt=0, le=300)
    seed: int = spec(0, ge=0, le=2**63 - 1)
    omega_g: float = spec(15.6, unit="rad/s", gt=0, le=300)       # soft soil ≈ 5, rock ≈ 30 rad/s
    zeta_g: float = spec(0.6, gt=0, lt=2)
    t1: float = spec(2.0, unit="s", gt=0, le=300)                  # envelope times within the duration
    t2: float = spec(10.0, unit="s", gt=0, le=300)
    c: float = spec(0.3, unit="1/s", ge=0, le=100)                 # decay; 100/s ends the motion at t2
    components: tuple[float, float, float] = spec((0.0, 1.0, 0.5), ge=0, le=1000)   # relative weights
    x: str | None = None
    y: str | None = None
    z: str | None = None
    file: str | None = None
    record: str | None = None
    record_set: str = "farfield"
    window: tuple[float, float] | None = spec(None, unit="s", ge=0, le=1000)   # as the longest record
    wave_speed: float = spec(0.0, unit="m/s", ge=0, le=1e5)        # apparent speeds ≤ ~10 km/s
    support_files: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check(self)
        if self.kind == "at2" and not (self.x or self.y or self.z):
            raise DefinitionError("x", "an AT2 earthquake needs at least one component file", "x, y or z = \"file.AT2\"")
        if self.kind == "csv" and not self.file:
            raise DefinitionError("file", "required for kind 'csv'", "a CSV with t,ax,ay,az")
        if self.kind == "fema" and not self.record:
            raise DefinitionError("record", "required for kind 'fema'", "an earthquake/station name or a record number")
        if self.kind == "synthetic" and not self.pga > 0:
            raise DefinitionError("pga", "a synthetic motion needs its PGA", "> 0 m/s²")
        if self.kind == "synthetic" and not any(w > 0 for w in self.components):
            raise DefinitionError("components", "a synthetic motion needs a component", "a weight > 0")
        if self.t2 < self.t1:
            raise DefinitionError("t2", f"{self.t2:g} s is before t1", f">= t1 = {self.t1:g} s")

    def motion(self, dt: float, base: Path | None = None) -> GroundMotion | None:
        """The processed ground motion on the solver grid ``dt`` [s] (None for kind "none")."""
        if self.kind == "none":
            return None
        if self.kind == "synthetic":
            gm = synthetic(self.duration, dt, self.pga, self.seed, wg=self.omega_g, zg=self.zeta_g,
                           t1=self.t1, t2=self.t2, c=self.c, components=self.components)
        elif self.kind == "at2":
            gm = from_at2(*(_resolve(p, base) if p else None for p in (self.x, self.y, self.z)))
        elif self.kind == "csv":
            gm = from_csv(_resolve(self.file, base))
        else:
            rec = int(self.record) if self.record.isdigit() else self.record
            gm = from_fema_p695(rec, self.record_set)
        if self.window is not None:
            try:
                gm = gm.window(*self.window)
            except DefinitionError as exc:
                raise DefinitionError("earthquake.window", exc.detail, exc.allowed) from None
        return self._on_grid(gm, dt, scale=self.kind != "synthetic")

    def _on_grid(self, gm: GroundMotion, dt: float, scale: bool = True) -> GroundMotion:
        """A record on the solver grid ``dt`` [s], processed to start and end at rest (taper and
        baseline, :meth:`GroundMotion.processed`) and then scaled to ``pga`` (when given and
        ``scale``), so the drive applies exactly the requested PGA."""
        gm = gm.resampled(dt) if abs(gm.dt - dt) > 1e-12 else gm
        gm = gm.processed()
        return gm.scaled(self.pga) if self.pga > 0 and scale else gm

    def start(self, trains: list[Train]) -> float:
        """Quake start time [s]: ``start_time``, or when the first train's head reaches the trigger."""
        if math.isnan(self.trigger_position):
            return self.start_time
        tr = trains[0]
        head = float(tr.axle_positions().max() if tr.direction > 0 else tr.axle_positions().min())
        need = (self.trigger_position - head) * tr.direction
        if need <= 0:
            return 0.0
        ts = np.linspace(0.0, 600.0, 600001)
        hit = np.nonzero(tr.profile.distance(ts) >= need)[0]
        if len(hit) == 0:
            raise DefinitionError("trigger_position", f"the train never reaches {self.trigger_position:g} m",
                                  "a position on the train's path")
        return float(ts[hit[0]])

    def drive(self, trains: list[Train], dt: float, base: Path | None = None) -> GroundDrive | None:
        """The ground drive of the run (None without an earthquake)."""
        gm = self.motion(dt, base)
        return None if gm is None else GroundDrive(gm, self.start(trains))

    def support_drives(self, drive: GroundDrive | None, support_x: list[float], dt: float = 1e-3,
                       base: Path | None = None) -> list[GroundDrive] | None:
        """Multi-support input: one drive per bearing line at x [m] — its own record
        (``support_files``) or the record delayed by (x − x_0)/c (wave passage)."""
        if self.support_files:
            if len(self.support_files) != len(support_x):
                raise DefinitionError("earthquake.support_files", f"{len(self.support_files)} records",
                                      f"one per bearing line: {len(support_x)}")
            start = drive.t_start if drive is not None else self.start_time
            return [GroundDrive(self._on_grid(from_csv(_resolve(f, base)), dt), start) for f in self.support_files]
        if drive is None or not self.wave_speed > 0:
            return None
        x0 = min(support_x)
        return [drive.delayed((x - x0) / self.wave_speed) for x in support_x]


def _resolve(p: str, base: Path | None) -> Path:
    """A record path as given, or relative to the scenario file's folder ``base``."""
    q = Path(p)
    return q if q.is_absolute() or base is None else base / q
