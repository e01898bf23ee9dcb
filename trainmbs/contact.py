"""Wheel–rail normal contact and the coupling of a vehicle contact point to the track.

Longitudinally a contact point follows the prescribed track coordinate s(t) through its own
guidance spring to the ground (not to the deck's material point: the deck top moves along x when
the girder rotates, which a rolling wheel accommodates by rolling, not by sliding). Traction and
braking forces therefore reach the ground track rather than the deck.

Normal law (Zhai; Yang–Yau–Wu ch. 10): Hertz N = (δ/G)^{3/2} = C_H·δ^{3/2} with separation
(δ ≤ 0 → N = 0) and optional contact damping; "linear" is a spring–dashpot unit standing on the
rail (sprung-mass and rigid-bar models, no separation). Longitudinal and lateral directions are
guided by stiff linear springs: the contact point follows the prescribed position s(t) along the
rail line (traction/braking forces reach the track) and the wheel keeps the rail's lateral position
(the no-lateral-slip hypothesis of Yang & Wu 2001 for vertical studies; the lateral-contact issue
replaces it with creep and flange forces).

Each contact point has a connector to the flexible bridge (through a moving marker on the FFRF
body) and one to the rigid approach track; exactly one is active. Laws are compiled: the Hertz law
is an Exudyn symbolic user function (no Python call per contact per iteration).

Sign convention (measured, exudyn notes §3): Exudyn passes the user function
``displacement = p1 − p0 − offset`` with marker 0 on the rail and marker 1 on the wheel, and the
returned force acts as a spring force (tension positive); penetration is δ = −displacement_z.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
from exudyn.advancedUtilities import CreateSymbolicUserFunction

from bridges.moving_contact import MovingRailPoint

from .contact_law import ContactLaw
from .symbolic_ops import symbolic_travel

esym = exu.symbolic


def hertz_force(displacement: np.ndarray, velocity: np.ndarray, stiffness: np.ndarray,
                damping: np.ndarray, conv: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """Plain-Python reference of the compiled Hertz law: the connector force (x, y, z) [N] for
    ``displacement`` = p_wheel − p_rail − offset [m], material relative ``velocity`` [m/s] and the
    convective rail velocities ``conv`` (y, z) [m/s]."""
    d = -displacement[2]
    fz = -stiffness[2] * d**1.5 + damping[2] * (velocity[2] - conv[1]) if d > 0 else 0.0
    return np.array([stiffness[0] * displacement[0] + damping[0] * velocity[0],
                     stiffness[1] * displacement[1] + damping[1] * (velocity[1] - conv[0]), fz])


def _make_uf(kind: str, conv_y, conv_z):
    """Compiled contact law with the convective rail velocities conv_y, conv_z [m/s] (named
    symbolic reals set every step): the damping acts on velocity − conv, i.e. on the velocity
    relative to the moving, deforming rail (the FFRF marker velocity is the material one only)."""
    if kind == "hertz":
        def uf(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            d = -displacement[2]
            fz = esym.IfThenElse(d > 0.0, -stiffness[2] * esym.max(d, esym.Real(0.0)) ** 1.5
                                 + damping[2] * (velocity[2] - conv_z), esym.Real(0.0))
            return [stiffness[0] * displacement[0] + damping[0] * velocity[0],
                    stiffness[1] * displacement[1] + damping[1] * (velocity[1] - conv_y), fz]
    else:
        def uf(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            return [stiffness[0] * displacement[0] + damping[0] * velocity[0],
                    stiffness[1] * displacement[1] + damping[1] * (velocity[1] - conv_y),
                    stiffness[2] * displacement[2] + damping[2] * (velocity[2] - conv_z)]
    return uf


class CompiledLaws:
    """Creates the compiled (symbolic) contact laws of one Exudyn system and keeps them alive.

    ``clock`` is 0 while the static equilibrium is solved (the guidance then holds every contact
    at its start position) and 1 during the run."""

    def __init__(self, mbs: exu.MainSystem) -> None:
        self.mbs = mbs
        self._keep: list = []
        self.clock = esym.Real(f"clock_{id(self)}", 0.0)

    def guidance(self, profile, direction: int):
        """Longitudinal guidance of a train's contact points to the track coordinate
        s(t) = offset_x + direction·travel(t), compiled (time enters symbolically)."""
        clock = self.clock

        def uf(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            tt = t * clock
            dist, speed = symbolic_travel(profile, tt)
            ex = displacement[0] - direction * dist
            # no damping while clock = 0: the static solver sees the initial velocities
            return [stiffness[0] * ex + damping[0] * (velocity[0] - direction * speed) * clock,
                    esym.Real(0.0) * ex, esym.Real(0.0) * ex]
        f = CreateSymbolicUserFunction(self.mbs, uf, "springForceUserFunction",
                                       itemTypeName="ObjectConnectorCartesianSpringDamper")
        self._keep.append(f)
        return f

    def law(self, kind: str) -> tuple[object, object, object]:
        """A new compiled law of ``kind`` with its own convective-velocity variables (y, z)."""
        n = len(self._keep)
        conv_y, conv_z = esym.Real(f"conv_y_{n}", 0.0), esym.Real(f"conv_z_{n}", 0.0)
        uf = CreateSymbolicUserFunction(self.mbs, _make_uf(kind, conv_y, conv_z), "springForceUserFunction",
                                        itemTypeName="ObjectConnectorCartesianSpringDamper")
        self._keep.append((uf, conv_y, conv_z))
        return uf, conv_y, conv_z


def add_guidance(mbs: exu.MainSystem, ground_marker: int, marker: int, s0: float, kx: float, cx: float,
                 guidance=None) -> int:
    """Longitudinal guidance of ``marker`` to the track coordinate s0 + travel(t) (compiled
    ``guidance`` from :meth:`CompiledLaws.guidance`; without it a fixed position s0), along the
    connector's x axis: the tangent of today's straight tracks (``trainmbs.track_geometry``)."""
    return mbs.AddObject(eii.ObjectConnectorCartesianSpringDamper(
        markerNumbers=[ground_marker, marker], stiffness=[kx, 0.0, 0.0], damping=[cx, 0.0, 0.0],
        offset=[float(s0), 0.0, 0.0], springForceUserFunction=guidance if guidance is not None else 0,
        visualization=eii.VCartesianSpringDamper(show=False)))


class RailContact:
    """One vehicle contact point on one rail line: a bridge connector through the moving deck point
    and an approach-track connector through the ground marker (both from the track support,
    ``trainmbs.track_support``), switched by :meth:`apply`.

    ``wheel_marker`` is a position marker at the axle centre (never below it: a marker below the
    axle turns the free spin into an inverted pendulum, exudyn notes §5). The approach track's rail
    top is at the bridge's rail height, so that there is no step at the abutments. Irregularities enter through :meth:`apply` as an elevation ``r``
    added to the rail.

    ``lateral_rest`` [m] is the lateral position of the wheel marker relative to the rail line in
    the undisturbed car (0 for a wheel standing on its rail; −y_rail for a sprung mass or moving
    mass whose one marker at the track centre stands on both rails): the lateral guidance holds
    the marker there, so at rest it carries no force. Without it a centre marker pulls each rail
    with k_y·y_rail (37.5 MN at 0.75 m): equal and opposite on the two rails, which cancels on a
    rigid-section beam but squeezes the deck of a solid model and drives its bending modes.
    """

    def __init__(self, mbs: exu.MainSystem, ground_marker: int, deck_point: MovingRailPoint | None, line,
                 wheel_marker: int, law: ContactLaw, laws: CompiledLaws, s0: float, guidance=None,
                 guide: bool = True, wheel_law=None, lateral_rest: float = 0.0) -> None:
        self.mbs = mbs
        self.law = law
        self.line = line
        k, c = law.vectors()
        # ``wheel_law``: the per-wheel profile contact (trainmbs.wheel_contact.ProfileWheelLaw) brings
        # its own compiled law and convective variables; it always needs both rail velocities
        self.wheel_law = wheel_law
        uf, self.conv_y, self.conv_z = wheel_law.user_function if wheel_law is not None else laws.law(law.kind)
        self.offset_z = law.radius
        self.offset_y = float(lateral_rest)
        self.ground_marker = ground_marker
        self.guide_connector = (add_guidance(mbs, self.ground_marker, wheel_marker, s0, law.kx, law.cx, guidance)
                                if guide else None)
        self.ground_connector = mbs.AddObject(eii.ObjectConnectorCartesianSpringDamper(
            markerNumbers=[self.ground_marker, wheel_marker], stiffness=k, damping=c, offset=self._offset(),
            springForceUserFunction=uf, visualization=eii.VCartesianSpringDamper(show=False)))
        self.point = deck_point
        self.bridge_connector = None
        on = False
        if deck_point is not None:
            on = deck_point.on_bridge
            self.bridge_connector = mbs.AddObject(eii.ObjectConnectorCartesianSpringDamper(
                markerNumbers=[deck_point.bridge_marker, wheel_marker], stiffness=k, damping=c,
                offset=self._offset(), springForceUserFunction=uf, activeConnector=on,
                visualization=eii.VCartesianSpringDamper(show=False)))
        mbs.SetObjectParameter(self.ground_connector, "activeConnector", not on)
        self.on_bridge = on
        self.r = 0.0
        self.ry = 0.0
        self.ry_rate = 0.0
        self.s = s0
        self._conv = (0.0, 0.0)
        self._damp_y, self._damp_z = (law.cy > 0, law.cz > 0) if wheel_law is None else (True, True)

    def set_convective(self, vy: float, vz: float) -> None:
        """Convective velocities of the rail point [m/s]: ṡ·∂u_y/∂s and ṡ·(∂u_z/∂s + r′).

        Only used where the law has damping in that direction; changes below 1 µm/s are skipped
        (they change the damping force by less than c·1e-6 N)."""
        cy, cz = self._conv
        if self._damp_y and abs(vy - cy) > 1e-6:
            self.conv_y.SetValue(vy)
            cy = vy
        if self._damp_z and abs(vz - cz) > 1e-6:
            self.conv_z.SetValue(vz)
            cz = vz
        self._conv = (cy, cz)

    @property
    def convective(self) -> tuple[float, float]:
        """The convective rail velocities (y, z) [m/s] last set (:meth:`set_convective`)."""
        return self._conv

    @property
    def active_connector(self) -> int:
        """The connector carrying the contact now: the deck one on the bridge, else the approach one."""
        return self.bridge_connector if self.on_bridge else self.ground_connector

    def apply(self, on: bool, nodes: list[int] | None, weights: list[float] | None, s: float, r: float,
              ry: float = 0.0) -> None:
        """Set the contact point at s [m]: on the bridge with marker ``nodes``/``weights`` (from
        :meth:`Line.locate`) or on the approach track; r [m] is the rail's vertical irregularity
        (up positive), ry [m] its lateral one (left positive), followed by the lateral guidance."""
        mbs = self.mbs
        if on:
            self.point.place(nodes, weights, s)
        if on != self.on_bridge:
            mbs.SetObjectParameter(self.bridge_connector, "activeConnector", on)
            mbs.SetObjectParameter(self.ground_connector, "activeConnector", not on)
            self.on_bridge = on
        if r != self.r or ry != self.ry:
            off = self._offset(r, ry)
            mbs.SetObjectParameter(self.ground_connector, "offset", off)
            if self.bridge_connector is not None:
                mbs.SetObjectParameter(self.bridge_connector, "offset", off)
            self.r, self.ry = r, ry
        self.s = s

    def _offset(self, r: float = 0.0, ry: float = 0.0) -> list[float]:
        """Connector offset [m] for rail irregularities r (up) and ry (left): the rail is r higher,
        so the gap closes by r; the wheel marker rests ``lateral_rest`` beside the rail, which ry
        moves to the left."""
        return [0.0, self.offset_y + float(ry), self.offset_z + float(r)]

    @property
    def connectors(self) -> tuple[int, ...]:
        """Connector object numbers (ground first)."""
        return (self.ground_connector,) + ((self.bridge_connector,) if self.bridge_connector is not None else ())
