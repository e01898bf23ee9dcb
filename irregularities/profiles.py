"""Random irregularity profiles from a one-sided PSD, and the two-rail track irregularity.

Generators (Shinozuka–Deodatis spectral representation, one-sided S as in :mod:`.spectra`):

* :func:`spectral_representation`: r(x) = Σ a_k cos(Ω_k x + φ_k), a_k = √(2 S(Ω_k) ΔΩ_k), so that
  Σ a_k²/2 ≈ ∫ S dΩ; φ_k independent uniform in [0, 2π); Ω_k jittered uniformly inside bin k.
  The slope r′ = −Σ a_k Ω_k sin(Ω_k x + φ_k) is exact.
* :func:`ifft_profile`: the same sum on the FFT grid Ω_k = k·2π/P (period P ≥ length), computed with
  ``numpy.fft.irfft``; r′ is computed spectrally (exact derivative of the trigonometric interpolant).

Random numbers: ``numpy.random.PCG64(seed)``; uniforms are taken from the raw 64-bit stream
(``random_raw``, top 53 bits), which NumPy keeps stable across versions and machines (NEP 19 guarantees
bit-generator streams, not ``Generator`` method streams). The same seed gives the same phases
everywhere; the profile values then agree to floating-point rounding of the trigonometric functions.

Two rails (sign convention, z up, y to the left, looking in the direction of increasing x)::

    z_L = z_v + z_c/2,  z_R = z_v − z_c/2   (cross-level z_c = z_L − z_R > 0: left rail higher)
    y_L = y_a + y_g/2,  y_R = y_a − y_g/2   (gauge y_g = y_L − y_R > 0: gauge widened)
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Sequence

import numpy as np

from bridges.base.errors import DefinitionError
from bridges.base.schema import read_text

from .defects import Defect, rail_contribution
from .spectra import Spectrum

RAILS = ("z_left", "z_right", "y_left", "y_right")
"""Order of the rail signals in :class:`TrackIrregularity` arrays: vertical left/right, lateral left/right."""

CSV_COLUMNS = ("position_m", "z_left_m", "z_right_m", "y_left_m", "y_right_m")

Seed = int | Sequence[int]


@dataclass(frozen=True, eq=False)
class Profile:
    """One sampled irregularity component: positions ``x`` [m] (uniform step), ``values`` r [m] and the
    slope r′ = dr/dx [m/m] (exact for the generators here; None when unknown)."""

    x: np.ndarray
    values: np.ndarray
    slope: np.ndarray | None = None
    component: str = ""
    name: str = ""

    def __post_init__(self) -> None:
        x = np.array(self.x, dtype=float)
        v = np.array(self.values, dtype=float)
        if x.ndim != 1 or v.shape != x.shape or x.size < 2:
            raise DefinitionError("profile", "x and values must be 1-D arrays of equal length >= 2")
        object.__setattr__(self, "x", _frozen(x))
        object.__setattr__(self, "values", _frozen(v))
        if self.slope is not None:
            p = np.array(self.slope, dtype=float)
            if p.shape != x.shape:
                raise DefinitionError("profile", "slope must have the shape of x")
            object.__setattr__(self, "slope", _frozen(p))

    @property
    def dx(self) -> float:
        """Sampling step [m]."""
        return float(self.x[1] - self.x[0])

    def rms(self) -> float:
        """Root mean square of the values about zero [m]."""
        return float(np.sqrt(np.mean(self.values**2)))


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def uniforms(seed: Seed, n: int) -> np.ndarray:
    """n uniforms in [0, 1) from PCG64(seed)'s raw stream (top 53 bits; version-stable)."""
    _check_seed(seed)
    raw = np.random.PCG64(seed).random_raw(n)
    return (raw >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


def _check_seed(seed: Seed) -> None:
    items = [seed] if isinstance(seed, (int, np.integer)) else list(seed)
    if not items or any(isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0 for s in items):
        raise DefinitionError("seed", f"{seed!r} is not a valid seed", "integer >= 0 (or a list of them)")


def _grid(length: float, dx: float, x0: float) -> np.ndarray:
    if not (math.isfinite(length) and length > 0):
        raise DefinitionError("length", f"{length!r} is out of range", "> 0 m")
    if not (math.isfinite(dx) and 0 < dx <= length):
        raise DefinitionError("dx", f"{dx!r} is out of range", f"> 0 and <= length = {length:g} m")
    n = int(math.ceil(length / dx - 1e-9))
    return x0 + dx * np.arange(n + 1)


def _band(spectrum: Spectrum, band: tuple[float, float] | None, dx: float) -> tuple[float, float]:
    w_lo, w_hi = spectrum.omega_band(band)
    if w_hi >= math.pi / dx:
        raise DefinitionError("dx", f"{dx:g} m cannot resolve lambda_min = {2 * math.pi / w_hi:g} m",
                              f"< lambda_min/2 = {math.pi / w_hi:g} m (lambda_min/4 or less recommended)")
    return w_lo, w_hi


BINS_PER_LOWEST = 32.0
"""Default linear bins: ΔΩ ≈ Ω_l / BINS_PER_LOWEST [-] (the lowest bins carry most of the variance)."""
MIN_DEFAULT_BINS, MAX_DEFAULT_BINS = 1024, 16384
"""Range of the default linear bin count [-]."""
LOG_BINS = 2048
"""Default bin count with logarithmic spacing [-]."""


def default_bins(spectrum: Spectrum, band: tuple[float, float] | None = None, spacing: str = "linear") -> int:
    """Default bin count: linear bins ΔΩ ≈ Ω_l/32 (:data:`BINS_PER_LOWEST`; so the jittered lowest
    bins, which carry most of the variance of red spectra, sample S finely), between 1024 and 16384;
    log bins: 2048."""
    if spacing == "log":
        return LOG_BINS
    w_lo, w_hi = spectrum.omega_band(band)
    return int(min(MAX_DEFAULT_BINS, max(MIN_DEFAULT_BINS, math.ceil(BINS_PER_LOWEST * (w_hi - w_lo) / w_lo))))


def spectral_representation(spectrum: Spectrum, length: float, dx: float, seed: Seed,
                            band: tuple[float, float] | None = None, n_bins: int | None = None,
                            jitter: bool = True, *, spacing: str = "linear", x0: float = 0.0) -> Profile:
    """Cosine-sum profile over [x0, x0 + length] [m] at step ``dx`` [m] (Shinozuka–Deodatis, one-sided S).

    ``band`` (λ_min, λ_max) [m] defaults to the spectrum's; ``n_bins`` bins of equal width ΔΩ
    (``spacing`` = "linear", data.md §1.4) or equal ΔΩ/Ω ("log"); a_k = √(2 S(Ω_k) ΔΩ_k); with
    ``jitter`` Ω_k is uniform inside its bin (unbiased: E[Σ a_k²/2] = ∫S dΩ, and no period 2π/ΔΩ),
    else the bin centre. Values and the exact slope r′ are returned; x is measured from x0 but the
    phases refer to x − x0, so a shifted start does not change the shape."""
    x = _grid(length, dx, x0)
    w_lo, w_hi = _band(spectrum, band, dx)
    if spacing not in ("linear", "log"):
        raise DefinitionError("spacing", f"unknown value {spacing!r}", "'linear', 'log'")
    n = default_bins(spectrum, band, spacing) if n_bins is None else int(n_bins)
    if n < 1:
        raise DefinitionError("n_bins", f"{n_bins!r} is out of range", ">= 1")
    edges = np.linspace(w_lo, w_hi, n + 1) if spacing == "linear" else np.geomspace(w_lo, w_hi, n + 1)
    u = uniforms(seed, 2 * n)
    phase = 2.0 * math.pi * u[:n]
    frac = u[n:] if jitter else 0.5
    width = np.diff(edges)
    omega = edges[:-1] + frac * width
    amp = np.sqrt(2.0 * spectrum.psd(omega) * width)
    values, slope = _cosine_sum(amp, omega, phase, x.size, dx)
    return Profile(x, values, slope, spectrum.component, f"{spectrum.name} (cosine sum)")


def _cosine_sum(amp: np.ndarray, omega: np.ndarray, phase: np.ndarray, m: int, dx: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Σ a_k cos(Ω_k x_j + φ_k) and its x-derivative at x_j = j·dx, j < m, as one complex matrix
    product: x_j = (b·B + i)·dx, e^{iΩ x_j} = e^{iΩ i dx} · e^{iΩ b B dx} (both factors evaluated
    directly, no recurrence), so the cost is m·N multiply-adds instead of 2·m·N trig calls."""
    B = int(min(m, 512))
    nblk = -(-m // B)
    inner = np.exp(1j * np.outer(dx * np.arange(B), omega))                   # (B, N)
    outer = amp[:, None] * np.exp(1j * (np.outer(omega, dx * B * np.arange(nblk)) + phase[:, None]))
    z = inner @ outer                                                         # (B, nblk)
    dz = inner @ (1j * omega[:, None] * outer)
    values = z.real.T.ravel()[:m]
    slope = dz.real.T.ravel()[:m]
    return values, slope


IFFT_MIN_WAVELENGTHS = 8.0
"""Default IFFT period at least this many longest wavelengths λ_max [-], so that the lowest band
frequency falls on several FFT bins."""
_GAUSS_T, _GAUSS_W = np.polynomial.legendre.leggauss(8)   # 8-point Gauss rule of the bin integrals


def ifft_profile(spectrum: Spectrum, length: float, dx: float, seed: Seed,
                 band: tuple[float, float] | None = None, *, period: float | None = None,
                 x0: float = 0.0) -> Profile:
    """IFFT profile over [x0, x0 + length] [m] at step ``dx`` [m] (data.md §1.4, IFFT version).

    The period P = n·dx is ``period`` rounded to an even number of steps, by default the first
    FFT-friendly n·dx ≥ max(length + dx, 8 λ_max); Ω_k = 2πk/P,
    X_k = (n/2)·a_k·e^{iφ_k}, r = irfft(X). The amplitude is bin-integrated, a_k² = 2∫S dΩ over
    [Ω_k ± ΔΩ/2] ∩ band (8-point Gauss), so Σ a_k²/2 = ∫S dΩ over the band also at its edges; a
    sample of one full period has exactly that variance. r′ = irfft(iΩ_k X_k) (spectral derivative)."""
    x = _grid(length, dx, x0)
    w_lo, w_hi = _band(spectrum, band, dx)
    lam_max = 2.0 * math.pi / w_lo
    if period is None:
        from scipy import fft as sfft        # loaded on use (import cost)
        n = sfft.next_fast_len(int(math.ceil(max(length + dx, IFFT_MIN_WAVELENGTHS * lam_max) / dx)), real=True)
        n += n % 2
    else:
        n = int(round(period / dx))
        n += n % 2
        if n * dx < length or n * dx < lam_max:
            raise DefinitionError("period", f"{period!r} is too short",
                                  f">= length = {length:g} m and >= lambda_max = {lam_max:g} m")
    dw = 2.0 * math.pi / (n * dx)
    k = np.arange(n // 2 + 1)
    omega = k * dw
    lo = np.clip(omega - 0.5 * dw, w_lo, w_hi)
    hi = np.clip(omega + 0.5 * dw, w_lo, w_hi)
    cell = hi > lo
    cell[0] = cell[-1] = False  # no mean, no Nyquist term
    idx = np.nonzero(cell)[0]
    nodes = 0.5 * (lo[idx, None] + hi[idx, None]) + 0.5 * (hi - lo)[idx, None] * _GAUSS_T[None, :]
    power = 0.5 * (hi - lo)[idx] * (spectrum.psd(nodes) @ _GAUSS_W)  # ∫ S over the cell
    amp = np.zeros(k.size)
    amp[idx] = np.sqrt(2.0 * power)
    phase = 2.0 * math.pi * uniforms(seed, k.size)
    X = 0.5 * n * amp * np.exp(1j * phase)
    wrap = np.arange(x.size) % n  # the sum is periodic: a sample of exactly one period wraps its end point
    values = np.fft.irfft(X, n)[wrap]
    slope = np.fft.irfft(1j * omega * X, n)[wrap]
    return Profile(x, values, slope, spectrum.component, f"{spectrum.name} (IFFT, period {n * dx:g} m)")


def sample_psd(profile: Profile | tuple[np.ndarray, np.ndarray], nperseg: int = 4096,
               window: str = "hann") -> tuple[np.ndarray, np.ndarray]:
    """Welch estimate (one-sided, 50 % overlap, constant detrend) of a uniformly sampled profile:
    returns Ω [rad/m] and S [m²/(rad/m)], the units of :class:`Spectrum`, so Σ S·ΔΩ ≈ variance."""
    if isinstance(profile, Profile):
        x, v = profile.x, profile.values
    else:
        x, v = (np.asarray(a, dtype=float) for a in profile)
    d = np.diff(x)
    if d.size < 1 or not np.allclose(d, d[0], rtol=1e-9, atol=0.0):
        raise DefinitionError("profile", "sample_psd needs a uniformly sampled profile", "constant dx")
    nperseg = int(min(nperseg, v.size))
    from scipy import signal         # loaded on use: scipy.signal costs ~0.8 s to import
    omega, s = signal.welch(v, fs=2.0 * math.pi / d[0], window=window, nperseg=nperseg,
                            return_onesided=True, scaling="density")
    return omega, s


# --- two-rail track irregularity -------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class TrackIrregularity:
    """Left/right rail irregularities on a grid: ``x`` [m] (strictly increasing), ``rails`` (4, n) [m]
    in :data:`RAILS` order (z_left, z_right, y_left, y_right; z up, y to the left), ``slopes`` (4, n)
    d/ds of the rails [m/m] when known (else None), and analytic ``defects`` added on top.

    :meth:`at` interpolates the grid (cubic Hermite with the stored exact slopes, else a not-a-knot
    cubic spline; or linear) and adds the defects exactly. Outside [x[0], x[-1]] the gridded part is
    **0 with 0 slope** (ideal track); defects keep their own support.
    """

    x: np.ndarray
    rails: np.ndarray
    slopes: np.ndarray | None = None
    defects: tuple[Defect, ...] = field(default=())
    source: str = ""

    def __post_init__(self) -> None:
        x = np.array(self.x, dtype=float)
        r = np.array(self.rails, dtype=float)
        if x.ndim != 1 or x.size < 2:
            raise DefinitionError("x", "need at least 2 positions")
        if not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0):
            raise DefinitionError("x", "positions must be finite and strictly increasing")
        if r.shape != (4, x.size) or not np.all(np.isfinite(r)):
            raise DefinitionError("rails", f"expected finite values of shape (4, {x.size}), got {r.shape}")
        object.__setattr__(self, "x", _frozen(x))
        object.__setattr__(self, "rails", _frozen(r))
        if self.slopes is not None:
            p = np.array(self.slopes, dtype=float)
            if p.shape != r.shape:
                raise DefinitionError("slopes", f"expected shape {r.shape}, got {p.shape}")
            object.__setattr__(self, "slopes", _frozen(p))
        object.__setattr__(self, "defects", tuple(self.defects))

    # --- construction ------------------------------------------------------------------------------
    @classmethod
    def from_components(cls, vertical: Profile | None = None, alignment: Profile | None = None,
                        cross_level: Profile | None = None, gauge: Profile | None = None, *,
                        x: np.ndarray | None = None, source: str = "") -> "TrackIrregularity":
        """Combine component profiles (missing ones are 0) on their common grid:
        z_L = z_v + z_c/2, z_R = z_v − z_c/2, y_L = y_a + y_g/2, y_R = y_a − y_g/2."""
        given = [p for p in (vertical, alignment, cross_level, gauge) if p is not None]
        if x is None:
            if not given:
                raise DefinitionError("components", "give at least one profile or the grid x")
            x = given[0].x
        x = np.asarray(x, dtype=float)
        for p in given:
            if p.x.shape != x.shape or not np.array_equal(p.x, x):
                raise DefinitionError("components", f"profile {p.component!r} is on a different grid")
        zero = np.zeros_like(x)

        def val(p: Profile | None) -> np.ndarray:
            return zero if p is None else p.values

        def der(p: Profile | None) -> np.ndarray | None:
            return zero if p is None else p.slope

        v, a, c, g = (val(p) for p in (vertical, alignment, cross_level, gauge))
        rails = np.stack([v + 0.5 * c, v - 0.5 * c, a + 0.5 * g, a - 0.5 * g])
        ds = [der(p) for p in (vertical, alignment, cross_level, gauge)]
        slopes = None
        if all(d is not None for d in ds):
            dv, da, dc, dg = ds
            slopes = np.stack([dv + 0.5 * dc, dv - 0.5 * dc, da + 0.5 * dg, da - 0.5 * dg])
        return cls(x, rails, slopes, (), source)

    @classmethod
    def zero(cls, x: np.ndarray) -> "TrackIrregularity":
        """A perfect track on grid ``x`` [m]."""
        x = np.asarray(x, dtype=float)
        return cls(x, np.zeros((4, x.size)), np.zeros((4, x.size)))

    # --- derived -----------------------------------------------------------------------------------
    def sampled(self) -> tuple[np.ndarray, np.ndarray | None]:
        """(rails, slopes) on the grid including the defects, shape (4, n) each (slopes None if unknown)."""
        dv, dp = rail_contribution(self.defects, self.x)
        return self.rails + dv, (None if self.slopes is None else self.slopes + dp)

    @property
    def z_left(self) -> np.ndarray:
        """Left-rail vertical irregularity on the grid, defects included [m]."""
        return self.sampled()[0][0]

    @property
    def z_right(self) -> np.ndarray:
        """Right-rail vertical irregularity on the grid, defects included [m]."""
        return self.sampled()[0][1]

    @property
    def y_left(self) -> np.ndarray:
        """Left-rail lateral irregularity on the grid, defects included [m]."""
        return self.sampled()[0][2]

    @property
    def y_right(self) -> np.ndarray:
        """Right-rail lateral irregularity on the grid, defects included [m]."""
        return self.sampled()[0][3]

    @cached_property
    def _cubic(self) -> "interpolate.PPoly":
        from scipy import interpolate    # loaded on use (import cost)
        if self.slopes is not None:
            return interpolate.CubicHermiteSpline(self.x, self.rails, self.slopes, axis=1)
        return interpolate.CubicSpline(self.x, self.rails, axis=1, bc_type="not-a-knot")

    def at(self, s: np.ndarray | float, method: str = "cubic") -> tuple[np.ndarray, np.ndarray]:
        """Rail values [m] and slopes d/ds [m/m] at positions ``s`` [m] (any shape), each of shape
        (4, *s.shape) in :data:`RAILS` order. ``method`` "cubic" (C¹; Hermite on exact slopes when
        known) or "linear" (slope = the segment's difference quotient). Gridded part 0 outside the grid."""
        s = np.asarray(s, dtype=float)
        if method not in ("cubic", "linear"):
            raise DefinitionError("method", f"unknown value {method!r}", "'cubic', 'linear'")
        flat = s.ravel()
        inside = (flat >= self.x[0]) & (flat <= self.x[-1])
        vals = np.zeros((4, flat.size))
        ders = np.zeros((4, flat.size))
        si = flat[inside]
        if method == "cubic":
            pp = self._cubic
            vals[:, inside] = pp(si)
            ders[:, inside] = pp(si, 1)
        else:
            j = np.clip(np.searchsorted(self.x, si, side="right") - 1, 0, self.x.size - 2)
            h = self.x[j + 1] - self.x[j]
            t = (si - self.x[j]) / h
            r0, r1 = self.rails[:, j], self.rails[:, j + 1]
            vals[:, inside] = r0 + t * (r1 - r0)
            ders[:, inside] = (r1 - r0) / h
        dv, dp = rail_contribution(self.defects, flat)
        shape = (4,) + s.shape
        return (vals + dv).reshape(shape), (ders + dp).reshape(shape)

    # --- transformations ---------------------------------------------------------------------------
    def with_ramp(self, ramp: float) -> "TrackIrregularity":
        """Multiply the gridded part by the cosine taper w = (1 − cos(π(x − x0)/ramp))/2 over the first
        ``ramp`` metres (w = 1 after), slopes updated exactly (r w)′ = r′w + r w′; defects untouched."""
        if not (math.isfinite(ramp) and ramp >= 0):
            raise DefinitionError("ramp", f"{ramp!r} is out of range", ">= 0 m")
        if ramp == 0:
            return self
        t = np.clip((self.x - self.x[0]) / ramp, 0.0, 1.0)
        w = 0.5 * (1.0 - np.cos(math.pi * t))
        dw = np.where(t < 1.0, 0.5 * math.pi / ramp * np.sin(math.pi * t), 0.0)
        slopes = None if self.slopes is None else self.slopes * w + self.rails * dw
        return TrackIrregularity(self.x, self.rails * w, slopes, self.defects, self.source)

    def with_defects(self, *defects: Defect) -> "TrackIrregularity":
        """The same track with ``defects`` superposed (evaluated exactly in :meth:`at`)."""
        return TrackIrregularity(self.x, self.rails, self.slopes, self.defects + tuple(defects), self.source)

    def resample(self, dx: float, method: str = "cubic") -> "TrackIrregularity":
        """The gridded part re-sampled at step ``dx`` [m] from x[0] (last point ≤ x[-1]) with :meth:`at`'s
        interpolation (values and slopes); defects are kept analytic."""
        span = float(self.x[-1] - self.x[0])
        if not (math.isfinite(dx) and 0 < dx <= span):
            raise DefinitionError("dx", f"{dx!r} is out of range", f"> 0 and <= {span:g} m")
        n = int(math.floor(span / dx + 1e-9))
        x = self.x[0] + dx * np.arange(n + 1)
        base = TrackIrregularity(self.x, self.rails, self.slopes)
        vals, ders = base.at(x, method)
        return TrackIrregularity(x, vals, ders, self.defects, self.source)

    # --- files -------------------------------------------------------------------------------------
    def to_csv(self, path: str | Path) -> Path:
        """Write the grid with defects included: columns position_m, z_left_m, z_right_m, y_left_m,
        y_right_m (17 significant digits, so :meth:`from_csv` restores the values exactly). A
        profile that is not finite everywhere (e.g. a defect with a NaN field) is refused before
        anything is written, so every file written can be read back; the file appears complete or
        not at all (temporary file + rename)."""
        path = Path(path)
        rails, _ = self.sampled()
        bad = ~np.isfinite(rails)
        if bad.any():
            j, i = (int(v[0]) for v in np.nonzero(bad))
            raise DefinitionError("irregularity.defects" if self.defects else "irregularity",
                                  f"the profile is {rails[j, i]!r} at x = {self.x[i]:g} m ({CSV_COLUMNS[1 + j]}); "
                                  f"not written to {path.name}", "finite values")
        tmp = path.with_name(f".{path.name}.tmp")
        try:
            with tmp.open("w", newline="", encoding="utf-8") as fh:
                if self.source:
                    fh.write(f"# {self.source}\n")
                w = csv.writer(fh)
                w.writerow(CSV_COLUMNS)
                for i in range(self.x.size):
                    w.writerow([repr(float(self.x[i]))] + [repr(float(v)) for v in rails[:, i]])
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)
        return path

    @classmethod
    def from_csv(cls, path: str | Path) -> "TrackIrregularity":
        """Read a measured or exported profile: header position_m, z_left_m, z_right_m, y_left_m,
        y_right_m (any order; '#' lines are comments), values in m, positions strictly increasing.
        Slopes are not stored: :meth:`at` then uses a cubic spline. Errors name the line and column."""
        path = Path(path)
        text = read_text(path)
        rows = [(n, ln) for n, ln in enumerate(text.splitlines(), 1)
                if ln.strip() and not ln.lstrip().startswith("#")]
        if not rows:
            raise DefinitionError(str(path), "no header row", ",".join(CSV_COLUMNS))
        hline, header = rows[0]
        names = [h.strip() for h in header.split(",")]
        missing = [c for c in CSV_COLUMNS if c not in names]
        unknown = [c for c in names if c not in CSV_COLUMNS]
        if missing or unknown or len(set(names)) != len(names):
            what = (f"missing column(s) {', '.join(missing)}" if missing
                    else f"unknown column(s) {', '.join(unknown)}" if unknown else "duplicate column")
            raise DefinitionError(f"{path}:{hline}", f"bad header: {what}", ",".join(CSV_COLUMNS))
        order = [names.index(c) for c in CSV_COLUMNS]
        data = np.empty((len(rows) - 1, 5))
        for r, (n, ln) in enumerate(rows[1:]):
            cells = ln.split(",")
            if len(cells) != len(names):
                raise DefinitionError(f"{path}:{n}", f"expected {len(names)} columns, got {len(cells)}")
            for j, c in enumerate(CSV_COLUMNS):
                cell = cells[order[j]].strip()
                try:
                    v = float(cell)
                except ValueError:
                    raise DefinitionError(f"{path}:{n} column {c}", f"not a number: {cell!r}") from None
                if not math.isfinite(v):
                    raise DefinitionError(f"{path}:{n} column {c}", f"{cell!r} is not finite")
                data[r, j] = v
        if data.shape[0] < 2:
            raise DefinitionError(str(path), f"need at least 2 data rows, got {data.shape[0]}")
        bad = np.nonzero(np.diff(data[:, 0]) <= 0)[0]
        if bad.size:
            n = rows[1 + bad[0] + 1][0]
            raise DefinitionError(f"{path}:{n} column position_m",
                                  f"{data[bad[0] + 1, 0]!r} does not increase", "strictly increasing positions")
        return cls(data[:, 0], data[:, 1:].T.copy(), None, (), f"file {path.name}")
