"""Trains: consists of cars with couplers, their track, direction and speed profile.

Speed profiles follow Yang–Yau–Wu §8.8.5: constant speed, or accelerating / braking at a constant
rate from a given time until a target speed (braking stops at standstill). A train's front axle
starts at ``start_position``; all its contact points follow the profile exactly (their positions
along the rail are prescribed), so traction and braking forces reach the track.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Literal

import numpy as np

from bridges.base.errors import DefinitionError
from bridges.base.schema import check, load_toml, spec

from .vehicle_kinds import KINDS, kind_of
from .vehicle_types import VehicleType, load_vehicle

ProfileKind = Literal["constant", "accelerate", "brake"]
"""Speed-profile laws (Yang–Yau–Wu §8.8.5)."""


@dataclass(frozen=True)
class SpeedProfile:
    """v(t) [m/s]: ``kind`` "constant", "accelerate" or "brake" at ``rate`` [m/s²] from
    ``start_time`` [s] until ``target_speed`` [m/s] (brake: 0 unless given)."""

    speed: float = spec(83.333, unit="m/s", ge=0, le=300)              # 1080 km/h
    kind: ProfileKind = "constant"
    rate: float = spec(0.0, unit="m/s²", ge=0, le=20)
    start_time: float = spec(0.0, unit="s", ge=0, le=3600)
    target_speed: float | None = spec(None, unit="m/s", ge=0, le=300)

    def __post_init__(self) -> None:
        check(self)
        if self.kind != "constant" and not self.rate > 0:
            raise DefinitionError("rate", f"a '{self.kind}' profile needs a rate", "> 0 m/s²")

    def _end_speed(self) -> float:
        """Speed [m/s] the ramp ends at (+inf: accelerating without a target)."""
        if self.kind == "brake":
            return min(self.target_speed or 0.0, self.speed)
        if self.kind == "accelerate":
            return max(self.target_speed if self.target_speed is not None else np.inf, self.speed)
        return self.speed

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Speed [m/s] at times t [s]."""
        return self.speed_law(np.asarray(t, float))

    def distance(self, t: np.ndarray | float) -> np.ndarray:
        """Distance travelled [m] since t = 0 (exact integral of :meth:`velocity`)."""
        return self.distance_law(np.asarray(t, float))

    def speed_law(self, t: Any, ops: TravelOps | None = None) -> Any:
        """v(t) [m/s] in the operations ``ops`` (default numpy; Exudyn symbolic:
        :data:`trainmbs.symbolic_ops.SYMBOLIC`): v0 until ``start_time``, then v0 ± rate·(t − t0)
        clamped at the end speed."""
        o = ops or NUMPY_OPS
        if self.kind == "constant":
            return o.full(self.speed, t)
        sign = 1.0 if self.kind == "accelerate" else -1.0
        v = self.speed + sign * self.rate * o.max(t - self.start_time, o.const(0.0))
        end = o.const(self._end_speed())
        return o.min(v, end) if sign > 0 else o.max(v, end)

    def distance_law(self, t: Any, ops: TravelOps | None = None) -> Any:
        """s(t) [m] since t = 0 in the operations ``ops``: the exact integral of :meth:`speed_law`
        — v0·min(t, t0) before and during the ramp of τ = clamp(t − t0, 0, t_ramp) [s]
        (v0·τ ± rate·τ²/2), then the end speed times the rest (none when the ramp never ends)."""
        o = ops or NUMPY_OPS
        if self.kind == "constant":
            return self.speed * t
        sign = 1.0 if self.kind == "accelerate" else -1.0
        end = self._end_speed()
        t_ramp = o.const(abs(end - self.speed) / self.rate)    # inf when accelerating without target
        tau = o.min(o.max(t - self.start_time, o.const(0.0)), t_ramp)
        rest = o.max(t - self.start_time - t_ramp, o.const(0.0))      # 0 when the ramp never ends
        v_end = end if np.isfinite(end) else 0.0
        return (self.speed * o.min(t, o.const(self.start_time)) + self.speed * tau
                + sign * 0.5 * self.rate * (tau * tau) + v_end * rest)


