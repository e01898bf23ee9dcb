"""Rails on the track layer: flexible rails on pads, sleepers and ballast (or a slab) carry the wheels,
on the bridge and on the approaches (Yang–Yau–Wu ch. 9–11: the train–rails–bridge models).

Each track that trains use gets one track-layer segment (``bridges.track_layer``: two Euler–Bernoulli
rails, rigid sleepers, pads and ballast per rail seat) from the first to the last wheel position of the
run plus ``margin``, so a train runs on and off the bridge over one continuous flexible track (no
transition inside the run; the segment's fixed ends lie where the rail's deflection has decayed).

In Exudyn the segment is one ObjectGenericODE2 with constant sparse M, K, D (no user function: Exudyn
evaluates and differentiates it in C++) over the rail node, the sleeper node and what the ballast (or
the slab's pads) rests on: under a sleeper on the bridge the deck point below it, i.e. the deck's modal
coordinates through the mode shapes interpolated at the sleeper's fixed position (constant coupling
blocks −Gᵀ k B, Bᵀ k B), plus the bridge frame's translation in an earthquake; on the approaches the
ground (the moving track body in an earthquake). The rails' self-weight and the sleepers' are loads of
the layer; on the deck they are part of its dead load (its superimposed mass), from which the deck's
modal coordinates are measured, as with rigid rails.

The wheels act on the rails: each contact's rail point is the rail element's Hermite interpolation at the
wheel (``bridges.track_layer.rail_weights``; lateral at the rail top = v − h·θx with the rail's
``head_height`` h), set per step by :meth:`ElasticSupport.place` in the contact element's rail columns;
the irregularities stay the rail's geometry (the contact offset) and the convective rates use the
rail's own slope. Moving-force cars (no wheel–rail contact) load the deck directly.
"""
from __future__ import annotations

from dataclasses import dataclass

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from bridges.base.errors import DefinitionError
from bridges.ffrf import BridgeBody
from bridges.modal_basis import ModalBasis
from bridges.track_layer import LATERAL, VERTICAL, TrackLayer, TrackLayerParams, build_track_layer

from . import contact_kernel as ck
from .consist import Train
from .feature import Feature
from .step_record import StepRecord
from .track import covered_range
from .track_support import RigidSupport
from .train_element import empty_jacobian
from .vehicle_kinds import GRAVITY

#: rigid nodes (Euler parameters) carry 7 coordinates, the translations first
RIGID_COORDINATES = 7


@dataclass
class LayerBody:
    """One track's layer in the system: the :class:`TrackLayer`, its nodes and object, the coupling
    to its base ``B`` (attachments × base coordinates [modal, frame translation, track translation])
    and, once the contact element exists, the offset ``r0`` of its rail node there."""

    track: int
    layer: TrackLayer
    rail_node: int
    sleeper_node: int | None
    object: int
    B: sp.csr_matrix
    base_nodes: list[int]
    r0: int = -1

    @property
    def n_rail(self) -> int:
        """Rail coordinates (both rails, 5 per node)."""
        return 10 * self.layer.n_nodes


def self_weight(layer: TrackLayer, B: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray]:
    """The layer's weight as loads [N]: on the layer, the consistent load of gravity on its rails and
    sleepers; on its base (``B``'s coordinates), the opposite of what the ballast hands the base under
    that weight. The weight is part of the deck's dead load (its superimposed mass), which the modal
    coordinates are measured from, as with rigid rails: so it leaves the deck at rest and the layer alone
    settles on its supports."""
    up = np.zeros(layer.n_dofs)
    up[layer.dof_table[:, 3] == 1] = 1.0                # w of rails and sleepers
    f = -GRAVITY * (layer.M @ up)
    att = layer.base_attachments
    q_sw = spsolve(layer.K.tocsc(), f)
    return f, -(B.T @ (att.k * (att.G @ q_sw)))


