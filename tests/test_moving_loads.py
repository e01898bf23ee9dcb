"""Moving loads on the beam spine against closed-form and independent references.

* Frýba (1972/1999) series for a single constant force crossing a simply supported EB beam, written
  here term by term: w(L/2, t) = Σ_n 2P/(mL) · [sin(nπ/2)/(ω_n² − Ω_n²)] · (sin Ω_n t − (Ω_n/ω_n) sin ω_n t),
  Ω_n = nπv/L, while the force is on the span.
* Resonance of a series of equal loads at spacing d: v = f1·d (Yang–Yau–Wu §2.6.3).
* Cancellation at L/d = 1.5 (Yang–Yau–Wu §2.6.4; Yang, Yau & Hsu 1997).
* Exudyn FFRF path vs the fast modal path on an HSLM train.
"""
import math

import numpy as np
import pytest

from bridges import BridgeDefinition, Damping, Material, Mesh, ModeSelection, Section, Track
from bridges.beam_model import build_beam_basis
from bridges.load_trains import hslm_a
from bridges.modal_solver import solve_modal
from bridges.moving_loads import MovingLoadCase

E, RHO = 30e9, 2500.0


def slender_beam(L=50.0, modes=30, zeta=0.0, element=1.0):
    """1 × 1 m rectangle: shear and rotary inertia change f1 by < 0.15 % at L = 50 m."""
    return BridgeDefinition(spans=(L,), section=Section(shape="rectangle", width=1.0, height=1.0),
                            material=Material(E=E, nu=0.2, rho=RHO), mesh=Mesh(element_length=element),
                            tracks=(Track(rail_height=0.0, rail_spacing=0.6),),
                            modes=ModeSelection(count=modes), damping=Damping(kind="modal", ratio=zeta))


def fryba(t, v, P, L, EI, m, nterms=80):
    w = np.zeros_like(t)
    on = t <= L / v
    for n in range(1, nterms + 1):
        wn = (n * math.pi / L) ** 2 * math.sqrt(EI / m)
        Om = n * math.pi * v / L
        w[on] += (2 * P / (m * L) * math.sin(n * math.pi / 2) / (wn**2 - Om**2)
                  * (np.sin(Om * t[on]) - Om / wn * np.sin(wn * t[on])))
    return w


@pytest.fixture(scope="module")
def beam50():
    return build_beam_basis(slender_beam())


@pytest.mark.parametrize("alpha", [0.05, 0.1, 0.2, 0.3, 0.5])
def test_single_moving_force_vs_fryba(beam50, alpha):
    L, EI, m, P = 50.0, E / 12, RHO, 1e5
    f1 = math.pi / (2 * L * L) * math.sqrt(EI / m)
    v = alpha * 2 * f1 * L
    r = solve_modal(beam50, MovingLoadCase((0.0,), (P,), v, tail=0.0, dt=2e-4))
    t = r.times
    w = -r.history("span0.mid.uz")            # downward deflection positive, like Frýba
    ref = fryba(t, v, P, L, EI, m)
    on = t <= L / v
    # 1 % of the peak over the whole passage (issue criterion); the FE beam differs from EB by
    # shear/rotary inertia (≈ 0.15 %) and the 1 m mesh, so 1 % is met with margin but a wrong
    # load position (one step late ≈ 0.3·α %) or a missing mode would show.
    assert np.max(np.abs(w[on] - ref[on])) < 0.01 * np.max(ref)
    assert abs(w.max() / ref.max() - 1) < 0.01
    # DAF from the exact static solution: w_static = P L³/(48 EI) (+ shear ≈ 0.1 %)
    assert abs(r.peak_static[r.names.index("span0.mid.uz")] / (P * L**3 / (48 * EI)) - 1) < 3e-3


