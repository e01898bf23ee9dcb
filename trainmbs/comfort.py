"""Ride comfort: Sperling ride index Wz and EN 12299 mean comfort N_MV with the ISO 2631 / EN 12299
frequency weightings.

Sperling (data.md §4): per spectral line i of the car-body acceleration,
Wz_i = 0.896·[a_i³·F(f_i)/f_i]^{0.1} with a_i the **peak amplitude** of line i in cm/s² and f_i in Hz,
combined as Wz = (Σ Wz_i^10)^{1/10} over 0.5–30 Hz.  The spectrum is a one-sided amplitude spectrum of
the de-meaned record with a rectangular window (a pure sine of amplitude A at a line frequency gives
one line of amplitude A); leakage from non-integer periods spreads a line and changes Wz slightly,
which is the usual ambiguity of the FFT form of Sperling's index.

EN 12299 §6 (simplified method): the horizontal accelerations are weighted with Wd, the vertical with
Wb; each is cut into consecutive 5 s blocks, their r.m.s. values taken, and the 95th percentile of the
blocks (numpy's linear percentile) enters N_MV = 6·√(a_XP95² + a_YP95² + a_ZP95²).  The standard asks
for 5 min records (60 blocks); shorter records are evaluated and flagged.

Weightings H(s) = K·Hh·Hl·Ht·Hs (ISO 2631-1 Annex A form, parameters in ``data/criteria.toml``).  The
time-domain filters are the bilinear transform of the analytic transfer function (scipy.signal,
second-order sections); the discrete gain matches |H(f)| to better than 1 % for f ≤ fs/25 (frequency
warping grows as (πf/fs)²/3), so sample car-body accelerations at ≥ 500 Hz to cover 0.5–20 Hz.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from scipy import signal

from bridges.base.errors import DefinitionError
from bridges.base.schema import check, check_choice, from_mapping, load_toml, spec

Direction = Literal["vertical", "lateral"]


# ----------------------------------------------------------------------------- Sperling

def sperling_F(f: Any, direction: Direction = "vertical") -> np.ndarray:
    """Sperling frequency-correction factor F(f) [-] for f [Hz] (data.md §4): vertical 0.325f²
    (0.5–5.9 Hz), 400/f² (5.9–20 Hz), 1 (> 20 Hz); lateral 0.8f² (0.5–5.4), 650/f² (5.4–26), 1."""
    check_choice("direction", direction, ("vertical", "lateral"))
    f = np.asarray(f, float)
    if direction == "vertical":
        return np.where(f <= 5.9, 0.325 * f**2, np.where(f <= 20.0, 400.0 / np.maximum(f, 1e-30)**2, 1.0))
    return np.where(f <= 5.4, 0.8 * f**2, np.where(f <= 26.0, 650.0 / np.maximum(f, 1e-30)**2, 1.0))


def sperling_wz_sine(amplitude: Any, f: Any, direction: Direction = "vertical") -> Any:
    """Sperling index of one harmonic: Wz = 0.896·[a³F(f)/f]^{0.1}, a = peak amplitude [m/s²]
    (converted to cm/s² internally), f [Hz] (data.md §4)."""
    a_cm = 100.0 * np.abs(np.asarray(amplitude, float))
    f = np.asarray(f, float)
    if np.any(f <= 0):
        raise DefinitionError("f", "frequency must be positive", "> 0 Hz")
    out = 0.896 * (a_cm**3 * sperling_F(f, direction) / f) ** 0.1
    return float(out) if np.ndim(out) == 0 else out


def amplitude_spectrum(a: Any, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided peak-amplitude spectrum of the de-meaned record ``a`` sampled at ``fs`` [Hz]:
    frequencies [Hz] and amplitudes [unit of a] (rectangular window)."""
    a = np.asarray(a, float)
    if a.ndim != 1 or a.size < 4:
        raise DefinitionError("a", "expected a 1-D record of at least 4 samples")
    if not fs > 0:
        raise DefinitionError("fs", f"{fs!r} is out of range", "> 0 Hz")
    n = a.size
    X = np.fft.rfft(a - a.mean())
    amp = 2.0 * np.abs(X) / n
    if n % 2 == 0:
        amp[-1] *= 0.5
    return np.fft.rfftfreq(n, 1.0 / fs), amp


