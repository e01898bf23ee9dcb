"""What every vehicle kind provides, and what a built car is made of.

A vehicle kind (one module of this package each, registered in ``__init__``) knows its car's axle
layout and mass (pure data, used to place trains before any model exists), how to build the car
into an Exudyn system through a :class:`trainmbs.car_builder.CarBuilder` (the kind modules call
only the builder's primitives, so they import no solver), and the static settlement of each of its
bodies that starts the static solution near equilibrium. Bodies carry a :class:`Role`, so no code
finds a wheelset or a car body by its name.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

if TYPE_CHECKING:
    from ..car_builder import CarBuilder
    from ..contact_law import ContactLaw
    from ..vehicle_types import VehicleType

GRAVITY = 9.81  # m/s², used for static loads and equilibrium


class Role(enum.Enum):
    """What a body of a car is (drawing colour, sensors, wheel–rail models and static settlement
    ask this)."""

    CAR_BODY = "body"        # the car body (or the mass of a moving or sprung mass)
    BOGIE = "bogie"
    WHEELSET = "wheelset"    # a rigid wheelset of a bogie car (lateral wheel–rail models act on it)
    WHEEL = "wheel"          # the unsprung point mass of a sprung mass or rigid bar


@dataclass
class BodyInfo:
    """A body of the train: Exudyn node and object, its ``role``, drawing ``kind`` ("box" or
    "cylinder") and ``size`` [m], ``rigid`` (6 DOF node with Euler parameters) or point mass,
    initial position [m] and velocity [m/s]."""

    name: str
    node: int
    body: int
    role: Role
    kind: str
    size: tuple[float, float, float]
    rigid: bool
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class ContactPoint:
    """A point of the car that rolls or stands on a rail: body marker at the axle centre (or the
    spring unit's top), axle offset from the car centre along the car [m] (+ = front), rail 0 left
    / 1 right, and its normal law. ``axle`` numbers the car's axles front to rear; ``y`` [m] is the
    marker's lateral position in the undisturbed car (the rail's for a wheel, the track centre's
    for the one marker of a sprung or moving mass on both rails); ``wheelset`` the body it belongs
    to when that is a wheelset (lateral wheel–rail models), else None."""

    marker: int
    offset: float
    rail: int
    law: ContactLaw
    axle: int
    label: str
    y: float
    wheelset: BodyInfo | None = None


@dataclass
class ForcePoint:
    """A moving vertical force [N] at an axle offset [m] on a rail (moving-force cars)."""

    offset: float
    rail: int
    load: float
    axle: int
    label: str


@dataclass
class CarModel:
    """What a vehicle kind added: bodies, contact and force points, the car body (for
    accelerations), the spin-lock joints to release after the static solution, and the car's end
    markers for couplers (front, rear)."""

    name: str
    vehicle: VehicleType
    bodies: list[BodyInfo] = field(default_factory=list)
    contacts: list[ContactPoint] = field(default_factory=list)
    forces: list[ForcePoint] = field(default_factory=list)
    car_body: BodyInfo | None = None
    spin_locks: list[int] = field(default_factory=list)
    ends: tuple[int, int] | None = None
    centre: float = 0.0

    def wheelsets(self) -> list[BodyInfo]:
        """The car's wheelsets, front to rear (empty for kinds without wheelsets)."""
        return [b for b in self.bodies if b.role is Role.WHEELSET]


@dataclass(frozen=True)
class Placement:
    """Where a car starts: centre along the track ``x`` [m], track centre ``y`` [m], rail-top
    height ``z`` [m], ``speed`` [m/s], running ``direction`` (+1 towards +s, −1 mirrored about its
    centre) and the Hertz ``tread`` ("worn" or "conical", Zhai)."""

    x: float
    y: float
    z: float
    speed: float
    direction: int = 1
    tread: str = "worn"

    @property
    def d(self) -> int:
        """±1 from ``direction``."""
        return 1 if self.direction >= 0 else -1

    @property
    def velocity(self) -> tuple[float, float, float]:
        """Initial velocity of every body [m/s]."""
        return (self.d * self.speed, 0.0, 0.0)


def bogie_axle_offsets(v: VehicleType) -> tuple[float, float, float, float]:
    """Axle positions of a two-bogie car relative to its centre [m] (+ = front), front first."""
    lc, lt = v.bogie_centre_distance / 2, v.wheelbase / 2
    return (lc + lt, lc - lt, -lc + lt, -lc - lt)


class VehicleKind:
    """One vehicle kind: its layout (pure data) and its Exudyn builder.

    ``wheelsets``: the car runs on rigid wheelsets in bogies (lateral wheel–rail models, Jacobs
    bogies and the wheelset checks apply); otherwise its contact points are guided. ``planar``:
    the car moves in the vertical plane only (its contacts need no lateral restraint)."""

    name: ClassVar[str] = ""
    wheelsets: ClassVar[bool] = False
    #: every body is restrained to the vertical plane (or tied laterally to one that is)
    planar: ClassVar[bool] = False

    # --- layout (no solver) ----------------------------------------------------------------------
    def axle_offsets(self, v: VehicleType) -> tuple[float, ...]:
        """Axle positions relative to the car centre [m] (+ = front), front first."""
        return bogie_axle_offsets(v)

    def total_mass(self, v: VehicleType) -> float:
        """Mass of the whole car [kg]."""
        raise NotImplementedError

    def static_axle_loads(self, v: VehicleType) -> tuple[float, ...]:
        """Static axle forces [N] (weight shares) in the order of :meth:`axle_offsets`."""
        n = len(self.axle_offsets(v))
        return (self.total_mass(v) * GRAVITY / n,) * n

    def validate(self, v: VehicleType) -> None:
        """Raise a DefinitionError when ``v`` does not make a car of this kind."""

    def unsprung_mass_per_wheel(self, v: VehicleType) -> float:
        """Mass on one wheel's contact spring [kg] (its contact frequency; 0 = no Hertz contact)."""
        return v.unsprung_mass

    # --- model ---------------------------------------------------------------------------------
    def build(self, b: CarBuilder, car: CarModel, p: Placement) -> None:
        """Add the car's bodies, suspensions and contact (or force) points to ``b``'s system."""
        raise NotImplementedError

    def static_settlement(self, v: VehicleType, body: BodyInfo, contact: float) -> float:
        """How far ``body`` sinks [m] under gravity when each wheel's contact compresses by
        ``contact`` [m] (suspension deflections added): the start of the static solution."""
        return contact
