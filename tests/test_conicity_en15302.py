"""Equivalent conicity against the EN 15302 benchmark (issue 11, part 4).

Data: the nine Annex E rolling-radius-difference functions Δr [mm] on a 0.1 mm grid (E1–E4 wheels A, B,
H, I on rail A; E5–E8 the same with one wheel 918 mm instead of 920 mm, so Δr(0) ≈ 1 mm and the
oscillation is not centred on y = 0; E9 wheel A right / B left), read in place from the project's
shared reference folder (``TRAINMBS_EXTERNAL_DATA``, default ``../shared/reference/external`` beside the checkout;
sources and grids in its README.md). The files hold Δr only, not the standard's tan γ_e, so the
reference here is an independent solution of EN 15302's definition: the kinematic equation
y'' = −Δr(y)/(2·e0·r0) (e0 = 0.75 m half contact distance, r0 = 0.46 m; tan γ_e does not depend on
e0·r0) integrated in the distance travelled with an explicit fixed-step RK4 written below, shot from
rest at the left turning point, the start point found (regula falsi) so that half the peak-to-peak
motion is ŷ; the wavelength is twice the distance to the next turning point and
tan γ_e = 4π²·e0·r0/λ² (Klingel). The code under test instead integrates the first integral by
quadrature.

Tolerance band: EN 15302 Annex F, Δ(tan γ_e) = ±min(0.05, 0.5·tan γ_e) about the reference (as
quoted in the README of github.com/criogenox/B_ECC-Equivalent-Conicity-Calculation, the source of the
Δr files). That repository also tabulates the Annex E reference tan γ_e (``data/ben_E*.dat``, not in
the shared data, so not used here); checked once by hand, the code under test matches them to
≤ 0.0007 for E1–E4 and E6–E9 and ≤ 0.0062 for E5 at every amplitude 1–6 mm that the Δr tables cover.
"""
from __future__ import annotations

import math
import os
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from bridges.base.errors import DefinitionError
from trainmbs.wheel_rail import equivalent_conicity

#: the project's shared reference folder sits beside the checkout (``../shared``), also in CI
_BESIDE = Path(__file__).resolve().parents[2] / "shared" / "reference" / "external"
DATA = Path(os.environ.get("TRAINMBS_EXTERNAL_DATA", str(_BESIDE))) / "en15302"
#: lateral grid [mm] of each case (first, last point; 0.1 mm step), from the data folder's README
GRIDS = {"E1": (-6.8, 6.8), "E2": (-6.8, 6.8), "E3": (-6.8, 6.8), "E4": (-7.1, 7.1), "E5": (-6.8, 6.8),
         "E6": (-6.9, 6.8), "E7": (-6.8, 6.7), "E8": (-7.1, 7.0), "E9": (-6.8, 6.8)}
E0, R0 = 0.75, 0.46                      # m: half contact distance, 920 mm wheels (tan γ_e independent of both)
AMPLITUDES = np.round(np.arange(1.0, 6.0001, 0.1), 1) * 1e-3      # m


def _case(name: str) -> tuple[np.ndarray, np.ndarray]:
    path = DATA / f"dr_ce_{name}.dat"
    if not path.exists():
        pytest.skip(f"EN 15302 benchmark data not found at {path} (set TRAINMBS_EXTERNAL_DATA)")
    dr = np.loadtxt(path) * 1e-3
    lo, hi = GRIDS[name]
    y = np.linspace(lo, hi, dr.size) * 1e-3
    assert np.allclose(np.diff(y), 1e-4, atol=1e-12), "grid of the data file not the README's"
    return y, dr


def _band(ref: float) -> float:
    """EN 15302 Annex F tolerance on tan γ_e."""
    return min(0.05, 0.5 * ref)