def sperling_spectrum(a: Any, fs: float, direction: Direction = "vertical",
                      band: tuple[float, float] = (0.5, 30.0)) -> tuple[np.ndarray, np.ndarray]:
    """Per-line Sperling values Wz_i for the lines inside ``band`` [Hz]; a in m/s²."""
    f, amp = amplitude_spectrum(a, fs)
    sel = (f >= band[0]) & (f <= band[1]) & (f > 0)
    return f[sel], np.asarray(sperling_wz_sine(amp[sel], f[sel], direction))


def sperling_index(a: Any, fs: float, direction: Direction = "vertical",
                   band: tuple[float, float] = (0.5, 30.0)) -> float:
    """Sperling ride index Wz = (Σ Wz_i^10)^{1/10} of an acceleration record a [m/s²] at fs [Hz]
    (FFT lines in ``band``, peak-amplitude convention; data.md §4)."""
    _, wz = sperling_spectrum(a, fs, direction, band)
    if wz.size == 0:
        raise DefinitionError("a", "record too short: no spectral line inside the Sperling band",
                              f"duration > {1.0 / band[1]:g} s")
    return float(np.sum(wz**10) ** 0.1)


# ----------------------------------------------------------------------------- weightings

@dataclass(frozen=True)
class Weighting:
    """Frequency weighting H = K·Hh·Hl·Ht·Hs (ISO 2631-1 Annex A; EN 12299): band limits f1, f2,
    a–v transition f3, f4, Q4, upward step f5, Q5, f6, Q6 (f5 = 0: none), gain K.  Frequencies in Hz."""

    f1: float = spec(unit="Hz", gt=0)
    f2: float = spec(unit="Hz", gt=0)
    f3: float = spec(unit="Hz", gt=0)
    f4: float = spec(unit="Hz", gt=0)
    Q4: float = spec(gt=0)
    f5: float = spec(0.0, unit="Hz", ge=0)
    Q5: float = spec(1.0, gt=0)
    f6: float = spec(0.0, unit="Hz", ge=0)
    Q6: float = spec(1.0, gt=0)
    K: float = spec(1.0, gt=0)

    def __post_init__(self) -> None:
        check(self)
        if (self.f5 > 0) != (self.f6 > 0):
            raise DefinitionError("f6", "f5 and f6 must both be zero (no step) or both positive")

    def response(self, f: Any) -> np.ndarray:
        """Complex H(i·2πf) [-] at f [Hz]."""
        f = np.asarray(f, float)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = 2j * np.pi * f
            w1, w2, w3, w4 = (2 * np.pi * x for x in (self.f1, self.f2, self.f3, self.f4))
            hh = s**2 / (s**2 + math.sqrt(2) * w1 * s + w1**2)
            hl = w2**2 / (s**2 + math.sqrt(2) * w2 * s + w2**2)
            ht = (1 + s / w3) / (1 + s / (self.Q4 * w4) + (s / w4) ** 2)
            hs = 1.0
            if self.f5 > 0:
                w5, w6 = 2 * np.pi * self.f5, 2 * np.pi * self.f6
                hs = ((1 + s / (self.Q5 * w5) + (s / w5) ** 2) / (1 + s / (self.Q6 * w6) + (s / w6) ** 2)
                      * (w5 / w6) ** 2)
        return self.K * hh * hl * ht * hs

    def zpk(self) -> tuple[np.ndarray, np.ndarray, float]:
        """Analog zeros, poles [rad/s] and gain of H(s)."""
        w1, w2, w3, w4 = (2 * np.pi * x for x in (self.f1, self.f2, self.f3, self.f4))
        z = [0.0, 0.0, -w3]
        p = list(np.roots([1, math.sqrt(2) * w1, w1**2])) + list(np.roots([1, math.sqrt(2) * w2, w2**2]))
        p += list(np.roots([1, w4 / self.Q4, w4**2]))
        k = self.K * w2**2 * w4**2 / w3
        if self.f5 > 0:
            w5, w6 = 2 * np.pi * self.f5, 2 * np.pi * self.f6
            z += list(np.roots([1, w5 / self.Q5, w5**2]))
            p += list(np.roots([1, w6 / self.Q6, w6**2]))
        return np.array(z, complex), np.array(p, complex), float(k)

    def sos(self, fs: float) -> np.ndarray:
        """Digital second-order sections at sampling rate fs [Hz] (bilinear transform)."""
        if not fs > 0:
            raise DefinitionError("fs", f"{fs!r} is out of range", "> 0 Hz")
        zd, pd, kd = signal.bilinear_zpk(*self.zpk(), fs)
        return signal.zpk2sos(zd, pd, kd)


