"""Horizontally curved girder (bridges/curved_beam.py) against curved-beam theory written here.

References, independent of the FE code (Euler–Bernoulli / Vlasov curved beam without warping or
rotary inertia, Yang–Yau–Wu §5.2; the same equations as Chidamparam & Leissa's review), in the
tangent frame (t, n towards the centre, z up) of an arc of radius R, s the arc length, k = nπ/L:

* out of plane, vertical deflection v and torsion φ: bending curvature κ = −v'' + φ/R, twist
  τ = φ' + v'/R (both vanish for a rigid rotation of the arc). With v = V sin ks, φ = Φ sin ks —
  exact for v = φ = M = 0 at both ends — the energy gives per n the 2 × 2 problem
      [EIy k⁴ + GJ k²/R²,  (EIy + GJ) k²/R ;  (EIy + GJ) k²/R,  EIy/R² + GJ k²] − ω² diag(m, Im),
  whose determinant EIy·GJ·k²(k² − 1/R²)² − … is the classical result;
* in plane, radial w and tangential u: strain ε = u' − w/R, curvature κ = w'' + u'/R. With
  w = W sin ks, u = U cos ks (exact for w = N = M = 0 at both ends, u free) per n
      [EA/R² + EIz k⁴,  (EA + EIz k²) k/R ;  (EA + EIz k²) k/R,  EA k² + EIz k²/R²] − ω² m I,
  plus the rigid rotation u = const about the centre (ω = 0). The girder's guided bearing holds
  u(0) = 0: the constrained modes are those of this modal model on the null space of the
  constraint row (u_j(0) of every mode) — the truncated receptance method; inextensional
  (ε = 0) limit: the classical series with u = (1/R)∫₀ˢ w;
* moving loads: the undamped response of each mode to sin(Ωt) from rest, closed form
  (sin Ωt − (Ω/ω) sin ωt)/(ω² − Ω²), then free vibration after the load has left.
"""
import math

import numpy as np
import pytest
import scipy.linalg as sl

from bridges.base.errors import DefinitionError
from bridges.curved_beam import (CurvedAxle, CurvedBeamModel, CurvedGirder, CurvedSection, build_curved_basis,
                                 curved_modes, curved_moving_loads)
from bridges.modal_basis import DeckGeometry
from bridges.modal_solver import solve_modal
from bridges.moving_loads import MovingLoadCase

# a concrete box girder (E = 34 GPa, A = 7 m², Iy = 5 m⁴, Iz = 20 m⁴, J = 10 m⁴, ρ = 2500 kg/m³ + track)
SEC = CurvedSection(EA=34e9 * 7, EIy=34e9 * 5, EIz=34e9 * 20, GJ=14.2e9 * 10, mass=20000.0, polar_mass=62500.0)
L = 30.0


# ----------------------------------------------------------------------------- references
def out_of_plane_modes(R, n_max, sec=SEC):
    """Out-of-plane modes: list of (ω [rad/s], n, V, Φ) mass-normalised (∫ m v² + Im φ² = 1)."""
    out = []
    for n in range(1, n_max + 1):
        k = n * math.pi / L
        c = (sec.EIy + sec.GJ) * k**2 / R
        K = np.array([[sec.EIy * k**4 + sec.GJ * k**2 / R**2, c], [c, sec.EIy / R**2 + sec.GJ * k**2]])
        w2, v = sl.eigh(K, np.diag([sec.mass, sec.polar_mass]))
        v = v / math.sqrt(L / 2)
        out += [(math.sqrt(w2[j]), n, v[0, j], v[1, j]) for j in range(2)]
    return out


