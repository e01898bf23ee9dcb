"""Profile generators: RMS and PSD of samples vs the target, seeding, amplitude convention, slopes,
interpolation, two-rail combination, ramp, resampling and CSV files.

Statistics (why the tolerances hold with margin; measured values are in the comments):

* IFFT over exactly one period P: Parseval makes the sample variance Σ a_k²/2, and the amplitudes are
  bin integrals of S, so it equals ∫S dΩ to quadrature accuracy for every seed (measured < 1e-6).
* Cosine sum: the sample variance of one realization differs from ∫S by (a) the jitter of the bins
  near Ω_l, where red spectra put most of the variance — relative std ≈ 1.15 (ΔΩ/Ω_l)^1.5 ≈ 0.6 % for
  S ∝ Ω⁻⁴ at the default ΔΩ = Ω_l/32 — and (b) cross terms between bins that a length
  L = 8·2π/ΔΩ averages to ~1/(2π·8) of their size. Measured per-seed RMS deviation ≤ 1.2 %; the mean
  of 4 seeds is within 0.7 % (Sato; ≤ 0.45 % for the others), so 2 % is > 4 standard deviations.
"""
import dataclasses
import math

import numpy as np
import pytest

import irregularities as ir
from bridges.base.errors import DefinitionError
from irregularities.profiles import default_bins, uniforms

TWO_PI = 2.0 * math.pi

ALL_SPECTRA = ([ir.fra(c, comp) for c in range(1, 7) for comp in ir.COMPONENTS]
               + [ir.german(lv, comp) for lv in ("low", "high") for comp in ir.COMPONENTS]
               + [ir.chinese(comp) for comp in ir.COMPONENTS]
               + [ir.sncf("good"), ir.sncf("poor"), ir.sato()])


def _id(s):
    return f"{s.name}-{s.component}".replace(" ", "_")


@pytest.mark.parametrize("spec", ALL_SPECTRA, ids=_id)
def test_ifft_rms_matches_integral(spec):
    """One full period (64 λ_max) of the IFFT profile: RMS = √∫S dΩ within 2 % (exact by Parseval,
    measured < 1e-6). The √(4SΔΩ) convention would give +41 %."""
    lo, hi = spec.band
    p = ir.ifft_profile(spec, 64 * hi, lo / 4, seed=11, period=64 * hi)
    sample = np.sqrt(np.mean(p.values[:-1] ** 2))  # drop the wrapped end point: exactly one period
    assert sample == pytest.approx(spec.rms(), rel=0.02)
    assert sample == pytest.approx(spec.rms(), rel=1e-5)  # the stronger, Parseval statement


COSINE_SPECTRA = ([ir.fra(6, "vertical"), ir.fra(6, "cross_level")]
                  + [ir.german(lv, comp) for lv in ("low", "high") for comp in ir.COMPONENTS]
                  + [ir.chinese(comp) for comp in ir.COMPONENTS]
                  + [ir.sncf("good"), ir.sncf("poor"), ir.sato()])


@pytest.mark.parametrize("spec", COSINE_SPECTRA, ids=_id)
def test_cosine_sum_rms_matches_integral(spec):
    """Cosine sum (default linear jittered bins): mean square of 4 seeds over L = 8·2π/ΔΩ each, RMS
    within 2 % of √∫S dΩ (see the module docstring; FRA alignment/gauge have the same shapes as
    vertical/cross-level and are covered through the IFFT test)."""
    lo, _ = spec.band
    wl, wu = spec.omega_band()
    length = 8 * TWO_PI / ((wu - wl) / default_bins(spec))
    ms = [np.mean(ir.spectral_representation(spec, length, lo / 2.5, seed=(s, 5)).values ** 2)
          for s in range(4)]
    assert math.sqrt(np.mean(ms)) == pytest.approx(spec.rms(), rel=0.02)


def _decade_ratios(omega, est, spec, wl, wu, guard):
    """Log-mean ratio est/S in each decade of Ω from Ω_l, skipping ``guard`` bins at both band edges."""
    keep = (omega > wl + guard) & (omega < wu - guard)
    out = []
    d0 = wl
    while d0 < wu:
        sel = keep & (omega >= d0) & (omega < 10 * d0)
        if sel.sum() >= 10:
            out.append((d0, float(np.exp(np.mean(np.log(est[sel] / spec.psd(omega[sel])))))))
        d0 *= 10
    return out