def test_slow_crossing_gives_static_response_for_all_three_impact_factors(beam50):
    """At α = 0.005 the DAFs of deflection, moment and end shear are 1 (mode acceleration makes the
    static part exact: the truncation error of 30 modes on shear would otherwise be ~5 %)."""
    L, EI, m = 50.0, E / 12, RHO
    f1 = math.pi / (2 * L * L) * math.sqrt(EI / m)
    v = 0.005 * 2 * f1 * L
    r = solve_modal(beam50, MovingLoadCase((0.0,), (1e5,), v, tail=0.0, dt=5e-3))
    daf = r.daf
    for name in ("span0.mid.uz", "span0.mid.My", "span0.start.Rz"):
        assert abs(daf[name] - 1) < 0.01, (name, daf[name])
    k = r.names.index("span0.mid.My")
    # PL/4; the load positions are sampled every v·dt = 1.6 mm, which cuts the tip of the tent-shaped
    # influence line by at most ds/L ≈ 3e-5
    assert abs(r.peak_static[k] - 1e5 * L / 4) / (1e5 * L / 4) < 1e-4
    k = r.names.index("span0.start.Rz")
    assert abs(r.peak_static[k] - 1e5) / 1e5 < 1e-6                      # whole load over the support


def equal_loads(n, d, P=1e5):
    return tuple(i * d for i in range(n)), (P,) * n


def peak_accel(basis, positions, loads, v):
    return solve_modal(basis, MovingLoadCase(positions, loads, v, tail=0.5), keep_histories=False).peak_acceleration


def test_resonance_speed_of_equal_loads():
    L, d = 20.0, 20.0
    basis = build_beam_basis(slender_beam(L=L, modes=6, zeta=0.01, element=0.5))
    f1 = basis.frequencies[0]
    pos, loads = equal_loads(12, d)
    v_res = f1 * d
    step = 0.02 * v_res
    speeds = v_res + step * np.arange(-6, 7)
    acc = [peak_accel(basis, pos, loads, v) for v in speeds]
    # the peak falls at v = f1·d within one speed step (issue criterion)
    assert abs(speeds[int(np.argmax(acc))] - v_res) <= step + 1e-9


def test_cancellation_at_span_to_spacing_1p5():
    """Same load series at its first resonance speed v = f1·d: L/d = 1 resonates, L/d = 1.5
    cancels the first mode's free vibration — its peak acceleration is < 10 % of the L/d = 1 case.
    Only the first (symmetric) mode is kept: cancellation is a property of that mode."""
    d = 20.0
    pos, loads = equal_loads(12, d)
    res = {}
    for ratio in (1.0, 1.5):
        basis = build_beam_basis(slender_beam(L=ratio * d, modes=1, zeta=0.01, element=0.5))
        res[ratio] = peak_accel(basis, pos, loads, basis.frequencies[0] * d)
    assert res[1.5] < 0.10 * res[1.0], res


def test_exudyn_ffrf_path_matches_fast_modal_path_on_hslm():
    from bridges.exudyn_solver import solve_exudyn
    d = BridgeDefinition(spans=(15.0,), section=Section(shape="box", width=4.0, height=1.4),
                         damping=Damping(kind="en1991"), modes=ModeSelection(cutoff_frequency=30.0))
    basis = build_beam_basis(d)
    train = hslm_a(1)
    # a shortened HSLM-A1 (first 14 axles) at its 1st-mode resonance speed f1·D keeps the test short
    case = MovingLoadCase(train.positions[:14], train.loads[:14], basis.frequencies[0] * 18.0, dt=1e-3, tail=0.3)
    fast = solve_modal(basis, case)
    ex = solve_exudyn(basis, case)
    # trapezoidal rule at h = 1e-3 vs exact integration: O((ωh)²) phase error; 1 % on the peak
    # acceleration is the criterion (measured: < 0.01 %)
    assert abs(ex.peak_acceleration / fast.peak_acceleration - 1) < 0.01
    for name in ("span0.mid.uz", "span0.mid.My"):
        k = fast.names.index(name)
        assert abs(ex.peak_dynamic[k] / fast.peak_dynamic[k] - 1) < 0.01