@lru_cache(maxsize=1)
def _criteria() -> dict[str, Any]:
    return load_toml(Path(str(resources.files("trainmbs") / "data" / "criteria.toml")))


def load_weightings(path: str | Path | None = None) -> dict[str, Weighting]:
    """The ``[weighting.*]`` tables of a criteria TOML (default: the packaged Wb, Wc, Wd, Wk)."""
    data = _criteria() if path is None else load_toml(path)
    tables = data.get("weighting", {})
    return {name: from_mapping(Weighting, t, f"weighting.{name}") for name, t in tables.items()}


def weighting(name: str | Weighting) -> Weighting:
    """A packaged weighting by name ('Wb', 'Wc', 'Wd', 'Wk') or the given one."""
    if isinstance(name, Weighting):
        return name
    table = _weightings()
    check_choice("weighting", name, table)
    return table[name]


@lru_cache(maxsize=1)
def _weightings() -> dict[str, Weighting]:
    return load_weightings()


def weighting_response(f: Any, name: str | Weighting) -> np.ndarray:
    """Complex analytic weighting H(f) [-] at f [Hz] (ISO 2631-1 Annex A, EN 12299)."""
    return weighting(name).response(f)


def apply_weighting(a: Any, fs: float, name: str | Weighting, axis: int = 0) -> np.ndarray:
    """Frequency-weighted acceleration (time domain, bilinear-transformed filter, zero initial
    state) of a [m/s²] sampled at fs [Hz] along ``axis``."""
    return signal.sosfilt(weighting(name).sos(fs), np.asarray(a, float), axis=axis)


# ----------------------------------------------------------------------------- EN 12299

def rms_blocks(a: Any, fs: float, window: float = 5.0) -> np.ndarray:
    """r.m.s. values [unit of a] of consecutive non-overlapping blocks of ``window`` [s] (EN 12299
    5 s r.m.s.); an incomplete trailing block is dropped."""
    a = np.asarray(a, float)
    n = int(round(window * fs))
    if n < 1:
        raise DefinitionError("window", "block shorter than one sample", f">= {1.0 / fs:g} s")
    nb = a.size // n
    if nb < 1:
        raise DefinitionError("a", f"record shorter than one {window:g} s block",
                              f">= {n} samples")
    return np.sqrt(np.mean(a[: nb * n].reshape(nb, n) ** 2, axis=1))


@dataclass(frozen=True)
class MeanComfort:
    """EN 12299 simplified mean comfort: 95th-percentile weighted 5 s r.m.s. [m/s²] per axis,
    N_MV [-], number of blocks used."""

    a_xp95: float
    a_yp95: float
    a_zp95: float
    n_mv: float
    blocks: int