@pytest.mark.parametrize("spec", [ir.fra(6), ir.fra(1, "gauge"), ir.german("low", "cross_level"),
                                  ir.chinese("vertical"), ir.sncf("good")], ids=_id)
def test_ifft_welch_psd_matches_target(spec):
    """Welch PSD (Hann, 50 % overlap, 31 segments of 16 λ_max) of an IFFT sample: the log-mean ratio
    to S in each decade is within 15 %. Each Welch value has ≈ 2·31/1.06 ≈ 58 degrees of freedom
    (relative std ≈ 19 %, log-bias ≈ −1/58); a decade holds ≥ 10 bins (≥ 5 independent), so the
    decade mean has std ≤ 8.5 % in the worst (first) decade and ≈ 1–3 % elsewhere; leakage of the
    Hann window is excluded by skipping 4 bins (2 main-lobe widths) at each band edge.
    Measured: all decade ratios within 0.997–1.006 (random phases, fixed amplitudes scatter less
    than the χ² estimate)."""
    lo, hi = spec.band
    dx = lo / 4
    nseg = int(round(16 * hi / dx))
    p = ir.ifft_profile(spec, 16 * nseg * dx, dx, seed=3)
    omega, est = ir.sample_psd(p, nperseg=nseg)
    wl, wu = spec.omega_band()
    ratios = _decade_ratios(omega, est, spec, wl, wu, 4 * (omega[1] - omega[0]))
    assert len(ratios) >= 2
    for d0, r in ratios:
        assert abs(r - 1) < 0.15, (d0, r)


def test_cosine_sum_welch_psd_matches_target():
    """Same check for the cosine sum (German low vertical), 31 segments of 16 λ_max (measured 0.99)."""
    spec = ir.german("low")
    dx = 0.25
    nseg = int(16 * 80 / dx)
    p = ir.spectral_representation(spec, 16 * nseg * dx, dx, seed=4)
    omega, est = ir.sample_psd(p, nperseg=nseg)
    wl, wu = spec.omega_band()
    for d0, r in _decade_ratios(omega, est, spec, wl, wu, 4 * (omega[1] - omega[0])):
        assert abs(r - 1) < 0.15, (d0, r)


def test_sample_psd_integrates_to_variance():
    """sample_psd is one-sided in m²/(rad/m): Σ S ΔΩ = sample variance (Welch with a Hann window
    preserves power to within the segment-to-segment scatter; 2 % with 63 segments)."""
    p = ir.ifft_profile(ir.chinese("alignment"), 32 * 400.0, 0.5, seed=8)
    omega, est = ir.sample_psd(p, nperseg=1600)
    assert np.sum(est) * (omega[1] - omega[0]) == pytest.approx(np.var(p.values), rel=0.02)


# --- amplitude convention: the factor-of-2 trap -----------------------------------------------------
def test_single_bin_amplitude_is_sqrt_2_S_dOmega():
    """One bin, no jitter: the profile is a_1 cos(Ω_1 x + φ), Ω_1 the bin centre, a_1 = √(2 S ΔΩ)
    (one-sided). The two-sided trap a = √(4SΔΩ) = 2√(SΔΩ) would be √2 larger; the test fails for
    it because the tolerance is 1e-6."""
    spec = ir.german("low")
    band = (9.0, 11.0)
    wl, wu = spec.omega_band(band)
    w1 = 0.5 * (wl + wu)
    a1 = math.sqrt(2 * spec.psd(w1) * (wu - wl))
    p = ir.spectral_representation(spec, 4 * TWO_PI / w1, 0.01, seed=1, band=band, n_bins=1, jitter=False)
    phi = TWO_PI * uniforms(1, 2)[0]
    np.testing.assert_allclose(p.values, a1 * np.cos(w1 * p.x + phi), rtol=0, atol=1e-9 * a1)
    # the sampled maximum misses the crest by at most a·(Ω dx)²/8 ≈ 5e-6 a
    assert np.max(np.abs(p.values)) == pytest.approx(a1, rel=1e-5)


