"""Rigid bar (Yang–Yau–Wu ch. 7): the car body bounces and pitches on two spring–dashpot units
at ±``bogie_centre_distance``/2, standing on the rails or on unsprung wheel masses."""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..contact_law import ContactLaw
from .base import GRAVITY, BodyInfo, CarModel, ContactPoint, Placement, Role, VehicleKind
from .sprung_mass import UNIT_HEIGHT, UNIT_TIE_C, UNIT_TIE_K

if TYPE_CHECKING:
    from ..car_builder import CarBuilder
    from ..vehicle_types import VehicleType


class RigidBar(VehicleKind):
    """``car_body`` (mass and pitch inertia) on two units ``secondary`` with optional
    ``unsprung_mass`` [kg] per unit."""

    name = "rigid_bar"
    planar = True          # the bar is restrained to the plane; its wheels are tied to it laterally

    def axle_offsets(self, v: VehicleType) -> tuple[float, ...]:
        lc = v.bogie_centre_distance / 2
        return (lc, -lc)

    def total_mass(self, v: VehicleType) -> float:
        return v.car_body.mass + 2 * v.unsprung_mass

    def build(self, b: CarBuilder, car: CarModel, p: Placement) -> None:
        v = car.vehicle
        s, lc, half = v.secondary, v.bogie_centre_distance / 2, v.contact_half_spacing
        h = UNIT_HEIGHT + (v.wheel_radius if v.unsprung_mass > 0 else 0.0)
        bar = b.rigid(car, "body", Role.CAR_BODY, v.car_body, (p.x, p.y, p.z + h), p.velocity, (0, 0, 0))
        b.planar(bar)
        car.car_body = bar
        for axle, off in enumerate((lc, -lc)):
            x = p.d * off
            if v.unsprung_mass > 0:
                wheel = b.point_mass(car, f"wheel{axle}", Role.WHEEL, v.unsprung_mass,
                                     (p.x + x, p.y, p.z + v.wheel_radius), p.velocity, (0.9, 1.5, 0.9))
                b.spring(b.marker(wheel, (0, 0, 0)), b.marker(bar, (x, 0, -UNIT_HEIGHT)),
                         (UNIT_TIE_K, UNIT_TIE_K, s.kz), (UNIT_TIE_C, UNIT_TIE_C, s.cz))
                law = b.wheel_law(v, p.tread)
                m = b.marker(wheel, (0, 0, 0))
                for rail in (0, 1):
                    car.contacts.append(ContactPoint(m, x, rail, law, axle, f"{car.name}.ax{axle}.{'LR'[rail]}", p.y))
            else:
                law = ContactLaw("linear", s.kz / 2, s.cz / 2, UNIT_HEIGHT)
                for rail, y in ((0, half), (1, -half)):
                    m = b.marker(bar, (x, y, 0.0))
                    car.contacts.append(ContactPoint(m, x, rail, law, axle, f"{car.name}.ax{axle}.{'LR'[rail]}",
                                                     p.y + y))

    def static_settlement(self, v: VehicleType, body: BodyInfo, contact: float) -> float:
        if v.unsprung_mass > 0 and body.role is not Role.WHEEL:
            return contact + v.car_body.mass * GRAVITY / 2 / v.secondary.kz
        return contact
