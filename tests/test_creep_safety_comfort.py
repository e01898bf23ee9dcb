"""Tests of trainmbs.creep, trainmbs.safety and trainmbs.comfort against references written here.

References and tolerances:
* Kalker table points: values typed in from data.md §3.2 (ν = 0.25) and Kalker 1990 Table E.3 as
  given in CONTACT's m_hertz.linrol (ν = 0, 0.5) — exact (1e-12).  Limits a/b → 0 from the
  analytic expressions, 1e-3 relative at a/b = 1e-6.  Worked example (data.md §3.2), quoted there
  to 3 digits: 0.5 %.
* Shen–Hedrick–Elkins: closed-form values, 1e-12; small-creep ratio 1e-5; continuity 1e-8.
* Nadal, Prud'homme: data.md rounds to 0.01 / 1 kN, compared within half of that.
* Sliding means: analytic means of a step and of a sine; trapezoidal-rule error bounds stated at
  each test.
* Sperling: 2.22 from data.md (±0.005, it is rounded); other cases from the formula typed here, 1e-9.
* Weightings: ISO table values (data.md §4) within 1 %; an independent polynomial implementation
  of H(s) written here, 1e-10; time-domain sine gain vs |H| within 1 %.
* N_MV: formula with the weighted r.m.s. of sines, 1 %.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bridges.base.errors import DefinitionError
from trainmbs import comfort, creep, safety

# ============================================================================ Kalker coefficients

# (a/b, nu, (C11, C22, C23, C33)) typed from data.md §3.2 (nu = 0.25) ...
TABLE_025 = [
    (0.1, (3.31, 2.52, 0.473, 8.28)),
    (0.4, (3.53, 2.88, 0.823, 2.32)),
    (1.0, (4.12, 3.67, 1.47, 1.19)),
    (1 / 0.9, (4.22, 3.81, 1.59, 1.11)),
    (1 / 0.5, (5.10, 4.90, 2.62, 0.819)),
    (1 / 0.1, (11.7, 12.8, 14.6, 0.526)),
]
# ... and C11, C22, C23 for nu = 0 and 0.5 (Kalker 1990 Table E.3 via CONTACT m_hertz.linrol)
TABLE_0_05 = [
    (0.2, 0.0, (2.59, 2.59, 0.483)),
    (0.7, 0.5, (4.97, 3.48, 1.29)),
    (1 / 0.6, 0.0, (4.06, 4.06, 2.01)),
    (1 / 0.3, 0.5, (7.34, 7.51, 5.01)),
]


@pytest.mark.parametrize("aob, expected", TABLE_025)
def test_kalker_table_points_nu025(aob, expected):
    got = creep.kalker_coefficients(aob, 0.25)
    assert got == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("aob, nu, expected", TABLE_0_05)
def test_kalker_table_points_other_nu(aob, nu, expected):
    got = creep.kalker_coefficients(aob, nu)
    assert got[:3] == pytest.approx(expected, rel=1e-12)


def test_kalker_nu0_isotropy():
    # For nu = 0 Kalker's theory gives C11 = C22 for every ellipse: a data-integrity check.
    aob = np.r_[np.linspace(0.1, 1.0, 10), 1.0 / np.linspace(0.1, 0.9, 9)]
    c11, c22, _, _ = creep.kalker_coefficients(aob, 0.0)
    np.testing.assert_allclose(c11, c22, rtol=1e-12)


def test_kalker_interpolation_rules():
    # linear in a/b on the a <= b branch: midway between the 0.5 and 0.6 rows
    assert creep.kalker_coefficients(0.55, 0.25)[0] == pytest.approx(0.5 * (3.62 + 3.72), rel=1e-12)
    # linear in b/a on the a > b branch: b/a = 0.75 midway between the 0.8 and 0.7 rows
    assert creep.kalker_coefficients(1 / 0.75, 0.25)[1] == pytest.approx(0.5 * (3.99 + 4.21), rel=1e-12)
    # linear in nu: nu = 0.125 at the circle, between 3.40 (nu=0) and 4.12 (nu=0.25)
    assert creep.kalker_coefficients(1.0, 0.125)[0] == pytest.approx(0.5 * (3.40 + 4.12), rel=1e-12)
    # vectorised over both arguments
    c = creep.kalker_coefficients(np.array([0.55, 1.0]), np.array([0.25, 0.125]))
    np.testing.assert_allclose(c[0], [0.5 * (3.62 + 3.72), 0.5 * (3.40 + 4.12)], rtol=1e-12)


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.28, 0.5])
def test_kalker_limits_small_a_over_b(nu):
    c11, c22, c23, c33 = creep.kalker_coefficients(1e-6, nu)
    assert c11 == pytest.approx(math.pi**2 / (4 * (1 - nu)), rel=1e-3)
    assert c22 == pytest.approx(math.pi**2 / 4, rel=1e-3)
    assert c23 < 0.02                      # ∝ √g
    assert c33 > 1e4                       # ∝ 1/g


@pytest.mark.parametrize("edge", [0.1, 10.0])
def test_kalker_continuous_at_table_edges(edge):
    inside = creep.kalker_coefficients(edge, 0.28)
    for r in (edge * (1 - 1e-9), edge * (1 + 1e-9)):
        assert creep.kalker_coefficients(r, 0.28) == pytest.approx(inside, rel=1e-6)


def test_worked_example_creep_coefficients():
    # data.md §3.2: a = 6.36 mm, b = 4.78 mm (a/b = 1.33), G = 8.0e10 Pa, nu = 0.25
    C = creep.kalker_coefficients(1.33, 0.25)
    assert C == pytest.approx((4.45, 4.10, 1.85, 1.00), rel=5e-3)
    f11, f22, f23, f33 = creep.creep_coefficients(6.36e-3, 4.78e-3, 8.0e10, 0.25)
    assert f11 == pytest.approx(1.08e7, rel=5e-3)
    assert f22 == pytest.approx(9.97e6, rel=5e-3)
    assert f23 == pytest.approx(2.48e4, rel=5e-3)
    assert f33 == pytest.approx(74.0, rel=5e-3)


def test_kalker_bad_input(tmp_path):
    with pytest.raises(DefinitionError):
        creep.kalker_coefficients(0.0, 0.25)
    with pytest.raises(DefinitionError):
        creep.kalker_coefficients(1.0, 0.6)
    with pytest.raises(DefinitionError):
        creep.creep_coefficients(-1e-3, 1e-3, 8e10, 0.25)
    bad = tmp_path / "k.toml"
    bad.write_text('nu = [0.25]\na_le_b = [{ g = 0.5, C11 = [1.0] }]\na_gt_b = []\n')
    with pytest.raises(DefinitionError):
        creep.load_kalker_table(bad)


def test_custom_table_single_nu(tmp_path):
    p = tmp_path / "k.toml"
    p.write_text(
        "nu = [0.25]\n"
        "a_le_b = [{ g = 0.5, C11 = [1.0], C22 = [2.0], C23 = [3.0], C33 = [4.0] },\n"
        "          { g = 1.0, C11 = [2.0], C22 = [3.0], C23 = [4.0], C33 = [5.0] }]\n"
        "a_gt_b = [{ g = 1.0, C11 = [2.0], C22 = [3.0], C23 = [4.0], C33 = [5.0] },\n"
        "          { g = 0.5, C11 = [4.0], C22 = [5.0], C23 = [6.0], C33 = [7.0] }]\n")
    tab = creep.load_kalker_table(p)
    assert creep.kalker_coefficients(0.75, 0.25, tab) == pytest.approx((1.5, 2.5, 3.5, 4.5), rel=1e-12)
    assert creep.kalker_coefficients(1 / 0.75, 0.25, tab) == pytest.approx((3.0, 4.0, 5.0, 6.0), rel=1e-12)


# ============================================================================ creep forces

def test_linear_creep_forces_signs_and_scalar():
    f = (1.0e7, 9.0e6, 2.0e4, 70.0)
    Fx, Fy, Mz = creep.linear_creep_forces(1e-3, -2e-3, 0.05, f)
    assert (Fx, Fy, Mz) == pytest.approx((-1e4, 1.8e4 - 1e3, -40.0 - 3.5), rel=1e-12)
    rng = np.random.default_rng(1)
    xi = rng.normal(size=(3, 50)) * 1e-3
    vec = creep.linear_creep_forces(xi[0], xi[1], xi[2], f)
    for i in range(50):
        ref = creep.linear_creep_forces_scalar(xi[0, i], xi[1, i], xi[2, i], *f)
        assert [v[i] for v in vec] == pytest.approx(ref, rel=1e-12)


def test_she_closed_form_and_limits():
    mu, N = 0.3, 1.0e5
    muN = mu * N
    # beta = 1.5 along a 3-4-5 direction: F' = muN (1.5 - 0.75 + 0.125)
    F = 1.5 * muN
    Fx, Fy, Mz = creep.shen_hedrick_elkins(0.6 * F, 0.8 * F, 100.0, N, mu)
    eps = 0.875 / 1.5
    assert (Fx, Fy, Mz) == pytest.approx((0.6 * F * eps, 0.8 * F * eps, 100.0 * eps), rel=1e-12)
    # small creep: ratio F'/F = 1 - beta/3 + beta²/27 -> 1 (linear law recovered)
    for scale in (1.0, 1e-3):
        beta = math.hypot(scale, 2 * scale) / muN
        Fx, Fy, _ = creep.shen_hedrick_elkins(scale, 2 * scale, 0.0, N, mu)
        assert Fx / scale == pytest.approx(1 - beta / 3 + beta**2 / 27, rel=1e-12)
    assert Fy / (2 * scale) == pytest.approx(1.0, rel=1e-7)
    # large creep: saturated at mu N, direction kept
    Fx, Fy, _ = creep.shen_hedrick_elkins(-300 * muN, 400 * muN, 0.0, N, mu)
    assert math.hypot(Fx, Fy) == pytest.approx(muN, rel=1e-12)
    assert Fy / Fx == pytest.approx(-4 / 3, rel=1e-12)
    # unloaded wheel: no force
    assert creep.shen_hedrick_elkins(1e3, 1e3, 1.0, 0.0, mu) == (0.0, 0.0, 0.0)


def test_she_continuous_and_smooth_at_beta3():
    mu, N = 0.25, 8.0e4
    muN = mu * N

    def mag(beta):
        Fx, Fy, _ = creep.shen_hedrick_elkins(beta * muN, 0.0, 0.0, N, mu)
        return float(Fx)

    assert mag(3 - 1e-9) == pytest.approx(muN, rel=1e-8)
    assert mag(3 + 1e-9) == pytest.approx(muN, rel=1e-12)
    h = 1e-4
    slope_below = (mag(3.0) - mag(3.0 - h)) / (h * muN)
    assert abs(slope_below) < 1e-3        # dF'/dF -> 0 at beta = 3 (C1 law)
    betas = np.linspace(0, 3, 301)
    vals = np.array([mag(b) for b in betas])
    assert np.all(np.diff(vals) >= -1e-9)  # monotone


def test_she_vectorised_matches_scalar():
    rng = np.random.default_rng(7)
    n = 200
    Fx, Fy, Mz = rng.normal(size=(3, n)) * 5e4
    N = rng.uniform(-1e4, 1e5, n)
    mu = 0.3
    vx, vy, vm = creep.shen_hedrick_elkins(Fx, Fy, Mz, N, mu)
    for i in range(n):
        ref = creep.shen_hedrick_elkins_scalar(Fx[i], Fy[i], Mz[i], N[i], mu)
        assert (vx[i], vy[i], vm[i]) == pytest.approx(ref, rel=1e-12, abs=1e-9)


# ============================================================================ safety formulas

def test_nadal_values():
    assert safety.nadal_limit(math.radians(70), 0.36) == pytest.approx(1.20, abs=0.005)
    assert safety.nadal_limit(math.radians(70), 0.30) == pytest.approx(1.34, abs=0.005)
    assert safety.SafetyLimits().nadal == pytest.approx(1.20, abs=0.005)


def test_prudhomme_and_en14363():
    assert safety.prudhomme_limit(157e3) == pytest.approx(53e3, abs=500)
    assert safety.prudhomme_limit(157e3) == pytest.approx(0.85 * (10e3 + 157e3 / 3), rel=1e-12)
    # EN 14363 (ΣY)_2m with alpha = 0.85 and Q0 = P0/2 equals Prud'homme
    assert safety.en14363_sum_y_limit(78.5e3, 0.85) == pytest.approx(safety.prudhomme_limit(157e3), rel=1e-12)


def test_quotients():
    yq = safety.derailment_quotient([10.0, 5.0, 1.0], [20.0, 0.0, -1.0])
    assert yq[0] == 0.5 and np.isnan(yq[1]) and np.isnan(yq[2])
    dq = safety.wheel_unloading(np.array([[70e3, 35e3]]), np.array([70e3, 50e3]))
    np.testing.assert_allclose(dq, [[0.0, 0.3]], rtol=1e-12)
    np.testing.assert_allclose(safety.axle_lateral_force([1.0, 2.0], [3.0, -2.0]), [4.0, 0.0])
    assert safety.japan_yq_limit(0.1) == 0.8
    assert safety.japan_yq_limit(0.02) == pytest.approx(2.0, rel=1e-12)


def test_sliding_mean_step():
    # step from 0 to 1 at s = 10.005 m (between samples), samples every 0.01 m.
    s = np.arange(0, 20.0001, 0.01)
    x = (s > 10.005).astype(float)
    m = safety.sliding_mean_distance(x, s, 2.0)
    exact = np.clip((s - 10.005) / 2.0, 0.0, 1.0)
    valid = s >= 2.0
    assert np.all(np.isnan(m[~valid]))
    # linear interpolation across the jump changes the mean by at most ds/(4L)
    np.testing.assert_allclose(m[valid], exact[valid], atol=0.01 / 8 + 1e-12)


def test_sliding_mean_sine_with_accelerating_train():
    # s = 0.5 a t² sampled uniformly in time: the mean must be distance-weighted, not time-weighted.
    t = np.linspace(0, 20, 40001)
    s = 0.5 * 1.0 * t**2
    lam, L = 3.0, 2.0
    x = np.sin(2 * np.pi * s / lam)
    m = safety.sliding_mean_distance(x, s, L)
    k = 2 * np.pi / lam
    exact = (np.cos(k * (s - L)) - np.cos(k * s)) / (k * L)
    valid = s >= L
    # trapezoidal error ~ (k ds)²/12 with ds <= 0.01 m here
    np.testing.assert_allclose(m[valid], exact[valid], atol=2e-4)
    # a window of one wavelength averages a sine to zero
    m2 = safety.sliding_mean_distance(np.sin(2 * np.pi * s / 2.0), s, 2.0)
    assert np.nanmax(np.abs(m2)) < 2e-4
    # speed input gives the same distance
    np.testing.assert_allclose(safety.travelled_distance(t, t * 1.0), s, atol=1e-6)


def test_intervals_and_flange_climb():
    t = np.arange(0, 1.0, 0.001)
    mask = (t >= 0.1) & (t < 0.2) | (t >= 0.5) & (t < 0.52)
    iv = safety.find_intervals(mask, t)
    assert len(iv) == 2
    assert iv[0] == pytest.approx((0.1, 0.2), abs=1e-9)
    assert iv[1] == pytest.approx((0.5, 0.52), abs=1e-9)
    yq = np.where(mask, 1.5, 0.3)
    climbs = safety.flange_climb_intervals(yq, t, 1.2, 0.05)
    assert len(climbs) == 1 and climbs[0] == pytest.approx((0.1, 0.2), abs=1e-9)
    Q = np.where(mask, 0.0, 5e4)
    assert len(safety.wheel_lift_intervals(Q, t)) == 2


def _run(yamp: float):
    v = 50.0
    t = np.arange(0, 2.0, 1e-3)
    s = v * t
    Q0 = 70e3
    Q = np.stack([Q0 * (1 + 0.2 * np.sin(2 * np.pi * 3 * t)), Q0 * (1 - 0.2 * np.sin(2 * np.pi * 3 * t))], 1)
    Y = np.stack([yamp * np.ones_like(t), yamp * np.ones_like(t)], 1)
    return t, s, Y, Q, np.array([Q0, Q0])


def test_evaluate_pass_and_fail():
    t, s, Y, Q, Qs = _run(10e3)
    out = safety.evaluate(t, Y, Q, Qs, s=s, labels=["L", "R"], axles=[(0, 1)],
                          carbody_vertical=0.5 * np.sin(t), carbody_lateral=0.2 * np.sin(t))
    json.dumps(out, allow_nan=False)
    assert out["passed"] is True
    assert out["wheel_unloading"]["value"] == pytest.approx(0.2, rel=1e-4)
    # H = 20 kN on P0 = 140 kN: limit 0.85 (10 + 46.67) kN = 48.17 kN
    assert out["axles"][0]["H_limit_N"] == pytest.approx(0.85 * (10e3 + 140e3 / 3), rel=1e-12)
    assert out["axles"][0]["H_2m_max_N"] == pytest.approx(20e3, rel=1e-9)
    # Y/Q 2 m mean of 10 kN / (70 kN (1 ± 0.2 sin)) at 60 m spatial wavelength: ≈ 0.143/(1-0.2)
    assert out["derailment_quotient_2m"]["value"] < 0.8
    t, s, Y, Q, Qs = _run(70e3)   # Y/Q ≈ 1 -> fails (Y/Q)_2m and H
    out = safety.evaluate(t, Y, Q, Qs, speed=50.0, axles=[(0, 1)])
    assert out["passed"] is False
    assert out["derailment_quotient_2m"]["pass"] is False
    assert out["lateral_force_2m"]["pass"] is False


def test_evaluate_short_run_is_undecided():
    t = np.arange(0, 0.01, 1e-3)
    out = safety.evaluate(t, np.zeros((10, 1)), np.full((10, 1), 5e4), [5e4], speed=10.0)
    assert out["derailment_quotient_2m"]["pass"] is None and out["passed"] is None
    json.dumps(out, allow_nan=False)


def test_safety_limits_toml(tmp_path):
    lim = safety.load_safety_limits()
    assert lim == safety.SafetyLimits()
    p = tmp_path / "c.toml"
    p.write_text("[safety]\nderailment_quotent = 0.9\n")
    with pytest.raises(DefinitionError, match="did you mean"):
        safety.load_safety_limits(p)
    p.write_text("[safety]\nwheel_unloading = 1.5\n")
    with pytest.raises(DefinitionError, match="wheel_unloading"):
        safety.load_safety_limits(p)
    p.write_text("[safety]\nderailment_quotient = 1.2\n")
    assert safety.load_safety_limits(p).derailment_quotient == 1.2


# ============================================================================ Sperling

def _sine(amp, f, fs, T, phase=0.3):
    t = np.arange(int(round(T * fs))) / fs
    return amp * np.sin(2 * np.pi * f * t + phase)


def _wz_hand(a_ms2, f, F):
    return 0.896 * ((100 * a_ms2) ** 3 * F / f) ** 0.1


def test_sperling_reference_value():
    a = _sine(0.3, 1.0, 200.0, 20.0)
    assert comfort.sperling_index(a, 200.0, "vertical") == pytest.approx(2.22, abs=0.005)


def test_sperling_formula_cases():
    fs, T = 256.0, 16.0
    # lateral 0.5 m/s² at 8 Hz: F = 650/64
    a = _sine(0.5, 8.0, fs, T)
    assert comfort.sperling_index(a, fs, "lateral") == pytest.approx(_wz_hand(0.5, 8.0, 650 / 64), rel=1e-9)
    # vertical 0.2 m/s² at 10 Hz: F = 400/100
    b = _sine(0.2, 10.0, fs, T)
    w_b = _wz_hand(0.2, 10.0, 4.0)
    assert comfort.sperling_index(b, fs, "vertical") == pytest.approx(w_b, rel=1e-9)
    # two lines: (Σ Wz^10)^0.1; 25 Hz vertical has F = 1
    c = _sine(0.4, 25.0, fs, T, 1.0)
    w_c = _wz_hand(0.4, 25.0, 1.0)
    assert comfort.sperling_index(b + c, fs) == pytest.approx((w_b**10 + w_c**10) ** 0.1, rel=1e-9)
    # 40 Hz is outside the 0.5-30 Hz band: no contribution
    d = _sine(1.0, 40.0, fs, T)
    assert comfort.sperling_index(b + d, fs) == pytest.approx(w_b, rel=1e-9)
    assert comfort.sperling_wz_sine(0.3, 1.0) == pytest.approx(_wz_hand(0.3, 1.0, 0.325), rel=1e-12)


def test_sperling_grades():
    assert comfort.sperling_grade(0.9)["comfort"] == "just noticeable"
    assert comfort.sperling_grade(3.9)["running"] == "acceptable for running"
    assert comfort.sperling_grade(4.8)["running"] == "dangerous"


# ============================================================================ weightings

def _H_ref(f, p):
    """Independent polynomial form of K·Hh·Hl·Ht·Hs (data.md §4)."""
    f1, f2, f3, f4, Q4, f5, Q5, f6, Q6, K = p
    w = [2 * np.pi * x if x else 0.0 for x in (f1, f2, f3, f4, f5, f6)]
    s = 2j * np.pi * np.asarray(f, float)
    num = np.polyval([1, 0, 0], s) * w[1] ** 2 * np.polyval([1 / w[2], 1], s)
    den = (np.polyval([1, np.sqrt(2) * w[0], w[0] ** 2], s) * np.polyval([1, np.sqrt(2) * w[1], w[1] ** 2], s)
           * np.polyval([1 / w[3] ** 2, 1 / (Q4 * w[3]), 1], s))
    if f5:
        num = num * np.polyval([1 / w[4] ** 2, 1 / (Q5 * w[4]), 1], s) * (w[4] / w[5]) ** 2
        den = den * np.polyval([1 / w[5] ** 2, 1 / (Q6 * w[5]), 1], s)
    return K * num / den


PARAMS = {  # data.md §4
    "Wk": (0.4, 100, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91, 1.0),
    "Wd": (0.4, 100, 2.0, 2.0, 0.63, 0, 0, 0, 0, 1.0),
    "Wb": (0.4, 100, 16, 16, 0.55, 2.5, 0.9, 4.0, 0.95, 1.024),
    "Wc": (0.4, 100, 8, 8, 0.63, 0, 0, 0, 0, 1.0),
}


@pytest.mark.parametrize("name, f, value", [
    ("Wk", 1.0, 0.482), ("Wk", 4.0, 0.967), ("Wk", 6.3, 1.054), ("Wk", 16.0, 0.769),
    ("Wd", 1.0, 1.011), ("Wd", 2.0, 0.890),
])
def test_weighting_iso_table(name, f, value):
    assert abs(comfort.weighting_response(f, name)) == pytest.approx(value, rel=0.01)


@pytest.mark.parametrize("name", sorted(PARAMS))
def test_weighting_matches_independent_form(name):
    f = np.geomspace(0.1, 80, 60)
    np.testing.assert_allclose(comfort.weighting_response(f, name), _H_ref(f, PARAMS[name]), rtol=1e-10)


@pytest.mark.parametrize("name, f", [("Wb", 1.0), ("Wb", 6.0), ("Wb", 16.0), ("Wd", 0.8), ("Wd", 4.0),
                                     ("Wk", 10.0), ("Wc", 2.0)])
def test_time_domain_gain(name, f):
    fs = 500.0
    a = _sine(1.0, f, fs, 40.0)
    y = comfort.apply_weighting(a, fs, name)
    tail = y[int(20 * fs):]               # transients of the 0.4 Hz high-pass have decayed
    gain = np.sqrt(2 * np.mean(tail**2))
    assert gain == pytest.approx(abs(_H_ref(f, PARAMS[name])), rel=0.01)


def test_n_mv_of_sines():
    fs, T = 200.0, 300.0
    ax, ay, az = _sine(0.2, 1.0, fs, T), _sine(0.3, 2.0, fs, T), _sine(0.4, 4.0, fs, T)
    mc = comfort.mean_comfort_nmv(ax, ay, az, fs)
    assert mc.blocks == 60
    rx = 0.2 * abs(_H_ref(1.0, PARAMS["Wd"])) / np.sqrt(2)
    ry = 0.3 * abs(_H_ref(2.0, PARAMS["Wd"])) / np.sqrt(2)
    rz = 0.4 * abs(_H_ref(4.0, PARAMS["Wb"])) / np.sqrt(2)
    assert (mc.a_xp95, mc.a_yp95, mc.a_zp95) == pytest.approx((rx, ry, rz), rel=0.01)
    assert mc.n_mv == pytest.approx(6 * np.sqrt(rx**2 + ry**2 + rz**2), rel=0.01)
    assert comfort.nmv_grade(mc.n_mv) == "medium"   # ≈ 2.07
    out = comfort.evaluate_comfort(fs, vertical=az, lateral=ay, longitudinal=ax)
    json.dumps(out, allow_nan=False)
    assert out["n_mv"]["full_5min"] is True and out["n_mv"]["pass"] is True
    assert out["sperling_vertical"]["value"] == pytest.approx(_wz_hand(0.4, 4.0, 0.325 * 16), rel=1e-6)


def test_rms_blocks_and_grades():
    np.testing.assert_allclose(comfort.rms_blocks(np.full(1100, -2.0), 100.0, 5.0), [2.0, 2.0])
    with pytest.raises(DefinitionError):
        comfort.rms_blocks(np.ones(10), 100.0, 5.0)
    assert comfort.nmv_grade(0.5) == "very comfortable"
    assert comfort.nmv_grade(4.5) == "uncomfortable"
    assert comfort.nmv_grade(7.0) == "very uncomfortable"


def test_weighting_toml_errors(tmp_path):
    p = tmp_path / "w.toml"
    p.write_text("[weighting.X]\nf1 = 0.4\nf2 = 100.0\nf3 = 2.0\nf4 = 2.0\nQ4 = 0.63\nf5 = 2.0\n")
    with pytest.raises(DefinitionError, match="f6"):
        comfort.load_weightings(p)
    with pytest.raises(DefinitionError):
        comfort.weighting("Wz")