def mean_comfort_nmv(ax: Any, ay: Any, az: Any, fs: float, window: float = 5.0,
                     percentile: float = 95.0) -> MeanComfort:
    """EN 12299 §6 simplified N_MV = 6·√((a_XP95^Wd)² + (a_YP95^Wd)² + (a_ZP95^Wb)²) from floor
    accelerations ax (longitudinal), ay (lateral), az (vertical) [m/s²] sampled at fs [Hz]."""
    vals, nb = [], 0
    for a, w in ((ax, "Wd"), (ay, "Wd"), (az, "Wb")):
        blocks = rms_blocks(apply_weighting(a, fs, w), fs, window)
        nb = blocks.size
        vals.append(float(np.percentile(blocks, percentile)))
    return MeanComfort(vals[0], vals[1], vals[2], 6.0 * math.sqrt(sum(v * v for v in vals)), nb)


# ----------------------------------------------------------------------------- grades and limits

def sperling_grade(wz: float) -> dict[str, str]:
    """Comfort and running-quality texts of a Sperling index (grade table in criteria.toml)."""
    for g in _criteria()["comfort"]["sperling_grades"]:
        if wz <= g["upto"]:
            return {"comfort": g["comfort"], "running": g["running"]}
    return {"comfort": "beyond table", "running": "beyond table"}


def nmv_grade(n_mv: float) -> str:
    """EN 12299 mean-comfort scale text (< 1 very comfortable … ≥ 5 very uncomfortable)."""
    for g in _criteria()["comfort"]["nmv_grades"]:
        if n_mv < g["below"]:
            return g["text"]
    return "beyond table"


@dataclass(frozen=True)
class ComfortLimits:
    """Configurable comfort limits (defaults and sources in ``data/criteria.toml`` [comfort])."""

    sperling_limit: float = spec(3.0, gt=0, doc="Wz pass limit (GB 5599 'acceptable')")
    sperling_band: tuple[float, float] = spec((0.5, 30.0), unit="Hz", gt=0)
    nmv_limit: float = spec(4.0, gt=0, doc="N_MV flag ('uncomfortable', EN 12299 scale)")
    rms_window: float = spec(5.0, unit="s", gt=0)
    percentile: float = spec(95.0, gt=0, le=100)

    def __post_init__(self) -> None:
        check(self)


def load_comfort_limits(path: str | Path | None = None) -> ComfortLimits:
    """Comfort limits from the ``[comfort]`` table (grade lists are ignored here)."""
    data = _criteria() if path is None else load_toml(path)
    table = {k: v for k, v in data.get("comfort", {}).items() if not k.endswith("_grades")}
    return from_mapping(ComfortLimits, table, "comfort")


def evaluate_comfort(fs: float, *, vertical: Any = None, lateral: Any = None,
                     longitudinal: Any = None, limits: ComfortLimits | None = None) -> dict[str, Any]:
    """JSON-ready comfort summary of one car-body point: Sperling Wz vertical/lateral with grades,
    and N_MV (EN 12299) when all three axes are given (missing horizontal axes count as zero only
    if passed as zeros).  Accelerations in m/s², fs in Hz."""
    lim = limits if limits is not None else load_comfort_limits()
    out: dict[str, Any] = {}
    verdicts = []
    for key, a, d in (("sperling_vertical", vertical, "vertical"), ("sperling_lateral", lateral, "lateral")):
        if a is None:
            continue
        wz = sperling_index(a, fs, d, lim.sperling_band)  # type: ignore[arg-type]
        ok = wz <= lim.sperling_limit
        out[key] = {"value": wz, "limit": lim.sperling_limit, "pass": ok, **sperling_grade(wz)}
        verdicts.append(ok)
    if vertical is not None and lateral is not None and longitudinal is not None:
        mc = mean_comfort_nmv(longitudinal, lateral, vertical, fs, lim.rms_window, lim.percentile)
        ok = mc.n_mv < lim.nmv_limit
        out["n_mv"] = {"value": mc.n_mv, "a_xp95_m_s2": mc.a_xp95, "a_yp95_m_s2": mc.a_yp95,
                       "a_zp95_m_s2": mc.a_zp95,
                       "blocks": mc.blocks, "full_5min": mc.blocks >= 60, "limit": lim.nmv_limit,
                       "pass": ok, "grade": nmv_grade(mc.n_mv)}
        verdicts.append(ok)
    out["passed"] = all(verdicts) if verdicts else None
    return out
