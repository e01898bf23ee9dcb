"""The full wheel–rail contact: S1002 wheels on 60E1 rails at 1:40, per wheel in its own contact
plane on the moving rail point of the deck or the approach — multi-point Hertz normal forces, Kalker
creep with spin and Shen–Hedrick–Elkins saturation, flange contact and climb
(``trainmbs.wheel_contact``; the compiled laws and their per-step explicit state)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..feature import Derailment
from ..histories import RawHistories
from .base import ContactSetup, WheelRailModel, guide_wheelset_centres
from .linear_creep import car_creep_parameters, creep_contact_setups

if TYPE_CHECKING:
    from ..consist import Train
    from ..feature import Rows
    from ..rail_contacts import ContactInfo
    from ..vehicle_kinds import CarModel


class ProfileContact(WheelRailModel):
    """Every wheel of every wheelset with its own profile contact law."""

    name = "profile"
    wheelsets = True
    stores_forces = True

    def __init__(self, model) -> None:
        super().__init__(model)
        from ..wheel_contact import ProfileContacts
        from ..wheel_rail.wheel_table import wheel_table
        self.profile = ProfileContacts(wheel_table())
        self.flange_clearance = self.profile.table.y_flange
        self.pairs: list[tuple[ContactInfo, ContactInfo]] = []    # (left, right) contact per wheelset

    def setup(self, car: CarModel, train: Train) -> list[ContactSetup]:
        setups = creep_contact_setups(self, car, train, car_creep_parameters(car))
        laws = []
        for k, ws in enumerate(car.wheelsets()):
            markers = (car.contacts[2 * k].marker, car.contacts[2 * k + 1].marker)
            laws.extend(self.profile.add_wheelset(self.model.mbs, ws.node, markers, train.profile, train.direction,
                                                  self.model.laws.clock))
        # the profile contact takes the wheel's actual position relative to its rail
        return [ContactSetup(s.law, False, law, 0.0) for s, law in zip(setups, laws)]

    def add_car(self, car: CarModel, train: Train, contacts: list[ContactInfo]) -> None:
        super().add_car(car, train, contacts)
        for c in contacts:
            self.profile.attach(c.contact.wheel_law, c.contact)
        self.pairs.extend((contacts[2 * k], contacts[2 * k + 1]) for k in range(len(contacts) // 2))
        guide_wheelset_centres(self.model, car, train)

    def update(self, t: float, static: bool) -> None:
        mbs = self.model.mbs
        if mbs.systemIsConsistent:            # also between static solutions
            self.profile.update(mbs, t)

    def wheel_lift(self, c: ContactInfo, dy: np.ndarray, dz: np.ndarray) -> np.ndarray:
        """dz − h(u): the wheel centre's height above its rigid-contact position."""
        law = c.contact.wheel_law
        return dz - law.table.height_at(law.sigma * np.asarray(dy))[0]

    def lateral_force(self, c: ContactInfo, dy: np.ndarray, force: np.ndarray | None) -> np.ndarray:
        return -force[:, 1]

    def collect(self, raw: RawHistories, rows: Rows) -> None:
        if not self.pairs:
            return
        # the wheels' lateral positions relative to their (irregular, moving) rails
        index = {id(c): i for i, c in enumerate(self.model.contacts)}
        dy = self.model.rail_contacts.dy
        raw.extra["wheelset_lateral"] = np.stack([0.5 * (dy[:, index[id(lf)]] + dy[:, index[id(rt)]])
                                                 for lf, rt in self.pairs], axis=1)
        raw.flange_clearance = self.flange_clearance

    def check(self, t: float, step: int) -> None:
        """Every wheel's position relative to its rail from the last update: flange tip past the
        rail crown, or lifted above the derailment limit."""
        prof = self.profile
        if not len(prof.gap):
            return
        k = prof.derailed()
        i = int(np.argmax(prof.gap)) if k is None else k
        if k is not None or prof.gap[i] > self.model.derailment_lift:
            rc = prof.wheels[i][2]
            label = next(c.point.label for c in self.contacts if c.contact is rc)
            how = (f"climbed over the rail (flange tip past the rail crown, lateral {1e3 * prof.y[i]:.1f} mm)"
                   if k is not None else f"lifted {1e3 * prof.gap[i]:.1f} mm")
            raise Derailment(f"{label} {how} at t = {t:.3f} s",
                             dict(time=float(t), contact=label, lift=float(prof.gap[i]), lateral=float(prof.y[i])))

    def static_positions(self) -> list:
        """Place the wheels at their current positions: their table segments and the contact points
        the law evaluates (the static solver calls no PreStep)."""
        self.profile.update(self.model.mbs, 0.0)
        return self.profile.segments.tolist() + self.profile.active.ravel().tolist()

    def prepenetrate(self, q: np.ndarray) -> None:
        """Each wheelset starts over its rails (mean lateral rail irregularity)."""
        mbs = self.model.mbs
        for ws, (left, right) in zip(self.profile.wheelsets, self.pairs):
            q[mbs.GetNodeODE2Index(ws["node"]) + 1] += 0.5 * (left.contact.ry + right.contact.ry)
