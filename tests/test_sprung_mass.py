"""Sprung mass and rigid bar crossing a simple beam vs independent modal solutions written here.

The reference integrates the Euler–Bernoulli modal equations of the beam (analytic modes
φ_n = √(2/mL)·sin(nπx/L), 10 modes) coupled with the vehicle DOFs by scipy's solve_ivp at tight
tolerance (Biggs 1964; Yang & Yau 1997, data.md §7; Yang–Yau–Wu ch. 7 for the rigid bar). The
simulated model is the Exudyn FFRF beam spine with the vehicle from the library, starting from
static equilibrium on the rigid approach.
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bridges import BridgeDefinition, Damping, Material, Mesh, ModeSelection, Section, Track
from bridges.beam_model import build_beam_basis
from trainmbs.assembly import build_model, static_equilibrium
from trainmbs.consist import SpeedProfile, Train
from trainmbs.metrics import analyse
from trainmbs.simulation import simulate
from trainmbs.solver_settings import SolverSettings
from trainmbs.vehicle_types import GRAVITY, load_vehicle

L, E, I, MPL = 25.0, 2.87e9, 2.9, 2303.0


def biggs_beam(n_modes=10):
    """The Biggs beam as a 'general' section: A = 1000 m² with ρ = m/A keeps the rotary inertia
    (ρI = 6.7 kg·m) negligible, huge shear areas remove shear flexibility: Euler–Bernoulli."""
    a = 1000.0
    sec = Section(shape="general", width=2.0, height=2.0, A=a, Iy=I, Iz=10 * I, J=10.0,
                  shear_area_y=1e6, shear_area_z=1e6)
    return BridgeDefinition(spans=(L,), section=sec, material=Material(E=E, nu=0.2, rho=MPL / a),
                            tracks=(Track(rail_height=0.0),), mesh=Mesh(element_length=0.5),
                            modes=ModeSelection(count=n_modes), damping=Damping(kind="modal", ratio=0.0))


def modal_reference(v, units, M, Iy, k, c, t_end, n=10, lead=0.0):
    """Beam modal coordinates + vehicle (bounce z and pitch θ of its CoG) under spring units at
    offsets d_j from the CoG (+ = front); the CoG is at x = v·t − lead. Returns t, midspan
    deflection (up +), CoG vertical acceleration."""
    wn = np.array([(j * math.pi / L) ** 2 * math.sqrt(E * I / MPL) for j in range(1, n + 1)])
    amp = math.sqrt(2 / (MPL * L))
    kn = np.arange(1, n + 1) * math.pi / L

    def phi(x):
        on = ((x >= 0) & (x <= L))[:, None]
        return np.where(on, amp * np.sin(np.outer(x, kn)), 0.0)

    def dphi(x):
        on = ((x >= 0) & (x <= L))[:, None]
        return np.where(on, amp * kn * np.cos(np.outer(x, kn)), 0.0)
    d = np.array(units)
    kj, cj = k / len(d), c / len(d)
    # static preload on rigid support: z0 = −Mg/k (unit springs unstressed at z = 0)
    z0 = -M * GRAVITY / k

    def rhs(t, y):
        q, qd, z, zd, th, thd = y[:n], y[n:2 * n], y[2 * n], y[2 * n + 1], y[2 * n + 2], y[2 * n + 3]
        x = v * t - lead + d
        P, dP = phi(x), dphi(x)
        w, wd = P @ q, P @ qd + v * (dP @ q)
        e = z + d * th - w
        ed = zd + d * thd - wd
        f = kj * e + cj * ed                      # unit tension (+ pulls beam up, vehicle down)
        qdd = -wn**2 * q + P.T @ f
        zdd = -M * GRAVITY / M - f.sum() / M
        thdd = -(d * f).sum() / Iy if Iy else 0.0
        return np.r_[qd, qdd, zd, zdd, thd, thdd]

    y0 = np.r_[np.zeros(2 * n), z0, 0.0, 0.0, 0.0]
    t = np.linspace(0.0, t_end, int(t_end / 1e-3) + 1)
    sol = solve_ivp(rhs, (0, t_end), y0, t_eval=t, rtol=1e-10, atol=1e-13, method="DOP853")
    q = sol.y[:n].T
    mid = q @ (amp * np.sin(np.arange(1, n + 1) * math.pi / 2))
    acc = np.array([rhs(tt, yy)[2 * n + 1] for tt, yy in zip(sol.t, sol.y.T)])
    return sol.t, mid, acc


def run_vehicle(name, v, t_end):
    basis = build_beam_basis(biggs_beam())
    veh = load_vehicle(name)
    lead = max(veh.axle_offsets())
    train = Train("t", (veh,), 0, 1, 0.0, SpeedProfile(speed=v))     # front unit enters at t = 0
    model = build_model([train], basis)
    static_equilibrium(model)
    raw = simulate(model, t_end, SolverSettings(step=1e-3, output_rate=1000.0))
    summary, ds = analyse(raw, model.basis)
    mid = ds["deck_displacement"].sel(displacement_response="span0.mid.uz").values
    acc = ds["car_body_acceleration"].isel(car=0).sel(axis="z").values
    return raw.t, mid, acc, lead


@pytest.mark.slow
def test_biggs_sprung_mass_vs_modal_solution():
    v = 100 / 3.6
    t_end = L / v
    t, mid, acc, _ = run_vehicle("BIGGS-SPRUNG-MASS", v, t_end)
    tr, mr, ar = modal_reference(v, [0.0], 5750.0, 0.0, 1595e3, 0.0, t_end)
    mr_i, ar_i = np.interp(t, tr, mr), np.interp(t, tr, ar)
    # issue criteria: 1 % of the peak deflection, 3 % of the peak vehicle acceleration; the FE
    # beam (0.5 m elements, consistent mass) differs from EB by < 0.05 % in f1, generalized-α
    # at h = 1 ms adds < 0.1 % phase error over one crossing
    assert np.max(np.abs(mid - mr_i)) < 0.01 * np.max(np.abs(mr))
    assert abs(np.max(np.abs(acc)) - np.max(np.abs(ar))) < 0.03 * np.max(np.abs(ar))
    assert np.max(np.abs(acc - ar_i)) < 0.05 * np.max(np.abs(ar))


@pytest.mark.slow
def test_rigid_bar_with_pitching_vs_modal_solution():
    veh = load_vehicle("RIGID-BAR")
    v = 100 / 3.6
    lc = veh.bogie_centre_distance / 2
    t_end = (L + 2 * lc) / v
    t, mid, acc, lead = run_vehicle("RIGID-BAR", v, t_end)
    # the reference puts the bar's centre at x = v t − lead (front unit at v t)
    tr, mr, ar = modal_reference(v, [lc, -lc], veh.car_body.mass, veh.car_body.Iyy, 2 * veh.secondary.kz,
                                 2 * veh.secondary.cz, t_end, lead=lead)
    mr_i, ar_i = np.interp(t, tr, mr), np.interp(t, tr, ar)
    # same criteria as the sprung mass (1 % deflection, 3 % acceleration peaks)
    assert np.max(np.abs(mid - mr_i)) < 0.01 * np.max(np.abs(mr))
    assert abs(np.max(np.abs(acc)) - np.max(np.abs(ar))) < 0.03 * np.max(np.abs(ar))
