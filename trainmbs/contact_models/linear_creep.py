"""Linear creep model: per wheelset a compiled lateral element with Kalker creep, gravitational
stiffness of the S1002/60E1 equivalent conicity and a flange stop, relative to the track line
(``trainmbs.lateral``); the wheels' normal contacts use the Hertz constant of the profile pair and
carry no lateral force."""
from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from ..histories import RawHistories
from ..lateral import add_wheelset_creep, creep_parameters_from_profiles
from ..vehicle_kinds import GRAVITY
from .base import ContactSetup, WheelRailModel, guide_wheelset_centres

if TYPE_CHECKING:
    from ..consist import Train
    from ..feature import Rows
    from ..rail_contacts import ContactInfo
    from ..vehicle_kinds import CarModel

#: wheels of a four-axle car sharing its weight (the static wheel load of the creep coefficients)
WHEELS_PER_CAR = 8


def creep_contact_setups(model: WheelRailModel, car: CarModel, train: Train, params) -> list[ContactSetup]:
    """Contacts of the lateral models: no lateral guidance, the Hertz constant of the S1002/60E1
    pair (local curvatures), the wheelset centre guided along the track instead."""
    out = []
    for cp in car.contacts:
        law = dataclasses.replace(cp.law, ky=0.0, cy=0.0, stiffness=params.hertz_G ** -1.5)
        out.append(ContactSetup(law, False, None, float(cp.y - model.rail_line(train, cp).y)))
    return out


def car_creep_parameters(car: CarModel):
    """Linear creep parameters of ``car``'s wheelsets at its static wheel load."""
    return creep_parameters_from_profiles(car.vehicle.total_mass * GRAVITY / WHEELS_PER_CAR)


class LinearCreep(WheelRailModel):
    """Kalker linear creep with Shen–Hedrick–Elkins saturation and a flange stop per wheelset."""

    name = "creep"
    wheelsets = True

    def __init__(self, model) -> None:
        super().__init__(model)
        self.elements: list[tuple[int, ContactInfo, ContactInfo]] = []   # creep connector, left, right contact
        self._keep: list = []
        self._sensors: list = []

    def setup(self, car: CarModel, train: Train) -> list[ContactSetup]:
        self._params = car_creep_parameters(car)          # the car's, used by add_car next
        return creep_contact_setups(self, car, train, self._params)

    def add_car(self, car: CarModel, train: Train, contacts: list[ContactInfo]) -> None:
        super().add_car(car, train, contacts)
        guide_wheelset_centres(self.model, car, train)
        p, geom = self._params, self.model.geometry(train.track)
        self.flange_clearance = p.flange_clearance
        for k, ws in enumerate(car.wheelsets()):
            conn, fn = add_wheelset_creep(self.model.mbs, ws.body, self.model.ground, geom.centre_y,
                                          geom.rail_z + car.vehicle.wheel_radius, p, train.profile, train.direction,
                                          self.model.laws.clock)
            self._keep.append(fn)
            self.elements.append((conn, contacts[2 * k], contacts[2 * k + 1]))

    def update(self, t: float, static: bool) -> None:
        if self.model.irregularity is None:
            return
        # the wheelset's track line follows the mean lateral rail position and rate
        for conn, left, right in self.elements:
            cl, cr = left.contact, right.contact
            ry, rate = 0.5 * (cl.ry + cr.ry), 0.5 * (cl.ry_rate + cr.ry_rate)
            self.model.mbs.SetObjectParameter(conn, "offset", [0.0, float(ry), 0.0, float(rate), 0.0, 0.0])

    def add_sensors(self, mbs: exu.MainSystem) -> None:
        def sensor(conn: int, kind: exu.OutputVariableType) -> int:
            return mbs.AddSensor(eii.SensorObject(objectNumber=conn, outputVariableType=kind, storeInternal=True))
        self._sensors = [(sensor(conn, exu.OutputVariableType.ForceLocal), sensor(conn, exu.OutputVariableType.DisplacementLocal))
                         for conn, _, _ in self.elements]

    def collect(self, raw: RawHistories, rows: Rows) -> None:
        if not self.elements:
            return
        index = {id(c): i for i, c in enumerate(self.model.contacts)}
        irregularity = self.model.irregularity
        lateral = []
        for (force, disp), (_, left, right) in zip(self._sensors, self.elements):
            # lateral force of the rails on the wheelset, shared equally by its two wheels
            fy = -rows(force)[:, 1]
            il, ir = index[id(left)], index[id(right)]
            raw.Y[:, il] = raw.Y[:, ir] = 0.5 * fy
            lat = rows(disp)[:, 1].copy()
            if irregularity is not None:        # relative to the actual (irregular) rails
                for c, i in ((left, il), (right, ir)):
                    lat -= 0.5 * irregularity(c.track.index, c.rail, raw.s[:, i])[2]
            lateral.append(lat)
        raw.extra["wheelset_lateral"] = np.stack(lateral, axis=1)
        raw.flange_clearance = self.flange_clearance