def test_section_station_influence_lines_follow_statics():
    """Static influence at a user section x = 5 m of a 20 m simple span (lever rule): shear jumps by
    the load as it passes the cut, moment is the tent a(L−a)/L shape."""
    from bridges.moving_loads import unit_load_static
    d = BridgeDefinition(spans=(20.0,), sections=(5.0,), modes=ModeSelection(count=4),
                         section=Section(width=4.0, height=1.6))
    basis = build_beam_basis(d)
    s = np.array([1.0, 4.75, 4.999, 5.001, 5.25, 12.0, 19.0])
    v = unit_load_static(basis, 0, s, ["x5.Vz", "x5.My"])
    ra = 1 - s / 20.0
    shear = np.where(s < 5.0, ra - 1, ra)
    moment = np.where(s < 5.0, ra * 5 - (5 - s), ra * 5)
    # exact FE statics at the rail points; within an element the quadratic interpolation of the
    # (linear) influence line is exact too
    assert np.allclose(v[:, 0], shear, atol=1e-9)
    assert np.allclose(v[:, 1], moment, atol=1e-9)


def test_deck_point_history_matches_midspan_response(beam50):
    v = 0.3 * 2 * beam50.frequencies[0] * 50.0
    r = solve_modal(beam50, MovingLoadCase((0.0,), (1e5,), v, tail=0.2, dt=1e-3))
    uz, az = r.deck_point(beam50, 25.0, 0.0)
    # modal superposition vs the mode-acceleration response: equal up to the quasi-static
    # truncation of 30 modes (< 0.1 % of the peak for deflection)
    assert np.max(np.abs(uz - r.history("span0.mid.uz"))) < 1e-3 * r.peak_dynamic[0]
    # the deck-acceleration envelope point at (25, 0) holds the same modal superposition
    k = int(np.argmin(np.hypot(r.accel_points[:, 0] - 25.0, r.accel_points[:, 1])))
    assert np.isclose(np.max(np.abs(az)), r.peak_accel_per_point[k], rtol=1e-9)


# --- per-run accuracy on a coarse mesh (issue 11) ---------------------------------------------------
def coarse_span():
    """20 m simply supported 5 × 1.5 m rectangle, 1 m Timoshenko elements (Φ = 12EI/(GA_s h²) ≈ 6.5:
    shear-dominated elements), 13 modes of which 5 are vertical bending (6.2 … 132 Hz), 1 % damping."""
    return BridgeDefinition(spans=(20.0,), section=Section(shape="rectangle", width=5.0, height=1.5),
                            material=Material(E=34e9, nu=0.2, rho=2500.0), mesh=Mesh(element_length=1.0),
                            tracks=(Track(rail_height=0.0, rail_spacing=1.5),), modes=ModeSelection(count=13),
                            damping=Damping(kind="modal", ratio=0.01))


def sine_modes(basis, L):
    """The vertical bending modes of the basis as A_n sin(nπx/L): (index, n, A_n). The FE nodal
    values equal A_n sin(nπx_i/L) to round-off (asserted), so only the nodes feed the reference."""
    lines = [basis.rail_line(0, r) for r in (0, 1)]
    nodes = [np.r_[ln.segments[:, 0], ln.segments[-1, 2]] for ln in lines]
    x = basis.points[nodes[0], 0]
    out = []
    for i in range(basis.n_modes):
        uz = basis.shape_z()[nodes[0], i]
        if np.abs(uz).max() < 1e-3 * np.abs(basis.shapes[:, i]).max():
            continue                                 # lateral or axial
        if np.abs(uz - basis.shape_z()[nodes[1], i]).max() > 1e-6 * np.abs(uz).max():
            continue                                 # torsion: not excited by equal rail loads
        n = 1 + int(np.argmax([abs(uz @ np.sin(k * np.pi * x / L)) for k in range(1, 12)]))
        s = np.sin(n * np.pi * x / L)
        a = float(uz @ s / (s @ s))
        assert np.abs(uz - a * s).max() < 1e-9 * abs(a)
        out.append((i, n, a))
    return out


