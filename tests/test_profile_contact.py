"""Per-wheel S1002/60E1 profile contact (``trainmbs.wheel_contact``) in the running model.

Low-speed limit: with the wheelset's inertia negligible (V = 1 m/s) the lateral and yaw creep balances
of a free wheelset reduce to a first-order nonlinear system in the distance x travelled, which the test
writes out and integrates separately with scipy on the single-wheel table (``wheel_table``), with its
own quasi-static load split between the loaded contact points of each wheel (Hertz per branch) and
Shen–Hedrick–Elkins saturation per contact point (the pure-Python reference functions): per contact
point b of wheel i (σ = ±1, u = σ y, normal force N_b, f = k(u)·N_b^{2/3}, f23 = k23·N_b)
    Σ [ε Fy_b cos δ_b − σ Q_b tan δ_b] = 0,   Fy_b = −f22_b (y' − ψ)/cos δ_b − f23_b φ_b,   φ_b = −σ sin δ_b / r0,
    Σ σ b ε Fx_b = 0,   Fx_b = −f11_b (−σ b ψ' − (ρ_b − ρ̄)),   ρ̄ = Σ f11 ρ / Σ f11 (free rolling),
solved for y', ψ' at every step. The rolling-radius changes ρ set the (amplitude-dependent)
kinematic wavelength, the inclined normal forces Q tan δ the decay (Wickens' gravitational-stiffness
damping; the reference without it does not decay). Tolerance 3 % of the initial amplitude over 16 m
(1.4 wavelengths) for what the reference leaves out: the inertia forces, growing with V² (with a
contact damping that stops the rig's bounce the error is 0.35 % at 0.5 m/s, 0.7 % at 1 m/s, 3.5 % at
2 m/s), the wheel-load changes of the undamped rig's vertical and roll motion (±10 % of W as the
contact passes the tread's two-point zone; +1.3 %) and the one-step lag of the yaw angle in the
lateral creepage and of the creepage magnitude in the saturation; measured 1.9 % at the test's 1 m/s, 2 ms steps."""
import exudyn as exu
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, fsolve
from wheelset_rig import B, R0, W, rig_settings, wheelset_rig

from trainmbs.consist import SpeedProfile
from trainmbs.creep import linear_creep_forces_scalar, shen_hedrick_elkins_scalar
from trainmbs.vehicle_types import GRAVITY
from trainmbs.wheel_rail.wheel_table import wheel_table


def _wheel_state(tab, u):
    """Quasi-static load split of one wheel over the table's contact branches at lateral position u:
    the centre height that carries W (Hertz per branch, vertical force C cos^2.5 δ · δz^1.5), and per
    branch the vertical force F_v, normal force N, slope h′, δ and ρ."""
    col = {k: np.array([np.interp(u, tab.y, getattr(tab, k)[:, b]) for b in range(tab.n_branches)])
           for k in ("height", "slope", "delta", "rho", "hertz_G", "k11", "k22", "k23")}
    kv = col["hertz_G"] ** -1.5 * np.cos(col["delta"]) ** 2.5

    def excess(dz):
        return np.sum(kv * np.clip(col["height"] - dz, 0.0, None) ** 1.5) - W

    top = col["height"].max()
    dz = brentq(excess, top - 2e-3, top)
    fv = kv * np.clip(col["height"] - dz, 0.0, None) ** 1.5
    col["N"] = fv / np.cos(col["delta"])
    col["fv"] = fv
    return col