def in_plane_modes(R, n_max, sec=SEC):
    """In-plane modes with u(0) = 0: circular frequencies ω (r) and radial shape coefficients
    (r × n_max) of w = Σ_n a_n sin(nπs/L), mass-normalised."""
    w_un, W, U, nn = [0.0], [0.0], [1 / math.sqrt(sec.mass * L)], [0]
    for n in range(1, n_max + 1):
        k = n * math.pi / L
        c = (sec.EA + sec.EIz * k**2) * k / R
        K = np.array([[sec.EA / R**2 + sec.EIz * k**4, c], [c, sec.EA * k**2 + sec.EIz * k**2 / R**2]])
        w2, v = sl.eigh(K, sec.mass * np.eye(2))
        v = v / math.sqrt(L / 2)
        for j in range(2):
            w_un.append(math.sqrt(w2[j]))
            W.append(v[0, j])
            U.append(v[1, j])
            nn.append(n)
    Z = sl.null_space(np.array(U)[None, :])                  # q = Z r satisfies u(0) = 0
    w2, r = sl.eigh(Z.T @ np.diag(np.square(w_un)) @ Z)
    shape = Z @ r                                            # unconstrained modal coordinates per mode
    a = np.zeros((len(w2), n_max))
    for j, n in enumerate(nn):
        if n:
            a[:, n - 1] += shape[j] * W[j]
    return np.sqrt(np.maximum(w2, 0.0)), a


def oscillator_response(omega, b, Om, v, t):
    """Response of undamped unit-mass oscillators ω (m) [rad/s] to forcing b·sin(Ω t) (b, Ω: m)
    while 0 ≤ t ≤ L/v, free afterwards (m × nt)."""
    om, b, Om = (np.asarray(x, float)[:, None] for x in (omega, b, Om))
    T = L / v
    tt = np.minimum(t, T)[None, :]
    den = om**2 - Om**2
    q = b * (np.sin(Om * tt) - Om / om * np.sin(om * tt)) / den
    qd = b * Om * (np.cos(Om * tt) - np.cos(om * tt)) / den
    tau = np.maximum(t - T, 0.0)[None, :]
    return q * np.cos(om * tau) + qd / om * np.sin(om * tau)


def reference_histories(R, axle, v, t, n_out=2000, n_in=50):
    """Midspan vertical, radial (outward) and torsion histories of one axle at speed v. The
    out-of-plane sum is plain modal, so it needs many terms: a concentrated torque's twist
    converges as 1/n (2000 terms: 0.008 % of the peak, measured against 4000)."""
    torque = axle.vertical * axle.eccentricity + axle.radial * axle.height
    om, n, V, P = (np.array(c) for c in zip(*out_of_plane_modes(R, n_out)))
    q = oscillator_response(om, -axle.vertical * V + torque * P, n * math.pi * v / L, v, t)
    mid = np.sin(n * math.pi / 2)
    vert, tors = (mid * V) @ q, (mid * P) @ q
    om_in, a = in_plane_modes(R, n_in)
    keep = om_in > 1e-6 * om_in.max()                # the rigid rotation is not loaded (w = 0)
    om_in, a = om_in[keep], a[keep]
    radial = np.zeros_like(t)
    sin_mid = np.sin(np.arange(1, n_in + 1) * math.pi / 2)
    for k in range(n_in):                            # the radial force's k-th sine harmonic
        q_in = oscillator_response(om_in, -axle.radial * a[:, k], np.full(len(om_in), (k + 1) * math.pi * v / L), v, t)
        radial -= (a @ sin_mid) @ q_in
    return np.column_stack([vert, radial, tors])


def girder(R, elements=40, section=SEC, **kw):
    return CurvedBeamModel.assemble(CurvedGirder(radius=R, length=L, section=section, elements=elements, **kw))