@dataclass(frozen=True)
class LayerRun:
    """The track layer of a run: parameters, the run's end time [s] (the segment covers every wheel
    position until then), ``margin`` [m] beyond them, the history ``points`` [m], and how it is solved:
    ``method`` "coupled" (one Exudyn body with the deck and the wheels) or "condensed"
    (``trainmbs.condensed_track``, with the run's generalized-α ``spectral_radius``)."""

    params: TrackLayerParams
    end_time: float
    margin: float = 10.0
    points: tuple[float, ...] = ()
    method: str = "condensed"
    spectral_radius: float = 0.8

    def segments(self, trains: list[Train]) -> dict[int, tuple[float, float]]:
        """[x0, x1] [m] of each track the trains use."""
        return {k: layer_segment(trains, k, self.end_time, self.margin, self.params.sleeper_spacing)
                for k in sorted({t.track for t in trains})}


def layer_segment(trains: list[Train], track: int, end_time: float, margin: float, spacing: float,
                  origin: float = 0.0) -> tuple[float, float]:
    """[x0, x1] [m] of track ``track``'s layer: every wheel position of the run during [0, end_time] s
    plus ``margin`` [m], on the sleeper grid through ``origin`` (the bridge start)."""
    lo, hi = covered_range([t for t in trains if t.track == track], end_time)
    x0 = origin + spacing * np.floor((lo - margin - origin) / spacing)
    x1 = origin + spacing * np.ceil((hi + margin - origin) / spacing)
    return float(x0), float(x1)


