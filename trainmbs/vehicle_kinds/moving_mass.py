"""Moving mass (Yang–Yau–Wu §2.2, §3): the car's mass rides on the rails through a stiff penalty
contact (the "rigid" contact of the moving-mass model), no suspension."""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..contact_law import ContactLaw
from .base import CarModel, ContactPoint, Placement, Role, VehicleKind

if TYPE_CHECKING:
    from ..car_builder import CarBuilder
    from ..vehicle_types import VehicleType

#: penalty stiffness of the "rigid" contact of a moving mass [N/m per rail]
MOVING_MASS_STIFFNESS = 5e9
#: height of the mass point above the rail top [m] (its contact's offset)
MASS_HEIGHT = 0.5


class MovingMass(VehicleKind):
    """``car_body.mass`` [kg] at one axle position (the car centre)."""

    name = "moving_mass"

    def axle_offsets(self, v: VehicleType) -> tuple[float, ...]:
        return (0.0,)

    def total_mass(self, v: VehicleType) -> float:
        return v.car_body.mass

    def build(self, b: CarBuilder, car: CarModel, p: Placement) -> None:
        v = car.vehicle
        body = b.point_mass(car, "mass", Role.CAR_BODY, v.car_body.mass, (p.x, p.y, p.z + MASS_HEIGHT),
                            p.velocity, (1.0, 1.0, 1.0))
        law = ContactLaw("linear", MOVING_MASS_STIFFNESS, 0.0, MASS_HEIGHT)
        m = b.marker(body, (0, 0, 0))
        for rail in (0, 1):
            car.contacts.append(ContactPoint(m, 0.0, rail, law, 0, f"{car.name}.ax0.{'LR'[rail]}", p.y))
