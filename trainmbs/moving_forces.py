"""Moving forces of moving-force cars in a train run: each force point of a car travels along its
rail and loads the deck through a moving deck point while it is on the bridge (Yang–Yau–Wu §2.2)."""
from __future__ import annotations

from dataclasses import dataclass

import exudyn as exu
import exudyn.itemInterface as eii

from bridges.ffrf import BridgeBody
from bridges.moving_contact import MovingRailPoint

from .consist import Train
from .feature import Feature
from .rail_contacts import travel
from .track_geometry import TrackGeometry
from .track_support import RigidSupport
from .vehicle_kinds import CarModel, ForcePoint


@dataclass
class LoadInfo:
    """A moving force: deck point (None off the bridge lines), Exudyn load, force point, train and
    car index, position s at t = 0 [m] and whether it is on the bridge now."""

    point: MovingRailPoint | None
    load: int | None
    force: ForcePoint
    train: int
    car: int
    s0: float
    on: bool = False


class MovingForces(Feature):
    """All moving forces of a run."""

    def __init__(self, mbs: exu.MainSystem, trains: list[Train], support: RigidSupport,
                 bridge: BridgeBody | None) -> None:
        self.mbs, self.trains, self.support, self.bridge = mbs, trains, support, bridge
        self.loads: list[LoadInfo] = []

    def add_car(self, car: CarModel, geometry: TrackGeometry, train: int, index: int) -> None:
        """The force points of ``car`` (on ``geometry``'s rails)."""
        for fp in car.forces:
            s0 = float(car.centre + fp.offset)
            line = geometry.rails[fp.rail]
            if self.support.carries(line):
                pt = MovingRailPoint(self.mbs, self.bridge, line, s0)
                load = self.mbs.AddLoad(eii.LoadForceVector(markerNumber=pt.bridge_marker, loadVector=[0.0, 0.0, 0.0]))
                self.loads.append(LoadInfo(pt, load, fp, train, index, s0))
            else:
                self.loads.append(LoadInfo(None, None, fp, train, index, s0))

    def update(self, t: float, static: bool) -> None:
        if not self.loads:
            return
        tr = travel(self.trains, t)[:, 0]
        for ld in self.loads:
            if ld.point is None:
                continue
            s = ld.s0 + tr[ld.train]
            line = ld.point.line
            on = line.start <= s <= line.end
            if on:
                ld.point.update(s)
            if on != ld.on:
                self.mbs.SetLoadParameter(ld.load, "loadVector", [0.0, 0.0, -ld.force.load if on else 0.0])
                ld.on = on
