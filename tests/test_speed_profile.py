"""One speed-profile law for numpy and the compiled Exudyn functions (Yang–Yau–Wu §8.8.5).

``SpeedProfile.distance`` / ``velocity`` (numpy: contact positions, results) and
``trainmbs.symbolic_ops.symbolic_travel`` (the compiled guidance and creep laws) come from one law
written against an operations namespace; the two must agree, and the distance must be the exact
integral of the speed.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from trainmbs.consist import SpeedProfile

exu = pytest.importorskip("exudyn")
esym = exu.symbolic

PROFILES = {
    "constant": SpeedProfile(speed=55.0),
    "accelerate_unbounded": SpeedProfile(speed=20.0, kind="accelerate", rate=0.9),
    "accelerate_to_target": SpeedProfile(speed=20.0, kind="accelerate", rate=0.9, target_speed=38.0),
    "accelerate_late_start": SpeedProfile(speed=0.0, kind="accelerate", rate=1.5, start_time=7.5,
                                          target_speed=30.0),
    "brake_to_rest": SpeedProfile(speed=45.0, kind="brake", rate=1.3),
    "brake_to_target": SpeedProfile(speed=45.0, kind="brake", rate=1.3, target_speed=12.0, start_time=4.0),
    "target_below_speed": SpeedProfile(speed=30.0, kind="accelerate", rate=1.0, target_speed=25.0),
}
T_END = 60.0            # [s] past every ramp's end (the longest: 45 m/s / 1.3 m/s² ≈ 35 s)


@pytest.mark.parametrize("name", PROFILES)
def test_symbolic_law_equals_numpy(name):
    """The Exudyn expressions evaluated at 50 times (before, on and after each ramp) equal the numpy
    values to 1e-12 relative: the same law, differing only in rounding (a few ulp of ~10³ m)."""
    from trainmbs.symbolic_ops import symbolic_travel
    profile = PROFILES[name]
    t_sym = esym.Real("t_profile", 0.0)
    dist, speed = symbolic_travel(profile, t_sym)
    times = np.linspace(0.0, T_END, 50)
    got = []
    for t in times:
        t_sym.SetValue(float(t))
        got.append((dist.Evaluate(), speed.Evaluate()))
    got = np.array(got)
    want = np.column_stack([profile.distance(times), profile.velocity(times)])
    for k in range(2):                  # scale of each column, so that exact zeros compare too
        scale = np.max(np.abs(want[:, k])) or 1.0
        np.testing.assert_allclose(got[:, k], want[:, k], rtol=1e-12, atol=1e-12 * scale)


@pytest.mark.parametrize("name", PROFILES)
def test_distance_is_the_integral_of_velocity(name):
    """s(t) against the cumulative trapezoid of v on a 1 ms grid. v is piecewise linear, so the rule
    is exact except in the (at most two) cells holding a kink, each off by at most rate·h²/8;
    the summation of 6·10⁴ terms adds ~1e-12 relative of s."""
    profile = PROFILES[name]
    h = 1e-3
    t = np.arange(0.0, T_END + h / 2, h) + 0.37e-3     # kinks fall inside cells, not on grid points
    t[0] = 0.0
    s_num = cumulative_trapezoid(profile.velocity(t), t, initial=0.0)
    s = profile.distance(t)
    tol = 2 * profile.rate * h**2 / 8 + 1e-11 * np.max(np.abs(s))
    assert np.max(np.abs(s - s_num)) <= tol
    # and not trivially: the profile really changes speed where it should
    if profile.kind != "constant" and profile.target_speed != 25.0:
        assert np.ptp(profile.velocity(t)) > 5.0


def test_end_speeds_and_shapes():
    """Unbounded acceleration keeps rising (end speed +inf handled without NaN); braking stops at
    rest or the target; scalar input gives a scalar-shaped result as before."""
    acc, brake = PROFILES["accelerate_unbounded"], PROFILES["brake_to_target"]
    assert acc.velocity(1000.0) == pytest.approx(20.0 + 0.9 * 1000.0)
    assert acc.distance(1000.0) == pytest.approx(20.0 * 1000.0 + 0.45 * 1000.0**2)
    assert PROFILES["brake_to_rest"].velocity(1000.0) == 0.0
    assert brake.velocity(1000.0) == 12.0
    assert np.shape(PROFILES["constant"].velocity(3.0)) == ()
    assert np.all(np.isfinite(acc.distance(np.linspace(0, 1e4, 11))))
