"""Vehicle parameter sets (SI units) and the TOML vehicle library.

A :class:`VehicleType` describes one car of a registered kind (``trainmbs.vehicle_kinds``;
Yang–Yau–Wu ch. 1.2): "moving_force", "moving_mass", "sprung_mass" (1 DOF, Biggs), "rigid_bar"
(bounce and pitch on two spring units, ch. 7), "car_2d" (car body, bogies and wheelsets in the
vertical plane) and "car_3d" (rigid car body, two bogie frames, four wheelsets, 3D primary and
secondary suspensions, dampers). The kind gives the car's axle layout and mass. Library files live
in ``trainmbs/data/vehicles/*.toml``, each citing its source.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Literal, get_args

from bridges.base.errors import DefinitionError
from bridges.base.schema import check, check_choice, from_mapping, load_toml, spec

from .vehicle_kinds import GRAVITY, KINDS, kind_of

#: Zhai's wheel treads of the Hertz constant
Tread = Literal["worn", "conical"]


@dataclass(frozen=True)
class Body:
    """A rigid body: mass [kg], roll/pitch/yaw inertias about its CoG [kg·m²], CoG height above
    the rail top [m], and drawing size (length, width, height) [m]."""

    # masses and inertias up to 1e10 (kg, kg·m²): 2·10⁴ × the heaviest rail vehicles (≈ 500 t), so a
    # validation model can hold a body practically fixed (e.g. bogies of 1e9 kg); heights and sizes
    # of a body at most 100 m long and 10 m above the rail
    mass: float = spec(1000.0, unit="kg", gt=0, le=1e10)
    Ixx: float = spec(1000.0, unit="kg·m²", gt=0, le=1e10)
    Iyy: float = spec(1000.0, unit="kg·m²", gt=0, le=1e10)
    Izz: float = spec(1000.0, unit="kg·m²", gt=0, le=1e10)
    cog_height: float = spec(1.5, unit="m", ge=-10, le=10)
    size: tuple[float, float, float] = spec((3.0, 2.0, 1.0), unit="m", gt=0, le=100)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class Suspension:
    """Linear 3D spring–damper: stiffnesses kx, ky, kz [N/m] and dampings cx, cy, cz [N·s/m] of one
    element (per axle box for the primary, per side for the secondary level), lateral half spacing
    of the elements [m] and their height above the rail top [m]."""

    # stiffnesses up to 1e10 N/m (100 × the stiffest traction links), dampings up to 1e8 N·s/m
    kx: float = spec(0.0, unit="N/m", ge=0, le=1e10)
    ky: float = spec(0.0, unit="N/m", ge=0, le=1e10)
    kz: float = spec(1e6, unit="N/m", gt=0, le=1e10)
    cx: float = spec(0.0, unit="N·s/m", ge=0, le=1e8)
    cy: float = spec(0.0, unit="N·s/m", ge=0, le=1e8)
    cz: float = spec(0.0, unit="N·s/m", ge=0, le=1e8)
    half_spacing: float = spec(1.0, unit="m", ge=0, le=5)
    height: float = spec(0.46, unit="m", ge=-10, le=10)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class Dampers:
    """Discrete dampers of a 3D bogie: secondary lateral damper per bogie [N·s/m] at the secondary
    height; yaw dampers per side [N·s/m] with series stiffness [N/m] (0 = rigid) at lateral half
    spacing [m]; anti-roll bar per bogie [N·m/rad]; lateral bump stop clearance [m] and stiffness
    [N/m] (0 = none)."""

    lateral: float = spec(0.0, unit="N·s/m", ge=0, le=1e8)          # as Suspension
    yaw: float = spec(0.0, unit="N·s/m", ge=0, le=1e8)
    yaw_series_stiffness: float = spec(0.0, unit="N/m", ge=0, le=1e10)
    yaw_half_spacing: float = spec(1.35, unit="m", gt=0, le=5)
    anti_roll: float = spec(0.0, unit="N·m/rad", ge=0, le=1e10)
    bump_stop_clearance: float = spec(0.04, unit="m", gt=0, le=1)
    bump_stop_stiffness: float = spec(0.0, unit="N/m", ge=0, le=1e10)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class VehicleType:
    """One car. ``length`` [m] is the car length over couplers (its share of the consist);
    ``bogie_centre_distance`` (2·lc) and ``wheelbase`` (2·lt) [m]; ``wheel_radius`` [m];
    ``contact_half_spacing`` [m] is half the distance of the two wheels' contact points.

    Simple kinds use: "moving_force" → ``load`` [N] per axle at the axle positions (default: the car's
    weight shared by its axles); "moving_mass" → ``car_body.mass``; "sprung_mass" → ``car_body.mass`` on
    ``secondary.kz``/``cz`` with optional ``unsprung_mass`` [kg]; "rigid_bar" → ``car_body`` (mass and
    pitch inertia) on two units ``secondary`` at ±``bogie_centre_distance``/2 with optional
    ``unsprung_mass`` per unit.
    """

    name: str = "car"
    kind: str = "car_3d"                      # a key of trainmbs.vehicle_kinds.KINDS
    source: str = ""
    # a car at most 100 m long (longest cars ≈ 40 m); wheels up to 1.5 m radius (steam drivers ≈ 1.1 m)
    length: float = spec(25.0, unit="m", gt=0, le=100)
    bogie_centre_distance: float = spec(17.5, unit="m", ge=0, le=100)
    wheelbase: float = spec(2.5, unit="m", ge=0, le=100)
    wheel_radius: float = spec(0.46, unit="m", gt=0, le=1.5)
    contact_half_spacing: float = spec(0.75, unit="m", gt=0, le=1.5)
    car_body: Body = dataclasses.field(default_factory=Body)
    bogie: Body = dataclasses.field(default_factory=lambda: Body(mass=2400.0, cog_height=0.5, size=(3.0, 2.0, 0.5)))
    wheelset: Body = dataclasses.field(default_factory=lambda: Body(mass=1800.0, cog_height=0.46, size=(0.92, 2.0, 0.92)))
    primary: Suspension = dataclasses.field(default_factory=Suspension)
    secondary: Suspension = dataclasses.field(default_factory=lambda: Suspension(height=0.8))
    dampers: Dampers = dataclasses.field(default_factory=Dampers)
    unsprung_mass: float = spec(0.0, unit="kg", ge=0, le=1e5)
    load: float = spec(0.0, unit="N", ge=0, le=5e6)          # axle force; heavy haul ≈ 0.4 MN

    def __post_init__(self) -> None:
        check(self)
        check_choice("kind", self.kind, KINDS)
        kind_of(self.kind).validate(self)

    # --- derived -------------------------------------------------------------------------------
    @property
    def n_axles(self) -> int:
        """Axles (contact points along the track) of this car."""
        return len(self.axle_offsets())

    def axle_offsets(self) -> tuple[float, ...]:
        """Axle positions relative to the car centre [m] (+ = front), front first."""
        return kind_of(self.kind).axle_offsets(self)

    @property
    def total_mass(self) -> float:
        """Mass of the whole car [kg]."""
        return kind_of(self.kind).total_mass(self)

    def static_axle_loads(self) -> tuple[float, ...]:
        """Static axle forces [N] (weight shares) in the order of :meth:`axle_offsets`."""
        return kind_of(self.kind).static_axle_loads(self)


def vehicle_from_mapping(data: dict, path: str = "vehicle") -> VehicleType:
    """Build a :class:`VehicleType` from a TOML table (field paths in errors)."""
    return from_mapping(VehicleType, data, path)


def _library_dir() -> Path:
    return Path(str(resources.files("trainmbs") / "data" / "vehicles"))


@lru_cache(maxsize=None)
def _library() -> dict[str, Path]:
    out = {}
    for p in sorted(_library_dir().glob("*.toml")):
        data = load_toml(p)
        for v in data.get("vehicle", []):
            out[str(v.get("name", "")).upper()] = p
    return out


def available_vehicles() -> list[str]:
    """Names of the vehicles in the built-in library."""
    return sorted(_library())


def load_vehicle(name: str, base: Path | None = None) -> VehicleType:
    """A library vehicle by name (case-insensitive), or the first vehicle of a TOML file path."""
    path = Path(name)
    if path.suffix.lower() == ".toml":
        if base is not None and not path.is_absolute():
            path = base / path
        data = load_toml(path)
        vehicles = data.get("vehicle", [])
        if not vehicles or not isinstance(vehicles, list) or not isinstance(vehicles[0], dict):
            raise DefinitionError(str(path), "no [[vehicle]] table in the file",
                                  "[[vehicle]] (an array of tables: note the double brackets)")
        return vehicle_from_mapping(vehicles[0], f"{path.name}:vehicle[0]")
    lib = _library()
    key = name.upper()
    if key not in lib:
        raise DefinitionError("vehicle", f"unknown vehicle {name!r}", ", ".join(available_vehicles()) + ", or a .toml path")
    for i, v in enumerate(load_toml(lib[key])["vehicle"]):
        if str(v.get("name", "")).upper() == key:
            return vehicle_from_mapping(v, f"{lib[key].name}:vehicle[{i}]")
    raise AssertionError("unreachable")


def hertz_constant(radius: float, tread: str = "worn") -> float:
    """Zhai's empirical Hertz constant G [m/N^(2/3)] for wheel radius R [m]: conical tread
    4.57·R^−0.149·1e-8, worn (LM) tread 3.86·R^−0.115·1e-8 (Zhai, Vehicle–Track Coupled Dynamics)."""
    check_choice("tread", tread, get_args(Tread))
    if not radius > 0:
        raise DefinitionError("wheel_radius", f"{radius!r} m", "> 0 m")
    return (3.86 * radius ** -0.115 if tread == "worn" else 4.57 * radius ** -0.149) * 1e-8


def hertz_stiffness(load: float, g: float) -> float:
    """Linearised Hertz stiffness k_H = 1.5·P^(1/3)/G [N/m] at static wheel load P [N]."""
    return 1.5 * load ** (1 / 3) / g


__all__ = ["Body", "Dampers", "GRAVITY", "KINDS", "Suspension", "VehicleType", "available_vehicles",
           "hertz_constant", "hertz_stiffness", "load_vehicle", "vehicle_from_mapping"]
