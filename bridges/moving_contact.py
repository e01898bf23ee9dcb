"""Moving forces along a rail line of the FFRF bridge.

A :class:`MovingRailForce` applies a force with the element's own
interpolation (:meth:`Line.locate_exact`, cubic on the beam spine) split over markers of at most
two nodes, so its modal force is the fast path's exactly (:func:`bridges.moving_loads.point_modal_forces`);
:func:`place_forces` places all forces of one rail line at once, releasing those off the line.
Exudyn passes the END of the step to PreStep functions, so callers update with the position at
that time (exudyn notes §2). The marker velocity is the material velocity only: a convective
v·∂w/∂x term, where needed, is added by the contact law (slopes from :meth:`Line.locate_with_slope`).
"""
from __future__ import annotations

import math
from contextlib import contextmanager
from typing import Iterator, Sequence

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from .ffrf import BridgeBody
from .modal_basis import Line, lagrange3, lagrange4


@contextmanager
def allocation_warning_off() -> Iterator[None]:
    """Switch off, for one solve, Exudyn's "detected large amount (N) of memory allocations"
    warning, which moving forces (:class:`MovingRailForce`) trigger by design.

    ``exudyn.SolveDynamic`` prints it when its C++ vector/matrix counters grew by more than
    ``exudyn.solver.solverCheckMemoryAllocationsThreshold`` (10⁵) and by at least one per Newton
    step. Every step each force on the deck gets its new weights through
    ``SetMarkerParameter(…, "weightingFactors", …)``, which copies them into a new C++ Vector
    (measured with the former moving contact markers: the default train run made 123 000 new
    vectors in 3960 steps). That is how moving markers work through Exudyn's Python interface
    (there is no moving-marker item), and ~0.1 µs an allocation is nothing against a step, so the
    warning says nothing here. ``exudyn.solver.solverCheckMemoryAllocations`` is not read by
    Exudyn 1.13; the threshold is the switch, set to ∞ inside the block and restored after it."""
    import exudyn.solver as exu_solver
    old = exu_solver.solverCheckMemoryAllocationsThreshold
    exu_solver.solverCheckMemoryAllocationsThreshold = math.inf
    try:
        yield
    finally:
        exu_solver.solverCheckMemoryAllocationsThreshold = old


class MovingRailForce:
    """A vertical force moving along rail line ``line`` of ``body`` on the bridge.

    The force is spread with the element's own interpolation (:meth:`Line.locate_exact`: 4 cubic
    points on the beam spine, 3 on Hex20 faces) over two MarkerSuperElementPosition markers of at
    most two nodes each, and the full force acts on both: the generalised force Σ_m J_mᵀ F =
    F·Σ_k w_k φ_k is that of one marker over all points, while each marker stays small (marker cost
    grows with its node count, exudyn notes §3). The markers' positions carry no meaning; use
    the contact element (``trainmbs.contact_element``) where a contact needs the rail position.
    """

    def __init__(self, mbs: exu.MainSystem, body: BridgeBody, line: Line) -> None:
        self.mbs = mbs
        self.line = line
        self.points = line.cubic if line.cubic is not None else line.segments
        self.shape = lagrange4 if line.cubic is not None else lagrange3
        width = self.points.shape[1]
        self.parts = [slice(0, 2), slice(2, width)]
        first = [int(i) for i in self.points[0]]
        self.nodes = [first[p] for p in self.parts]
        self.markers, self.loads = [], []
        for nodes in self.nodes:
            m = mbs.AddMarker(eii.MarkerSuperElementPosition(
                bodyNumber=body.object, meshNodeNumbers=nodes, weightingFactors=[1.0] + [0.0] * (len(nodes) - 1),
                visualization=eii.VMarkerSuperElementPosition(show=False)))
            self.markers.append(m)
            self.loads.append(mbs.AddLoad(eii.LoadForceVector(markerNumber=m, loadVector=[0.0, 0.0, 0.0])))
        self.fz = 0.0

    def set_force(self, fz: float) -> None:
        """Set the vertical force [N] (up positive; 0 releases it); an unchanged value costs no
        Exudyn call."""
        fz = float(fz)
        if fz != self.fz:
            for load in self.loads:
                self.mbs.SetLoadParameter(load, "loadVector", [0.0, 0.0, fz])
            self.fz = fz

    def place(self, nodes: Sequence[int], weights: Sequence[float]) -> None:
        """Spread the force over the element points ``nodes`` with ``weights`` (one row of
        :meth:`Line.locate_exact`); the markers' nodes change only when the segment does."""
        nodes = [int(i) for i in nodes]
        w = [float(v) for v in weights]
        for j, part in enumerate(self.parts):
            if nodes[part] != self.nodes[j]:
                self.nodes[j] = nodes[part]
                self.mbs.SetMarkerParameter(self.markers[j], "meshNodeNumbers", nodes[part])
            self.mbs.SetMarkerParameter(self.markers[j], "weightingFactors", w[part])


def place_forces(forces: Sequence[MovingRailForce], s: np.ndarray, fz: np.ndarray) -> None:
    """Place the moving forces of one rail line in one call: force j at s[j] [m] with the vertical
    value fz[j] [N] (up positive) where s[j] lies on the line; released (0) where it does not
    (an axle before or after the bridge), without moving its markers."""
    if not forces:
        return
    idx, w, on = forces[0].line.locate_exact(np.asarray(s, float))
    for j, force in enumerate(forces):
        if on[j]:
            force.place(idx[j], w[j])
            force.set_force(fz[j])
        else:
            force.set_force(0.0)