def sine_mode_acceleration(t, omega, zeta, n, amp, L, v, positions, loads):
    """Exact q̈_n(t) of q̈ + 2ζωq̇ + ω²q = −Σ_k P_k A sin(nπ(vt − d_k)/L) on the span, from rest.

    One axle gives the one-sided sine response s(τ) from rest, minus (−1)^n s(τ − L/v) (the same
    sine started when it leaves, which cancels the force from then on). s̈ = Im(A Ω² H e^{iΩτ}) +
    Re(c λ² e^{λτ}), H = 1/(ω² − Ω² + 2iζωΩ), λ = −ζω + iω_d, c from s(0) = ṡ(0) = 0; the sum over
    axles collapses to cumulative sums of P_k e^{−iΩt_k} and P_k e^{−λt_k} (closed form, no steps).
    """
    om = n * math.pi * v / L
    h = 1.0 / (omega**2 - om**2 + 2j * zeta * omega * om)
    sig, wd = zeta * omega, omega * math.sqrt(1 - zeta**2)
    lam = -sig + 1j * wd
    a = (amp * h).imag                               # −s_p(0), s_p = Im(−A H e^{iΩτ})
    c = a + 1j * (-sig * a - amp * om * h.real) / wd
    tk = np.asarray(positions) / v

    def one_sided(shift):
        ts = tk + shift
        k = np.searchsorted(ts, t, side="right")
        c1 = np.r_[0, np.cumsum(np.asarray(loads) * np.exp(-1j * om * ts))][k]
        c2 = np.r_[0, np.cumsum(np.asarray(loads) * np.exp(-lam * ts))][k]
        return (amp * om**2 * h * np.exp(1j * om * t) * c1).imag + (c * lam**2 * np.exp(lam * t) * c2).real

    return one_sided(0.0) - (-1) ** n * one_sided(L / v)


def reference_peaks(basis, case, r, L):
    """Peak |acceleration| at midspan and over the deck points of run ``r`` (m/s²) by exact modal
    superposition of the sine modes with the basis' frequencies, damping and nodal amplitudes
    (vertical bending: the same at every y)."""
    t = r.times
    xs = np.unique(np.r_[r.accel_points[:, 0], L / 2])
    acc = np.zeros((len(t), len(xs)))
    for i, n, amp in sine_modes(basis, L):
        qdd = sine_mode_acceleration(t, basis.omega[i], basis.damping_ratios[i], n, amp, L, case.speed,
                                     case.positions, case.loads)
        acc += np.outer(qdd, amp * np.sin(n * np.pi * xs / L))
    return np.abs(acc[:, np.argmin(np.abs(xs - L / 2))]).max(), np.abs(acc).max()


@pytest.fixture(scope="module")
def coarse():
    return build_beam_basis(coarse_span())


# the worst runs (A5/A8 at 145, A6 at 150 km/h) and the worst of this span on the old
# 3-node interpolation (A9 170, A7 175, A4 180: up to 10 % off; A10 220: 3 % even at 0.5 m), plus
# resonance and high-speed runs
PER_RUN = [(5, 145), (8, 145), (6, 150), (9, 170), (7, 175), (4, 180), (10, 220), (1, 250), (3, 300), (2, 420)]


def test_every_run_within_1_percent_of_exact_sine_modes_on_1m_mesh(coarse):
    """Per-run criterion: peak midspan and deck accelerations of the fast path within 1 % of the
    exact solution at every listed train/speed. Before the fix (quadratic through the element's
    interdependent field, which is nearly linear inside shear-dominated elements) the worst of
    these was 10 % off; after it the measured worst over all 570 HSLM runs is ~0.1 %. 1 % is
    the issue's criterion: the remaining differences are the cubic interpolation of the recovered
    mode (≤ 3e-4 of the 5th mode's amplitude) and the FE frequencies' own use in both."""
    from bridges.load_trains import hslm_a_all
    trains = hslm_a_all()
    worst = []
    for k, kmh in PER_RUN:
        tr = trains[k - 1]
        r = solve_modal(coarse, MovingLoadCase(tr.positions, tr.loads, kmh / 3.6))
        mid, deck = reference_peaks(coarse, MovingLoadCase(tr.positions, tr.loads, kmh / 3.6), r, 20.0)
        worst.append((abs(r.peak_midspan_acceleration / mid - 1), abs(r.peak_acceleration / deck - 1), tr.name, kmh))
    assert max(w[0] for w in worst) < 0.01, max(worst)
    assert max(w[1] for w in worst) < 0.01, max(worst, key=lambda w: w[1])