def _shoot(y: np.ndarray, dr: np.ndarray, ys: np.ndarray, h: float = 2e-3, x_max: float = 60.0):
    """Klingel motion from rest at ``ys`` [m] (vectorised RK4, step ``h`` [m] of distance): the next
    turning point y_max [m] (cubic Hermite at the sign change of y') and the distance to it [m]
    (inf if the wheelset does not move or has not turned by ``x_max``)."""
    def acc(q):
        return -np.interp(q, y, dr) / (2.0 * E0 * R0)

    q, p = ys.astype(float).copy(), np.zeros(ys.size)
    ymax, half = ys.astype(float).copy(), np.full(ys.size, np.inf)
    done = acc(q) <= 0.0                           # not pushed to the right: no motion to the right
    x = 0.0
    while not done.all() and x < x_max:
        k1q, k1p = p, acc(q)
        k2q, k2p = p + 0.5 * h * k1p, acc(q + 0.5 * h * k1q)
        k3q, k3p = p + 0.5 * h * k2p, acc(q + 0.5 * h * k2q)
        k4q, k4p = p + h * k3p, acc(q + h * k3q)
        qn = q + h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        pn = p + h / 6.0 * (k1p + 2 * k2p + 2 * k3p + k4p)
        hit = ~done & (p > 0.0) & (pn <= 0.0)
        if hit.any():
            t = p[hit] / (p[hit] - pn[hit])
            ymax[hit] = ((2 * t**3 - 3 * t**2 + 1) * q[hit] + (t**3 - 2 * t**2 + t) * h * p[hit]
                         + (3 * t**2 - 2 * t**3) * qn[hit] + (t**3 - t**2) * h * pn[hit])
            half[hit] = x + t * h
            done |= hit
        q, p, x = qn, pn, x + h
    return ymax, half


def klingel_reference(y: np.ndarray, dr: np.ndarray, amplitudes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Independent tan γ_e [-] at ``amplitudes`` [m] and the left turning point [m] of each cycle;
    NaN where the cycle leaves the table; 0 where Δr ≡ 0 over a whole cycle (no motion, λ = ∞)."""
    yz = y[np.argmax(dr >= 0.0)]                   # first table point with Δr ≥ 0: the left turning
    grid = np.linspace(y[0], yz, 241)              # point lies left of it
    top, _ = _shoot(y, dr, grid)
    amp_grid = 0.5 * (top - grid)                  # decreasing towards yz
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate(([0], (dr == 0.0).astype(int), [0])))))[::2]
    zero_width = (runs.max() - 1) * 1e-4 if runs.size else -1.0     # widest exact-zero stretch [m]
    lam, start = np.full(amplitudes.size, np.nan), np.full(amplitudes.size, np.nan)
    zero = 2.0 * amplitudes <= zero_width + 1e-9
    lam[zero] = 0.0
    todo = ~zero & (amplitudes <= amp_grid[0])     # the others' cycles reach beyond the table
    a = amplitudes[todo]
    k = np.array([min(int(np.nonzero(amp_grid >= v)[0][-1]), grid.size - 2) for v in a], dtype=int)
    lo, hi, f_lo, f_hi = grid[k], grid[k + 1], amp_grid[k] - a, amp_grid[k + 1] - a
    for _ in range(40):                            # Illinois regula falsi on the start points
        mid = np.where(f_hi != f_lo, lo - f_lo * (hi - lo) / np.where(f_hi != f_lo, f_hi - f_lo, 1.0),
                       0.5 * (lo + hi))
        top, half = _shoot(y, dr, mid)
        f = 0.5 * (top - mid) - a
        if np.all(np.abs(f) < 1e-9):
            break
        same = np.sign(f) == np.sign(f_lo)
        lo, f_lo, f_hi = np.where(same, mid, lo), np.where(same, f, 0.5 * f_lo), np.where(same, 0.5 * f_hi, f)
        hi = np.where(same, hi, mid)
    assert np.all(np.abs(f) < 1e-9), "reference shooting did not converge"
    inside = top <= y[-1] + 1e-9
    idx = np.flatnonzero(todo)[inside]
    lam[idx] = 4.0 * math.pi**2 * E0 * R0 / (2.0 * half[inside]) ** 2
    start[idx] = mid[inside]
    return lam, start


@lru_cache(maxsize=None)
def _reference(name: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`klingel_reference` of case ``name`` at :data:`AMPLITUDES` (computed once per session)."""
    y, dr = _case(name)
    return klingel_reference(y, dr, AMPLITUDES)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(GRIDS))
