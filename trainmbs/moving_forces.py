"""Moving forces of moving-force cars in a train run: each force point of a car travels along its
rail and loads the deck with the element's own interpolation while it is on the bridge
(:class:`bridges.moving_contact.MovingRailForce`, the moving-load solver's forces; Yang–Yau–Wu §2.2)."""
from __future__ import annotations

from dataclasses import dataclass

import exudyn as exu
import numpy as np

from bridges.ffrf import BridgeBody
from bridges.moving_contact import MovingRailForce, place_forces

from .consist import Train
from .feature import Feature, Rows
from .histories import RawHistories
from .rail_contacts import travel
from .track_geometry import TrackGeometry
from .track_support import TrackSupport
from .vehicle_kinds import CarModel, ForcePoint


@dataclass
class LoadInfo:
    """A moving force: its force point, train and car index, position s at t = 0 [m], track
    geometry and (on a bridge rail line) its Exudyn force."""

    force: ForcePoint
    train: int
    car: int
    s0: float
    track: TrackGeometry
    load: MovingRailForce | None = None


class MovingForces(Feature):
    """All moving forces of a run, grouped by bridge rail line."""

    def __init__(self, mbs: exu.MainSystem, trains: list[Train], support: TrackSupport,
                 bridge: BridgeBody | None) -> None:
        self.mbs, self.trains, self.support, self.bridge = mbs, trains, support, bridge
        self.loads: list[LoadInfo] = []
        self._lines: dict[tuple[int, int], list[int]] = {}
        self._placed: list | None = None

    def add_car(self, car: CarModel, geometry: TrackGeometry, train: int, index: int) -> None:
        """The force points of ``car`` (on ``geometry``'s rails)."""
        for fp in car.forces:
            line = geometry.rails[fp.rail]
            ld = LoadInfo(fp, train, index, float(car.centre + fp.offset), geometry)
            if self.support.carries(line):
                ld.load = MovingRailForce(self.mbs, self.bridge, line)
                self._lines.setdefault((geometry.index, fp.rail), []).append(len(self.loads))
                self._placed = None
            self.loads.append(ld)

    def positions_array(self, t: np.ndarray) -> np.ndarray:
        """Position histories along the tracks [m] of every force at times t [s] (nt × m)."""
        if not self.loads:
            return np.zeros((len(t), 0))
        tr = travel(self.trains, t)
        return np.stack([ld.s0 + tr[ld.train] for ld in self.loads], axis=1)

    def update(self, t: float, static: bool) -> None:
        if not self._lines:
            return
        if self._placed is None:       # per rail line, fixed once built: forces, s0 [m], train index, fz [N]
            self._placed = [([self.loads[i].load for i in idx], np.array([self.loads[i].s0 for i in idx]),
                             np.array([self.loads[i].train for i in idx], int),
                             np.array([-self.loads[i].force.load for i in idx])) for idx in self._lines.values()]
        tr = travel(self.trains, t)[:, 0]
        for forces, s0, train, fz in self._placed:
            place_forces(forces, s0 + tr[train], fz)

    def collect(self, raw: RawHistories, rows: Rows) -> None:
        raw.loads = tuple(ld.force.label for ld in self.loads)
        raw.load_s = self.positions_array(raw.t)
        raw.load_P = np.array([ld.force.load for ld in self.loads])
        raw.load_tracks = np.array([ld.track.index for ld in self.loads], int)
        raw.load_rails = np.array([ld.force.rail for ld in self.loads], int)
