"""What carries the rails: the link between a rail point and the structure under it.

:class:`RigidSupport` is today's track: the rail rigidly attached to the deck (a moving marker on
the FFRF bridge body, :class:`bridges.moving_contact.MovingRailPoint`) and to the approach ground
(a marker on the track body, which an earthquake drive moves). A contact asks the support for the
markers of its rail point and, every step, where that point is on the deck and how fast the rail
under a moving point rises there (the convective rate ṡ·∂u/∂s). An elastic track layer (rails on
pads, sleepers and ballast) replaces this class, giving rail-body markers instead.
"""
from __future__ import annotations

from typing import Protocol

import exudyn as exu
import numpy as np

from bridges.ffrf import BridgeBody
from bridges.modal_basis import Line, ModalBasis
from bridges.moving_contact import MovingRailPoint

from .system_state import SystemState
from .track_geometry import RailLine, TrackGeometry


class TrackSupport(Protocol):
    """What the rail contacts and moving forces ask of the structure under the rails."""

    def rail_point(self, geometry: TrackGeometry, rail: int, s0: float) -> tuple[int, MovingRailPoint | None]:
        """The approach marker of a contact on ``rail`` and its moving deck point (None: no deck)."""

    def carries(self, line: RailLine) -> bool:
        """Whether part of ``line`` lies on the bridge."""

    def assembled(self) -> None:
        """Called once after the system is assembled."""

    def begin_step(self, static: bool) -> None:
        """Called before the contacts of a step are located."""

    def modal_state(self, static: bool) -> np.ndarray:
        """The deck's modal coordinates at the step start (zeros in static solutions)."""

    def locate(self, line: RailLine, s: np.ndarray) -> tuple:
        """Deck marker nodes, weights, on-bridge flags and rail slopes at positions s [m]."""


class RigidSupport:
    """Rails rigidly on the deck of ``bridge`` (modal basis ``basis``) and on the ``ground`` body."""

    def __init__(self, mbs: exu.MainSystem, bridge: BridgeBody | None, basis: ModalBasis | None, ground: int) -> None:
        self.mbs, self.bridge, self.basis, self.ground = mbs, bridge, basis, ground
        self.system = SystemState(mbs)      # replaced by the run's shared one (assembly)
        self._modal_index = 0
        self._shape_y = self._shape_z = None
        self._uy = self._uz = None

    def rail_point(self, geometry: TrackGeometry, rail: int, s0: float) -> tuple[int, MovingRailPoint | None]:
        """The approach-ground marker of a contact on ``rail`` and, where the rail line runs over
        the bridge, its moving deck point at s0 [m]."""
        import exudyn.itemInterface as eii
        ground = self.mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=self.ground,
                                                           localPosition=geometry.approach_anchor(rail)))
        line = geometry.rails[rail]
        deck = MovingRailPoint(self.mbs, self.bridge, line, s0) if self.carries(line) else None
        return ground, deck

    def carries(self, line: RailLine) -> bool:
        """Whether part of ``line`` lies on the bridge."""
        return self.bridge is not None and isinstance(line, Line)

    def assembled(self) -> None:
        """After Assemble: the bridge's modal coordinate index and rail-direction mode shapes."""
        if self.bridge is not None:
            self._modal_index = self.mbs.GetNodeODE2Index(self.bridge.modal_node)
            self._shape_y, self._shape_z = self.basis.shapes[1::3], self.basis.shapes[2::3]

    def begin_step(self, static: bool) -> None:
        """Read the deck's state for this step's convective rates (none during static solutions)."""
        self._uy = self._uz = None
        if self.bridge is not None and not static and self._shape_z is not None:
            i0 = self._modal_index
            q = np.asarray(self.mbs.systemData.GetODE2Coordinates())[i0:i0 + self.basis.n_modes]
            self._uy, self._uz = self._shape_y @ q, self._shape_z @ q

    def modal_state(self, static: bool) -> np.ndarray:
        """The deck's modal coordinates at the step start (zeros during static solutions: no
        convective rates then; empty without a bridge)."""
        if self.bridge is None:
            return np.zeros(0)
        n = self.basis.n_modes
        if static:
            return np.zeros(n)
        i0 = self._modal_index
        return self.system.q()[i0:i0 + n]

    def locate(self, line: RailLine, s: np.ndarray) -> tuple:
        """Deck points of positions s [m] on ``line``: marker nodes, weights, on-the-bridge flags
        and the deformed rail's slopes ∂u_y/∂s, ∂u_z/∂s [-] there (None during static solutions:
        the convective rates ṡ·∂u/∂s are then zero); all None for a line off the bridge."""
        if not self.carries(line):
            return None, None, None, None, None
        nodes, weights, dweights, on = line.locate_with_slope(s)
        if self._uz is None:
            return nodes, weights, on, None, None
        return (nodes, weights, on, np.einsum("mk,mk->m", dweights, self._uy[nodes]),
                np.einsum("mk,mk->m", dweights, self._uz[nodes]))