@pytest.mark.slow
def test_exudyn_moving_forces_per_run_within_1_percent_of_exact_sine_modes(coarse):
    """The Exudyn path on the worst run of the issue (A8 at 145 km/h; its first 10 axles keep it at
    ~13k steps): within 1 % of the exact solution (was +2.3 % with the 3-node markers; the
    trapezoidal rule at h = 0.2 ms adds ~0.3 %)."""
    from bridges.exudyn_solver import solve_exudyn
    from bridges.load_trains import hslm_a
    tr = hslm_a(8)
    case = MovingLoadCase(tr.positions[:10], tr.loads[:10], 145 / 3.6, dt=2e-4, tail=0.3)
    r = solve_exudyn(coarse, case)
    mid, deck = reference_peaks(coarse, case, r, 20.0)
    assert abs(r.peak_midspan_acceleration / mid - 1) < 0.01
    assert abs(r.peak_acceleration / deck - 1) < 0.01


class CountingSystem:
    """Forwards to an Exudyn MainSystem and counts marker node changes."""

    def __init__(self, mbs):
        self.mbs, self.node_changes = mbs, 0

    def __getattr__(self, name):
        return getattr(self.mbs, name)

    def SetMarkerParameter(self, marker, name, value):
        self.node_changes += name == "meshNodeNumbers"
        return self.mbs.SetMarkerParameter(marker, name, value)


def test_placed_moving_forces_give_the_modal_forces_of_the_point_sums():
    """Five forces on one rail placed in one call (two of them off the bridge, released), moved
    once within their segments and once across segments: the Exudyn static solution of the FFRF
    body is q = K_red⁻¹ F = F/ω² with F the numpy point sum (moving_loads.point_modal_forces) of
    the forces on the bridge; rtol 1e-8 (a linear static solve). Marker nodes change only when a
    force changes segment."""
    import exudyn as exu

    from bridges.ffrf import add_bridge
    from bridges.moving_contact import MovingRailForce, place_forces
    from bridges.moving_loads import point_modal_forces
    basis = build_beam_basis(slender_beam(L=20.0, modes=6))
    line = basis.rail_line(0, 0)
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    body = add_bridge(mbs, basis)
    counting = CountingSystem(mbs)
    forces = [MovingRailForce(mbs, body, line) for _ in range(5)]
    for f in forces:
        f.mbs = counting
    fz = np.array([-1e5, -2e5, -5e4, -3e5, -1e5])
    place_forces(forces, np.array([2.3, 7.1, -1.0, 15.55, 25.0]), fz)
    changes = counting.node_changes
    place_forces(forces, np.array([2.4, 7.2, -0.5, 15.6, 24.0]), fz)       # same segments (1 m elements)
    assert counting.node_changes == changes
    s = np.array([3.7, 8.3, -0.2, 19.2, 20.5])
    place_forces(forces, s, fz)
    assert counting.node_changes - changes == 2 * 3                   # 3 forces, 2 markers each
    mbs.Assemble()
    exu.SolveStatic(mbs, exu.SimulationSettings(), showHints=False, showCausingItems=False)
    q = np.asarray(mbs.GetNodeOutput(body.modal_node, exu.OutputVariableType.Coordinates))
    F = point_modal_forces(basis, [line] * 5, s[None], -fz[None])[0]
    assert np.allclose(q, F / basis.omega**2, rtol=1e-8, atol=1e-8 * np.max(np.abs(F / basis.omega**2)))
    assert [f.fz for f in forces] == [-1e5, -2e5, 0.0, -3e5, 0.0]