def test_cosine_sum_matches_direct_sum():
    """The block-factored complex evaluation equals the plain Σ a_k cos(Ω_k x + φ_k) written here,
    with phases and jitter from the same PCG64 raw stream."""
    spec = ir.chinese("gauge")
    n, dx, L = 300, 0.5, 1200.0
    p = ir.spectral_representation(spec, L, dx, seed=9, n_bins=n)
    u = uniforms(9, 2 * n)
    edges = np.linspace(*spec.omega_band(), n + 1)
    w = edges[:-1] + u[n:] * np.diff(edges)
    a = np.sqrt(2 * spec.psd(w) * np.diff(edges))
    ref = np.cos(np.outer(p.x, w) + TWO_PI * u[:n]) @ a
    dref = -np.sin(np.outer(p.x, w) + TWO_PI * u[:n]) @ (a * w)
    np.testing.assert_allclose(p.values, ref, rtol=0, atol=1e-12 * np.abs(a).sum())
    np.testing.assert_allclose(p.slope, dref, rtol=0, atol=1e-12 * np.abs(a * w).sum())


# --- seeds ------------------------------------------------------------------------------------------
def test_same_seed_bitwise_identical():
    s = ir.fra(5, "alignment")
    for gen in (ir.spectral_representation, ir.ifft_profile):
        a, b = gen(s, 500.0, 0.25, 42), gen(s, 500.0, 0.25, 42)
        assert a.values.tobytes() == b.values.tobytes() and a.slope.tobytes() == b.slope.tobytes()


def test_seed_stream_is_pinned():
    """PCG64 raw output is stable across NumPy versions (NEP 19); pin the first uniforms of seed 0
    (values from PCG64(0).random_raw: a change of the seeding scheme breaks reproducibility)."""
    raw = np.random.PCG64(0).random_raw(2)
    expected = (raw >> np.uint64(11)).astype(float) * 2.0**-53
    np.testing.assert_array_equal(uniforms(0, 2), expected)
    np.testing.assert_allclose(uniforms(0, 3), [0.6369616873214543, 0.2697867137638703,
                                                0.04097352393619469], rtol=0, atol=0)


@pytest.mark.parametrize("gen", [ir.spectral_representation, ir.ifft_profile])
def test_different_seeds_uncorrelated(gen):
    """Sample correlation of two seeds over L: for independent zero-mean processes its std is
    √(π ∫S² dΩ / L) / ∫S dΩ (the one-sided R(τ) = ∫S cos Ωτ dΩ gives ∫R² dτ = π∫S² dΩ); require
    |ρ| < 4 std (false-failure chance 6e-5). Same seed, sanity: ρ = 1."""
    spec = ir.german("low")
    L = 20000.0
    a, b = gen(spec, L, 0.25, 1), gen(spec, L, 0.25, 2)
    rho = np.mean(a.values * b.values) / math.sqrt(np.mean(a.values**2) * np.mean(b.values**2))
    w = np.linspace(*spec.omega_band(), 200001)
    s2 = np.trapezoid(spec.psd(w) ** 2, w)
    std = math.sqrt(math.pi * s2 / L) / spec.variance()
    assert abs(rho) < 4 * std, (rho, std)
    assert std < 0.05  # the bound is meaningful


# --- slopes -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("gen", [ir.spectral_representation, ir.ifft_profile])
def test_slope_matches_finite_difference(gen):
    """Central difference (r(x+h) − r(x−h))/2h has transfer sin(Ωh)/(Ωh) ≥ 1 − (Ω_u h)²/6 for every
    component of the sum, so its RMS deviation from the exact r′ is ≤ (Ω_u h)²/6·RMS(r′) (= 2.6 % at
    h = λ_min/16). A wrong sign or factor in r′ gives ≥ 100 %."""
    spec = ir.german("high", "alignment")
    h = spec.band[0] / 16
    p = gen(spec, 2000.0, h, 5)
    fd = (p.values[2:] - p.values[:-2]) / (2 * h)
    ex = p.slope[1:-1]
    bound = (spec.omega_band()[1] * h) ** 2 / 6
    err = math.sqrt(np.mean((fd - ex) ** 2)) / math.sqrt(np.mean(ex**2))
    assert err <= bound
    assert err > 1e-4  # the check has resolution: FD really differs at this h