# ----------------------------------------------------------------------------- frequencies
@pytest.mark.parametrize("R", [100.0, 30.0])        # θ0 = 0.3 rad (a viaduct curve) and 1 rad (strong coupling)
def test_frequencies_vs_curved_beam_series(R):
    model = girder(R)
    modes = curved_modes(model, 16)
    f, types = modes.frequencies, modes.types
    ref_out = sorted(out_of_plane_modes(R, 6))
    f_out = np.array([m[0] for m in ref_out]) / (2 * math.pi)
    f_in = in_plane_modes(R, 400)[0] / (2 * math.pi)
    fe_out = f[[t.startswith("out-of-plane") for t in types]]
    fe_in = f[[t.startswith("in-plane") for t in types]]
    assert len(fe_out) >= 6 and len(fe_in) >= 5, types
    # 40 elements: measured error ≤ 0.24 % out of plane (the 3rd torsional mode, 75 Hz) and
    # ≤ 0.05 % in plane, falling as O(Δθ²) (80 elements: 0.06 %); the in-plane series with 400
    # terms converges as 1/N (N = 200 → 400 changes it by ≤ 0.05 %). 1 % is the bound, 4×
    # the largest of these; unrolled (straight) elements put f1 1.5 % (R = 100) / 19 % (R = 30) high.
    np.testing.assert_allclose(fe_out[:6], f_out[:6], rtol=1e-2)
    np.testing.assert_allclose(fe_in[:5], f_in[:5], rtol=1e-2)
    # the labels: out-of-plane modes whose reference shape is mostly torsion (Im Φ² > m V²) are
    # "torsional", the others "vertical"; the first in-plane mode is radial
    ref_types = ["out-of-plane torsional" if SEC.polar_mass * P**2 > SEC.mass * V**2 else "out-of-plane vertical"
                 for _, _, V, P in ref_out[:6]]
    assert [t for t in types if t.startswith("out-of-plane")][:6] == ref_types
    assert [t for t in types if t.startswith("in-plane")][0] == "in-plane radial"


def inextensional_frequencies(R, n_max, sec=SEC):
    """In-plane frequencies [Hz] of the inextensional arc (ε = u' − w/R = 0) with u(0) = 0:
    u = (1/R)∫₀ˢ w, so w = Σ W_n sin k_n s carries u_n = (1 − cos k_n s)/(R k_n); the curvature
    κ = w'' + w/R² keeps the sines uncoupled in the stiffness (L/2)·EIz(k_n² − 1/R²)², the
    tangential inertia couples them: M_nm = m[δ_nm L/2 + (L + δ_nm L/2)/(R² k_n k_m)]."""
    k = np.arange(1, n_max + 1) * math.pi / L
    K = np.diag(L / 2 * sec.EIz * (k**2 - 1 / R**2) ** 2)
    M = sec.mass * (L / 2 * np.eye(n_max) + (L + L / 2 * np.eye(n_max)) / (R**2 * np.outer(k, k)))
    return np.sqrt(sl.eigh(K, M, eigvals_only=True)) / (2 * math.pi)


@pytest.mark.parametrize("R", [100.0, 30.0])
def test_inextensional_in_plane_frequencies(R):
    """A girder with a very large EA (1e15 N: EA·R²/EIz ≥ 1e6) has the inextensional arc's radial
    frequencies (the classical inextensional series, here with the guided bearing's u(0) = 0)."""
    sec = CurvedSection(EA=1e15, EIy=SEC.EIy, EIz=SEC.EIz, GJ=SEC.GJ, mass=SEC.mass, polar_mass=SEC.polar_mass)
    modes = curved_modes(girder(R, section=sec), 16)
    fe = modes.frequencies[[t == "in-plane radial" for t in modes.types]]
    # measured: 2e-5 (R = 100) / 1.6e-4 (R = 30) on the first four; the series has converged at 50
    # terms (200 change it by < 2e-9); 1 % as asked
    np.testing.assert_allclose(fe[:4], inextensional_frequencies(R, 50, sec)[:4], rtol=1e-2)


def test_straight_limit():
    """R → ∞: the simply supported straight beam, f_n = (n²π/2L²)·√(EI/m) vertically and
    laterally and (n/2L)·√(GJ/Im) in torsion."""
    model = girder(1e7)
    f = curved_modes(model, 12).frequencies
    targets = [n**2 * math.pi / (2 * L**2) * math.sqrt(SEC.EIy / SEC.mass) for n in (1, 2, 3)]
    targets += [n**2 * math.pi / (2 * L**2) * math.sqrt(SEC.EIz / SEC.mass) for n in (1, 2)]
    targets += [n / (2 * L) * math.sqrt(SEC.GJ / SEC.polar_mass) for n in (1, 2)]
    # 40 cubic elements: the bending error is O((h/λ)⁴) ≈ 1e-6, the torsion (linear) one
    # (nπh/L)²/24 = 0.03 % for n = 2 — well inside the 0.5 % asked
    for target in targets:
        assert np.min(np.abs(f - target)) / target < 5e-3, (target, f)