def low_speed_limit(tab, x, amp, mu=0.3):
    """The first-order reference of the module docstring, integrated over the distances x [m]: the
    creep forces of every loaded contact point saturated by Shen–Hedrick–Elkins at μN (the
    pure-Python ``shen_hedrick_elkins_scalar``), y′ and ψ′ solved from the two balances each step."""
    def rhs(_x, state):
        y, psi = state
        wheels = [(sg, _wheel_state(tab, sg * y)) for sg in (1.0, -1.0)]
        f11_all = [w["k11"] * w["N"] ** (2 / 3) for _, w in wheels]
        rm = sum(f @ w["rho"] for f, (_, w) in zip(f11_all, wheels)) / sum(f.sum() for f in f11_all)

        def balances(rates):
            yp, pp = rates
            lat = yaw = 0.0
            for (sg, w), f11 in zip(wheels, f11_all):
                n23 = w["N"] ** (2 / 3)
                for b in range(tab.n_branches):
                    if w["N"][b] <= 0:
                        continue
                    c, sn = np.cos(w["delta"][b]), np.sin(w["delta"][b])
                    xi_x = -sg * B * pp - (w["rho"][b] - rm)
                    xi_y = (yp - psi) / c
                    fx, fy, _ = linear_creep_forces_scalar(xi_x, xi_y, -sg * sn / R0, f11[b], w["k22"][b] * n23[b],
                                                           w["k23"][b] * w["N"][b], 0.0)
                    fx, fy, _ = shen_hedrick_elkins_scalar(fx, fy, 0.0, w["N"][b], mu)
                    lat += fy * c - sg * w["fv"][b] * w["slope"][b]
                    yaw += -sg * B * fx
            return lat / 1e4, yaw / 1e4

        return fsolve(balances, (psi, 0.0), xtol=1e-12)

    return solve_ivp(rhs, (0.0, x[-1]), (amp, 0.0), t_eval=x, rtol=1e-7, atol=1e-10, max_step=0.05).y[0]


@pytest.mark.slow
def test_s1002_free_wheelset_follows_the_nonlinear_low_speed_limit():
    amp, v = 3e-3, 1.0
    tab = wheel_table()
    rig = wheelset_rig(v, amp, 5e-8, wheel_table=tab)
    mbs = rig.mbs

    def pre(mbs, t):
        rig.update()
        return True

    mbs.SetPreStepUserFunction(pre)
    mbs.Assemble()
    rig.update()
    exu.SolveDynamic(mbs, rig_settings(16.0, 8000))
    _, d = rig.positions()
    x, y = d[:, 0], d[:, 1]
    ref = low_speed_limit(tab, x, amp)
    assert ref[-1000:].max() < 0.85 * amp  # the reference does decay: the inclined normal forces act
    err = np.abs(ref - y).max() / amp
    assert err < 0.03, err
    assert rig.wheels.missed == 0      # each tread branch entered the step before it touched


def test_3d_car_in_profile_mode_keeps_its_loads_and_recentres_after_a_kick():
    """An ICE3 trailer in ``lateral="profile"`` on smooth rigid track at 40 m/s (below its critical
    speed): the static wheel loads are the weight shares (F_g = 0 at the centred position, 0.1 %),
    and after a 0.2 m/s lateral kick of the car body the wheelsets move laterally (the S1002 Δr and
    F_g act) but stay inside the flange clearance and the motion decays."""
    from trainmbs.assembly import build_model, static_equilibrium
    from trainmbs.consist import Train
    from trainmbs.simulation import simulate
    from trainmbs.solver_settings import SolverSettings
    from trainmbs.vehicle_types import load_vehicle
    v = load_vehicle("ICE3-TRAILER")
    model = build_model([Train("t", (v,), 0, 1, 0.0, SpeedProfile(speed=40.0))], None, lateral="profile")
    static_equilibrium(model)
    body = [b for b in model.bodies if b.name.endswith("/body")][0]
    model.train.set_initial_velocity(body.body, 1, 0.2)
    raw = simulate(model, 2.0, SolverSettings())
    share = v.total_mass * GRAVITY / 8
    assert np.max(np.abs(raw.Q[0] / share - 1)) < 1e-3
    assert np.max(np.abs(raw.Y)) > 100.0
    n = len(raw.Y) // 4
    assert np.max(np.abs(raw.Y[-n:])) < np.max(np.abs(raw.Y[:n]))
    ws = [b for b in model.bodies if "/ws" in b.name]
    y_end = [abs(model.body_pose(b)[0][1]) for b in ws]
    assert max(y_end) < model.flange_clearance


