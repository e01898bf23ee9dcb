"""The track layer condensed onto the wheels and the deck: the same rails, sleepers, pads and ballast as
``trainmbs.elastic_track`` (whose monolithic Exudyn body is the reference for this one), integrated
outside Exudyn's system by the same generalized-α scheme, with one factorization per step size.

Each step the layer's implicit step equation S_a ẍ = f − D v̂ − K x̂ (S_a = M + c_v D + c_q K, constant
for a constant step: Arnold & Brüls' generalized-α, the scheme of Exudyn's implicit solver, with the
run's ρ∞) makes its end-of-step state affine in the forces on it, x = x_free + H f with H = c_q S_a⁻¹.
The forces are the wheels' (on the rail points r = W x under each contact, Hermite weights W) and the
ballast's from the deck (Gᵀ(kB z + cB ż), deck coordinates z). Eliminating x leaves a small linear
element over [rail points, deck coordinates] — the Schur complement of the layer's step — which Exudyn
solves with the trains and the deck: F = C⁻¹(r − r_free − P z − Q ż) on the rail points (C = W H Wᵀ),
and the ballast's reaction on the deck, affine in r, z, ż. After the step the layer's state follows
from the converged forces (one back-substitution). H between two rail points comes from the layer's
Green's function, translation-invariant by sleeper bays (one table per step size, from the segment's
middle), so C costs nothing per step; the couplings to the deck (H Gᵀ k B …) are computed once per step
size. Static solutions use H = K⁻¹ the same way.

The rail points are a node of two coordinates (lateral, vertical) per contact with a negligible mass
(``RAIL_POINT_MASS``, like the Maxwell nodes of the car builder: it keeps them ODE2). The contact laws
see the rail's material velocity over the step, W ẋ = ρ r + W(v̂ − ρ x̂) with ρ = c_v/c_q (affine in
the rail point: ``vpos`` of the contact element), plus the convective rate ṡ·W′x of the rail's slope —
as the coupled body's contacts do; the rail points' own Newmark rate would oscillate (a quasi-static
coordinate) and put noise into the contact damping. Validated against the coupled body
(tests/test_elastic_track.py): wheel loads within 0.025 %, in an earthquake 0.045 %.
"""
from __future__ import annotations

from dataclasses import dataclass

import exudyn as exu
import exudyn.itemInterface as eii
import numba as nb
import numpy as np
import scipy.sparse as sp
from scipy.linalg import cho_solve_banded, cholesky_banded

from bridges.track_layer import build_track_layer

from .contact_kernel import rail_point_weights
from .elastic_track import ElasticSupport, LayerBody, self_weight

#: mass of each rail-point coordinate [kg] (negligible against the wheel loads: 1 kg × 20 m/s² = 20 N)
RAIL_POINT_MASS = 1.0
#: reach of the layer's Green's function between two rail points [m] (static decay e^(−βx), β ≈ 1 /m)
GREEN_REACH = 15.0


class BandedSolver:
    """Solves with a symmetric positive definite layer matrix S by banded Cholesky (LAPACK pbtrf/pbtrs)
    in the bay-interleaved order of ``perm`` (both rails' node dofs and the sleeper of each node next
    to each other: bandwidth ~26 instead of the rails' separate numbering), ~5× faster than a sparse LU
    of the same matrix per solve."""

    def __init__(self, S: sp.spmatrix, perm: np.ndarray) -> None:
        Sp = S.tocsr()[perm][:, perm].tocoo()
        u = int(np.max(Sp.col - Sp.row)) if Sp.nnz else 0
        ab = np.zeros((u + 1, Sp.shape[0]))
        up = Sp.col >= Sp.row
        ab[u + Sp.row[up] - Sp.col[up], Sp.col[up]] = Sp.data[up]
        self.cb = cholesky_banded(ab, lower=False)
        self.perm = perm
        self.inv = np.argsort(perm)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """S⁻¹ rhs (a vector or n × m columns)."""
        return cho_solve_banded((self.cb, False), rhs[self.perm])[self.inv]


