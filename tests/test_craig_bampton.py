"""Craig–Bampton reduction with the support lines as interfaces.

Independent references: (1) with the interface coordinates held, the reduced model's frequencies
are the support-fixed ones; (2) the static constraint modes reproduce a rigid-body translation
exactly (a unit settlement of all supports moves every point by one); (3) with elastic springs
attached to the interface coordinates the reduced model converges to the full FE model on elastic
bearings (eigenvalues of the full sparse system computed here)."""
import math

import numpy as np
import scipy.linalg as sla

from bridges import Bearing, BridgeDefinition, Damping, ModeSelection, Section
from bridges.beam_model import BeamModel, build_beam_basis
from bridges.reduction import eigen_solve

SEC = Section(shape="box", width=4.0, height=1.6)


def test_interfaces_held_give_support_fixed_frequencies_and_rigid_modes_are_exact():
    fixed = build_beam_basis(BridgeDefinition(spans=(20.0,), section=SEC, modes=ModeSelection(count=6),
                                              damping=Damping(kind="modal", ratio=0.0)))
    cb = build_beam_basis(BridgeDefinition(spans=(20.0,), section=SEC, damping=Damping(kind="modal", ratio=0.0),
                                           modes=ModeSelection(count=6, method="craig_bampton")))
    assert cb.n_constraint == 7          # pinned: x, y, z, θx; roller: y, z, θx
    n = cb.n_modes - cb.n_constraint
    w2 = sla.eigh(cb.k_red[:n, :n], cb.m_red[:n, :n], eigvals_only=True)
    assert np.allclose(np.sqrt(w2) / (2 * math.pi), fixed.frequencies, rtol=1e-9)
    # a unit vertical settlement of both bearings: the constraint modes' sum moves all points by 1 m
    dofs = cb.info["craig_bampton_interface_dofs"]
    z_modes = [n + i for i, d in enumerate(dofs) if d % 6 == 2]
    uz = cb.shape_z()[:, z_modes].sum(axis=1)
    assert np.allclose(uz, 1.0, atol=1e-9)


def test_reduced_model_on_springs_converges_to_full_elastic_bearing_model():
    kz = 2e9
    cb = build_beam_basis(BridgeDefinition(spans=(20.0,), section=SEC, damping=Damping(kind="modal", ratio=0.0),
                                           modes=ModeSelection(count=12, method="craig_bampton")))
    k = cb.k_red.copy()
    dofs = cb.info["craig_bampton_interface_dofs"]
    n = cb.n_modes - cb.n_constraint
    for i, d in enumerate(dofs):
        if d % 6 == 2:
            k[n + i, n + i] += kz        # a vertical spring on each vertical interface coordinate
        else:
            k[n + i, n + i] += 1e14      # keep the other interface coordinates practically rigid
    f_cb = np.sqrt(np.abs(sla.eigh(k, cb.m_red, eigvals_only=True))) / (2 * math.pi)
    elastic = BridgeDefinition(spans=(20.0,), section=SEC, damping=Damping(kind="modal", ratio=0.0),
                               modes=ModeSelection(count=3),
                               bearings=(Bearing("elastic", kz=kz), Bearing("elastic", kx=0.0, kz=kz)))
    model = BeamModel.assemble(elastic)
    free = model.free
    f_full, _ = eigen_solve(model.K[free][:, free], model.M[free][:, free], 3)
    # 12 fixed-interface modes + exact static modes: the lowest frequencies agree to < 0.1 %
    assert np.allclose(np.sort(f_cb)[:3], f_full, rtol=1e-3)


def test_section_results_of_a_settled_support_equal_the_full_fe_static_solution():
    """Mode-acceleration responses on a Craig–Bampton basis with a nonzero constraint coordinate: a
    two-span continuous girder whose middle support has settled Δ = 10 mm, carrying a static force
    P on a rail. The reduced state is the static one (q_i = F_i/ω_i², constraint coordinate Δ: the
    fixed-interface and constraint modes are K-orthogonal); the reference is the unreduced FE model
    solved here with the settlement prescribed (u = K_ff⁻¹ (f − K_fc u_c)), its midspan
    deflections and moments (element end forces) and bearing reactions (K u − f on the support
    rows). Linear superposition makes the two equal up to round-off: rtol 1e-7 of the largest value
    of each quantity. Without the constraint-mode term Σ r_b q_b the settlement part (≈ 5 mm
    deflection, MN·m moments) is missing."""
    from bridges.moving_loads import point_modal_forces, point_static
    from bridges.results import response_histories
    defn = BridgeDefinition(spans=(20.0, 20.0), continuity="continuous", section=SEC,
                            damping=Damping(kind="modal", ratio=0.0),
                            modes=ModeSelection(count=8, method="craig_bampton"))
    cb = build_beam_basis(defn)
    model = BeamModel.assemble(defn)
    mesh = model.mesh
    mid_support = int(mesh.supports[1][0])
    settle, delta = 6 * mid_support + 2, -0.01
    n = cb.n_eigen
    b = n + cb.info["craig_bampton_interface_dofs"].index(settle)
    # a 200 kN force on rail 0 at the node x = 8 m of span 0
    node = int(np.argmin(np.abs(mesh.x - 8.0)))
    P, line = 2e5, cb.rail_line(0, 0)
    s, Q = np.array([[mesh.x[node]]]), np.array([[P]])
    forces = point_modal_forces(cb, [line], s, Q)
    q = np.zeros((1, cb.n_modes))
    q[0, :n] = forces[0, :n] / cb.omega**2
    q[0, b] = delta
    names = list(cb.responses)
    got = response_histories(cb, names, q, forces, point_static(cb, [line], s, Q, names))[0]

    # the full FE static solution (torsion from the rail's offset does not couple into vertical
    # bending of the spine, so only the vertical force is applied)
    f = np.zeros(mesh.ndof)
    f[6 * node + 2] = -P
    u = np.zeros(mesh.ndof)
    u[settle] = delta
    free = model.free
    K = model.K.tocsr()
    rhs = f[free] - K[free][:, model.fixed] @ u[model.fixed]
    import scipy.sparse.linalg as spla
    u[free] = spla.spsolve(K[free][:, free].tocsc(), rhs)
    reaction = K @ u - f
    expected = {}
    for j in range(2):
        span = mesh.elements[mesh.element_span == j]
        mid = int(span[len(span) // 2 - 1, 1])
        e = int(np.nonzero(mesh.elements[:, 1] == mid)[0][0])
        a, c = mesh.elements[e]
        end_forces = model.elements[e].stiffness() @ u[np.r_[6 * a:6 * a + 6, 6 * c:6 * c + 6]]
        expected[f"span{j}.mid.uz"] = u[6 * mid + 2]
        expected[f"span{j}.mid.My"] = -end_forces[10]
        expected[f"span{j}.start.Rz"] = reaction[6 * span[0, 0] + 2]
        expected[f"span{j}.end.Rz"] = reaction[6 * span[-1, 1] + 2]
    for quantity in ("uz", "My", "Rz"):
        keys = [k for k in expected if k.endswith(quantity)]
        ref = np.array([expected[k] for k in keys])
        val = np.array([got[names.index(k)] for k in keys])
        assert np.allclose(val, ref, rtol=0, atol=1e-7 * np.max(np.abs(ref))), (quantity, keys, val, ref)