# ----------------------------------------------------------------------------- moving loads
def test_moving_vertical_and_radial_load_vs_modal_series():
    R, v = 100.0, 50.0
    model = girder(R)
    modes = curved_modes(model, 80)
    axle = CurvedAxle.of_mass(17000.0, v, R, eccentricity=0.75, height=2.0)   # P = 167 kN, F = 4.25 kN
    res = curved_moving_loads(model, modes, [axle], speed=v, dt=5e-4, tail=0.3)
    ref = reference_histories(R, axle, v, res.t)
    # measured: vertical 0.06 %, radial 0.009 %, torsion 0.60 % of the peak. The largest errors
    # lie in the free vibration after the axle has left: phase drift of the 50–75 Hz torsional
    # modes, whose frequency error is O((nπh/L)²) (torsion 0.46 % at 80, 0.30 % at 160 elements);
    # the reference is converged (n_in 50 → 100, n_out 2000 → 4000, dt/2: < 0.03 %). 1 % as asked.
    for i, name in enumerate(("vertical", "radial", "torsion")):
        peak = np.max(np.abs(ref[:, i]))
        err = np.max(np.abs(res.dynamic[:, i] - ref[:, i])) / peak
        assert err < 1e-2, (name, err, peak)
        assert abs(res.peak(name) - peak) / peak < 1e-2
    # loads that do something
    assert res.peak("vertical") > 5e-4 and res.peak("radial") > 1e-4 and res.peak("torsion") > 5e-5


def test_crawl_gives_static_and_amplification_one():
    R = 100.0
    model = girder(R)
    modes = curved_modes(model, 60)
    axle = CurvedAxle.of_mass(17000.0, 1.0, R, eccentricity=0.75, height=2.0)
    res = curved_moving_loads(model, modes, [axle], speed=1.0, dt=1e-2)
    # 1 m/s: Ω/ω1 = 0.0033, the undamped overshoot is ~ Ω/ω (measured 0.32 % vertical, 0.16 %
    # radial, 0.06 % torsion); a static solution off by a wrong static part fails the 1 %
    for name in ("vertical", "radial", "torsion"):
        assert abs(res.amplification(name) - 1.0) < 1e-2, (name, res.amplification(name))
    # static peak = the series' static flexibility at midspan, load at midspan (measured 2e-5)
    mid_out = out_of_plane_modes(R, 80)
    torque = axle.vertical * axle.eccentricity + axle.radial * axle.height
    uz = sum((-axle.vertical * V + torque * P) * V / w**2 for w, n, V, P in mid_out if n % 2)
    assert abs(res.peak("vertical", static=True) - abs(uz)) / abs(uz) < 1e-2


def residual(res, t_left):
    """Largest midspan vertical deflection [m] after the last axle has left at t_left [s]."""
    return float(np.max(np.abs(res.dynamic[res.t > t_left, 0])))


