"""Wheel/rail profiles, contact geometry, Hertz ellipses and equivalent conicity (issue 4, part 1).

Each test computes its reference independently of the code under test (closed forms, the standards'
nominal dimensions, data.md §3 worked examples, or an independent solve) and states its tolerance.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from bridges.base.errors import DefinitionError
from trainmbs.wheel_rail import (ConicalWheelProfile, RailProfile, TrackSpec, WheelsetSpec,
                                 contact_table, equivalent_conicity, hertz, klingel_wavelength,
                                 load_wheel_profile, manchester_table, rail_60e1, s1002,
                                 standard_track)

MM = 1e-3


# ------------------------------------------------------------------------------------ S1002 wheel
def test_s1002_flange_height_and_thickness():
    """EN 13715 S1002 nominal: flange height 28 mm above the tape circle (flange tip, S = −55 mm),
    flange thickness 32.5 mm measured 10 mm above the tape circle from the flange back (S = −70 mm),
    flange angle 70°. Tolerances: 1 µm on the height (an exact arc top), 0.01 mm on the thickness
    (the standard's rounding), 0.05° on the angle."""
    w = s1002()
    y = np.linspace(-0.0695, 0.060, 130001)
    z = w.z(y)
    assert np.nanmax(z) == pytest.approx(28.0 * MM, abs=1e-6)
    assert y[np.nanargmax(z)] == pytest.approx(-55.0 * MM, abs=2e-6)
    assert w.z(0.0) == pytest.approx(0.0, abs=1e-12)             # tape circle
    # flange thickness: gauge side of the flange where z = 10 mm (between flange root and tip)
    m = (y > -0.055) & (y < -0.030)
    y10 = np.interp(10.0 * MM, z[m][::-1], y[m][::-1])           # z decreases with y there
    assert (y10 + 0.070) == pytest.approx(32.5 * MM, abs=0.01 * MM)
    assert math.degrees(math.atan(np.nanmax(np.abs(w.slope(y[m]))))) == pytest.approx(70.0, abs=0.05)


def test_s1002_sections_join_continuously():
    """The closed-form sections A…H meet at their breaks: values to 0.2 µm and slopes to 1e-4 (the
    published coefficients carry 10 significant digits; the largest measured mismatch is 0.12 µm at
    S = −35 mm). Evaluates both adjoining formulas at each break."""
    w = s1002()
    secs = sorted(w.sections, key=lambda s: s.s_from)
    assert len(secs) == 8
    for lo, hi in zip(secs, secs[1:]):
        assert lo.s_to == pytest.approx(hi.s_from, abs=1e-9)
        s = np.array([lo.s_to])
        f1, d1, _ = lo.evaluate(s)
        f2, d2, _ = hi.evaluate(s)
        assert abs(f1[0] - f2[0]) * MM < 2e-7, (lo.name, hi.name)
        assert abs(d1[0] - d2[0]) < 1e-4, (lo.name, hi.name)
    # analytic slope vs central differences of the heights (checks the derivative formulas), away
    # from the breaks; tolerance 1e-6 (difference error h²·z'''/6 with h = 1 µm)
    y = np.linspace(-0.0690, 0.0595, 2001)
    y = y[np.min(np.abs(y[:, None] - w.breaks()[None, :]), axis=1) > 1e-5]
    h = 1e-6
    fd = (w.z(y + h) - w.z(y - h)) / (2 * h)
    assert np.max(np.abs(fd - w.slope(y))) < 1e-5
    fd2 = (w.slope(y + h) - w.slope(y - h)) / (2 * h)
    assert np.max(np.abs(fd2 - w.d2z(y)) / (1 + np.abs(w.d2z(y)))) < 1e-3


# -------------------------------------------------------------------------------------- 60E1 rail
def test_60e1_head_width_and_crown():
    """EN 13674-1 60E1: head width 72 mm (nominal, where the R13 gauge corner meets the 1:20 flank;
    tolerance 0.05 mm: the arc end points are given to 1 µm, the width is a rounded nominal); the crown
    is the R300 arc z = √(R² − u²) − R for |u| ≤ 10.228 mm (tolerance 1 nm), and every arc joins its
    neighbour tangentially (tangent angles to 1 µrad)."""
    rail = rail_60e1()
    u_flank, _ = rail.flank_top
    assert 2 * u_flank == pytest.approx(72.0 * MM, abs=0.05 * MM)
    u = np.linspace(-10.228 * MM, 10.228 * MM, 501)
    R = 0.300
    np.testing.assert_allclose(rail.z(u), np.sqrt(R * R - u * u) - R, atol=1e-9)
    assert rail.d2z(0.0) == pytest.approx(-1.0 / R, rel=1e-12)
    assert rail.z(10.228 * MM) == pytest.approx(-0.17441 * MM, abs=1e-8)
    for ub in (10.228 * MM, 26.0265 * MM, u_flank):
        e = 1e-10
        assert abs(np.arctan(rail.slope(ub - e)) - np.arctan(rail.slope(ub + e))) < 1e-6
    assert rail.slope(u_flank + 1e-4) == pytest.approx(-20.0)    # 1:20 flank
    # R80 and R13 regions have those curvatures
    assert rail.d2z(18e-3) / (1 + rail.slope(18e-3) ** 2) ** 1.5 == pytest.approx(-1 / 0.080, rel=1e-9)
    assert rail.d2z(30e-3) / (1 + rail.slope(30e-3) ** 2) ** 1.5 == pytest.approx(-1 / 0.013, rel=1e-9)


def test_track_placement_gauge_and_inclination():
    """Gauge 1435 mm between the gauge faces 14 mm below the rail top (tolerance 1 µm, the sampling
    of the placed rail is 5 µm with linear interpolation), rail top at Z = 0, crown normal tilted 1:40
    towards the track centre: the surface slope at the crown centreline is +1/40 on the left rail and
    −1/40 on the right (tolerance 1e-4)."""
    for incl in (0.025, 0.05):
        t = standard_track(incl)
        for side, sgn in (("left", 1.0), ("right", -1.0)):
            Y, Z, u = t.rail_surface(side)
            assert np.all(np.diff(Y) > 0)
            assert Z.max() == pytest.approx(0.0, abs=1e-12)
            gauge_side = (u < 0) & (Z < -0.005)
            order = np.argsort(Z[gauge_side])
            yg = np.interp(-0.014, Z[gauge_side][order], Y[gauge_side][order])
            assert abs(yg) == pytest.approx(0.7175, abs=1e-6)
            i0 = np.argmin(np.abs(u))
            slope = (Z[i0 + 5] - Z[i0 - 5]) / (Y[i0 + 5] - Y[i0 - 5])
            assert slope == pytest.approx(sgn * incl, abs=1e-4)


# ------------------------------------------------------------------------------ cones (Klingel)
def _knife_track() -> TrackSpec:
    """Near knife-edge rails: a 10 mm crown radius, ±3 mm wide, no inclination, at 1.435 m gauge."""
    knife = RailProfile(name="knife", arc_radii=(0.010,), flank_inclination=None, last_arc_end_u=0.003)
    return TrackSpec(rail=knife, gauge=1.435, gauge_depth=0.0, inclination=0.0)


@pytest.mark.parametrize("lam", [0.05, 0.10])
def test_cone_without_roll_is_exactly_linear(lam):
    """A cone of conicity λ on knife-edge rails, wheelset roll suppressed: Δr = 2λy exactly (1 nm),
    contact angle atan(λ) (1e-9 rad), EN 15302 equivalent conicity λ at 3 mm by both methods
    (regression: 1e-9, quadrature of a linear function; integration: 1e-5, ODE tolerance)."""
    ws = WheelsetSpec(ConicalWheelProfile(lam))
    T = contact_table(ws, _knife_track(), y_max=0.005, roll=False)
    np.testing.assert_allclose(T.delta_r, 2 * lam * T.y, atol=1e-9)
    np.testing.assert_allclose(T.delta, math.atan(lam), atol=1e-9)
    assert not T.two_point.any()
    assert equivalent_conicity(T.y, T.delta_r, 3e-3, "regression") == pytest.approx(lam, abs=1e-9)
    assert equivalent_conicity(T.y, T.delta_r, 3e-3, "integration") == pytest.approx(lam, rel=1e-5)


@pytest.mark.parametrize("lam", [0.05, 0.10])
def test_cone_with_roll_matches_independent_kinematics(lam):
    """With roll, each wheel's generatrix (a straight line in the axle plane) must be tangent to its
    rail's crown circle: solved here independently (scipy fsolve on the two tangency conditions for
    axle height and roll). Δr to 1e-8 m, roll to 1e-8 rad; Δr ≈ 2λy(1 + λ·r0/b) to first order
    (3 % / 7 % above 2λy), so this test fails if the roll were ignored."""
    r0, d, Rc = 0.46, 0.75, 0.010
    track = _knife_track()
    T = contact_table(WheelsetSpec(ConicalWheelProfile(lam)), track, y_max=0.005, roll=True)
    yc = track.rail_top_y                                    # crown centres at (±yc, −Rc)

    def residual(x, y):
        zc, phi = x
        out = []
        for sgn in (1.0, -1.0):
            # wheel generatrix in the wheelset frame: (s, −r0 + λ(|s| − d)), direction (1, sgn·λ)
            p = np.array([sgn * d, -r0])
            t = np.array([1.0, sgn * lam]) / math.hypot(1.0, lam)
            c, s = math.cos(phi), math.sin(phi)
            rot = np.array([[c, -s], [s, c]])
            P = np.array([y, zc]) + rot @ p
            tv = rot @ t
            n = np.array([-tv[1], tv[0]])                    # upward normal of the line
            centre = np.array([sgn * yc, -Rc])
            out.append(float(n @ (P - centre)) - Rc)         # distance of the centre below the line
        return out

    for i in np.nonzero(np.abs(T.y) <= 0.004)[0][::4]:
        y = float(T.y[i])
        zc, phi = fsolve(residual, (r0, 0.0), args=(y,), xtol=1e-12)
        # contact radii: foot of the perpendicular from each centre on its line
        radii = []
        for sgn in (1.0, -1.0):
            c, s = math.cos(phi), math.sin(phi)
            # centre in the wheelset frame
            q = np.array([[c, s], [-s, c]]) @ (np.array([sgn * yc, -Rc]) - np.array([y, zc]))
            t = np.array([1.0, sgn * lam]) / math.hypot(1.0, lam)
            p = np.array([sgn * d, -r0])
            foot = p + t * float(t @ (q - p))
            radii.append(r0 - lam * (abs(foot[0]) - d))
        assert T.roll[i] == pytest.approx(phi, abs=1e-8)
        assert T.delta_r[i] == pytest.approx(radii[0] - radii[1], abs=1e-8)
    k = np.argmin(np.abs(T.y - 0.003))
    assert T.delta_r[k] / (2 * lam * T.y[k]) == pytest.approx(1 + lam * r0 / d, abs=0.01)


def test_klingel_wavelengths():
    """L = 2π√(r0·b/λ), r0 = 0.46 m, b = 0.7465 m: 16.5 / 11.6 / 9.5 / 8.2 / 6.7 m for
    λ = 0.05 / 0.10 / 0.15 / 0.20 / 0.30 (data.md §3.3, rounded to 0.1 m → tolerance 0.05 m); and the
    nonlinear-integration conicity of a coned wheelset reproduces Klingel's wavelength (0.1 %)."""
    lam = np.array([0.05, 0.10, 0.15, 0.20, 0.30])
    np.testing.assert_allclose(klingel_wavelength(lam), [16.5, 11.6, 9.5, 8.2, 6.7], atol=0.05)
    T = contact_table(WheelsetSpec(ConicalWheelProfile(0.15)), _knife_track(), y_max=0.005, roll=False)
    lam_e = equivalent_conicity(T.y, T.delta_r, 4e-3, "integration")
    assert klingel_wavelength(lam_e) == pytest.approx(9.5067, rel=1e-3)
    with pytest.raises(DefinitionError):
        klingel_wavelength(0.0)


# ------------------------------------------------------------------------------ S1002 on 60E1
def test_manchester_s1002_60e1_contact():
    """Manchester benchmark pair (S1002, 60E1 at 1:40, gauge 1435, flange-back 1360, r0 = 460 mm;
    data.md §7): Δr increases monotonically with y (to 1 nm) and is antisymmetric (1 nm); positive y
    first brings a second (flange-root) contact point on the LEFT rail only, with the onset
    (gap ≤ 0.1 mm) and the jump of the contact point to the flange root both between 4.0 and 5.5 mm
    (this implementation: onset 4.45 mm, jump between 4.95 and 5.00 mm; gauge 1437 mm or a
    1:20 inclination move the jump to 6 mm and fail this test); the contact angle then reaches the S1002
    flange angle 70° (±0.5°) before y = 7 mm; the right wheel stays on its tread (δ < 3°)."""
    T = manchester_table(dy=5e-5, y_max=0.010)
    dr = T.delta_r
    assert np.all(np.diff(dr) >= -1e-9)
    np.testing.assert_allclose(dr, -dr[::-1], atol=1e-9)
    np.testing.assert_allclose(T.delta[:, 0], T.delta[::-1, 1], atol=1e-7)
    pos = T.y > 1e-3
    onset = T.y[pos][np.argmax(T.two_point[pos, 0])]
    assert T.two_point[pos, 0].any() and 4.0e-3 <= onset <= 5.5e-3
    assert not T.two_point[pos, 1].any()
    jump = T.y[np.argmax(T.y_wheel[:, 0] < -0.025)]
    assert 4.0e-3 <= jump <= 5.5e-3
    # the jump is a discontinuity of Δr of more than 1 mm within one 0.05 mm step
    k = np.argmax(T.y >= jump)
    assert dr[k] - dr[k - 1] > 1e-3
    flange = T.y[np.argmax(T.delta[:, 0] > math.radians(69.5))]
    assert 5.5e-3 < flange < 7e-3
    assert np.degrees(T.delta[(T.y > 0) & (T.y < 7e-3), 0]).max() == pytest.approx(70.0, abs=0.5)
    assert np.degrees(T.delta[(T.y > 0) & (T.y < 7e-3), 1]).max() < 3.0
    # both wheels touch their rails (solved roll and height): contact points lie on the placed rail
    # surfaces to 0.2 µm (sampling/parabolic refinement; the Hertz approach is ~20 µm), and the wheel's
    # contact angle equals the rail's own slope angle at the contact plus the 1:40 cant (1e-4 rad)
    track, rail = standard_track(), rail_60e1()
    for k, side in enumerate(("left", "right")):
        Y, Z, _ = track.rail_surface(side)
        assert np.max(np.abs(T.Z[:, k] - np.interp(T.Y[:, k], Y, Z))) < 2e-7
        rail_angle = np.arctan(rail.slope(T.y_rail[:, k])) + math.atan(0.025)
        assert np.max(np.abs(rail_angle - T.delta[:, k])) < 1e-4
    # symmetric two-point onset on the right rail for negative y
    neg = T.y < -1e-3
    assert T.two_point[neg, 1].any() and not T.two_point[neg, 0].any()


def test_manchester_equivalent_conicity():
    """EN 15302 equivalent conicity of S1002/60E1 1:40, 1435/1360 at 3 mm amplitude lies in the usual
    0.1–0.2 (data.md §3.3); the regression (Annex C) and integration (Annex B) methods agree within 3 %
    (they linearise differently; measured 0.179 vs 0.177)."""
    T = manchester_table()
    lr = equivalent_conicity(T.y, T.delta_r, 3e-3, "regression")
    li = equivalent_conicity(T.y, T.delta_r, 3e-3, "integration")
    assert 0.1 <= lr <= 0.2 and 0.1 <= li <= 0.2
    assert li == pytest.approx(lr, rel=0.03)
    with pytest.raises(DefinitionError):
        equivalent_conicity(T.y, T.delta_r, 0.05)          # beyond the table


def test_contact_table_cached_and_read_only():
    """Computed once per argument set (in-memory cache) and immutable."""
    a = manchester_table()
    assert manchester_table() is a
    with pytest.raises(ValueError):
        a.r[0, 0] = 0.5


# ------------------------------------------------------------------------------------------ Hertz
def test_hertz_worked_example():
    """data.md §3.1: E = 210 GPa, ν = 0.3, wheel R = 0.46 m laterally flat, crown R = 0.30 m, 70 kN:
    A = 1.087, B = 1.667 1/m, a = 6.36 mm (rolling), b = 4.78 mm, δ = 0.082 mm, G = 4.83e-8
    (rounded to 3 digits: tolerance 0.5 %). Also the circular limit A = B against the sphere formula
    a = (3NR/(4E*))^{1/3}, δ = a²/R, R = 1/(A + B), E* = E/(2(1−ν²)) (1e-9 relative)."""
    a, b, d, G = hertz(1 / (2 * 0.46), 1 / (2 * 0.30), 70e3)
    assert float(a) == pytest.approx(6.36e-3, rel=5e-3)
    assert float(b) == pytest.approx(4.78e-3, rel=5e-3)
    assert float(d) == pytest.approx(0.082e-3, rel=5e-3)
    assert float(G) == pytest.approx(4.83e-8, rel=5e-3)
    # swapped curvatures swap the axes
    a2, b2, d2, _ = hertz(1 / (2 * 0.30), 1 / (2 * 0.46), 70e3)
    assert float(a2) == pytest.approx(float(b), rel=1e-9) and float(b2) == pytest.approx(float(a), rel=1e-9)
    Estar = 2.1e11 / (2 * (1 - 0.3 ** 2))
    R = 1 / (2 * 2.0)
    ac, bc, dc, _ = hertz(2.0, 2.0, 1e4)
    a_ref = (3 * 1e4 * R / (4 * Estar)) ** (1 / 3)
    assert float(ac) == pytest.approx(a_ref, rel=1e-9) and float(bc) == pytest.approx(a_ref, rel=1e-9)
    assert float(dc) == pytest.approx(a_ref ** 2 / R, rel=1e-9)


def test_hertz_from_the_contact_table():
    """The table's curvatures feed Hertz: a cylindrical wheel (λ = 0) of r0 = 0.46 m on a flat-laid
    R300 crown rail gives the data.md §3.1 ellipse at 70 kN (a = 6.36 mm, b = 4.78 mm, 0.5 %)."""
    crown = RailProfile(name="R300", arc_radii=(0.300,), flank_inclination=None, last_arc_end_u=0.02)
    track = TrackSpec(rail=crown, gauge=1.435, gauge_depth=0.0, inclination=0.0)
    T = contact_table(WheelsetSpec(ConicalWheelProfile(0.0), radius=0.46), track, y_max=0.002,
                      roll=False)
    i = int(np.argmin(np.abs(T.y)))
    a, b = T.semi_axes(70e3)
    assert T.curv_rail[i, 0] == pytest.approx(1 / 0.3, rel=1e-6)
    assert a[i, 0] == pytest.approx(6.36e-3, rel=5e-3)
    assert b[i, 0] == pytest.approx(4.78e-3, rel=5e-3)
    assert T.hertz_G[i, 0] * 70e3 ** (2 / 3) == pytest.approx(0.082e-3, rel=5e-3)


# ---------------------------------------------------------------------------------- bad input
def test_profile_input_errors():
    """Bad profile data raise DefinitionError naming the field."""
    with pytest.raises(DefinitionError, match="profile"):
        load_wheel_profile("no_such_profile")
    with pytest.raises(DefinitionError, match="arc_end_u"):
        RailProfile(name="x", arc_radii=(0.3, 0.08), arc_end_u=())
    with pytest.raises(DefinitionError, match="arc_radii"):
        RailProfile(name="x", arc_radii=(0.01, 0.08), arc_end_u=(0.02,))   # R10 cannot reach 20 mm
    with pytest.raises(DefinitionError, match="conicity"):
        ConicalWheelProfile(-0.1)
    with pytest.raises(DefinitionError, match="gauge"):
        TrackSpec(rail=rail_60e1(), gauge=3.0)


def test_single_wheel_table_heights_and_branches():
    """The per-wheel table of the running contact (``wheel_table``) against a brute-force minimum of
    the vertical gap between the S1002 wheel (zero roll) and the 60E1 rail written here: the highest
    branch is the one-point contact height (to 2 µm, the sampling of the brute force), its slope is the
    heights' derivative, the flange flank is at the S1002 flange angle of 70°, and the tread's two-point
    zone near the centre and the tread → flange jump are where the branch heights cross."""
    from trainmbs.wheel_rail import s1002, standard_track, standard_wheelset
    from trainmbs.wheel_rail.wheel_table import wheel_table

    tab = wheel_table()
    ws, track = standard_wheelset(), standard_track()
    wheel = s1002()
    S = np.linspace(wheel.y_min + 5e-4, wheel.y_max, 20001)
    Yr, Zr, _ = track.rail_surface("left")

    def height(y):             # lowest wheel centre [m] above the rail-top level, wheel over the left rail
        Y = y + ws.tape_half_spacing + S
        zr = np.interp(Y, Yr, Zr, left=np.nan, right=np.nan)
        return np.nanmax(zr - (-(ws.radius + wheel.z(S))))

    ys = np.array([-0.02, -0.005, 0.002, 0.004, 0.0062, 0.0075, 0.012, 0.03])
    ref = np.array([height(y) for y in ys]) - height(0.0)
    h, s = tab.height_at(ys)
    assert np.max(np.abs(h - ref)) < 2e-6, (h, ref)
    assert np.allclose(s, np.gradient(tab.height.max(axis=1), tab.y)[np.searchsorted(tab.y, ys - 1e-9)], atol=0.05)
    flank = tab.delta[(tab.y > 0.0069) & (tab.y < 0.0079)].max(axis=1)
    assert np.allclose(np.degrees(flank), 70.0, atol=0.3)
    assert tab.n_branches == 4 and 0.0045 < tab.y_flange < 0.0060
    assert 0.040 < tab.y_derail < 0.046     # the flange tip reaches the rail crown 28 mm up