@pytest.mark.slow
def test_profile_contact_forces_reach_the_deck_where_the_wheels_are():
    """An ICE3 trailer in ``lateral="profile"`` crosses a 25 m box girder (6 modes: vertical, lateral at
    12.3 Hz, torsion at 25.4 Hz, ...) over a 3 mm/12 m lateral rail sinusoid. The deck's modal
    coordinates from the coupled Exudyn run are compared with a modal superposition written here: the
    recorded 3D force of every wheel's contact connector on its rail (normal, lateral creep and flange
    forces, longitudinal creep), projected on the mode shapes at the contact point and integrated with
    the basis' own modal damping (scipy, force linear between samples), the constant loads taken from
    the static start. Tolerance 3 % of each mode's peak: the generalized-α integration (ρ∞ = 0.8,
    1 ms; its period error at 25 Hz is (ωh)²/12 = 2 %) and 1 ms force sampling; measured 0.01–0.7 %
    (the 32.9 Hz mode largest, torsion 0.5 %). Without the lateral components of the wheel forces the lateral mode's
    superposition misses by more than 50 % (asserted), so the test sees whether the lateral
    reactions reach the deck."""
    from scipy.interpolate import interp1d

    from bridges.beam_model import build_beam_basis
    from trainmbs.assembly import build_model, static_equilibrium
    from trainmbs.consist import Train
    from trainmbs.simulation import simulate
    from trainmbs.solver_settings import SolverSettings
    from trainmbs.vehicle_types import load_vehicle
    from test_train_bridge import BRIDGE, SPAN

    basis = build_beam_basis(BRIDGE)
    amp, wave = 3e-3, 12.0

    def alignment(track, rail, s):
        s = np.asarray(s, float)
        z = np.zeros_like(s)
        return z, z, amp * np.sin(2 * np.pi * s / wave), amp * 2 * np.pi / wave * np.cos(2 * np.pi * s / wave)

    v = 30.0
    train = Train("t", (load_vehicle("ICE3-TRAILER"),), 0, 1, -1.0, SpeedProfile(speed=v))
    model = build_model([train], basis, irregularity=alignment, lateral="profile")
    static_equilibrium(model)
    t_end = (SPAN + 2.0 + train.length) / v
    raw = simulate(model, t_end, SolverSettings())
    assert raw.status == "completed"
    t = raw.t
    n = len(basis.frequencies)
    modal_force = np.zeros((len(t), n))
    lateral_force = np.zeros((len(t), n))
    rc = model.rail_contacts
    forces = rc.recorded("force", t)        # every contact's force on its rail point, recorded each step
    for i, c in enumerate(model.contacts):
        line = c.contact.line
        f = forces[:, i]
        nodes, w, on = line.locate(raw.s[:, i])
        for comp in range(3):
            phi = np.einsum("mk,mkn->mn", w, basis.shapes[comp::3][nodes])
            modal_force += (phi * on[:, None]) * f[:, comp:comp + 1]
            if comp == 1:
                lateral_force += (phi * on[:, None]) * f[:, comp:comp + 1]
    K, D = np.diag(basis.omega ** 2), np.asarray(basis.damping_reduced)
    q0 = raw.q[0, :n]
    dyn = raw.q[:, :n] - q0

    def superpose(modal_force):
        constant = K @ q0 - modal_force[0]
        force = interp1d(t, modal_force, axis=0)

        def rhs(tt, x):
            q, qd = x[:n], x[n:]
            return np.concatenate([qd, constant + force(min(tt, t[-1])) - D @ qd - K @ q])

        ref = solve_ivp(rhs, (t[0], t[-1]), np.concatenate([q0, np.zeros(n)]), t_eval=t, rtol=1e-8,
                        atol=1e-12, max_step=2e-4).y[:n].T
        return np.max(np.abs(ref - q0 - dyn), axis=0) / np.max(np.abs(dyn), axis=0)

    err = superpose(modal_force)
    assert np.all(err < 0.03), err
    lateral = int(np.argmax(np.abs(basis.shapes[1::3]).max(axis=0)))
    assert superpose(modal_force - lateral_force)[lateral] > 0.5