# --- two rails, ramp, interpolation, resampling -----------------------------------------------------
def _profiles(L=400.0, dx=0.25):
    s = [ir.german("low", c) for c in ir.COMPONENTS]
    return [ir.spectral_representation(sp, L, dx, seed=(3, i)) for i, sp in enumerate(s)]


def test_two_rail_combination_and_signs():
    v, a, c, g = _profiles()
    t = ir.TrackIrregularity.from_components(vertical=v, alignment=a, cross_level=c, gauge=g)
    np.testing.assert_allclose(t.z_left - t.z_right, c.values, atol=1e-15)   # cross-level z_L − z_R
    np.testing.assert_allclose(0.5 * (t.z_left + t.z_right), v.values, atol=1e-15)
    np.testing.assert_allclose(t.y_left - t.y_right, g.values, atol=1e-15)   # gauge y_L − y_R
    np.testing.assert_allclose(0.5 * (t.y_left + t.y_right), a.values, atol=1e-15)
    np.testing.assert_allclose(t.slopes[0], v.slope + 0.5 * c.slope, atol=1e-15)


def test_at_cubic_hermite_against_analytic_sinusoid():
    """Grid of a sine with exact slopes; cubic Hermite errors ≤ h⁴/384·max|r⁗| (value) and
    √3/216·h³·max|r⁗| (slope); linear ≤ h²/8·max|r″| with slope error ≤ h/2·max|r″|."""
    k, A, h = TWO_PI / 7.0, 3e-3, 0.25
    x = np.arange(0, 100 + h / 2, h)
    prof = ir.Profile(x, A * np.sin(k * x), A * k * np.cos(k * x), "vertical")
    t = ir.TrackIrregularity.from_components(vertical=prof)
    s = np.random.Generator(np.random.PCG64(0)).uniform(0, 100, 500)
    vals, ders = t.at(s)
    assert vals.shape == (4, 500) and ders.shape == (4, 500)
    assert np.max(np.abs(vals[0] - A * np.sin(k * s))) <= h**4 / 384 * A * k**4
    assert np.max(np.abs(ders[1] - A * k * np.cos(k * s))) <= math.sqrt(3) / 216 * h**3 * A * k**4
    assert np.all(vals[2:] == 0)
    lv, ld = t.at(s, "linear")
    assert np.max(np.abs(lv[0] - A * np.sin(k * s))) <= h**2 / 8 * A * k**2
    assert np.max(np.abs(ld[0] - A * k * np.cos(k * s))) <= h / 2 * A * k**2
    # outside the grid: 0 with 0 slope
    ov, od = t.at(np.array([-1.0, 100.5]))
    assert np.all(ov == 0) and np.all(od == 0)


def test_at_midpoints_of_random_profile():
    """Same seed at dx and dx/2 gives the same Ω_k and φ_k (bins depend only on the band), so the fine
    profile's odd points are exact values at the coarse midpoints: Hermite interpolation of the
    coarse grid (dx = λ_min/10) agrees to 1e-3 of the RMS (per-frequency bound (Ω_u dx)⁴/384 = 4e-4)."""
    spec = ir.german("low", "gauge")
    dx = spec.band[0] / 10
    coarse = ir.spectral_representation(spec, 300.0, dx, 2)
    fine = ir.spectral_representation(spec, 300.0, dx / 2, 2)
    t = ir.TrackIrregularity.from_components(gauge=coarse)
    mid = fine.x[1::2]
    vals, ders = t.at(mid)
    assert np.max(np.abs(vals[2] - 0.5 * fine.values[1::2])) <= 1e-3 * coarse.rms()
    assert np.sqrt(np.mean((ders[2] - 0.5 * fine.slope[1::2]) ** 2)) <= 1e-2 * np.sqrt(np.mean(fine.slope**2))


