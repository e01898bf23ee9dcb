"""Moving forces (Yang–Yau–Wu §2.2): the car's axle loads travel along the rails, half on each
rail; no bodies, no contact."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import GRAVITY, CarModel, ForcePoint, Placement, VehicleKind

if TYPE_CHECKING:
    from ..car_builder import CarBuilder
    from ..vehicle_types import VehicleType


class MovingForce(VehicleKind):
    """``load`` [N] per axle at the bogie-car axle positions (default: the car's weight shared by
    its axles)."""

    name = "moving_force"

    def total_mass(self, v: VehicleType) -> float:
        return v.load * len(self.axle_offsets(v)) / GRAVITY if v.load else v.car_body.mass

    def static_axle_loads(self, v: VehicleType) -> tuple[float, ...]:
        if v.load:
            return (v.load,) * len(self.axle_offsets(v))
        return super().static_axle_loads(v)

    def build(self, b: CarBuilder, car: CarModel, p: Placement) -> None:
        v = car.vehicle
        for i, (off, load) in enumerate(zip(self.axle_offsets(v), self.static_axle_loads(v))):
            for rail in (0, 1):
                car.forces.append(ForcePoint(p.d * off, rail, 0.5 * load, i, f"{car.name}.ax{i}.{'LR'[rail]}"))
