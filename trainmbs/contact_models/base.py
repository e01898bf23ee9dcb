"""What a wheel–rail model provides to a run.

A wheel–rail model decides, for the contact points of the cars it applies to, the normal law and
the lateral restraint of each contact connector, adds its own per-wheelset elements (creep
elements, centre guidance, per-wheel profile laws), updates its explicit state every step, and
reports what only it knows: the wheel's lift above the rail, the lateral wheel–rail force, the
wheelsets' lateral position relative to the rails and the derailment check. Cars it does not apply
to (``wheelsets`` models on cars without wheelsets) are run with the guidance model.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..contact_law import ContactLaw
from ..feature import Derailment, Feature

if TYPE_CHECKING:
    from ..assembly import Model
    from ..consist import Train
    from ..rail_contacts import ContactInfo
    from ..vehicle_kinds import CarModel, ContactPoint

#: lift checks run every this many steps for models without their own explicit wheel state
LIFT_CHECK_EVERY = 10


@dataclass(frozen=True)
class ContactSetup:
    """How one contact connector is made: its normal ``law``, whether it has its own longitudinal
    guidance to s(t) (``guide``; else the model guides the wheelset centre), the per-wheel compiled
    law that replaces the normal law (``wheel_law``) and the marker's lateral rest position
    relative to its rail [m]."""

    law: ContactLaw
    guide: bool
    wheel_law: object | None
    lateral_rest: float


class WheelRailModel(Feature):
    """A wheel–rail model of one run (one instance per run, built by :func:`trainmbs.contact_models.model`)."""

    name: ClassVar[str] = ""
    #: applies only to cars running on wheelsets (else the guidance model takes the car)
    wheelsets: ClassVar[bool] = False

    def __init__(self, model: Model) -> None:
        self.model = model
        self.contacts: list[ContactInfo] = []      # the contacts this model owns, in model order
        self.flange_clearance: float | None = None  # m: where the flange touches (lateral models)

    def applies_to(self, car: CarModel) -> bool:
        """Whether this model runs ``car``."""
        from ..vehicle_kinds import kind_of
        return not self.wheelsets or kind_of(car.vehicle.kind).wheelsets

    def setup(self, car: CarModel, train: Train) -> list[ContactSetup]:
        """The connector set-up of each of ``car``'s contact points (in their order)."""
        return [ContactSetup(cp.law, True, None, float(cp.y - self.rail_line(train, cp).y)) for cp in car.contacts]

    def add_elements(self, builder, car: CarModel, train: Train) -> None:
        """Before the train element is made: the model's own linear elements of ``car`` (through
        the car builder ``builder``, ``trainmbs.car_builder.CarBuilder``)."""

    def creep_elements(self) -> list[tuple[int, tuple[float, float, float], np.ndarray]]:
        """The model's linear creep elements for the contact element: (wheelset body, track-line
        anchor [m], kernel parameter row) each (``trainmbs.creep_kernel``)."""
        return []

    def add_car(self, car: CarModel, train: Train, contacts: list[ContactInfo]) -> None:
        """After ``car``'s contacts exist (the contact element is made): the model's bookkeeping."""
        self.contacts.extend(contacts)

    def wheel_lift(self, c: ContactInfo, dy: np.ndarray, dz: np.ndarray) -> np.ndarray:
        """Gap [m] of contact ``c`` between wheel and rail (positive = lifted) from its connector's
        lateral and vertical displacement histories dy, dz [m]."""
        return dz

    def lateral_force(self, c: ContactInfo, dy: np.ndarray, force: np.ndarray | None) -> np.ndarray:
        """Lateral force of the rail on the wheel [N] (towards +y positive) from the connector's
        lateral displacement dy [m] or its force history (nt × 3) [N]."""
        return -c.contact.law.ky * dy

    def check(self, t: float, step: int) -> None:
        """A wheel lifted above the run's derailment limit [m] ends the run (every
        LIFT_CHECK_EVERY steps, from the contacts' vertical displacement at the step start)."""
        if step % LIFT_CHECK_EVERY or not self.contacts:
            return
        limit = self.model.derailment_lift
        if not hasattr(self, "_idx"):
            self._idx = np.array([c.contact.index for c in self.contacts], int)
        lifts = self.model.element.disp[self._idx, 2]
        k = int(np.argmax(lifts))
        if lifts[k] > limit:
            c, lift = self.contacts[k], float(lifts[k])
            raise Derailment(f"{c.point.label} lifted {1e3 * lift:.1f} mm at t = {t:.3f} s",
                             dict(time=float(t), contact=c.point.label, lift=lift))

    def static_positions(self) -> list:
        """State the static solution is repeated until it no longer changes (explicit contact
        geometry that follows the wheels; empty: one static solution suffices)."""
        return []

    def prepenetrate(self, q: np.ndarray) -> None:
        """Adjust the start coordinates ``q`` of the static solution (in place)."""

    def rail_line(self, train: Train, cp: ContactPoint):
        """The rail line under contact point ``cp`` of a car of ``train``."""
        return self.model.geometry(train.track).rails[cp.rail]


#: longitudinal guidance of a wheelset centre to s(t) for the lateral models: stiffness [N/m] and
#: damping [N·s/m] (stiff against the traction forces, the wheels themselves are free along the rail)
CENTRE_GUIDANCE_K, CENTRE_GUIDANCE_C = 1e8, 4e5


def guide_wheelset_centres(builder, car: CarModel) -> None:
    """Longitudinal guidance of every wheelset centre of ``car`` to its track coordinate s(t) (the
    lateral models free the wheels' own contacts along the rail): a spring–damper along x to the
    centre's reference position in the track frame, which moves with the train."""
    for ws in car.wheelsets():
        anchor = builder.frame_point(builder.layout.ref[ws.body])
        builder.spring(anchor, builder.marker(ws, (0.0, 0.0, 0.0)), (CENTRE_GUIDANCE_K, 0.0, 0.0),
                       (CENTRE_GUIDANCE_C, 0.0, 0.0))