def bay_order(layer) -> np.ndarray:
    """The layer's dofs node by node: rail 0's five, rail 1's five, then the sleeper (three) seated there."""
    order = []
    sleeper_of = {int(round((x - layer.x0) / (layer.node_x[1] - layer.node_x[0]))): j
                  for j, x in enumerate(layer.sleeper_x)} if layer.params.kind == "ballasted" else {}
    for i in range(layer.n_nodes):
        for r in (0, 1):
            order.extend(layer.rail_dof(r, i, c) for c in range(5))
        if i in sleeper_of:
            order.extend(layer.sleeper_dof(sleeper_of[i], c) for c in range(3))
    return np.array(order, np.int64)


def alpha_constants(rho: float) -> tuple[float, float, float, float]:
    """(α_m, α_f, β, γ) of generalized-α for the spectral radius ρ∞ (Chung & Hulbert; Exudyn's)."""
    am = (2.0 * rho - 1.0) / (rho + 1.0)
    af = rho / (rho + 1.0)
    g = 0.5 + af - am
    return am, af, 0.25 * (g + 0.5) ** 2, g


@dataclass
class CondensedLayer(LayerBody):
    """A :class:`LayerBody` without an Exudyn body of its own: its self-weight loads on the layer and on
    the base [N], Bᵀ (CSR), the banded solver's dof order and the base blocks Bᵀ k B, Bᵀ c B."""

    f_gravity: np.ndarray | None = None
    f_sw: np.ndarray | None = None
    Bt: sp.csr_matrix | None = None
    order: np.ndarray | None = None
    BkB: np.ndarray | None = None
    BcB: np.ndarray | None = None


@dataclass
class _StepData:
    """One layer's precomputation for one step size h [s] (h = 0: the static solution): the
    factorization, the step compliance constants c_q, c_v, the Green's table and the deck couplings."""

    h: float
    cq: float
    cv: float
    lu: object
    table: np.ndarray           # (2 rails, 2 rails, epb phases, 2K+1, 10, 10)
    reach: int
    U: np.ndarray               # H Gᵀ k B (n × nb)
    Uc: np.ndarray              # H Gᵀ c B
    Ue: np.ndarray              # H Gᵀ (k + ρc) B
    Nk: np.ndarray              # (Gᵀ (k + ρc) B)ᵀ U
    Nc: np.ndarray              # (Gᵀ (k + ρc) B)ᵀ Uc