def test_vertical_irregularity_gives_the_guidance_models_wheel_loads():
    """Vertical irregularities only (FRA class 6, 5–150 m) under an ICE3 trailer at 300 km/h on rigid
    track: the wheelsets stay centred, so the full contact's wheel loads must be the guidance model's
    (an independent vertical contact: one Hertz law per wheel, no lateral dynamics). The rail rises and
    falls by up to ~0.1 mm per step here, so this also checks that the per-step state and the gate of
    the contact points are taken under the rail offsets the state was solved with (with the coming
    step's offsets a loaded tread point was gated off: loads 0–190 kN against 53–88 kN). Tolerance 10 %
    of the dynamic load amplitude at any time and 4 % in RMS: the two models' normal stiffnesses differ
    (two tread points with their own Hertz constants against one G), which shifts the unsprung mass
    on its contact a little (measured 4.7 % and 1.6 %)."""
    from irregularities import IrregularityConfig
    from trainmbs.assembly import build_model, static_equilibrium
    from trainmbs.consist import Train
    from trainmbs.simulation import simulate
    from trainmbs.solver_settings import SolverSettings
    from trainmbs.track import IrregularityHook, track_profiles
    from trainmbs.vehicle_types import load_vehicle
    cfg = IrregularityConfig(kind="spectrum", spectrum="fra", track_class=6, seed=3, band=(5.0, 150.0),
                             components=("vertical",))
    train = Train("t", (load_vehicle("ICE3-TRAILER"),), 0, 1, 0.0, SpeedProfile(speed=300 / 3.6))
    loads = {}
    for lateral in ("guidance", "profile"):
        model = build_model([train], None, irregularity=IrregularityHook(track_profiles(cfg, [train], 1.5)),
                            lateral=lateral)
        static_equilibrium(model)
        raw = simulate(model, 1.5, SolverSettings())
        assert raw.status == "completed"
        loads[lateral] = raw.Q
    g, p = loads["guidance"], loads["profile"]
    dynamic = g - g[0]
    assert np.abs(dynamic).max() > 10e3                      # the irregularity does load the wheels
    assert np.abs(p - g).max() < 0.10 * np.abs(dynamic).max()
    assert np.sqrt(np.mean((p - g) ** 2)) < 0.04 * np.sqrt(np.mean(dynamic ** 2))
    assert model.wheel_rail.profile.missed == 0


def test_wheelset_dropped_on_the_rails_peaks_at_the_hertz_energy_balance():
    """A wheelset dropped from 1 mm onto S1002/60E1 at y = 0 (rolling at 1 m/s): the peak wheel load
    of the impact follows from the energy balance of each wheel's half mass m on its contact points
    (the tread's two, 7.5 µm apart, each a Hertz spring F = kv·(x − g)^1.5 with kv = G^(−3/2) cos^2.5 δ
    from the table columns): m g (h + x_max) = Σ ∫ F dx, F_max = Σ kv (x_max − g)^1.5. This checks the
    law's normal force in a fast approach and that the per-step gate lets the tread points into the
    step in time (none found already in penetration). Tolerance 1 %: time step 20 µs, about 90 steps
    per half period of the impact (peak sampling < 0.1 %), no contact damping, the creep forces' vertical
    parts (σ F_y sin δ) vanish at the centred, free-rolling wheelset."""
    drop, tab = 1e-3, wheel_table()
    rig = wheelset_rig(1.0, 0.0, 5e-8, wheel_table=tab)
    mbs, node = rig.mbs, rig.body["nodeNumber"]
    col = _wheel_state(tab, 0.0)
    top = col["height"].max()
    z_touch = R0 + top                                         # centre height at the first touch
    q0 = list(mbs.GetNode(node)["initialCoordinates"])
    q0[rig.index(2)] = z_touch + drop - rig.train.ref[rig.body["bodyNumber"]][2]    # the wheelset's u_z
    mbs.SetNodeParameter(node, "initialCoordinates", q0)
    mbs.SetPreStepUserFunction(lambda mbs, t: (rig.update(), True)[1])
    mbs.Assemble()
    rig.update()
    s = rig_settings(0.022, 1100)
    s.solution.sensors.writePeriod = 2e-5
    exu.SolveDynamic(mbs, s)
    _, force, _ = rig.contact_rows()                       # every step: the left wheel's contact force
    peak = float(np.max(-force[:, 0, 2]))
    kv = col["hertz_G"] ** -1.5 * np.cos(col["delta"]) ** 2.5
    gap = top - col["height"]
    m = W / GRAVITY                                       # half the wheelset: W is its weight share

    def surplus(x):
        work = np.sum(kv * np.clip(x - gap, 0.0, None) ** 2.5) / 2.5
        return work - m * GRAVITY * (drop + x)

    x_max = brentq(surplus, 1e-7, 2e-3)
    expected = float(np.sum(kv * np.clip(x_max - gap, 0.0, None) ** 1.5))
    assert abs(peak / expected - 1) < 0.01, (peak, expected)
    assert rig.wheels.missed == 0
