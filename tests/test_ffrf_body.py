"""The Exudyn FFRF body of the beam spine.

References: with the frame held, Exudyn's linearised eigenvalues reproduce the FE frequencies; the
floating-frame mass terms equal integrals written here from the section properties (total mass,
centre of mass, rotational inertia about the frame origin) and the participation factors equal
Φᵀ M r computed with the assembled consistent mass matrix — a different code path from the point
quadrature that produces them.
"""
import math

import numpy as np

from bridges import BridgeDefinition, Damping, ModeSelection, Section, Track
from bridges.beam_model import BeamModel, build_beam_basis
from bridges.modal_basis import ffrf_from_mass_matrix
from bridges.reduction import support_fixed_modes

from ffrf_eigen import ffrf_frequencies

DEFN = BridgeDefinition(spans=(24.0,), section=Section(shape="box", width=4.0, height=2.0),
                        superimposed_mass=3000.0, superimposed_width=3.0, modes=ModeSelection(count=8),
                        damping=Damping(kind="modal", ratio=0.02), tracks=(Track(eccentricity=0.3),))


def test_exudyn_eigenvalues_equal_fe_frequencies():
    basis = build_beam_basis(DEFN)
    # undamped eigenvalues of the constrained system (frame fixed by the generic joint)
    assert np.allclose(ffrf_frequencies(basis, basis.n_modes), basis.frequencies, rtol=1e-6)


def test_floating_frame_inertia_terms_from_section_integrals():
    basis = build_beam_basis(DEFN)
    ff = basis.ffrf
    s, L, rho = DEFN.section, 24.0, DEFN.material.rho
    ms, ws, zs = 3000.0, 3.0, s.z_top
    m = (rho * s.area + ms) * L
    assert abs(ff.mass - m) / m < 1e-12
    assert np.allclose(ff.center_of_mass, [L / 2, 0.0, ms * zs / (rho * s.area + ms)], atol=1e-9)
    # inertia about the frame origin (x = 0 at the first bearing, on the centroid axis)
    ixx = rho * (s.inertia_y + s.inertia_z) * L + ms * L * (ws**2 / 12 + zs**2)
    iyy = (rho * s.area + ms) * L**3 / 3 + rho * s.inertia_y * L + ms * L * zs**2
    izz = (rho * s.area + ms) * L**3 / 3 + rho * s.inertia_z * L + ms * L * ws**2 / 12
    assert np.allclose(np.diag(ff.inertia), [ixx, iyy, izz], rtol=1e-10)


def test_participation_factors_equal_consistent_mass_products():
    basis = build_beam_basis(DEFN)
    model = BeamModel.assemble(DEFN)
    modes = support_fixed_modes(model.K, model.M, model.fixed, DEFN.modes).shapes
    n = model.mesh.ndof // 6
    for axis in range(3):
        r = np.zeros(model.mesh.ndof)
        r[axis::6] = 1.0              # rigid translation of every node along the axis
        gamma = modes.T @ (model.M @ r)
        assert np.allclose(basis.ffrf.mPhitTPsi[axis], gamma, atol=1e-9 * max(1.0, np.abs(gamma).max()))
    # the first vertical mode carries most of the effective mass: EB value 8/π² = 81 %
    k = int(np.argmax(np.abs(basis.ffrf.mPhitTPsi[2])))
    eff = basis.ffrf.mPhitTPsi[2, k] ** 2 / basis.ffrf.mass
    assert 0.78 < eff < 8 / math.pi**2 + 1e-3


def test_point_quadrature_equals_matrix_form_for_lumped_points():
    """ffrf_from_mass_points and ffrf_from_mass_matrix implement the same Aᵀ M B products."""
    rng = np.random.default_rng(1)
    pos = rng.normal(size=(7, 3))
    mass = rng.uniform(1, 2, size=7)
    psi = rng.normal(size=(21, 4))
    from bridges.modal_basis import ffrf_from_mass_points
    a = ffrf_from_mass_points(pos, mass, psi)
    b = ffrf_from_mass_matrix(pos.ravel(), np.diag(np.repeat(mass, 3)), psi)
    for name in ("inertia", "center_of_mass", "mPsiTildePsi", "mPsiTildePsiTilde", "mPhitTPsi",
                 "mPhitTPsiTilde", "mXRefTildePsi", "mXRefTildePsiTilde"):
        assert np.allclose(getattr(a, name), getattr(b, name)), name
    assert math.isclose(a.mass, b.mass)
