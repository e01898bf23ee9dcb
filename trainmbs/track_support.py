"""What carries the rails: the link between a rail point and the structure under it.

:class:`RigidSupport` is today's track: the rail rigidly attached to the deck of the FFRF bridge
body (a contact's rail point is the deck's material point under it, its modes interpolated there:
``trainmbs.contact_kernel``) and to the approach ground (the track body, which an earthquake drive
moves). The contacts ask the support which rail lines run over the bridge and, every step, the
deck's modal state for the convective rates ṡ·∂u/∂s of the moving rail points. The elastic track
layer (rails on pads, sleepers and ballast: ``trainmbs.elastic_track.ElasticSupport``) extends it.
"""
from __future__ import annotations

from typing import Protocol

import exudyn as exu
import numpy as np

from bridges.ffrf import BridgeBody
from bridges.modal_basis import Line, ModalBasis

from .system_state import SystemState
from .track_geometry import RailLine


class TrackSupport(Protocol):
    """What the rail contacts and moving forces ask of the structure under the rails."""

    def carries(self, line: RailLine) -> bool:
        """Whether part of ``line`` lies on the bridge."""

    def assembled(self) -> None:
        """Called once after the system is assembled."""

    def modal_state(self, static: bool) -> np.ndarray:
        """The deck's modal coordinates at the step start (zeros in static solutions)."""

    def rail_nodes(self, n_contacts: int = 0) -> list[tuple[int, int]]:
        """(node, coordinates) of flexible rails the ``n_contacts`` contacts act on (none for rigid rails)."""

    def attach(self, offsets: list[int]) -> None:
        """The offsets of :meth:`rail_nodes` in the contact element."""

    def place(self, element, contacts: list, s: np.ndarray, sdot: np.ndarray, dr: np.ndarray, dry: np.ndarray,
              static: bool, t: float = 0.0) -> None:
        """After the rigid placement: put contacts that stand on flexible rails onto them."""

    def finish(self) -> None:
        """After the solve."""

    def rail_sag(self, wheel_load: float) -> float:
        """Static rail deflection [m] under one wheel load [N] (starting the static solution near it)."""


class RigidSupport:
    """Rails rigidly on the deck of ``bridge`` (modal basis ``basis``) and on the approach ground."""

    def __init__(self, mbs: exu.MainSystem, bridge: BridgeBody | None, basis: ModalBasis | None) -> None:
        self.mbs, self.bridge, self.basis = mbs, bridge, basis
        self.system = SystemState(mbs)      # replaced by the run's shared one (assembly)
        self._modal_index = 0

    def carries(self, line: RailLine) -> bool:
        """Whether part of ``line`` lies on the bridge."""
        return self.bridge is not None and isinstance(line, Line)

    def assembled(self) -> None:
        """After Assemble: the bridge's modal coordinate index."""
        if self.bridge is not None:
            self._modal_index = self.mbs.GetNodeODE2Index(self.bridge.modal_node)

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

    def rail_nodes(self, n_contacts: int = 0) -> list[tuple[int, int]]:
        """Rigid rails: no rail coordinates."""
        return []

    def attach(self, offsets: list[int]) -> None:
        """Rigid rails: nothing to attach."""

    def place(self, element, contacts: list, s: np.ndarray, sdot: np.ndarray, dr: np.ndarray, dry: np.ndarray,
              static: bool, t: float = 0.0) -> None:
        """Rigid rails: the rigid placement stands."""

    def finish(self) -> None:
        """Rigid rails: nothing recorded."""

    def rail_sag(self, wheel_load: float) -> float:
        """Rigid rails do not deflect."""
        return 0.0
