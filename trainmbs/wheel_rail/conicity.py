"""Equivalent conicity (EN 15302) and the kinematic (Klingel) wavelength (SI units: m, -).

EN 15302 (clause 4) defines the equivalent conicity tan γ_e(ŷ) of a wheelset/track pair as the conicity
of the cone wheelset whose kinematic (Klingel) oscillation has the same wavelength as the real
wheelset's at amplitude ŷ, ŷ being half the peak-to-peak lateral motion. The oscillation is taken about
its own centre, which is not y = 0 when Δr(0) ≠ 0 (unequal wheel radii, different left/right profiles).
Both informative methods of the standard work on the rolling-radius difference Δr(y) = r_L − r_R of
the contact-geometry table, taken as linear between the table points:

* ``"integration"`` (default; EN 15302 Annex B, integration of the nonlinear kinematic equation
  y'' = −Δr(y)/(2·e0·r0) in the distance travelled): the first integral y'² = (S(y1) − S(y))/(e0·r0),
  S = ∫Δr dy, has turning points y1 < y2 with S(y1) = S(y2) and y2 − y1 = 2ŷ; the half wavelength is
  √(e0·r0)·∫dy/√(S(y1) − S), so tan γ_e = 4π²·e0·r0/L² does not depend on e0·r0. The quadrature is
  done per table interval (where S is quadratic) after the substitution y = a + h·sin²φ, which removes
  the inverse-square-root end singularities: Gauss–Legendre is then spectrally accurate. This is the
  standard's definition itself and stays within its tolerance band where Δr jumps (flange contact,
  two-point contact) inside the amplitude.
* ``"regression"`` (EN 15302 Annex C, linear regression of Δr over the cycle y = y_c + ŷ·sin θ, θ
  uniform in the distance travelled): Δr ≈ a + 2·tan γ_e·(y − y_c); the centre y_c makes the
  intercept a (the mean of Δr over the cycle) zero, as a cone wheelset oscillating about y_c requires,
  and tan γ_e = ⟨Δr·sin θ⟩/ŷ. A harmonic linearisation: near a jump in Δr it overweights the extremes
  of the cycle and leaves the EN 15302 band (e.g. E2, ŷ = 3 mm: 0.090 vs 0.058).

Δr ≡ 0 over the cycle (no restoring, infinite wavelength) gives tan γ_e = 0.

The tables (:mod:`.geometry`) give Δr of a rigid wheelset whose roll angle is solved so that both
wheels touch their rails (positive roll = left wheel up, a right-hand rotation about the forward
track axis X with Y to the left and Z up): a rigid wheelset shifted sideways rolls, and without the
roll the raised wheel would lose contact and Δr would not be that of the running wheelset.
"""
from __future__ import annotations

import math
from typing import Callable, Literal

import numpy as np
from scipy.optimize import brentq

from bridges.base.errors import DefinitionError
from bridges.base.schema import check_choice

#: Half distance between the nominal contact points [m] and wheel radius [m] of data.md §3.3.
HALF_CONTACT_DISTANCE = 0.7465
WHEEL_RADIUS = 0.46

Method = Literal["integration", "regression"]

_N_THETA = 4096                                   # cycle samples of the regression (periodic trapezoid)
_PHI, _W_PHI = np.polynomial.legendre.leggauss(24)  # Gauss–Legendre nodes on [−1, 1] per table interval


def klingel_wavelength(conicity: float | np.ndarray, wheel_radius: float = WHEEL_RADIUS,
                       half_contact_distance: float = HALF_CONTACT_DISTANCE) -> np.ndarray | float:
    """Kinematic wavelength L = 2π·√(r0·b/λ) [m] of a free coned wheelset (Klingel 1883)."""
    lam = np.asarray(conicity, dtype=float)
    if np.any(lam <= 0) or wheel_radius <= 0 or half_contact_distance <= 0:
        raise DefinitionError("conicity", "must be positive (as must r0 and b)", "> 0")
    out = 2.0 * math.pi * np.sqrt(wheel_radius * half_contact_distance / lam)
    return float(out) if out.ndim == 0 else out


class _DeltaR:
    """Δr(y) [m] linear between table points and its integral S(y) = ∫Δr dy [m²] (exact)."""

    def __init__(self, y: np.ndarray, dr: np.ndarray) -> None:
        self.y, self.dr = y, dr
        self.h = np.diff(y)
        self.k = np.diff(dr) / self.h                       # slope of Δr per interval [-/m]
        self.S = np.concatenate(([0.0], np.cumsum(0.5 * (dr[1:] + dr[:-1]) * self.h)))

    def __call__(self, q: np.ndarray) -> np.ndarray:
        return np.interp(q, self.y, self.dr)

    def integral(self, q: np.ndarray | float) -> np.ndarray:
        i = np.clip(np.searchsorted(self.y, q, side="right") - 1, 0, len(self.y) - 2)
        t = np.asarray(q) - self.y[i]
        return self.S[i] + self.dr[i] * t + 0.5 * self.k[i] * t * t


