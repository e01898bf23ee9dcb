"""Vehicle kinds by name: one module each, registered here (Yang–Yau–Wu §1.2 fidelity levels).

To add a kind: write a module with a :class:`~.base.VehicleKind` subclass (its layout, mass and
``build`` through the :class:`trainmbs.car_builder.CarBuilder` primitives) and add one line to
``KINDS``. Its name is then valid as ``kind`` of a ``[[vehicle]]`` table. The modules import no
solver, so vehicle files are checked without Exudyn."""
from __future__ import annotations

from .base import GRAVITY, BodyInfo, CarModel, ContactPoint, ForcePoint, Placement, Role, VehicleKind
from .bogie_car import Car2D, Car3D
from .moving_force import MovingForce
from .moving_mass import MovingMass
from .rigid_bar import RigidBar
from .sprung_mass import SprungMass

#: the registry: kind name → its builder
KINDS: dict[str, VehicleKind] = {k.name: k for k in (
    MovingForce(), MovingMass(), SprungMass(), RigidBar(), Car2D(), Car3D(),
)}


def kind_of(name: str) -> VehicleKind:
    """The vehicle kind called ``name`` (a KeyError names the known ones)."""
    try:
        return KINDS[name]
    except KeyError:
        raise KeyError(f"unknown vehicle kind {name!r}: {', '.join(KINDS)}") from None


__all__ = ["GRAVITY", "KINDS", "BodyInfo", "CarModel", "ContactPoint", "ForcePoint", "Placement", "Role",
           "VehicleKind", "kind_of"]