def test_resonance_and_cancellation_speeds():
    """Yang–Yau–Wu §5.6 (as §2.3 for straight beams): 10 equal loads at spacing d excite the first
    vertical–torsional mode resonantly at v = f1·d; a single load's free vibration vanishes at
    v = 2 f1 L/(2i + 1), so with L/d = 1.5 the resonance is cancelled. The free vibration after the
    train has left peaks at v_res (d = L) and has its minimum at v_res = v_cancel (d = 2L/3)."""
    R = 100.0
    model = girder(R, elements=20)
    modes = curved_modes(model, 10)
    f1 = modes.frequencies[0]
    out = {}
    for d in (L, 2 * L / 3):
        axles = [CurvedAxle(vertical=1e5, offset=k * d) for k in range(10)]
        v_res = f1 * d
        speeds = v_res * np.linspace(0.85, 1.15, 31)                 # 1 % steps
        amps = []
        for v in speeds:
            res = curved_moving_loads(model, modes, axles, speed=v, dt=1e-3, tail=0.6)
            amps.append(residual(res, (L + 9 * d) / v))
        out[d] = (speeds, np.array(amps), v_res)
    speeds, amps, v_res = out[L]
    # the peak sits at v_res within one speed step (1 %): on a 0.2 % grid the free vibration peaks
    # at 1.006 v_res (the single load's residual grows with v), so the largest 1 % sample is one step up
    assert abs(speeds[np.argmax(amps)] - v_res) <= 1.01 * (speeds[1] - speeds[0])
    speeds_c, amps_c, v_c = out[2 * L / 3]
    assert abs(speeds_c[np.argmin(amps_c)] - v_c) <= 1.01 * (speeds_c[1] - speeds_c[0])
    # cancelled resonance: below 10 % of the uncancelled one (measured: 1.3e-4 of it, the minimum
    # exactly at v_cancel; without the cancellation, i.e. a wrong f1 or mode shape, it is O(1))
    assert np.min(amps_c) < 0.1 * np.max(amps)


# ----------------------------------------------------------------------------- modal basis
RIGID = CurvedSection(EA=SEC.EA, EIy=SEC.EIy, EIz=SEC.EIz, GJ=SEC.GJ, mass=SEC.mass, polar_mass=SEC.polar_mass,
                      rotary_y=SEC.polar_mass * 5 / 25, rotary_z=SEC.polar_mass * 20 / 25)   # ρIy, ρIz of the box
DECK = DeckGeometry(spans=(L,), width=6.0, z_top=1.2, z_bottom=-1.2)
RAILS = ((0.75, 1.2), (-0.75, 1.2))