def test_integration_within_en15302_band(name):
    """The default method (Annex B, nonlinear integration about the oscillation's own centre) is within
    the Annex F band of the independent reference at every amplitude 1–6 mm (0.1 mm steps) and, as
    both solve the same equation, within 2e-5 of it (measured ≤ 3e-6: RK4 step 2 mm; near the jumps a
    1 nm amplitude error moves tan γ_e by 1e-6); Δr ≡ 0 over the cycle (E4, ŷ ≤ 1.7 mm) gives 0;
    where the cycle leaves the table (E5 from 5.5 mm, E6 from 5.7, E7 from 5.2: the shifted centre
    needs Δr beyond ±6.8 mm) a DefinitionError names the amplitude. Fails on the old code: its
    regression default leaves the band at E2 3.0 mm (+57 %), E3 2.6 mm (+71 %), E4 1.8 mm (+118 %);
    its integration about y = 0 puts E5 6 of 45 amplitudes outside the band and raises at 13 more
    (E6 28 + 13 of 47, E7 18 + 17 of 42, E8 17 + 11 of 51), and gets E4 ŷ ≤ 1.7 mm wrong or raises."""
    y, dr = _case(name)
    ref, _ = _reference(name)
    assert np.isfinite(ref[AMPLITUDES <= 5.0e-3 + 1e-9]).all()
    for a, r in zip(AMPLITUDES, ref):
        if np.isnan(r):
            with pytest.raises(DefinitionError, match="amplitude"):
                equivalent_conicity(y, dr, a)
            continue
        lam = equivalent_conicity(y, dr, a)
        assert abs(lam - r) <= _band(r), (a, lam, r)
        assert lam == pytest.approx(r, abs=2e-5), (a, lam, r)
        assert lam == equivalent_conicity(y, dr, a, "integration")


def _jump_near(y: np.ndarray, dr: np.ndarray, at: float, reach: float = 5e-4) -> bool:
    """Whether Δr jumps (slope > 5, i.e. local conicity > 2.5: flange or two-point contact) within
    ``reach`` [m] of ``at`` [m]."""
    steep = np.abs(np.diff(dr) / np.diff(y)) > 5.0
    return bool(np.any(steep & (y[1:] > at - reach) & (y[:-1] < at + reach)))


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(GRIDS))
def test_regression_about_own_centre(name):
    """Annex C regression over the cycle about its own centre: within the Annex F band of the
    reference wherever no jump of Δr lies within 0.5 mm of a turning point of the reference cycle
    (28–50 of the 51 amplitudes per case; measured: all points outside the band have a jump within
    0.3 mm). With a jump there it can leave the band (a harmonic linearisation overweights the
    extremes of the cycle: E2 3.0 mm +57 %, E4 1.8 mm +118 %), hence the default and the creep model
    use the integration. Fails on the old code (regression about y = 0) for the pairs not centred on
    y = 0 (outside the band: E5 38 of 45 amplitudes, E6 30 of 47, E7 31 of 42, E8 18 of 51, E9 3 of 51)."""
    y, dr = _case(name)
    ref, start = _reference(name)
    checked = 0
    for a, r, y1 in zip(AMPLITUDES, ref, start):
        if not r > 0 or _jump_near(y, dr, y1) or _jump_near(y, dr, y1 + 2 * a):
            continue
        lam = equivalent_conicity(y, dr, a, "regression")
        assert abs(lam - r) <= _band(r), (a, lam, r)
        checked += 1
    assert checked >= 25


def test_translation_invariance_and_zero():
    """EN 15302's amplitude is about the oscillation's own centre, so shifting the Δr table sideways
    by c = 1.3 mm changes neither method's tan γ_e (1e-9; old code: about y = 0); Δr ≡ 0 gives 0
    for both methods (old code: the integration raised an error)."""
    y, dr = _case("E1")
    for method in ("integration", "regression"):
        for a in (2e-3, 3.5e-3, 5e-3):
            assert equivalent_conicity(y + 1.3e-3, dr, a, method) == pytest.approx(
                equivalent_conicity(y, dr, a, method), abs=1e-9)
        assert equivalent_conicity(y, np.zeros_like(y), 3e-3, method) == 0.0