def _centre(f: Callable[[float], float], lo: float, hi: float, amplitude: float, y: np.ndarray) -> float:
    """Root of the increasing centring condition ``f`` in [lo, hi] [m]; an error if the cycle of this
    amplitude does not fit in the table (its centre lies too near a table end) or Δr is not restoring."""
    if hi < lo:
        raise DefinitionError("amplitude", f"{amplitude:g} m: the cycle (2ŷ) is wider than the table "
                              f"[{y[0]:g}, {y[-1]:g}] m", f"<= {0.5 * (y[-1] - y[0]):g} m")
    f_lo, f_hi = f(lo), f(hi)
    if f_lo == 0.0:
        return lo
    if f_hi == 0.0:
        return hi
    if not (f_lo < 0.0 < f_hi):
        raise DefinitionError("amplitude", f"{amplitude:g} m: no kinematic oscillation of this amplitude "
                              f"within the table [{y[0]:g}, {y[-1]:g}] m (its centre lies too near a table "
                              "end, or Δr does not increase through zero)", "a smaller amplitude or a wider table")
    return brentq(f, lo, hi, xtol=1e-15, rtol=4.0 * np.finfo(float).eps, maxiter=200)


def _integration(d: _DeltaR, amplitude: float) -> float:
    """tan γ_e from the wavelength of the nonlinear kinematic oscillation (module docstring)."""
    y = d.y
    span = 2.0 * amplitude
    y1 = _centre(lambda a: float(d.integral(a + span) - d.integral(a)), y[0], y[-1] - span, amplitude, y)
    y2 = y1 + span
    tiny = 1e-9 * span                                  # a table point this close to a turning point is dropped
    inner = y[(y > y1 + tiny) & (y < y2 - tiny)]
    if not np.any(d.dr[(y >= y1) & (y <= y2)]) and d(y1) == 0.0 and d(y2) == 0.0:
        return 0.0                                       # Δr ≡ 0 over the cycle: no restoring, L = ∞
    edges = np.concatenate(([y1], inner, [y2]))
    a, h = edges[:-1, None], np.diff(edges)[:, None]
    phi = 0.25 * math.pi * (_PHI[None, :] + 1.0)       # [0, π/2]
    t = h * np.sin(phi) ** 2
    Q = float(d.integral(y1)) - d.integral(a + t)      # = (e0·r0)·y'² ≥ 0 on the cycle
    if np.any(Q < -1e-12 * np.max(np.abs(Q))):
        raise DefinitionError("delta_r", f"no kinematic oscillation of amplitude {amplitude:g} m: the "
                              "wheelset turns back before the far turning point (Δr not restoring over "
                              "the cycle)", "Δr increasing through zero over the cycle")
    with np.errstate(divide="ignore"):
        f = h * np.sin(2.0 * phi) / np.sqrt(np.maximum(Q, 0.0))
    half = float(np.sum(f * _W_PHI[None, :]) * 0.25 * math.pi)   # ∫dy/√Q over y1…y2, e0·r0 = 1
    return 0.0 if not math.isfinite(half) else math.pi ** 2 / half ** 2


def _regression(d: _DeltaR, amplitude: float) -> float:
    """tan γ_e from the linear regression of Δr over the cycle about its own centre (module docstring)."""
    s = np.sin(2.0 * math.pi * np.arange(_N_THETA) / _N_THETA)
    yc = _centre(lambda c: float(np.mean(d(c + amplitude * s))), d.y[0] + amplitude,
                 d.y[-1] - amplitude, amplitude, d.y)
    return float(np.mean(d(yc + amplitude * s) * s) / amplitude)


def equivalent_conicity(y: np.ndarray, delta_r: np.ndarray, amplitude: float,
                        method: Method = "integration") -> float:
    """Equivalent conicity tan γ_e [-] at lateral amplitude ``amplitude`` [m] (EN 15302, half the
    peak-to-peak motion about the oscillation's own centre).

    ``y`` [m] (increasing) and ``delta_r`` [m]: rolling-radius difference r_L − r_R vs wheelset lateral
    displacement (positive towards the left wheel); the cycle must fit in the table. Methods: see the
    module docstring.
    """
    check_choice("method", method, ("integration", "regression"))
    y = np.asarray(y, dtype=float)
    dr = np.asarray(delta_r, dtype=float)
    if not amplitude > 0:
        raise DefinitionError("amplitude", f"{amplitude!r} must be positive", "> 0 m")
    if y.shape != dr.shape or y.ndim != 1 or y.size < 2 or np.any(np.diff(y) <= 0):
        raise DefinitionError("y", "y and delta_r must be 1-D, of equal length (>= 2), y increasing")
    if not np.all(np.isfinite(dr)):
        raise DefinitionError("delta_r", "must be finite", "finite values [m]")
    d = _DeltaR(y, dr)
    return _integration(d, amplitude) if method == "integration" else _regression(d, amplitude)


def conicity_curve(y: np.ndarray, delta_r: np.ndarray, amplitudes: np.ndarray,
                   method: Method = "integration") -> np.ndarray:
    """tan γ_e [-] at each amplitude [m] (EN 15302 Annex A presentation: tan γ_e vs amplitude)."""
    return np.array([equivalent_conicity(y, delta_r, float(a), method) for a in np.atleast_1d(amplitudes)])