class ElasticSupport(RigidSupport, Feature):
    """Rails of every track in ``segments`` (track → [x0, x1] m) on layers of ``params``; the bridge
    ``bridge`` (modal basis ``basis``) and, in earthquakes, the bridge frame and the approach track
    body (``frame_node``, ``track_node``) carry them. ``points`` [m]: positions of the histories."""

    def __init__(self, mbs: exu.MainSystem, bridge: BridgeBody | None, basis: ModalBasis | None,
                 params: TrackLayerParams, segments: dict[int, tuple[float, float]],
                 frame_node: int | None = None, track_node: int | None = None,
                 points: tuple[float, ...] = ()) -> None:
        super().__init__(mbs, bridge, basis)
        self.params = params
        self.frame_node, self.track_node = frame_node, track_node
        for i, x in enumerate(points):
            if not any(x0 <= x <= x1 for x0, x1 in segments.values()):
                spans = ", ".join(f"[{x0:g}, {x1:g}]" for x0, x1 in segments.values())
                raise DefinitionError(f"track.points[{i}]", f"{x:g} m is outside the track layer of this run",
                                      f"within {spans} m (where the wheels run, plus track.margin)")
        self.layers = [self._add_layer(track, *seg) for track, seg in sorted(segments.items())]
        self._points = tuple(points)
        self._contact_layers: tuple | None = None
        self._compliance: float | None = None
        self.record = StepRecord("u", "acc", "pad", "ballast")

    # --- building -------------------------------------------------------------------------------
    def _base_columns(self) -> tuple[list[int], int, int, int]:
        """The base nodes (modal, frame, track body), their coordinate count and the offsets of the
        frame's and the track body's translations (−1: absent)."""
        nodes, size, f0, t0 = [], 0, -1, -1
        if self.bridge is not None:
            nodes.append(self.bridge.modal_node)
            size += self.basis.n_modes
            if self.frame_node is not None:
                nodes.append(self.frame_node)
                f0, size = size, size + RIGID_COORDINATES
        if self.track_node is not None:
            nodes.append(self.track_node)
            t0, size = size, size + RIGID_COORDINATES
        return nodes, size, f0, t0

    def _coupling(self, track: int, layer: TrackLayer) -> tuple[sp.csr_matrix, list[int]]:
        """B (attachments × base coordinates): each base attachment's base displacement — the deck
        point under it (modes interpolated at the rail line, the frame's translation) on the bridge,
        the approach track body's translation off it (zero on ground at rest)."""
        att = layer.base_attachments
        nodes, size, f0, t0 = self._base_columns()
        rows, cols, vals = [], [], []
        n_a = len(att.x)
        on = np.zeros(n_a, bool)
        if self.bridge is not None:
            nm = self.basis.n_modes
            shapes = np.asarray(self.basis.shapes, float).reshape(-1, 3, nm)
            lines = [self.basis.rail_line(track, r) for r in (0, 1)]

            def phi(rail: int, x: np.ndarray, comp: int) -> np.ndarray:
                idx, w, _ = lines[rail].locate_exact(x)
                return np.einsum("ak,akm->am", w, shapes[idx, comp, :])

            for r, line in enumerate(lines):
                side = (att.y > 0) == (r == 0)
                for direction, comp in ((LATERAL, 1), (VERTICAL, 2)):
                    sel = np.flatnonzero(side & (att.direction == direction) & (att.x >= line.start)
                                         & (att.x <= line.end))
                    on[sel] = True
                    if len(sel):
                        P = phi(r, att.x[sel], comp)
                        rr, cc = np.nonzero(np.ones_like(P, bool))
                        rows.append(sel[rr]), cols.append(cc), vals.append(P[rr, cc])
                        if f0 >= 0:
                            rows.append(sel), cols.append(np.full(len(sel), f0 + comp)), vals.append(np.ones(len(sel)))
                sel = np.flatnonzero(side & (att.direction == 2) & (att.x >= line.start) & (att.x <= line.end))
                if len(sel):
                    # a pad's roll on the slab: the deck's section rotation from its two rail lines
                    on[sel] = True
                    dy = lines[0].y - lines[1].y
                    P = (phi(0, att.x[sel], 2) - phi(1, att.x[sel], 2)) / dy
                    rr, cc = np.nonzero(np.ones_like(P, bool))
                    rows.append(sel[rr]), cols.append(cc), vals.append(P[rr, cc])
        if t0 >= 0:
            for direction, comp in ((LATERAL, 1), (VERTICAL, 2)):
                sel = np.flatnonzero(~on & (att.direction == direction))
                rows.append(sel), cols.append(np.full(len(sel), t0 + comp)), vals.append(np.ones(len(sel)))
        if rows:
            B = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_a, size))
        else:
            B = sp.csr_matrix((n_a, size))
        return B, nodes

    def _add_layer(self, track: int, x0: float, x1: float) -> LayerBody:
        """The layer segment [x0, x1] of ``track`` as an Exudyn body coupled to its base."""
        layer = build_track_layer(self.params, x0, x1)
        mbs = self.mbs
        n, nr = layer.n_dofs, 10 * layer.n_nodes
        B, base_nodes = self._coupling(track, layer)
        att = layer.base_attachments
        kG, cG = sp.diags(att.k) @ att.G, sp.diags(att.c) @ att.G
        # coupled matrices over [layer | base]: the layer's K already holds Gᵀ k G
        K = sp.bmat([[layer.K, -kG.T @ B], [-B.T @ kG, B.T @ sp.diags(att.k) @ B]]).tocsr()
        D = sp.bmat([[layer.D, -cG.T @ B], [-B.T @ cG, B.T @ sp.diags(att.c) @ B]]).tocsr()
        M = sp.bmat([[layer.M, None], [None, sp.csr_matrix((B.shape[1], B.shape[1]))]]).tocsr()
        size = K.shape[0]
        f = np.concatenate(self_weight(layer, B))
        rail = mbs.AddNode(eii.NodeGenericODE2(name=f"track{track}.rails", numberOfODE2Coordinates=nr,
                                               referenceCoordinates=[0.0] * nr, initialCoordinates=[0.0] * nr,
                                               initialCoordinates_t=[0.0] * nr))
        nodes = [rail]
        sleeper = None
        if n > nr:
            ns = n - nr
            sleeper = mbs.AddNode(eii.NodeGenericODE2(name=f"track{track}.sleepers", numberOfODE2Coordinates=ns,
                                                      referenceCoordinates=[0.0] * ns, initialCoordinates=[0.0] * ns,
                                                      initialCoordinates_t=[0.0] * ns))
            nodes.append(sleeper)
        obj = mbs.AddObject(eii.ObjectGenericODE2(
            name=f"track{track}.layer", nodeNumbers=nodes + base_nodes, massMatrix=_container(M),
            stiffnessMatrix=_container(K), dampingMatrix=_container(D), forceVector=f.tolist(),
            jacobianUserFunction=empty_jacobian(size), visualization=eii.VObjectGenericODE2(show=False)))
        return LayerBody(track, layer, rail, sleeper, obj, B, base_nodes)

    def rail_sag(self, wheel_load: float) -> float:
        """Static vertical rail deflection [m] under ``wheel_load`` [N] at mid-segment of the first
        layer (base fixed; a single wheel: the starting point of the static solution)."""
        if self._compliance is None:
            L = self.layers[0].layer
            i = L.rail_dof(0, L.n_nodes // 2, 1)
            f = np.zeros(L.n_dofs)
            f[i] = 1.0
            self._compliance = float(spsolve(L.K.tocsc(), f)[i])
        return wheel_load * self._compliance

    # --- the wheels on the rails ------------------------------------------------------------------
    def rail_nodes(self, n_contacts: int = 0) -> list[tuple[int, int]]:
        """(node, coordinates) of every layer's rail node, for the contact element (of ``n_contacts``)."""
        return [(lb.rail_node, lb.n_rail) for lb in self.layers]

    def attach(self, offsets: list[int]) -> None:
        """The rail nodes' coordinate offsets in the contact element (order of :meth:`rail_nodes`)."""
        for lb, r0 in zip(self.layers, offsets):
            lb.r0 = r0

    def _tables(self, contacts: list) -> tuple:
        of_track = {lb.track: i for i, lb in enumerate(self.layers)}
        layer = np.array([of_track.get(c.track.index, -1) for c in contacts], np.int64)
        rail = np.array([c.rail for c in contacts], np.int64)
        x0 = np.array([lb.layer.x0 for lb in self.layers])
        le = np.array([lb.layer.node_x[1] - lb.layer.node_x[0] for lb in self.layers])
        nn = np.array([lb.layer.n_nodes for lb in self.layers], np.int64)
        r0 = np.array([lb.r0 for lb in self.layers], np.int64)
        qoff = np.concatenate(([0], np.cumsum([lb.n_rail for lb in self.layers])[:-1])).astype(np.int64)
        head = np.full(len(self.layers), self.params.rail.head_height)
        return layer, rail, x0, le, nn, r0, qoff, head

    def place(self, element, contacts: list, s: np.ndarray, sdot: np.ndarray, dr: np.ndarray, dry: np.ndarray,
              static: bool, t: float = 0.0) -> None:
        """Every contact on a layer acts on its rail at s [m] (rates ṡ [m/s], irregularity slopes dr,
        dry): the rail columns and weights of the element under the wheel, the convective rates with
        the rail's slope at the step start (``contact_kernel.place_on_layers``)."""
        if self._contact_layers is None:
            self._contact_layers = self._tables(contacts)
        layer, rail, x0, le, nn, r0, qoff, head = self._contact_layers
        qr = self.rail_state(static)
        ck.place_on_layers(s, sdot, layer, rail, x0, le, nn, r0, qoff, head, qr, dr, dry, element.rc, element.rw,
                           element.conv)

    def rail_state(self, static: bool) -> np.ndarray:
        """The rail coordinates of every layer at the step start, concatenated (zeros in static solutions:
        no convective rates then)."""
        if static:
            return np.zeros(sum(lb.n_rail for lb in self.layers))
        q = self.system.q()
        return np.concatenate([q[i:i + lb.n_rail] for i, lb in zip(self._rail_index, self.layers)])

    def assembled(self) -> None:
        """After Assemble: the nodes' coordinate indices, and the history rows at ``points``."""
        super().assembled()
        mbs = self.mbs
        self._rail_index = [mbs.GetNodeODE2Index(lb.rail_node) for lb in self.layers]
        self._object_index = []
        for lb in self.layers:
            nodes = mbs.GetObject(lb.object)["nodeNumbers"]
            self._object_index.append(np.concatenate([
                mbs.GetNodeODE2Index(nd) + np.arange(len(mbs.GetNode(nd)["referenceCoordinates"])) for nd in nodes]))
        self._history_maps()

    def layer_coordinates(self, i: int) -> np.ndarray:
        """Layer i's coordinates now (rails then sleepers, ``bridges.track_layer`` numbering) [m, rad]."""
        return self.system.q()[self._object_index[i][:self.layers[i].layer.n_dofs]]

    # --- drawing --------------------------------------------------------------------------------
    def vertical_displacements(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per layer, from :meth:`layer_coordinates`: the rails' vertical displacement at their nodes
        (2 × n_nodes) [m] and the sleepers' (n_sleepers; empty for a slab) [m] (the recording's)."""
        out = []
        for i, lb in enumerate(self.layers):
            L = lb.layer
            x = self.layer_coordinates(i)
            rails = np.stack([x[L.rail_dof(r, np.arange(L.n_nodes), 1)] for r in (0, 1)])
            sleepers = x[L.sleeper_dof(np.arange(len(L.sleeper_x)), 1)] if L.params.kind == "ballasted" else np.zeros(0)
            out.append((rails, sleepers))
        return out

    # --- histories ------------------------------------------------------------------------------
    def output_points(self) -> list[tuple[int, float]]:
        """(layer, x [m]) of the histories: ``points`` on every layer that holds them, or each
        bridge midspan and span joint (the ends of the spans) on the layers."""
        if self._points:
            xs = list(self._points)
        elif self.basis is not None:
            sup = sorted({float(s.x) for s in self.basis.supports})
            xs = sorted(set(sup) | {0.5 * (a + b) for a, b in zip(sup[:-1], sup[1:])})
        else:
            xs = []
        return [(i, x) for i, lb in enumerate(self.layers) for x in xs if lb.layer.x0 <= x <= lb.layer.x1]

    def _history_maps(self) -> None:
        """Sparse maps from the object coordinates of each layer to the history quantities: rail
        vertical displacement (both rails, nearest node), sleeper vertical (nearest sleeper's centre),
        pad and ballast vertical forces at that sleeper (both rails)."""
        self._maps = []
        for i, lb in enumerate(self.layers):
            L = lb.layer
            pts = [x for j, x in self.output_points() if j == i]
            size = self._history_size(i)
            rows_u = []
            for x in pts:
                node = int(np.argmin(np.abs(L.node_x - x)))
                for r in (0, 1):
                    e = np.zeros(size)
                    e[L.rail_dof(r, node, 1)] = 1.0
                    rows_u.append(e)
                sl = int(np.argmin(np.abs(L.sleeper_x - x))) if len(L.sleeper_x) else -1
                e = np.zeros(size)
                if L.params.kind == "ballasted" and sl >= 0:
                    e[L.sleeper_dof(sl, 1)] = 1.0
                rows_u.append(e)
            U = sp.csr_matrix(np.array(rows_u).reshape(-1, size))
            pad_sel = _rows_at(L.pads, L.sleeper_x, pts, VERTICAL)
            bal_sel = _rows_at(L.ballast, L.sleeper_x, pts, VERTICAL)
            pad = _force_map(L.pads, pad_sel, size, None)
            bal = _force_map(L.ballast, bal_sel, size, lb.B) if len(L.ballast.k) else \
                (sp.csr_matrix((0, size)), sp.csr_matrix((0, size)))
            self._maps.append((U, pad, bal))

    def update(self, t: float, static: bool) -> None:
        """During the run, record the histories at the state the step starts from."""
        if static or not self._maps:
            return
        self._store(float(self.mbs.systemData.GetTime(exu.ConfigurationType.StartOfStep)))

    def _history_size(self, i: int) -> int:
        """Coordinates of layer i's object (the history maps' columns)."""
        return len(self._object_index[i])

    def _layer_vectors(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per layer: its object's coordinates, rates and accelerations now."""
        q, qt, qdd = self.system.q(), self.system.qt(), self.system.qdd()
        return [(q[idx], qt[idx], qdd[idx]) for idx in self._object_index]

    def _store(self, t: float) -> None:
        u, acc, pad, bal = [], [], [], []
        for (z, zt, ztt), (U, (Pk, Pc), (Bk, Bc)) in zip(self._layer_vectors(), self._maps):
            u.append(U @ z), acc.append(U @ ztt)
            pad.append(Pk @ z + Pc @ zt), bal.append(Bk @ z + Bc @ zt)
        self.record.append(t, u=np.concatenate(u), acc=np.concatenate(acc), pad=np.concatenate(pad),
                           ballast=np.concatenate(bal))

    def finish(self) -> None:
        """Record the final state (after the solve; nothing inside a step, e.g. a flush's histories from
        the step hook: the step's end state does not exist yet)."""
        if self._maps and not self.inside_step():
            self._store(float(self.mbs.systemData.GetTime()))

    def inside_step(self) -> bool:
        """Whether the system's current coordinates are still those of the step start (called from a
        step hook, before the step is solved)."""
        sd = self.mbs.systemData
        return np.array_equal(np.asarray(sd.GetODE2Coordinates()),
                              np.asarray(sd.GetODE2Coordinates(configuration=exu.ConfigurationType.StartOfStep)))


def _rows_at(springs, sleeper_x: np.ndarray, pts: list[float], direction: int) -> np.ndarray:
    """Rows of ``springs`` in ``direction`` at the sleeper nearest each point, rail 0 then rail 1 (−1: none)."""
    out = []
    for x in pts:
        if not len(sleeper_x) or not len(springs.k):
            out += [-1, -1]
            continue
        xs = sleeper_x[int(np.argmin(np.abs(sleeper_x - x)))]
        for r in (0, 1):
            side = (springs.y > 0) if r == 0 else (springs.y < 0)
            hit = np.flatnonzero(side & (springs.direction == direction) & (np.abs(springs.x - xs) < 1e-9))
            out.append(int(hit[0]) if len(hit) else -1)
    return np.array(out, int)


def _force_map(springs, sel: np.ndarray, size: int, B: sp.csr_matrix | None) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """(stiffness, damping) maps from the object coordinates to the spring forces of rows ``sel``
    (−1: a zero row); ``B`` (the base coupling) subtracts the base displacement under each attachment
    (the ballast rows are the base attachments)."""
    n_layer = springs.G.shape[1]
    G = sp.hstack([springs.G, sp.csr_matrix((springs.G.shape[0], size - n_layer))]).tocsr()
    if B is not None:
        G = G - sp.hstack([sp.csr_matrix((B.shape[0], n_layer)), B]).tocsr()
    pick = sp.csr_matrix((np.ones(int((sel >= 0).sum())), (np.flatnonzero(sel >= 0), sel[sel >= 0])),
                         shape=(len(sel), G.shape[0]))
    return (pick @ sp.diags(springs.k) @ G).tocsr(), (pick @ sp.diags(springs.c) @ G).tocsr()


def _container(A: sp.csr_matrix) -> exu.MatrixContainer:
    A = A.tocoo()
    mc = exu.MatrixContainer()
    mc.SetWithSparseMatrixCSR(A.shape[0], A.shape[1], np.column_stack((A.row, A.col, A.data)), useDenseMatrix=False)
    return mc
