"""Irregularity spectra: formulas, unit conversions and band RMS against published values.

References are written here, not taken from the package: the formulas of data.md §1 re-typed with
scipy quadrature, and the RMS tables of data.md §1.1–1.3 (sditt's test values for the Chinese law).
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad

import irregularities as ir
from bridges.base.errors import DefinitionError

TWO_PI = 2.0 * math.pi


# --- Chinese TB/T 3352-2014 -----------------------------------------------------------------------
@pytest.mark.parametrize("component, rms_mm", [("vertical", 1.2203), ("alignment", 0.6678),
                                                ("cross_level", 0.5235), ("gauge", 0.3437)])
def test_chinese_rms_over_2_200_m(component, rms_mm):
    """∫S dΩ over 2–200 m reproduces sditt's RMS values to 0.1 % (they are given to 4 digits, i.e.
    to ≤ 0.01 %; 0.1 % leaves room for their rounding only)."""
    s = ir.chinese(component)
    assert s.band == (2.0, 200.0)
    assert s.rms((2.0, 200.0)) * 1e3 == pytest.approx(rms_mm, rel=1e-3)


def test_chinese_jacobian_f_to_omega():
    """S_Ω(Ω) = 1e-6·S_f(Ω/2π)/(2π): vertical segment 2 (0.0187 < f < 0.0474), A = 3.5588e-3,
    n = 1.9271, re-typed from data.md; a missing 1/(2π) would be off by 6.28×."""
    f = 0.03
    expected = 3.5588e-3 / f**1.9271 * 1e-6 / TWO_PI
    assert ir.chinese("vertical").psd(TWO_PI * f) == pytest.approx(expected, rel=1e-12)


def test_chinese_segments_join():
    """The piecewise law is continuous at its breaks (to the 4-5 digits of the published A, n)."""
    for c in ir.COMPONENTS:
        s = ir.chinese(c)
        for b in s.law.breaks_f:
            lo, hi = s.psd(TWO_PI * b * (1 - 1e-9)), s.psd(TWO_PI * b * (1 + 1e-9))
            assert lo == pytest.approx(hi, rel=5e-3), (c, b)


# --- German ORE B176 ------------------------------------------------------------------------------
def test_german_low_vertical_rms_1_80m():
    """data.md §1.4: 2.074 mm over 1–80 m (given to 4 digits → 0.05 % tolerance)."""
    assert ir.german("low", "vertical").rms((1.0, 80.0)) * 1e3 == pytest.approx(2.074, rel=5e-4)


@pytest.mark.parametrize("level, values", [("low", (2.07, 1.50, 0.32, 1.76)),
                                           ("high", (3.39, 2.56, 0.44, 2.88))])
def test_german_rms_table(level, values):
    """data.md §1.2 table (vertical, alignment, gauge, cross-level as 2bφ), rounded to 0.01 mm."""
    for comp, mm in zip(("vertical", "alignment", "gauge", "cross_level"), values):
        assert abs(ir.german(level, comp).rms() * 1e3 - mm) <= 0.005 + 1e-9, comp


def test_german_cross_level_is_height_difference():
    """Cross-level returned as Δz = 2bφ: S_Δz = (2b)² (Av/b²) Ωc² Ω² / [(Ω²+Ωr²)(Ω²+Ωc²)(Ω²+Ωs²)],
    b = 0.75 m, re-typed from data.md; returning the angle PSD would be 2.25× smaller."""
    w = 0.7
    Av, Oc, Or, Os, b = 4.032e-7, 0.8246, 0.0206, 0.4380, 0.75
    phi = (Av / b**2) * Oc**2 * w**2 / ((w**2 + Or**2) * (w**2 + Oc**2) * (w**2 + Os**2))
    assert ir.german("low", "cross_level").psd(w) == pytest.approx((2 * b) ** 2 * phi, rel=1e-12)


# --- FRA --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("cls, column, band, mm", [
    (1, "vertical", (1.524, 304.8), 37.6), (6, "vertical", (1.524, 304.8), 6.3),
    (1, "vertical", (1, 50), 13.7), (6, "vertical", (1, 50), 2.3),
    (1, "alignment", (1, 50), 22.9), (6, "alignment", (1, 50), 2.3),
    (1, "cross_level", (1, 50), 11.9), (6, "cross_level", (1, 50), 2.4)])
def test_fra_rms_table(cls, column, band, mm):
    """data.md §1.1 RMS table (rounded to 0.1 mm → |Δ| ≤ 0.05 mm). The table's "1.5–300 m" column is
    the FRA band 1.524–304.8 m: over exactly 1.5–300 m class 1 gives 37.26 mm, not 37.6."""
    assert abs(ir.fra(cls, column).rms(band) * 1e3 - mm) <= 0.05 + 1e-9


def test_fra_formula_and_cm2_conversion():
    """Class 4 vertical at Ω = 0.3: k·Av·Ωc²/[Ω²(Ω²+Ωc²)] cm² → ×1e-4 m²; cross-level 4k·Av·Ωc²/
    [(Ω²+Ωc²)(Ω²+Ωs²)] with Ωs = 1.1312 (data.md table)."""
    w, k, Av, Oc, Os = 0.3, 0.25, 0.5376, 0.8245, 1.1312
    assert ir.fra(4).psd(w) == pytest.approx(k * Av * Oc**2 / (w**2 * (w**2 + Oc**2)) * 1e-4, rel=1e-12)
    assert ir.fra(4, "cross_level").psd(w) == pytest.approx(
        4 * k * Av * Oc**2 / ((w**2 + Oc**2) * (w**2 + Os**2)) * 1e-4, rel=1e-12)


def test_fra_rms_decreases_with_class():
    rms = [ir.fra(c).rms() for c in range(1, 7)]
    assert all(a > b for a, b in zip(rms, rms[1:]))


# --- SNCF, Sato, table, by name -------------------------------------------------------------------
def test_sncf_closed_form_variance():
    """∫ A/(1+f/n0)³ df = (A n0/2)[(1+f1/n0)⁻² − (1+f2/n0)⁻²] over f = 1/40 … 1/2 m⁻¹ (TTB-2D's band);
    the per-f to per-Ω conversion must not change it."""
    A, n0 = 0.509 * 308e-6, 0.0489
    f1, f2 = 1 / 40, 1 / 2
    var = 0.5 * A * n0 * ((1 + f1 / n0) ** -2 - (1 + f2 / n0) ** -2)
    assert ir.sncf("good").variance() == pytest.approx(var, rel=1e-8)
    assert ir.sncf("poor").variance() == pytest.approx(var * 1.790 / 0.509, rel=1e-4)


def test_sato_closed_form_variance():
    """∫ A/Ω³ dΩ = (A/2)(Ω_l⁻² − Ω_u⁻²), A = 3.15e-7, band 1–80 m."""
    wl, wu = TWO_PI / 80, TWO_PI / 1
    assert ir.sato().variance() == pytest.approx(3.15e-7 / 2 * (wl**-2 - wu**-2), rel=1e-8)


def test_table_spectrum_reproduces_power_law(tmp_path):
    """A tabulated power law is reproduced exactly by log-log interpolation between its nodes, from
    arrays or a CSV; variance over a sub-band matches the closed form."""
    lam = np.geomspace(1.0, 100.0, 7)
    S = 2e-7 * (TWO_PI / lam) ** -3
    t = ir.table((lam, S), "alignment")
    assert t.band == pytest.approx((1.0, 100.0))
    w = 0.37
    assert t.psd(w) == pytest.approx(2e-7 * w**-3, rel=1e-10)
    assert t.psd(1e-3) == 0.0 and t.psd(100.0) == 0.0  # outside the table
    wl, wu = TWO_PI / 50, TWO_PI / 2
    assert t.variance((2, 50)) == pytest.approx(1e-7 * (wl**-2 - wu**-2), rel=1e-8)
    p = tmp_path / "s.csv"
    p.write_text("# my spectrum\nomega_rad_per_m,psd_m2_per_rad_per_m\n"
                 + "".join(f"{TWO_PI / a:.17g},{b:.17g}\n" for a, b in zip(lam, S)))
    assert ir.table(p).psd(w) == pytest.approx(t.psd(w), rel=1e-12)


def test_table_errors(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("wavelength_m,psd_m2_per_rad_per_m\n10,1e-6\n5,abc\n")
    with pytest.raises(DefinitionError, match=r"bad.csv:3 column psd_m2_per_rad_per_m.*abc"):
        ir.table(p)
    p.write_text("lambda,psd\n10,1e-6\n")
    with pytest.raises(DefinitionError, match=r"bad.csv:1.*bad header"):
        ir.table(p)
    with pytest.raises(DefinitionError, match="> 0"):
        ir.table(([1.0, 2.0], [1e-6, 0.0]))


def test_by_name_and_errors():
    assert ir.spectrum("fra", "gauge", class_=3) == ir.fra(3, "gauge")
    assert ir.spectrum("german", "alignment", level="high") == ir.german("high", "alignment")
    assert ir.spectrum("chinese", "gauge").rms() == ir.chinese("gauge").rms()
    with pytest.raises(DefinitionError, match=r"class.*1\.\.6"):
        ir.fra(7)
    with pytest.raises(DefinitionError, match="level.*'low', 'high'"):
        ir.german("medium")
    with pytest.raises(DefinitionError, match="component.*'vertical'"):
        ir.sncf("good", "alignment")
    with pytest.raises(DefinitionError, match="spectrum.*'fra'"):
        ir.spectrum("usa")
    with pytest.raises(DefinitionError, match="band"):
        ir.fra(6).variance((50.0, 1.0))


def test_variance_is_one_sided_integral():
    """variance() = ∫S dΩ, checked against an independent quad of the re-typed German formula."""
    Av, Oc, Or = 1.080e-6, 0.8246, 0.0206
    ref, _ = quad(lambda w: Av * Oc**2 / ((w**2 + Or**2) * (w**2 + Oc**2)), TWO_PI / 80, TWO_PI / 1,
                  epsrel=1e-12)
    assert ir.german("high").variance() == pytest.approx(ref, rel=1e-9)