def rigid_motions(model):
    """Nodal DOF vectors (ndof × 6) of unit rigid translations along X, Y, Z and rotations about the
    global X, Y, Z axes through the origin, in the nodes' tangent frames."""
    out = np.zeros((model.ndof, 6))
    th = model.s / model.girder.radius
    for i, (r, a) in enumerate(zip(model.position(model.s), th)):
        # global → node frame
        q = np.array([[math.cos(a), math.sin(a), 0.0], [-math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
        for k in range(3):
            e = np.eye(3)[k]
            out[6 * i: 6 * i + 3, k] = q @ e
            out[6 * i: 6 * i + 3, 3 + k] = q @ np.cross(e, r)
            out[6 * i + 3: 6 * i + 6, 3 + k] = q @ e
    return out


def test_modal_basis_inertia_terms_match_the_assembled_mass():
    """The FFRF terms come from a mass-point quadrature; the assembled consistent mass gives the
    same integrals another way: total mass, participation Φᵀ M r and inertia rᵀ M r of the rigid
    motions r (measured: round-off, ≤ 6e-13 of the largest value)."""
    model = girder(100.0, section=RIGID)
    modes = curved_modes(model, 12)
    basis = build_curved_basis(model, modes, DECK, RAILS)
    r = rigid_motions(model)
    rmr = r.T @ (model.M @ r)
    np.testing.assert_allclose(basis.m_red, np.eye(12), atol=1e-10)
    assert abs(basis.ffrf.mass - rmr[0, 0]) < 1e-9 * rmr[0, 0]
    np.testing.assert_allclose(basis.ffrf.inertia, rmr[3:, 3:], rtol=1e-9, atol=1e-9 * np.abs(rmr[3:, 3:]).max())
    ref = r[:, :3].T @ (model.M @ modes.shapes)
    np.testing.assert_allclose(basis.ffrf.mPhitTPsi, ref, atol=1e-9 * np.abs(ref).max())


def test_modal_basis_runs_the_fast_modal_path_like_the_girder_solver():
    """An axle on track 0 (½ on each rail, symmetric: no torque) through the project's
    solve_modal on the basis = curved_moving_loads with a centred vertical load on the same
    modes: the rail lines' interpolation and the static influence values are the basis'."""
    model = girder(100.0, section=RIGID)
    modes = curved_modes(model, 30)
    basis = build_curved_basis(model, modes, DECK, RAILS)
    case = MovingLoadCase(positions=(0.0,), loads=(170e3,), speed=50.0, dt=5e-4, tail=0.2)
    res = solve_modal(basis, case)
    own = curved_moving_loads(model, modes, [CurvedAxle(vertical=170e3)], speed=50.0, dt=5e-4, tail=0.2)
    i = res.names.index("span0.mid.uz")
    assert res.dynamic.shape[0] == len(own.t)
    peak = np.max(np.abs(own.dynamic[:, 0]))
    # the rail lines' cubic through the ⅓-points is the element's Hermite cubic (shear-rigid), and
    # both integrate with the same recursion: measured 2e-14 of the peak
    assert np.max(np.abs(res.dynamic[:, i] - own.dynamic[:, 0])) < 1e-9 * peak
    assert abs(res.peak_static[i] - own.peak("vertical", static=True)) < 1e-9 * own.peak("vertical", static=True)
    # reactions: the two bearings carry the axle at crawl (static), P·(L − s)/L and P·s/L
    j, k = res.names.index("span0.start.Rz"), res.names.index("span0.end.Rz")
    np.testing.assert_allclose(res.static[:, j] + res.static[:, k], np.where(own.t * 50.0 <= L, 170e3, 0.0),
                               atol=1e-6 * 170e3)


def test_modal_basis_as_exudyn_ffrf_body():
    """The basis builds an Exudyn FFRF body (frame held): its linearised eigenvalues are the
    girder's frequencies (as tests/test_ffrf_body.py for the straight spine)."""
    from ffrf_eigen import ffrf_frequencies

    model = girder(100.0, elements=20, section=RIGID)
    basis = build_curved_basis(model, curved_modes(model, 8), DECK, RAILS)
    np.testing.assert_allclose(ffrf_frequencies(basis, 8), basis.frequencies, rtol=1e-6)


def test_modal_basis_needs_a_rigid_section():
    model = girder(100.0, elements=8)
    with pytest.raises(DefinitionError) as err:
        build_curved_basis(model, curved_modes(model, 4), DECK, RAILS)
    assert err.value.field == "section.rotary_y"


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw, field", [
    (dict(radius=0.0), "radius"), (dict(radius=-50.0), "radius"), (dict(radius=math.nan), "radius"),
    (dict(length=-1.0), "length"), (dict(elements=2), "elements"), (dict(elements=5), "elements"),
    (dict(radius=10.0, elements=20), "elements"),          # 3 rad on 20 chords: 0.15 rad each
    (dict(radius=4.0), "length"),                          # L > 2πR: the arc overlaps itself
    (dict(damping=-0.1), "damping"),
])
def test_bad_girder_names_the_field(kw, field):
    args = dict(radius=100.0, length=L, section=SEC, elements=40) | kw
    with pytest.raises(DefinitionError) as err:
        CurvedGirder(**args)
    assert err.value.field == field and err.value.allowed, str(err.value)


@pytest.mark.parametrize("field", ["EA", "EIy", "EIz", "GJ", "mass", "polar_mass", "GAz"])
def test_negative_section_value_names_the_field(field):
    values = dict(EA=1e11, EIy=1e11, EIz=1e11, GJ=1e11, mass=1e4, polar_mass=1e4) | {field: -1.0}
    with pytest.raises(DefinitionError) as err:
        CurvedSection(**values)
    assert err.value.field == field and "> 0" in err.value.allowed


def test_bad_mode_count_and_speed():
    model = girder(100.0, elements=4)
    with pytest.raises(DefinitionError, match="count"):
        curved_modes(model, 1000)
    modes = curved_modes(model, 4)
    with pytest.raises(DefinitionError, match="speed"):
        curved_moving_loads(model, modes, [CurvedAxle(vertical=1.0)], speed=0.0, dt=1e-3)