def test_spline_without_slopes_is_consistent():
    """From CSV (no slopes) at() uses a cubic spline; its slope agrees with a central difference of
    its own values to O(h²) (h = 1e-4 m → ~1e-9 relative)."""
    v, *_ = _profiles(200.0, 0.1)
    base = ir.TrackIrregularity.from_components(vertical=v)
    t = ir.TrackIrregularity(base.x, base.rails, None)
    s = np.linspace(10, 190, 777)
    e = 1e-4
    (vp, _), (vm, _), (_, d) = t.at(s + e), t.at(s - e), t.at(s)
    np.testing.assert_allclose((vp[0] - vm[0]) / (2 * e), d[0], rtol=0, atol=1e-6 * np.abs(d[0]).max())


def test_ramp_in():
    """Cosine taper: 0 value and 0 slope at the start, untouched after ``ramp``, slope (r w)′ = r′w + r w′
    with w = (1 − cos(πx/20))/2 re-typed here; on a constant profile the slope is w′, checked by a
    central difference: error ≤ h²/6·max|w‴| on the smooth part, ≤ h/4·|jump of w″| = h/4·(π/20)²/2 at
    x = 20 m where the C¹ taper meets w = 1."""
    v, a, c, g = _profiles()
    t = ir.TrackIrregularity.from_components(v, a, c, g)
    r = t.with_ramp(20.0)
    assert np.all(r.rails[:, 0] == 0) and np.all(r.slopes[:, 0] == 0)
    after = t.x >= 20.0
    np.testing.assert_array_equal(r.rails[:, after], t.rails[:, after])
    half = np.argmin(np.abs(t.x - 10.0))
    np.testing.assert_allclose(r.rails[:, half], 0.5 * t.rails[:, half], rtol=1e-12)
    x = t.x
    w = np.where(x < 20, 0.5 * (1 - np.cos(np.pi * x / 20)), 1.0)
    dw = np.where(x < 20, 0.5 * np.pi / 20 * np.sin(np.pi * x / 20), 0.0)
    np.testing.assert_allclose(r.slopes, t.slopes * w + t.rails * dw, rtol=1e-12, atol=1e-18)
    one = ir.TrackIrregularity(x, np.ones((4, x.size)), np.zeros((4, x.size))).with_ramp(20.0)
    h = x[1] - x[0]
    fd = (one.rails[:, 2:] - one.rails[:, :-2]) / (2 * h)
    assert np.max(np.abs(fd - one.slopes[:, 1:-1])) <= 1.001 * h / 4 * 0.5 * (np.pi / 20) ** 2


def test_resample():
    """Resampling onto a finer grid reproduces values of the original (Hermite on exact slopes) at the
    shared points exactly and keeps defects analytic."""
    v, *_ = _profiles()
    dip = ir.CosineDip(depth=2e-3, length=0.6, position=123.4)
    t = ir.TrackIrregularity.from_components(vertical=v).with_defects(dip)
    r = t.resample(0.125)
    assert r.x[1] - r.x[0] == pytest.approx(0.125)
    np.testing.assert_allclose(r.rails[:, ::2], t.rails, rtol=0, atol=1e-15)
    assert r.defects == (dip,)
    assert r.at(123.4)[0][0] == pytest.approx(t.at(123.4)[0][0], abs=1e-12)
    with pytest.raises(DefinitionError, match="dx"):
        t.resample(-1.0)


# --- CSV --------------------------------------------------------------------------------------------
def test_csv_round_trip(tmp_path):
    v, a, c, g = _profiles(100.0, 0.25)
    t = ir.TrackIrregularity.from_components(v, a, c, g, source="German low, seed 3").with_defects(
        ir.Step(height=1e-3, position=50.0, smoothing=2.0, direction="lateral", rail="left"))
    path = t.to_csv(tmp_path / "p.csv")
    header = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")][0]
    assert header == "position_m,z_left_m,z_right_m,y_left_m,y_right_m"
    back = ir.TrackIrregularity.from_csv(path)
    np.testing.assert_array_equal(back.x, t.x)
    np.testing.assert_array_equal(back.rails, t.sampled()[0])
    assert back.slopes is None


