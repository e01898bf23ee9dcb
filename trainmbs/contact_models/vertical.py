"""The vertical-only model: each contact point carries its vehicle's normal law and is guided along
the rail, with no lateral restraint at all — for cars that move in the vertical plane only
(Yang–Yau–Wu ch. 7–9 2D vehicle–bridge models), where the guidance model's lateral springs carry
nothing and only add stiffness entries to every Newton step."""
from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from bridges.base.errors import DefinitionError

from ..vehicle_kinds import kind_of
from .base import ContactSetup, WheelRailModel

if TYPE_CHECKING:
    from ..consist import Train
    from ..vehicle_kinds import CarModel


class VerticalOnly(WheelRailModel):
    """Normal contact and longitudinal guidance only; every car must be planar."""

    name = "vertical"

    def setup(self, car: CarModel, train: Train) -> list[ContactSetup]:
        kind = kind_of(car.vehicle.kind)
        if not kind.planar:
            raise DefinitionError("run.lateral", f"'vertical' holds no wheel laterally, but {car.name} is a "
                                  f"{kind.name} car free to move sideways",
                                  "cars restrained to the vertical plane (car_2d, rigid_bar), or 'guidance'")
        return [ContactSetup(dataclasses.replace(cp.law, ky=0.0, cy=0.0), True, None, 0.0) for cp in car.contacts]