class CondensedSupport(ElasticSupport):
    """:class:`ElasticSupport` with the layer condensed onto the rail points and the deck (module
    docstring); ``spectral_radius`` ρ∞ of the run's generalized-α."""

    def __init__(self, *args, spectral_radius: float = 0.8, **kwargs) -> None:
        self._alpha = alpha_constants(spectral_radius)
        super().__init__(*args, **kwargs)
        self._steps: dict[tuple[int, int], _StepData] = {}
        self._state: list[dict] | None = None
        self._t_state: float | None = None
        self._last: list[dict] = []
        self.n_contacts = 0
        self.object = None
        self._element = None

    # --- building -------------------------------------------------------------------------------
    def _add_layer(self, track: int, x0: float, x1: float) -> LayerBody:
        """The layer segment and its coupling to the base, without an Exudyn body of its own."""
        layer = build_track_layer(self.params, x0, x1)
        B, base_nodes = self._coupling(track, layer)
        att = layer.base_attachments
        f_gravity, f_sw = self_weight(layer, B)
        return CondensedLayer(track, layer, -1, None, -1, B, base_nodes, f_gravity=f_gravity, f_sw=f_sw,
                              Bt=B.T.tocsr(), order=bay_order(layer), BkB=(B.T @ sp.diags(att.k) @ B).toarray(),
                              BcB=(B.T @ sp.diags(att.c) @ B).toarray())

    def rail_nodes(self, n_contacts: int = 0) -> list[tuple[int, int]]:
        """The rail-point node: two coordinates (lateral, vertical) per contact."""
        self.n_contacts = n_contacts
        n = 2 * n_contacts
        self.rail_point_node = None
        if not n:
            return []
        self.rail_point_node = self.mbs.AddNode(eii.NodeGenericODE2(
            name="track.rail_points", numberOfODE2Coordinates=n, referenceCoordinates=[0.0] * n,
            initialCoordinates=[0.0] * n, initialCoordinates_t=[0.0] * n))
        return [(self.rail_point_node, n)]

    def attach(self, offsets: list[int]) -> None:
        """The rail points' offset in the contact element; the condensed element over the rail points
        and the base nodes."""
        self.r0 = offsets[0] if offsets else -1
        nodes, nb, _, _ = self._base_columns()
        self.nb = nb
        size = 2 * self.n_contacts + nb
        self.size = size
        if not size:                 # no wheel on the rails and nothing under them that moves
            return
        self._Kc, self._Dc, self._f0 = np.zeros((size, size)), np.zeros((size, size)), np.zeros(size)
        m = np.zeros(size)
        m[:2 * self.n_contacts] = RAIL_POINT_MASS
        mc = exu.MatrixContainer()
        mc.SetWithSparseMatrixCSR(size, size, np.column_stack((np.arange(2 * self.n_contacts),) * 2
                                                              + (m[:2 * self.n_contacts],)))
        self.object = self.mbs.AddObject(eii.ObjectGenericODE2(
            name="track.condensed", nodeNumbers=([self.rail_point_node] if self.n_contacts else []) + nodes, massMatrix=mc,
            forceUserFunction=self._force, jacobianUserFunction=self._jacobian,
            visualization=eii.VObjectGenericODE2(show=False)))

    def _force(self, mbs, t, itemNumber, q, q_t):
        y = np.fromiter(q, np.float64, self.size)
        yt = np.fromiter(q_t, np.float64, self.size)
        return (self._f0 - self._Kc @ y - self._Dc @ yt).tolist()

    def _jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        mc = exu.MatrixContainer()
        mc.SetWithDenseMatrix(fODE2 * self._Kc + fODE2_t * self._Dc, useDenseMatrix=False)
        return mc

    def _step_data(self, i: int, h: float) -> _StepData:
        """Layer i's factorization, Green's table and deck couplings for step h [s] (0: static)."""
        key = (i, int(round(h * 1e12)))
        if key in self._steps:
            return self._steps[key]
        lb = self.layers[i]
        L = lb.layer
        att = L.base_attachments
        am, af, beta, gamma = self._alpha
        if h > 0:
            cq = h * h * beta * (1 - af) / (1 - am)
            cv = h * gamma * (1 - af) / (1 - am)
            S = (L.M + cv * L.D + cq * L.K).tocsc()
            rho = cv / cq
            ke = att.k + rho * att.c
        else:
            cq, cv, rho = 1.0, 0.0, 0.0
            S = L.K.tocsc()
            ke = att.k
        lu = BandedSolver(S, lb.order)
        solve = (lambda rhs: cq * lu.solve(rhs))
        # Green's table from the middle of the segment, per rail and element phase within a bay
        epb = int(L.params.elements_per_bay)
        le = L.node_x[1] - L.node_x[0]
        ne = L.n_nodes - 1
        K = int(min(np.ceil(GREEN_REACH / le), ne // 2 - epb - 1))
        mid = (ne // 2) // epb * epb
        table = np.zeros((2, 2, epb, 2 * K + 1, 10, 10))
        for r in (0, 1):
            for p in range(epb):
                e = mid + p
                cols = 5 * (r * L.n_nodes + e) + np.arange(10)
                rhs = np.zeros((L.n_dofs, 10))
                rhs[cols, np.arange(10)] = 1.0
                Hcols = solve(rhs)
                for r2 in (0, 1):
                    for k in range(-K, K + 1):
                        rows = 5 * (r2 * L.n_nodes + e + k) + np.arange(10)
                        table[r, r2, p, k + K] = Hcols[rows, :]
        GkB = (att.G.T @ sp.diags(att.k) @ lb.B).toarray()
        GcB = (att.G.T @ sp.diags(att.c) @ lb.B).toarray()
        GeB = (att.G.T @ sp.diags(ke) @ lb.B).toarray()
        U = solve(GkB) if GkB.size else np.zeros((L.n_dofs, 0))
        Uc = solve(GcB) if (h > 0 and GcB.size) else np.zeros_like(U)
        Ue = solve(GeB) if GeB.size else np.zeros_like(U)
        data = _StepData(h, cq, cv, lu, table, K, U, Uc, Ue, GeB.T @ U, GeB.T @ Uc)
        self._steps[key] = data
        return data

    # --- per step --------------------------------------------------------------------------------
    def _contact_tables(self, contacts: list) -> None:
        of_track = {lb.track: i for i, lb in enumerate(self.layers)}
        self._layer_of = np.array([of_track.get(c.track.index, -1) for c in contacts], np.int64)
        self._rail_of = np.array([c.rail for c in contacts], np.int64)

    def place(self, element, contacts: list, s: np.ndarray, sdot: np.ndarray, dr: np.ndarray, dry: np.ndarray,
              static: bool, t: float = 0.0) -> None:
        """Every contact on a layer acts on its rail point (the rail-point node); before each step the
        layer's state advances to the step start (the converged forces of the step before) and the
        condensed element is set up for the coming step [t_start, t]."""
        if self._contact_layers is None:
            self._contact_tables(contacts)
            self._contact_layers = True
        self._element = element
        if self.object is None:
            return
        on = self._layer_of >= 0
        idx = np.flatnonzero(on)
        element.rc[idx, :] = -1
        element.rw[idx] = 0.0
        element.rc[idx, 0] = self.r0 + 2 * idx
        element.rc[idx, 1] = self.r0 + 2 * idx + 1
        element.rw[idx, 1, 0] = 1.0
        element.rw[idx, 2, 1] = 1.0
        # the irregularity's convective rate; the rail's own velocity terms follow in _setup
        element.conv[idx, 0] = sdot[idx] * dry[idx]
        element.conv[idx, 1] = sdot[idx] * dr[idx]
        self._sdot = sdot
        sd = self.mbs.systemData
        if static:
            h = 0.0
        else:
            t0 = float(sd.GetTime(exu.ConfigurationType.StartOfStep))
            self._advance(element, t0)
            h = float(t) - t0
            if not h > 0:
                return
        self._setup(s, h, static)

    def _advance(self, element, t0: float) -> None:
        """Bring every layer's state to the step start t0 [s]: from the static solution at the first
        step, from the previous step's condensation and its converged forces after that (a retried
        step starts from the same state: nothing to do)."""
        if self._t_state is not None and t0 <= self._t_state + 1e-12:
            return
        q, qt = self.system.q(), self.system.qt()
        am, af, beta, gamma = self._alpha
        new = []
        z, zt = q[self._base_index], qt[self._base_index]
        for i, last in enumerate(self._last):
            d = last["data"]
            x = self._response(i, q, z, zt)
            if self._state is None:           # from the static solution: at rest
                zero = np.zeros_like(x)
                new.append({"x": x, "v": zero, "xdd": zero.copy(), "a": zero.copy()})
                continue
            st = self._state[i]
            xdd = (x - last["x_hat"]) / d.cq
            v = last["v_hat"] + d.cv * xdd
            a = ((1 - af) * xdd + af * st["xdd"] - am * st["a"]) / (1 - am)
            new.append({"x": x, "v": v, "xdd": xdd, "a": a})
        self._state = new
        self._t_state = t0

    def _response(self, i: int, q: np.ndarray, z: np.ndarray, zt: np.ndarray) -> np.ndarray:
        """Layer i's coordinates at the end of the step last set up, for the rail points in q and the base
        coordinates z, ż: x_free + H(Wᵀ F) + U z + U_c ż."""
        last = self._last[i]
        d = last["data"]
        F = self._rail_forces(last, q, z, zt)
        f = np.zeros(self.layers[i].layer.n_dofs)
        np.add.at(f, last["dofs"].ravel(), np.einsum("ikc,ik->ic", last["W"], F).ravel())
        return last["x_free"] + d.cq * d.lu.solve(f) + d.U @ z + d.Uc @ zt

    def _rail_forces(self, last: dict, q: np.ndarray, z: np.ndarray, zt: np.ndarray) -> np.ndarray:
        """The forces (lateral, vertical) [N] the condensed element applied to the rail under each
        contact of a layer at the state q (its rail points), z, ż: C⁻¹(r − r_free − P z − Q ż), what the
        layer itself received (not the contact forces, which differ by the rail points' own inertia)."""
        r = q[self._rail_index_of(last["R"])]
        return (last["Ci"] @ (r - last["r_free"] - last["P"] @ z - last["Q"] @ zt)).reshape(-1, 2)

    def _rail_index_of(self, R: np.ndarray) -> np.ndarray:
        """System indices of the rail-point coordinates R (the condensed element's first rows)."""
        return self.mbs.GetNodeODE2Index(self.rail_point_node) + R

    def _setup(self, s: np.ndarray, h: float, static: bool) -> None:
        """The condensed element's matrices for the coming step (h [s]; static: H = K⁻¹)."""
        am, af, beta, gamma = self._alpha
        nc2 = 2 * self.n_contacts
        Kc, Dc, f0 = self._Kc, self._Dc, self._f0
        Kc[:], Dc[:], f0[:] = 0.0, 0.0, 0.0
        self._last = []
        for i, lb in enumerate(self.layers):
            L = lb.layer
            d = self._step_data(i, 0.0 if static else h)
            cont = np.flatnonzero(self._layer_of == i)
            if static or self._state is None and h == 0.0:
                x_hat = np.zeros(L.n_dofs)
                v_hat = np.zeros(L.n_dofs)
                x_free = d.lu.solve(lb.f_gravity)
            else:
                st = self._state[i]
                x_hat = st["x"] + h * st["v"] + h * h * (0.5 - beta) * st["a"] \
                    + h * h * beta * (af * st["xdd"] - am * st["a"]) / (1 - am)
                v_hat = st["v"] + h * (1 - gamma) * st["a"] + h * gamma * (af * st["xdd"] - am * st["a"]) / (1 - am)
                x_free = x_hat + d.cq * d.lu.solve(lb.f_gravity - L.D @ v_hat - L.K @ x_hat)
            le = L.node_x[1] - L.node_x[0]
            W, dW, dofs, elem = _weights(s[cont], self._rail_of[cont], L.x0, le, L.n_nodes, self.params.rail.head_height)
            C = _compliance(W, elem, self._rail_of[cont], int(L.params.elements_per_bay), d.table, d.reach)
            Ci = np.linalg.inv(C) if C.size else C
            r_free = np.einsum("ikc,ic->ik", W, x_free[dofs]).ravel()
            P = np.einsum("ikc,icb->ikb", W, d.U[dofs]).reshape(2 * len(cont), -1)
            Q = np.einsum("ikc,icb->ikb", W, d.Uc[dofs]).reshape(2 * len(cont), -1)
            E = np.einsum("ikc,icb->ikb", W, d.Ue[dofs]).reshape(2 * len(cont), -1)
            att = L.base_attachments
            BkB, BcB = lb.BkB, (lb.BcB if not static else 0.0)
            ke = att.k + ((d.cv / d.cq) * att.c if not static else 0.0)
            fz0 = lb.Bt @ (ke * (att.G @ x_free)) + lb.f_sw
            if not static:
                fz0 = fz0 + lb.Bt @ (att.c * (att.G @ (v_hat - (d.cv / d.cq) * x_hat)))
            R = (2 * cont[:, None] + np.arange(2)[None, :]).ravel()
            Z = nc2 + np.arange(self.nb)
            EtCi = E.T @ Ci
            Kc[np.ix_(R, R)] += Ci
            Kc[np.ix_(R, Z)] += -Ci @ P
            Kc[np.ix_(Z, R)] += -EtCi
            Kc[np.ix_(Z, Z)] += EtCi @ P - (d.Nk - BkB)
            if not static:
                Dc[np.ix_(R, Z)] += -Ci @ Q
                Dc[np.ix_(Z, Z)] += EtCi @ Q - (d.Nc - BcB)
            f0[R] += Ci @ r_free
            f0[Z] += fz0 - EtCi @ r_free
            # the rail point's material velocity over the step is affine in its position: W ẋ = ρ r +
            # W(v̂ − ρ x̂); the contact law adds the convective rate ṡ·W′x of the rail's slope at the step
            # start (and the irregularity's, already in conv)
            el = self._element
            if static:
                el.vpos[cont] = 0.0
            else:
                rho = d.cv / d.cq
                x0_ = self._state[i]["x"] if self._state is not None else x_free
                vm = np.einsum("ikc,ic->ik", W, v_hat[dofs] - rho * x_hat[dofs])
                slope = np.einsum("ikc,ic->ik", dW, x0_[dofs])
                el.vpos[cont] = rho
                el.conv[cont] += vm + self._sdot[cont, None] * slope
            self._last.append({"data": d, "x_free": x_free, "x_hat": x_hat, "v_hat": v_hat, "W": W, "dofs": dofs,
                               "contacts": cont, "R": R, "Ci": Ci, "r_free": r_free, "P": P, "Q": Q})

    def assembled(self) -> None:
        """After Assemble: the base coordinates' indices; the static condensation at the start."""
        super(ElasticSupport, self).assembled()         # the rigid support's (the modal index), not the coupled body's
        mbs = self.mbs
        nodes = [] if self.object is None else mbs.GetObject(self.object)["nodeNumbers"][1 if self.n_contacts else 0:]
        self._base_index = np.concatenate([mbs.GetNodeODE2Index(nd) + np.arange(len(mbs.GetNode(nd)["referenceCoordinates"]))
                                           for nd in nodes]) if nodes else np.zeros(0, int)
        self._object_index = [None] * len(self.layers)
        self._history_maps()

    def finish(self) -> None:
        """After the solve: the layer's state at the end of the last step, then its final record. Called
        inside a step too (the histories of a flush, from the step hook): the step's end state does
        not exist yet then (the current coordinates are still the step start's), so nothing is done."""
        if not (self._maps and self._last and self._state is not None and self._element is not None) \
                or self.inside_step():
            return
        self._advance(self._element, float(self.mbs.systemData.GetTime()))
        super().finish()

    def layer_coordinates(self, i: int) -> np.ndarray:
        """Layer i's coordinates at the last step start, or (before the run) of the static solution
        under the contact forces now."""
        if self._state is not None:
            return self._state[i]["x"]
        q = self.system.q()
        z = q[self._base_index]
        return self._response(i, q, z, np.zeros_like(z))

    # --- states for histories and drawing --------------------------------------------------------
    def _layer_vectors(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per layer: its coordinates, rates and accelerations at the last step start, followed by the
        base coordinates' (the order of the history maps)."""
        q, qt, qdd = self.system.q(), self.system.qt(), self.system.qdd()
        zb, zbt, zbb = q[self._base_index], qt[self._base_index], qdd[self._base_index]
        if self._state is None:
            return [(np.concatenate([np.zeros(lb.layer.n_dofs), zb]),) * 3 for lb in self.layers]
        return [(np.concatenate([st["x"], zb]), np.concatenate([st["v"], zbt]), np.concatenate([st["xdd"], zbb]))
                for st in self._state]

    def _history_size(self, i: int) -> int:
        return self.layers[i].layer.n_dofs + self.nb


def _weights(s: np.ndarray, rails: np.ndarray, x0: float, le: float, nn: int, head: float):
    """Per contact: W (2 × 10) of (lateral at the rail top, vertical) on its rail element and their
    x-derivatives dW [1/m], the element's ten layer dofs and the element index."""
    n = len(s)
    W = np.zeros((n, 2, 10))
    dW = np.zeros((n, 2, 10))
    dofs = np.zeros((n, 10), np.int64)
    elem = np.zeros(n, np.int64)
    _fill_weights(np.asarray(s, float), rails, x0, le, nn, head, W, dW, dofs, elem)
    return W, dW, dofs, elem


@nb.njit(cache=True)
def _fill_weights(s, rails, x0, le, nn, head, W, dW, dofs, elem):
    W3, dW3 = np.zeros((3, 10)), np.zeros((3, 10))
    for i in range(s.shape[0]):
        e = rail_point_weights(s[i], x0, le, nn, head, W3, dW3, W[i], dW[i])
        for c in range(10):
            dofs[i, c] = 5 * (rails[i] * nn + e) + c
        elem[i] = e


@nb.njit(cache=True)
def _compliance(W, elem, rails, epb, table, reach):
    """C (2n × 2n): the step compliance between the contacts' rail points from the Green's table
    (zero beyond ``reach`` elements)."""
    n = W.shape[0]
    C = np.zeros((2 * n, 2 * n))
    for i in range(n):
        for j in range(n):
            k = elem[i] - elem[j]
            if k > reach or k < -reach:
                continue
            Hb = table[rails[j], rails[i], elem[j] % epb, k + reach]
            for a in range(2):
                for b in range(2):
                    v = 0.0
                    for c in range(10):
                        if W[i, a, c] == 0.0:
                            continue
                        for d in range(10):
                            v += W[i, a, c] * Hb[c, d] * W[j, b, d]
                    C[2 * i + a, 2 * j + b] = v
    return C