@pytest.mark.parametrize("content, pattern", [
    ("position_m,z_left_m,z_right_m,y_left_m\n0,0,0,0\n", r"bad.csv:1.*missing column\(s\) y_right_m"),
    ("position_m,z_left_m,z_right_m,y_left_m,y_right_m\n0,0,0,0,0\n1,0,x1,0,0\n",
     r"bad.csv:3 column z_right_m: not a number: 'x1'"),
    ("position_m,z_left_m,z_right_m,y_left_m,y_right_m\n0,0,0,0,0\n1,0,0,0\n",
     r"bad.csv:3: expected 5 columns, got 4"),
    ("# c\nposition_m,z_left_m,z_right_m,y_left_m,y_right_m\n0,0,0,0,0\n2,0,0,0,0\n1,0,0,0,0\n",
     r"bad.csv:5 column position_m.*does not increase"),
    ("position_m,z_left_m,z_right_m,y_left_m,y_right_m\n0,0,0,0,0\n", r"at least 2 data rows"),
    ("position_m,z_left_m,z_right_m,y_left_m,y_right_m\n0,0,0,0,0\n1,nan,0,0,0\n",
     r"bad.csv:3 column z_left_m.*not finite"),
])
def test_csv_errors_name_line_and_column(tmp_path, content, pattern):
    p = tmp_path / "bad.csv"
    p.write_text(content)
    with pytest.raises(DefinitionError, match=pattern):
        ir.TrackIrregularity.from_csv(p)


def test_csv_any_column_order_and_missing_file(tmp_path):
    p = tmp_path / "o.csv"
    p.write_text("z_right_m,position_m,z_left_m,y_left_m,y_right_m\n2,0,1,3,4\n2,1,1,3,4\n")
    t = ir.TrackIrregularity.from_csv(p)
    np.testing.assert_array_equal(t.rails[:, 0], [1, 2, 3, 4])
    with pytest.raises(DefinitionError, match="file not found"):
        ir.TrackIrregularity.from_csv(tmp_path / "nope.csv")


def test_generator_input_errors():
    with pytest.raises(DefinitionError, match=r"dx.*lambda_min/2"):
        ir.spectral_representation(ir.german("low"), 100.0, 0.6, 1)
    with pytest.raises(DefinitionError, match="seed"):
        ir.ifft_profile(ir.german("low"), 100.0, 0.25, -1)
    with pytest.raises(DefinitionError, match="length"):
        ir.ifft_profile(ir.german("low"), 0.0, 0.25, 1)


def test_csv_writer_refuses_a_non_finite_profile_and_round_trips_a_finite_one(tmp_path):
    """A NaN defect field (NaN in the sampled profile) used to be written as 'nan' cells that
    from_csv then rejected: the writer must refuse before writing (no file left), naming the
    position; the same profile with a finite defect round-trips exactly. (Defects now refuse NaN
    fields themselves; the NaN one is made here past that check, as code building defects could.)"""
    x = np.linspace(0.0, 10.0, 41)
    base = ir.TrackIrregularity(x, np.zeros((4, x.size)), None, (), "flat")
    nan_dip = object.__new__(ir.CosineDip)
    for name, value in dict(depth=float("nan"), length=1.0, position=5.0).items():
        object.__setattr__(nan_dip, name, value)
    for f in dataclasses.fields(ir.CosineDip):             # the other fields at their defaults
        if not hasattr(nan_dip, f.name):
            object.__setattr__(nan_dip, f.name, f.default)
    bad = base.with_defects(nan_dip)
    with pytest.raises(DefinitionError, match=r"irregularity.defects.*x = 4\.5 m"):
        bad.to_csv(tmp_path / "bad.csv")
    assert list(tmp_path.iterdir()) == []
    good = base.with_defects(ir.CosineDip(depth=2e-3, length=1.0, position=5.0))
    back = ir.TrackIrregularity.from_csv(good.to_csv(tmp_path / "good.csv"))
    np.testing.assert_array_equal(back.rails, good.sampled()[0])
    assert back.rails[0].min() == -2e-3
