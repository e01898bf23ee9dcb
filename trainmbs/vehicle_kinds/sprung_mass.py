"""Sprung mass (Biggs; Yang–Yau–Wu §3.2): the car body on one spring–dashpot unit, standing on the
rail or on an unsprung wheel mass with a Hertz contact."""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..contact_law import ContactLaw
from .base import GRAVITY, BodyInfo, CarModel, ContactPoint, Placement, Role, VehicleKind

if TYPE_CHECKING:
    from ..car_builder import CarBuilder
    from ..vehicle_types import VehicleType

#: free height of spring units standing on the rail (sprung mass, rigid bar) [m]
UNIT_HEIGHT = 1.0
#: lateral/longitudinal stiffness [N/m] and damping [N·s/m] that tie a wheel mass under its unit
#: (stiff: the unit is vertical only)
UNIT_TIE_K, UNIT_TIE_C = 1e7, 1e4


class SprungMass(VehicleKind):
    """``car_body.mass`` [kg] on ``secondary.kz``/``cz`` with optional ``unsprung_mass`` [kg]."""

    name = "sprung_mass"

    def axle_offsets(self, v: VehicleType) -> tuple[float, ...]:
        return (0.0,)

    def total_mass(self, v: VehicleType) -> float:
        return v.car_body.mass + v.unsprung_mass

    def build(self, b: CarBuilder, car: CarModel, p: Placement) -> None:
        v = car.vehicle
        s = v.secondary
        if v.unsprung_mass > 0:
            wheel = b.point_mass(car, "wheel", Role.WHEEL, v.unsprung_mass, (p.x, p.y, p.z + v.wheel_radius),
                                 p.velocity, (0.9, 1.5, 0.9))
            mass = b.point_mass(car, "mass", Role.CAR_BODY, v.car_body.mass,
                                (p.x, p.y, p.z + v.wheel_radius + UNIT_HEIGHT), p.velocity, (2.0, 2.0, 1.0))
            b.spring(b.marker(wheel, (0, 0, 0)), b.marker(mass, (0, 0, 0)), (UNIT_TIE_K, UNIT_TIE_K, s.kz),
                     (UNIT_TIE_C, UNIT_TIE_C, s.cz))
            law = b.wheel_law(v, p.tread)
            m = b.marker(wheel, (0, 0, 0))
        else:
            mass = b.point_mass(car, "mass", Role.CAR_BODY, v.car_body.mass, (p.x, p.y, p.z + UNIT_HEIGHT),
                                p.velocity, (2.0, 2.0, 1.0))
            law = ContactLaw("linear", s.kz / 2, s.cz / 2, UNIT_HEIGHT)
            m = b.marker(mass, (0, 0, 0))
        car.car_body = mass
        for rail in (0, 1):
            car.contacts.append(ContactPoint(m, 0.0, rail, law, 0, f"{car.name}.ax0.{'LR'[rail]}", p.y))

    def static_settlement(self, v: VehicleType, body: BodyInfo, contact: float) -> float:
        if v.unsprung_mass > 0 and body.role is not Role.WHEEL:
            return contact + v.car_body.mass * GRAVITY / v.secondary.kz
        return contact
