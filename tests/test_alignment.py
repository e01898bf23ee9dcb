"""Track alignment geometry (trainmbs/alignment.py, issue 17) against references written here: the
circle equation, quadrature of (cos ψ, sin ψ), the clothoid series, the parabola and its PVI,
EN 13803's 11.8 V²/R, the exact banked force balance, finite differences, and field-named errors."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.integrate import quad

from bridges.base.errors import DefinitionError
from trainmbs.alignment import (Alignment, alignment_from_mapping, balanced_cant, balanced_speed,
                                cant_deficiency, load_alignment, uncompensated_acceleration)
from trainmbs.track_geometry import TrackGeometry

G = 9.81


def make(elements, **kw) -> Alignment:
    return alignment_from_mapping({"elements": elements, **kw})


def scurve() -> Alignment:
    """Tangent – clothoid – left arc R 3000 (cant 100 mm) – clothoid – right arc R 1500 (cant 150 mm)
    – clothoid – tangent, starting off the origin at a heading of 30°."""
    return make([{"type": "tangent", "length": 100.0},
                 {"type": "clothoid", "length": 80.0},
                 {"type": "arc", "radius": 3000.0, "direction": "left", "length": 200.0, "cant": 0.1},
                 {"type": "clothoid", "length": 150.0},
                 {"type": "arc", "radius": 1500.0, "direction": "right", "angle_deg": 5.0, "cant": 0.15},
                 {"type": "clothoid", "length": 90.0},
                 {"type": "tangent", "length": 60.0}],
                start=[12.0, -7.0], heading_deg=30.0)


def quad_path(psi, s0: float, s1: float) -> np.ndarray:
    """∫ (cos ψ, sin ψ) ds from s0 to s1 by adaptive Gauss–Kronrod to 1e-13 (relative and absolute)."""
    opts = dict(epsabs=1e-13, epsrel=1e-13, limit=200)
    return np.array([quad(lambda t: math.cos(psi(t)), s0, s1, **opts)[0],
                     quad(lambda t: math.sin(psi(t)), s0, s1, **opts)[0]])


# ---------------------------------------------------------------- arcs and the circle equation

def test_a_single_arc_lies_on_its_circle_also_beyond_its_ends():
    """Arc of R = 700 m to the right from (5, 3) at heading 20°: every point (also before s = 0 and
    past the end, where the alignment continues its end elements) is on the circle with centre
    start − R·(−sin ψ0, cos ψ0), at the polar angle the arc length gives, to 1e-9 m (round-off of
    coordinates of a few hundred metres is ~1e-13 m)."""
    R, psi0, start = 700.0, math.radians(20.0), np.array([5.0, 3.0])
    a = make([{"type": "arc", "radius": R, "direction": "right", "length": 400.0}],
             start=list(start), heading_deg=20.0)
    centre = start - R * np.array([-math.sin(psi0), math.cos(psi0)])
    s = np.linspace(-150.0, 600.0, 41)
    p = a.position(s)[:, :2]
    assert np.max(np.abs(np.hypot(*(p - centre).T) - R)) < 1e-9
    polar = psi0 + math.pi / 2 - s / R                     # right turn: clockwise about the centre
    expected = centre + R * np.stack([np.cos(polar), np.sin(polar)], axis=1)
    assert np.max(np.abs(p - expected)) < 1e-9
    assert np.allclose(a.curvature(s), -1.0 / R, rtol=0, atol=1e-15)


def test_arc_inside_an_alignment_is_a_circle_of_its_radius():
    """The R = 3000 m arc of the S-curve: the centre found from the arc's first point and heading;
    all other arc points are at R from it to 1e-9 m."""
    a = scurve()
    s_start = 180.0
    psi = a.heading(s_start)[0]
    centre = a.position(s_start)[0, :2] + 3000.0 * np.array([-math.sin(psi), math.cos(psi)])
    s = np.linspace(s_start, s_start + 200.0, 21)
    assert np.max(np.abs(np.hypot(*(a.position(s)[:, :2] - centre).T) - 3000.0)) < 1e-9


# ---------------------------------------------------------------- clothoids

def test_clothoid_points_match_quadrature_of_the_heading():
    """Entry clothoid of the S-curve (κ 0 → 1/3000 over 80 m from (12, −7) at 30°): points along it
    against quad of (cos ψ, sin ψ) with ψ = ψ0 + τ²/(2RL). Tolerance 1e-9 m: quad is converged to
    1e-13, the Fresnel closed form has ≈ 4e-16·σ m of round-off."""
    a = scurve()
    psi0, R, L, p0 = math.radians(30.0), 3000.0, 80.0, np.array([12.0, -7.0])
    p_entry = p0 + 100.0 * np.array([math.cos(psi0), math.sin(psi0)])
    for sigma in (10.0, 40.0, 80.0):
        ref = p_entry + quad_path(lambda t: psi0 + t**2 / (2 * R * L), 0.0, sigma)
        assert np.max(np.abs(a.position(100.0 + sigma)[0, :2] - ref)) < 1e-9


def test_clothoid_between_reverse_arcs_matches_quadrature():
    """A general clothoid (κ from +1/900 to −1/2500 over 300 m, through zero) after an arc that starts
    the alignment: its start from the circle, its points by quad, to 1e-9 m."""
    R1, L1, R2, Lc = 900.0, 250.0, 2500.0, 300.0
    a = make([{"type": "arc", "radius": R1, "direction": "left", "length": L1},
              {"type": "clothoid", "length": Lc},
              {"type": "arc", "radius": R2, "direction": "right", "length": 50.0}])
    p1 = np.array([R1 * math.sin(L1 / R1), R1 * (1 - math.cos(L1 / R1))])
    k0, k1 = 1 / R1, -1 / R2
    psi = lambda t: L1 / R1 + k0 * t + (k1 - k0) * t**2 / (2 * Lc)
    for sigma in (75.0, 150.0, 300.0):
        assert np.max(np.abs(a.position(L1 + sigma)[0, :2] - (p1 + quad_path(psi, 0.0, sigma)))) < 1e-9


def test_nearly_circular_clothoid_keeps_its_accuracy():
    """Compound curve R 3000 → 3100 m over 100 m (dκ/ds = 1.1e-7 1/m², where completing the square
    puts the Fresnel arguments far from zero): still within 1e-9 m of quad."""
    a = make([{"type": "arc", "radius": 3000.0, "direction": "left", "length": 10.0},
              {"type": "clothoid", "length": 100.0},
              {"type": "arc", "radius": 3100.0, "direction": "left", "length": 10.0}])
    k0, k1 = 1 / 3000.0, 1 / 3100.0
    p1 = np.array([3000.0 * math.sin(10 / 3000), 3000.0 * (1 - math.cos(10 / 3000))])
    ref = p1 + quad_path(lambda t: 10 / 3000 + k0 * t + (k1 - k0) * t**2 / 200.0, 0.0, 100.0)
    assert np.max(np.abs(a.position(110.0)[0, :2] - ref)) < 1e-9


def test_curvature_is_linear_along_each_clothoid_and_the_derivative_of_heading():
    """κ on the three clothoids of the S-curve equals the straight line between its neighbours'
    curvatures (1e-15 1/m); heading is the direction of dp/ds and κ = dψ/ds (central differences,
    h = 1e-3 m: errors h²·|κ''| ≈ 0 and h²·|κ'|·… well below 1e-9)."""
    a = scurve()
    for s0, L, k0, k1 in ((100.0, 80.0, 0.0, 1 / 3000), (380.0, 150.0, 1 / 3000, -1 / 1500),
                          (530.0 + 1500 * math.radians(5.0), 90.0, -1 / 1500, 0.0)):
        sigma = np.linspace(0.0, L, 17)
        assert np.max(np.abs(a.curvature(s0 + sigma) - (k0 + (k1 - k0) * sigma / L))) < 1e-15
    s, h = np.linspace(-20.0, a.length + 20.0, 301), 1e-3
    dp = (a.position(s + h) - a.position(s - h))[:, :2] / (2 * h)
    assert np.max(np.abs(np.angle(np.exp(1j * (np.arctan2(dp[:, 1], dp[:, 0]) - a.heading(s)))))) < 1e-9
    assert np.max(np.abs((a.heading(s + h) - a.heading(s - h)) / (2 * h) - a.curvature(s))) < 1e-10


def test_a_clothoid_into_a_very_large_radius_follows_its_series():
    """Clothoid 0 → 1/R over L with R = 1e7 m: end point x = L − L³/(40R²), y = L²/(6R) − L⁴/(336R³)
    (the clothoid series), to 1e-12 m."""
    R, L = 1e7, 120.0
    a = make([{"type": "tangent", "length": 10.0}, {"type": "clothoid", "length": L},
              {"type": "arc", "radius": R, "direction": "left", "length": 10.0}])
    x, y, _ = a.position(10.0 + L)[0]
    assert abs(x - (10.0 + L - L**3 / (40 * R**2))) < 1e-12
    assert abs(y - (L**2 / (6 * R) - L**4 / (336 * R**3))) < 1e-12


# ---------------------------------------------------------------- R → ∞

def test_a_huge_radius_gives_the_straight_line():
    """Arcs of R = 1e5 … 1e8 m: the offset from the straight line is the sagitta 2R sin²(s/2R)
    (relative 1e-9, no cancellation in the chord formula) and vanishes as 1/R; the frame tends to
    the straight track's identity."""
    s = np.linspace(0.0, 200.0, 11)
    straight = make([{"type": "tangent", "length": 200.0}])
    for R in (1e5, 1e6, 1e7, 1e8):
        arc = make([{"type": "arc", "radius": R, "direction": "left", "length": 200.0}])
        offset = arc.position(s) - straight.position(s)
        sagitta = 2 * R * np.sin(s / (2 * R)) ** 2
        assert np.allclose(offset[:, 1], sagitta, rtol=1e-9, atol=1e-15)
        assert np.max(np.abs(offset)) <= 200.0**2 / (2 * R) * (1 + 1e-6)
        t, n, b = arc.frame(200.0)
        assert np.max(np.abs(np.vstack([t, n, b]) - np.eye(3))) <= 200.0 / R * (1 + 1e-6)


def test_straight_alignment_is_todays_straight_track_geometry():
    """A flat tangent along x and TrackGeometry without a bridge: same centre line, frame and rails
    (±0.75 m), so a straight alignment can stand in for today's geometry."""
    a = make([{"type": "tangent", "length": 300.0}])
    g = TrackGeometry.of(None, 0)
    s = np.linspace(-10.0, 320.0, 12)
    assert np.allclose(a.position(s), g.position(s), atol=1e-12)
    for u, v in zip(a.frame(s), g.frame(s)):
        assert np.allclose(u, v, atol=1e-15)
    for rail in (0, 1):
        assert np.allclose(a.rail_position(rail, s), g.rail_position(rail, s), atol=1e-12)


# ---------------------------------------------------------------- continuity

def test_continuity_at_every_joint_of_the_s_curve():
    """At every joint (and at the ends): jumps between s − ε and s + ε (ε = 1e-7 m) within what 2ε of
    smooth change gives (position 2ε + 1e-12 m; heading 2ε·κ_max; curvature 2ε·max|κ'|; cant
    2ε·max|u'|) + round-off; the joints' own report is zero to the stated tolerances."""
    a = scurve()
    eps = 1e-7
    for s in [0.0, *a.joint_positions, a.length]:
        lo, hi = s - eps, s + eps
        assert np.linalg.norm(a.position(hi) - a.position(lo)) <= 2 * eps + 1e-12
        assert abs(a.heading(hi) - a.heading(lo))[0] <= 2 * eps / 1500 + 1e-13
        assert abs(a.curvature(hi) - a.curvature(lo))[0] <= 2 * eps * (1 / 1500 + 1 / 3000) / 80 + 1e-15
        assert abs(a.cant(hi) - a.cant(lo))[0] <= 2 * eps * 0.25 / 150 + 1e-15
    for joint in a.joints():
        assert all(v < 1e-9 for k, v in joint.items() if k != "s")


@st.composite
def alignments(draw):
    """Random tangents and arcs (R 100 m … 1e6 m, either side, cant 0 … 0.2 m) with a clothoid
    wherever the curvature or cant changes, a random start and heading, and a random vertical profile."""
    items, last = [], None
    for _ in range(draw(st.integers(1, 6))):
        if draw(st.booleans()):
            e = {"type": "tangent", "length": draw(st.floats(1.0, 500.0))}
            key = (0.0, 0.0)
        else:
            e = {"type": "arc", "radius": draw(st.floats(100.0, 1e6)),
                 "direction": draw(st.sampled_from(["left", "right"])),
                 "length": draw(st.floats(1.0, 500.0)), "cant": draw(st.floats(0.0, 0.2))}
            key = ((1 if e["direction"] == "left" else -1) / e["radius"], e["cant"])
        if last is not None:
            if last[0] == key[0]:
                continue                           # equal curvature: a clothoid is not allowed; skip
            items.append({"type": "clothoid", "length": draw(st.floats(5.0, 300.0))})
        items.append(e)
        last = key
    slopes = draw(st.lists(st.floats(-0.04, 0.04), min_size=1, max_size=4, unique=True))
    vertical = []
    for i, g in enumerate(slopes):
        if i:
            vertical.append({"type": "curve", "radius": draw(st.floats(2000.0, 50000.0))})
        vertical.append({"type": "grade", "slope": g, "length": draw(st.floats(10.0, 400.0))})
    return make(items, start=[draw(st.floats(-1e3, 1e3)), draw(st.floats(-1e3, 1e3))],
                heading_deg=draw(st.floats(-180.0, 180.0)), vertical=vertical)


@settings(max_examples=60, deadline=None)
@given(alignments())
def test_generated_alignments_are_continuous_and_turn_by_the_sum_of_their_elements(a):
    """Any valid alignment: position, heading, curvature, cant, elevation and slope continuous at
    every joint (ε = 1e-6 m; bounds from the largest rates the generator allows: |κ| ≤ 1/100 m,
    |κ'| ≤ 2/(100·5) 1/m², |u'| ≤ 0.4/5, |z''| ≤ 1/2000 1/m, plus round-off); the end heading is ψ0 plus the sum of
    each element's turn (tangent 0, arc ±L/R, clothoid (κ0 + κ1)·L/2); the frame stays orthonormal
    and right-handed."""
    eps = 1e-6
    for s in [*a.joint_positions, *a._vertical.s0[1:]]:
        lo, hi = s - eps, s + eps
        assert np.linalg.norm(a.position(hi) - a.position(lo)) <= 2 * eps * 1.001 + 1e-9
        assert abs(a.heading(hi) - a.heading(lo))[0] <= 2 * eps / 100 + 1e-12
        assert abs(a.curvature(hi) - a.curvature(lo))[0] <= 2 * eps * 2 / (100 * 5) + 1e-14
        assert abs(a.cant(hi) - a.cant(lo))[0] <= 2 * eps * 0.4 / 5 + 1e-14
        assert abs(a.slope(hi) - a.slope(lo))[0] <= 2 * eps / 2000 + 1e-14
    turn, prev = 0.0, None
    curv = [(1 if e.direction == "left" else -1) / e.radius if e.type == "arc" else 0.0 for e in a.elements]
    for i, e in enumerate(a.elements):
        if e.type == "clothoid":
            turn += 0.5 * (curv[i - 1] + curv[i + 1]) * e.length
        else:
            turn += curv[i] * e.arc_length
    assert abs(a.heading(a.length)[0] - math.radians(a.heading_deg) - turn) < 1e-9
    s = np.linspace(-5.0, a.length + 5.0, 50)
    t, n, b = a.frame(s)
    for u, v in ((t, t), (n, n), (b, b)):
        assert np.allclose(np.einsum("ij,ij->i", u, v), 1.0, atol=1e-12)
    assert np.allclose(np.einsum("ij,ij->i", t, n), 0.0, atol=1e-12)
    assert np.allclose(np.cross(t, n), b, atol=1e-12)


# ---------------------------------------------------------------- cant

def test_cant_ramps_linearly_and_banks_the_rails():
    """Along the entry clothoid the cant is u·σ/L (left curve: positive, the right rail higher); on the
    arc u; the rails are base apart, their height difference is the cant (flat track) and the bank
    angle is asin(u/base); a right curve raises the left rail."""
    a = scurve()
    sigma = np.linspace(0.0, 80.0, 9)
    assert np.max(np.abs(a.cant(100.0 + sigma) - 0.1 * sigma / 80.0)) < 1e-15
    assert np.allclose(a.cant_gradient(100.0 + sigma[:-1]), 0.1 / 80.0, rtol=1e-14)
    s = np.array([120.0, 250.0, 600.0])            # clothoid, left arc, right arc
    left, right = a.rail_position(0, s), a.rail_position(1, s)
    u = a.cant(s)
    assert np.allclose(np.linalg.norm(left - right, axis=1), 1.5, rtol=1e-14)
    assert np.allclose(right[:, 2] - left[:, 2], u, atol=1e-14)
    assert np.allclose(u, [0.1 * 20 / 80, 0.1, -0.15], atol=1e-15)
    assert np.allclose(a.roll(s), np.arcsin(u / 1.5), atol=1e-15)
    _, n, b = a.frame(s)
    assert np.allclose(b[:, 2], np.sqrt(1 - (u / 1.5) ** 2), atol=1e-14)     # normal tilted by φ


# ---------------------------------------------------------------- vertical

def test_vertical_curve_is_the_parabola_through_its_pvi():
    """Grade +8 ‰ for 200 m, crest of R = 15000 m, grade −4 ‰: L = R·0.012 = 180 m; z on the curve is
    the parabola z1 + g1σ + (g2 − g1)σ²/(2L); its tangents meet at the PVI (σ = L/2) with the curve
    (g1 − g2)L/8 below it; z'' = −1/R; the centre line's z and tangent follow the profile."""
    a = make([{"type": "tangent", "length": 1000.0}], elevation=12.0,
             vertical=[{"type": "grade", "slope": 0.008, "length": 200.0}, {"type": "curve", "radius": 15000.0},
                       {"type": "grade", "slope": -0.004}])
    g1, g2, L, z1 = 0.008, -0.004, 180.0, 12.0 + 0.008 * 200.0
    sigma = np.linspace(0.0, L, 13)
    assert np.max(np.abs(a.elevation_at(200.0 + sigma) - (z1 + g1 * sigma + (g2 - g1) * sigma**2 / (2 * L)))) < 1e-12
    pvi = z1 + g1 * L / 2
    assert abs(a.elevation_at(200.0 + L / 2)[0] - (pvi - (g1 - g2) * L / 8)) < 1e-12
    assert abs(a.elevation_at(600.0)[0] - (pvi + g2 * (600.0 - 200.0 - L / 2))) < 1e-12   # back on the grade
    h = 1.0
    zpp = (a.elevation_at(290.0 + h) - 2 * a.elevation_at(290.0) + a.elevation_at(290.0 - h)) / h**2
    assert abs(zpp[0] + 1 / 15000.0) < 1e-12
    s = np.array([100.0, 250.0, 800.0])
    t, _, _ = a.frame(s)
    assert np.allclose(a.position(s)[:, 2], a.elevation_at(s))
    assert np.allclose(t[:, 2] / t[:, 0], a.slope(s), atol=1e-15)


# ---------------------------------------------------------------- engineering helpers

def test_balanced_speed_gives_no_uncompensated_acceleration():
    """On the arc: at v = √(gRu/base) a_nc = 0 (1e-12 m/s²); balanced cant = EN 13803's 11.8 V²/R
    [mm, km/h, m] (11.8 rounds 1500/(3.6²·9.81) = 11.7985: 2e-4); a_nc = v²/R − g u/base = g I/base,
    and within v²/R·φ²/2 of the exact in-plane balance v²/R·cos φ − g·sin φ."""
    a, R, u = scurve(), 3000.0, 0.1
    v = balanced_speed(R, u)
    assert abs(a.uncompensated_acceleration(250.0, v)[0]) < 1e-12
    assert abs(uncompensated_acceleration(v, R, u)) < 1e-12
    for V in (160.0, 250.0, 320.0):
        assert balanced_cant(V / 3.6, R) * 1000 == pytest.approx(11.8 * V**2 / R, rel=2e-4)
        v = V / 3.6
        anc = uncompensated_acceleration(v, R, u)
        assert anc == pytest.approx(a.uncompensated_acceleration(250.0, v)[0], rel=1e-12)
        assert anc == pytest.approx(G * cant_deficiency(v, R, u) / 1.5, rel=1e-12)
        phi = math.asin(u / 1.5)
        assert abs(anc - (v**2 / R * math.cos(phi) - G * math.sin(phi))) <= v**2 / R * phi**2 / 2 * 1.01
    # right arc: towards the right is negative
    assert a.uncompensated_acceleration(600.0, 50.0)[0] == pytest.approx(-(50.0**2 / 1500 - G * 0.15 / 1.5))


def test_the_shipped_example_loads_with_its_cited_figures():
    """trainmbs/data/alignment_r3000.toml: 940 m, R 3000 m left with 100 mm cant; the figures its
    comments cite (balanced 160 km/h; at 200 km/h I = 57 mm, a_nc = 0.37 m/s²; crest 200 m long)."""
    a = load_alignment()
    assert a.length == pytest.approx(940.0)
    assert a.curvature(470.0)[0] == pytest.approx(1 / 3000.0) and a.cant(470.0)[0] == pytest.approx(0.1)
    assert balanced_speed(3000.0, 0.1) * 3.6 == pytest.approx(160.0, abs=1.0)
    assert cant_deficiency(200 / 3.6, 3000.0, 0.1) == pytest.approx(0.057, abs=0.001)
    assert a.uncompensated_acceleration(470.0, 200 / 3.6)[0] == pytest.approx(0.37, abs=0.01)
    assert a.slope(570.0)[0] == pytest.approx(-0.005) and a.slope(369.0)[0] == pytest.approx(0.005)


# ---------------------------------------------------------------- bad input

T, C = {"type": "tangent", "length": 100.0}, {"type": "clothoid", "length": 50.0}
ARC = {"type": "arc", "radius": 3000.0, "direction": "left", "length": 100.0}


@pytest.mark.parametrize("data, field, allowed", [
    ({"elements": [{"type": "tangent", "length": -5.0}]}, "track.alignment.elements[0].length", "> 0 m"),
    ({"elements": [T, C, {**ARC, "radius": 50.0}]}, "track.alignment.elements[2].radius", ">= 100 m"),
    ({"elements": [{"type": "spiral", "length": 10.0}]}, "track.alignment.elements[0].type", "'clothoid'"),
    ({"elements": [T, C, T]}, "track.alignment.elements[1]", "different curvature"),
    ({"elements": [C, ARC]}, "track.alignment.elements[0]", "clothoid between"),
    ({"elements": [T, C, C, ARC]}, "track.alignment.elements[1]", "clothoid between"),
    ({"elements": [T, ARC]}, "track.alignment.elements[1]", "clothoid between elements of different curvature"),
    ({"elements": [ARC, {**ARC, "cant": 0.1}]}, "track.alignment.elements[1]", "different curvature or cant"),
    ({"elements": [{**ARC, "angle_deg": 3.0}]}, "track.alignment.elements[0].length", "angle_deg"),
    ({"elements": [{"type": "arc", "radius": 900.0, "length": 10.0}]}, "track.alignment.elements[0].direction", ""),
    ({"elements": [{**ARC, "direction": "up"}]}, "track.alignment.elements[0].direction", "'left'"),
    ({"elements": [{**T, "cant": 0.1}]}, "track.alignment.elements[0].cant", "leave 'cant' out"),
    ({"elements": [{**ARC, "cant": 0.4}]}, "track.alignment.elements[0].cant", "<= 0.25 m"),
    ({"elements": [{"type": "tangent", "lenght": 5.0}]}, "track.alignment.elements[0].lenght", "length"),
    ({"elements": []}, "track.alignment.elements", "at least one"),
    ({"elements": [T], "base": 3.0}, "track.alignment.base", "<= 2.5 m"),
    ({"elements": [T], "vertical": [{"type": "grade", "slope": 0.0, "length": 9.0},
                                    {"type": "curve", "radius": 9000.0}]},
     "track.alignment.vertical[1]", "vertical curve between two grades"),
    ({"elements": [T], "vertical": [{"type": "grade", "slope": 0.01}, {"type": "grade", "slope": 0.0}]},
     "track.alignment.vertical[0].length", "0 < length"),
    ({"elements": [T], "vertical": [{"type": "grade", "slope": 0.01, "length": 50.0},
                                    {"type": "grade", "slope": 0.0}]},
     "track.alignment.vertical[1]", "vertical curve between grades"),
    ({"elements": [T], "vertical": [{"type": "grade", "slope": 0.2}]}, "track.alignment.vertical[0].slope", "<= 0.1"),
    ({"elements": [T], "vertical": [{"type": "grade", "slope": 0.01, "length": 50.0}, {"type": "curve"},
                                    {"type": "grade", "slope": 0.0}]},
     "track.alignment.vertical[1].radius", "radius >= 500 m or length"),
])
def test_bad_input_names_the_field_and_the_allowed_range(data, field, allowed):
    with pytest.raises(DefinitionError) as info:
        alignment_from_mapping(data)
    assert info.value.field == field
    assert allowed in str(info.value)