@dataclass(frozen=True)
class TravelOps:
    """The operations the speed-profile law is written in, so that one law serves numpy arrays
    (:data:`NUMPY_OPS`) and Exudyn symbolic expressions of time (:mod:`trainmbs.symbolic_ops`)."""

    min: Callable[[Any, Any], Any]      #: elementwise minimum
    max: Callable[[Any, Any], Any]      #: elementwise maximum
    const: Callable[[float], Any]       #: a constant (may be ±inf)
    full: Callable[[float, Any], Any]   #: a constant with the shape of the time argument


NUMPY_OPS = TravelOps(np.minimum, np.maximum, float, lambda x, t: np.full(np.shape(t), x))
"""The law on numpy arrays of time [s]."""


@dataclass(frozen=True)
class Train:
    """A consist on a track: ``cars`` (vehicle types, front first), ``track`` index, ``direction``
    +1 (towards +x) or −1, the front axle's ``start_position`` [m] at t = 0 and the speed profile.
    ``articulated``: the car bodies share Jacobs bogies at their ends (N bodies on N + 1 bogies)."""

    def __post_init__(self) -> None:
        if self.articulated and not all(kind_of(c.kind).wheelsets for c in self.cars):
            raise DefinitionError("jacobs", "Jacobs bogies need bogie cars",
                                  "cars of kind " + " / ".join(k for k, v in KINDS.items() if v.wheelsets))

    name: str
    cars: tuple[VehicleType, ...]
    track: int
    direction: int
    start_position: float
    profile: SpeedProfile
    articulated: bool = False

    def car_centres(self) -> np.ndarray:
        """Car-centre positions along x at t = 0 [m]."""
        d = self.direction
        out = []
        first = self.cars[0]
        # the front axle sits front_offset ahead of the first car's centre
        lead = (first.length / 2 + first.wheelbase / 2 if self.articulated
                else max(first.axle_offsets()) if first.axle_offsets() else 0.0)
        centre = self.start_position - d * lead
        for i, car in enumerate(self.cars):
            if i:
                centre -= d * (self.cars[i - 1].length / 2 + car.length / 2)
            out.append(centre)
        return np.array(out)

    def axle_positions(self) -> np.ndarray:
        """x of every axle at t = 0 [m], front first."""
        d = self.direction
        centres = self.car_centres()
        if self.articulated:
            ends = [centres[0] + d * self.cars[0].length / 2] + [c - d * v.length / 2 for c, v in zip(centres, self.cars)]
            lts = [v.wheelbase / 2 for v in self.cars] + [self.cars[-1].wheelbase / 2]
            return np.array([e + d * sgn * lt for e, lt in zip(ends, lts) for sgn in (1, -1)])
        return np.array([c + d * off for c, car in zip(centres, self.cars) for off in car.axle_offsets()])

    @property
    def length(self) -> float:
        """First to last axle [m]."""
        a = self.axle_positions()
        return float(np.max(a) - np.min(a))


@lru_cache(maxsize=None)
def _consists() -> dict[str, tuple[str, ...]]:
    path = Path(str(resources.files("trainmbs") / "data" / "consists.toml"))
    return {c["name"].upper(): tuple(c["cars"]) for c in load_toml(path)["consist"]}


def available_consists() -> list[str]:
    """Names of the built-in consists."""
    return sorted(_consists())


def consist_cars(name: str) -> tuple[str, ...]:
    """Vehicle names of a built-in consist."""
    key = name.upper()
    if key not in _consists():
        raise DefinitionError("consist", f"unknown consist {name!r}", ", ".join(available_consists()))
    return _consists()[key]


def make_train(name: str, car_names: tuple[str, ...], track: int, direction: int, start_position: float,
               profile: SpeedProfile, base: Path | None = None, articulated: bool = False) -> Train:
    """A :class:`Train` from vehicle names (library names or TOML paths)."""
    if direction not in (1, -1):
        raise DefinitionError("direction", f"{direction!r}", "1 (towards +x) or -1 (towards -x)")
    cars = tuple(load_vehicle(n, base) for n in car_names)
    return Train(name, cars, track, direction, start_position, profile, articulated)


__all__ = ["NUMPY_OPS", "ProfileKind", "SpeedProfile", "TravelOps", "Train", "available_consists", "consist_cars", "make_train"]
