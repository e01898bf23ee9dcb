"""Track-irregularity power spectral densities.

Convention (stated once, used everywhere in this package): a :class:`Spectrum` is the **one-sided**
PSD S(Ω) of a zero-mean profile r(x), in m²/(rad/m), with Ω = 2π/λ the spatial angular frequency
in rad/m, defined for Ω > 0 only, so that the variance of r over a band is

    σ² = ∫_{Ω_l}^{Ω_u} S(Ω) dΩ        (no factor 2, no negative frequencies).

Spectra given per spatial frequency f = 1/λ [1/m] are converted with S_Ω(Ω) = S_f(Ω/2π)/(2π), which
keeps the variance of every band unchanged. Every component is a length: the German cross-level
spectrum (a cant angle φ, rad²/(rad/m)) is converted to the height difference between the rails
Δz = 2b·φ [m]. Parameter tables live in ``irregularities/data/spectra.toml`` with their sources.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Literal, Sequence, get_args

import numpy as np
import tomllib

from bridges.base.errors import DefinitionError
from bridges.base.schema import check, check_choice, read_text

Component = Literal["vertical", "alignment", "cross_level", "gauge"]
"""Irregularity components: vertical profile, alignment (lateral), cross-level (height difference
between the rails) and gauge (deviation of the distance between the rails)."""
COMPONENTS: tuple[str, ...] = get_args(Component)
SpectrumName = Literal["fra", "german", "chinese", "sncf", "sato", "table"]
"""Spectrum families of :func:`spectrum`."""
SPECTRA: tuple[str, ...] = get_args(SpectrumName)
GermanLevel = Literal["low", "high"]
"""Disturbance levels of the German high-speed spectrum (:func:`german`)."""
SncfLevel = Literal["good", "poor"]
"""Track qualities of the SNCF spectrum (:func:`sncf`)."""
LEVELS: dict[str, tuple[str, ...]] = {"german": get_args(GermanLevel), "sncf": get_args(SncfLevel)}
"""Spectrum family → its levels (first = default)."""
_VERTICAL_ONLY = ("sncf", "sato")
"""Families that define the vertical profile only."""
Abscissa = Literal["wavelength", "omega"]
"""Abscissa of a user table given as arrays: wavelength [m] or Ω [rad/m]."""

UNIT = "m²/(rad/m)"


def _data() -> dict[str, Any]:
    """The bundled spectrum parameter table (``data/spectra.toml``)."""
    text = resources.files("irregularities").joinpath("data/spectra.toml").read_text("utf-8")
    return tomllib.loads(text)


# --- PSD laws: small frozen callables S(Ω) [m²/(rad/m)] with value equality --------------------------
@dataclass(frozen=True)
class RationalLaw:
    """Rational PSD laws [m²/(rad/m)], Ω [rad/m]:

    * default: A·Ωc² / [(Ω² + Ω1²)(Ω² + Ωc²)] (FRA vertical/alignment with Ω1 = 0; German with Ω1 = Ωr);
    * ``highpass``: the default times Ω²/(Ω² + Ω2²) (German cross-level and gauge, Ω2 = Ωs);
    * ``bounded``: A·Ωc² / [(Ω² + Ωc²)(Ω² + Ω2²)] (FRA cross-level and gauge, Ω2 = Ωs).
    """

    A: float
    omega_c: float
    omega_1: float = 0.0
    omega_2: float = 0.0
    highpass: bool = False
    bounded: bool = False

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        w2 = omega * omega
        if self.bounded:  # FRA cross-level / gauge: A Ωc² / ((Ω²+Ωc²)(Ω²+Ωs²))
            return self.A * self.omega_c**2 / ((w2 + self.omega_c**2) * (w2 + self.omega_2**2))
        s = self.A * self.omega_c**2 / ((w2 + self.omega_1**2) * (w2 + self.omega_c**2))
        if self.highpass:
            s = s * w2 / (w2 + self.omega_2**2)
        return s

    def breaks(self) -> tuple[float, ...]:
        return ()


@dataclass(frozen=True)
class PiecewisePowerLaw:
    """S_f(f) = A_i / f^n_i on the segments between ``breaks`` [1/m]; S_f in ``scale``·m²/(1/m)
    (scale = 1e-6 for mm²), returned as S(Ω) = S_f(Ω/2π)/(2π) [m²/(rad/m)] (TB/T 3352-2014 form)."""

    breaks_f: tuple[float, ...]
    A: tuple[float, ...]
    n: tuple[float, ...]
    scale: float = 1e-6

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        f = omega / (2.0 * math.pi)
        i = np.searchsorted(np.asarray(self.breaks_f), f)
        A, n = np.asarray(self.A)[i], np.asarray(self.n)[i]
        with np.errstate(divide="ignore"):
            return self.scale * A / f**n / (2.0 * math.pi)

    def breaks(self) -> tuple[float, ...]:
        return tuple(2.0 * math.pi * b for b in self.breaks_f)


@dataclass(frozen=True)
class SNCFLaw:
    """S_f(f) = A / (1 + f/n0)³ [m²/(1/m)], f [1/m], returned per Ω [m²/(rad/m)] (TTB-2D form)."""

    A: float
    n0: float

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        f = omega / (2.0 * math.pi)
        return self.A / (1.0 + f / self.n0) ** 3 / (2.0 * math.pi)

    def breaks(self) -> tuple[float, ...]:
        return ()


@dataclass(frozen=True)
class PowerLaw:
    """S(Ω) = A / Ω^n [m²/(rad/m)] (Sato: n = 3)."""

    A: float
    n: float

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return self.A / omega**self.n

    def breaks(self) -> tuple[float, ...]:
        return ()


@dataclass(frozen=True)
class TableLaw:
    """Log-log linear interpolation of tabulated (Ω [rad/m], S [m²/(rad/m)]); 0 outside the table."""

    omega: tuple[float, ...]
    psd: tuple[float, ...]

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        w = np.asarray(omega, dtype=float)
        lw, ls = np.log(np.asarray(self.omega)), np.log(np.asarray(self.psd))
        inside = (w >= self.omega[0]) & (w <= self.omega[-1])
        out = np.zeros_like(w)
        out[inside] = np.exp(np.interp(np.log(w[inside]), lw, ls))
        return out

    def breaks(self) -> tuple[float, ...]:
        return tuple(self.omega)


# --- the Spectrum ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Spectrum:
    """A one-sided irregularity PSD S(Ω) [m²/(rad/m)] of one component.

    ``band`` is the default wavelength band (λ_min, λ_max) [m]; ``law`` any callable
    Ω [rad/m] → S [m²/(rad/m)] (vectorised); ``source`` cites where the formula and numbers come from.
    """

    name: str
    component: Component
    band: tuple[float, float]
    source: str
    law: Callable[[np.ndarray], np.ndarray]

    def __post_init__(self) -> None:
        check(self)
        _check_band(self.band, "band")

    @property
    def unit(self) -> str:
        """Unit of S: always m²/(rad/m) (cross-level converted to a height difference)."""
        return UNIT

    def __call__(self, omega: np.ndarray | float) -> np.ndarray:
        """S(Ω) [m²/(rad/m)] at Ω [rad/m] (Ω > 0)."""
        return self.psd(omega)

    def psd(self, omega: np.ndarray | float) -> np.ndarray:
        """S(Ω) [m²/(rad/m)] at Ω [rad/m]; 0 for Ω ≤ 0."""
        w = np.asarray(omega, dtype=float)
        out = np.zeros_like(w)
        pos = w > 0
        out[pos] = self.law(w[pos])
        return out

    def omega_band(self, band: tuple[float, float] | None = None) -> tuple[float, float]:
        """(Ω_l, Ω_u) = (2π/λ_max, 2π/λ_min) [rad/m] of ``band`` (default: the spectrum's band)."""
        lo, hi = _check_band(band if band is not None else self.band, "band")
        return 2.0 * math.pi / hi, 2.0 * math.pi / lo

    def variance(self, band: tuple[float, float] | None = None) -> float:
        """σ² = ∫ S dΩ over the wavelength ``band`` (λ_min, λ_max) [m] → [m²] (adaptive quadrature in
        ln Ω, split at the law's break points)."""
        w_lo, w_hi = self.omega_band(band)
        breaks = getattr(self.law, "breaks", lambda: ())()
        edges = [w_lo] + sorted(b for b in breaks if w_lo < b < w_hi) + [w_hi]
        from scipy import integrate          # loaded on use (import cost)
        total = 0.0
        for a, b in zip(edges[:-1], edges[1:]):
            val, _ = integrate.quad(lambda u: float(self.law(np.array([math.exp(u)]))[0]) * math.exp(u),
                                    math.log(a), math.log(b), epsabs=0.0, epsrel=1e-11, limit=200)
            total += val
        return total

    def rms(self, band: tuple[float, float] | None = None) -> float:
        """√(∫ S dΩ) over ``band`` [m]."""
        return math.sqrt(self.variance(band))


def _check_band(band: Sequence[float], name: str) -> tuple[float, float]:
    if len(band) != 2:
        raise DefinitionError(name, f"expected (lambda_min, lambda_max), got {band!r}", "two wavelengths in m")
    lo, hi = float(band[0]), float(band[1])
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise DefinitionError(name, f"{band!r} is not a wavelength band", "0 < lambda_min < lambda_max, in m")
    return lo, hi


# --- constructors ----------------------------------------------------------------------------------
def fra(class_: int, component: Component = "vertical") -> Spectrum:
    """FRA track class 1..6, all four components (FRA, as in Zhai 2020; k = 0.25; Av in cm²·rad/m).

    Vertical/alignment S = k·A·Ωc²/[Ω²(Ω²+Ωc²)], cross-level/gauge S = 4k·Av·Ωc²/[(Ω²+Ωc²)(Ω²+Ωs²)],
    converted from cm² to m²; default band 1.524–304.8 m."""
    if isinstance(class_, bool) or not isinstance(class_, (int, np.integer)) or not 1 <= class_ <= 6:
        raise DefinitionError("class", f"FRA class {class_!r} does not exist", "integer 1..6")
    check_choice("component", component, COMPONENTS)
    d = _data()["fra"]
    i = int(class_) - 1
    k, wc = float(d["k"]), float(d["omega_c"])
    cm2 = 1e-4
    if component == "vertical":
        law = RationalLaw(k * d["Av"][i] * cm2, wc)
    elif component == "alignment":
        law = RationalLaw(k * d["Aa"][i] * cm2, wc)
    else:
        law = RationalLaw(4.0 * k * d["Av"][i] * cm2, wc, omega_2=float(d["omega_s"][i]), bounded=True)
    return Spectrum(f"FRA class {class_}", component, tuple(d["band_m"]), f"{d['source']}; {d['confidence']}",
                    law)


def german(level: GermanLevel = "low", component: Component = "vertical") -> Spectrum:
    """German high-speed spectrum, ``level`` "low" or "high" disturbance (ORE B176, as in Guo et al. 2012).

    The cross-level angle PSD (Av/b²)·… [rad²/(rad/m)] is returned as the height difference 2b·φ,
    i.e. multiplied by (2b)² → 4·Av·… [m²/(rad/m)]; default band 1–80 m."""
    check_choice("level", level, LEVELS["german"])
    check_choice("component", component, COMPONENTS)
    d = _data()["german"]
    p = d[level]
    wc, wr, ws, b = (float(d[k]) for k in ("omega_c", "omega_r", "omega_s", "b"))
    if component == "vertical":
        law = RationalLaw(p["Av"], wc, omega_1=wr)
    elif component == "alignment":
        law = RationalLaw(p["Aa"], wc, omega_1=wr)
    elif component == "cross_level":
        law = RationalLaw(p["Av"] / b**2 * (2.0 * b) ** 2, wc, omega_1=wr, omega_2=ws, highpass=True)
    else:
        law = RationalLaw(p["Ag"], wc, omega_1=wr, omega_2=ws, highpass=True)
    return Spectrum(f"German {level} disturbance", component, tuple(d["band_m"]),
                    f"{d['source']}; {d['confidence']}", law)


def chinese(component: Component = "vertical") -> Spectrum:
    """Chinese high-speed ballastless-track spectrum (TB/T 3352-2014): S(f) = A/f^n piecewise,
    f [1/m], S [mm²/(1/m)], converted to m²/(rad/m) by S(Ω) = 1e-6·S(Ω/2π)/(2π); band 2–200 m."""
    check_choice("component", component, COMPONENTS)
    d = _data()["chinese"]
    p = d[component]
    law = PiecewisePowerLaw(tuple(p["breaks"]), tuple(p["A"]), tuple(p["n"]), 1e-6)
    return Spectrum("Chinese TB/T 3352-2014", component, tuple(d["band_m"]),
                    f"{d['source']}; {d['confidence']}", law)


def sncf(level: SncfLevel = "good", component: Component = "vertical") -> Spectrum:
    """SNCF vertical-profile spectrum S(f) = A/(1+f/n0)³ [m²/(1/m)], ``level`` "good" or "poor"
    track (TTB-2D after Berawi; one source [S], units inferred); vertical only; band 2–40 m."""
    check_choice("level", level, LEVELS["sncf"])
    check_choice("component", component, available_components("sncf"))
    d = _data()["sncf"]
    law = SNCFLaw(float(d[f"A_{level}"]), float(d["n0"]))
    return Spectrum(f"SNCF {level} track", component, tuple(d["band_m"]),
                    f"{d['source']}; {d['confidence']}", law)


def sato(component: str = "vertical") -> Spectrum:
    """Sato (Japan) vertical spectrum S = A/Ω³ [m²/(rad/m)], A = 3.15e-7 (one source [S], low
    confidence in the one-/two-sided convention); vertical only; band 1–80 m (this package's choice)."""
    check_choice("component", component, available_components("sato"))
    d = _data()["sato"]
    return Spectrum("Sato", component, tuple(d["band_m"]), f"{d['source']}; {d['confidence']}",
                    PowerLaw(float(d["A"]), 3.0))


def table(source: str | Path | tuple[Sequence[float], Sequence[float]], component: str = "vertical", *,
          abscissa: Abscissa = "wavelength", name: str = "table", band: tuple[float, float] | None = None
          ) -> Spectrum:
    """A user spectrum from a table, log-log interpolated and 0 outside the tabulated range.

    ``source`` is a CSV path (header row, two columns: ``wavelength_m`` or ``omega_rad_per_m``, then
    ``psd_m2_per_rad_per_m``; '#' lines are comments) or a pair of arrays (abscissa, S). ``abscissa``
    = "wavelength" [m] or "omega" [rad/m] for arrays (a CSV names it in its header). S must be the
    one-sided PSD in m²/(rad/m) and > 0. Default band: the table's wavelength range."""
    check_choice("component", component, COMPONENTS)
    if isinstance(source, (str, Path)):
        abscissa, xs, ss = _read_table_csv(Path(source))
        origin = f"user table {source}"
    else:
        check_choice("abscissa", abscissa, get_args(Abscissa))
        xs, ss = (np.asarray(v, dtype=float).ravel() for v in source)
        origin = "user table"
        if xs.shape != ss.shape or xs.size < 2:
            raise DefinitionError("table", "abscissa and PSD must be arrays of equal length >= 2")
    if not (np.all(np.isfinite(xs)) and np.all(xs > 0)):
        raise DefinitionError("table", f"{abscissa} values must be finite and > 0")
    if not (np.all(np.isfinite(ss)) and np.all(ss > 0)):
        raise DefinitionError("table", "PSD values must be finite and > 0 (log-log interpolation)")
    omega = 2.0 * math.pi / xs if abscissa == "wavelength" else xs
    order = np.argsort(omega)
    omega, ss = omega[order], ss[order]
    if np.any(np.diff(omega) <= 0):
        raise DefinitionError("table", f"{abscissa} values must be distinct")
    law = TableLaw(tuple(float(v) for v in omega), tuple(float(v) for v in ss))
    default_band = (2.0 * math.pi / omega[-1], 2.0 * math.pi / omega[0])
    return Spectrum(name, component, tuple(band) if band is not None else default_band, origin, law)


def _read_table_csv(path: Path) -> tuple[str, np.ndarray, np.ndarray]:
    lines = read_text(path).splitlines()
    rows = [(n, ln) for n, ln in enumerate(lines, 1) if ln.strip() and not ln.lstrip().startswith("#")]
    if not rows:
        raise DefinitionError(str(path), "empty spectrum table")
    head = [h.strip() for h in rows[0][1].split(",")]
    kinds = {"wavelength_m": "wavelength", "omega_rad_per_m": "omega"}
    if len(head) != 2 or head[0] not in kinds or head[1] != "psd_m2_per_rad_per_m":
        raise DefinitionError(f"{path}:{rows[0][0]}", f"bad header {','.join(head)!r}",
                              "wavelength_m,psd_m2_per_rad_per_m or omega_rad_per_m,psd_m2_per_rad_per_m")
    xs, ss = [], []
    for n, ln in rows[1:]:
        cells = ln.split(",")
        if len(cells) != 2:
            raise DefinitionError(f"{path}:{n}", f"expected 2 columns, got {len(cells)}")
        vals = []
        for col, c in zip(head, cells):
            try:
                vals.append(float(c))
            except ValueError:
                raise DefinitionError(f"{path}:{n} column {col}", f"not a number: {c.strip()!r}") from None
        xs.append(vals[0])
        ss.append(vals[1])
    if len(xs) < 2:
        raise DefinitionError(str(path), "a spectrum table needs at least 2 rows")
    return kinds[head[0]], np.array(xs), np.array(ss)


def spectrum(name: SpectrumName, component: Component = "vertical", **kw: Any) -> Spectrum:
    """A spectrum by family name: ``fra`` (class_=1..6), ``german`` (level="low"|"high"),
    ``chinese``, ``sncf`` (level="good"|"poor"), ``sato``, ``table`` (source=path or arrays)."""
    check_choice("spectrum", name, SPECTRA)
    if name == "fra":
        return fra(kw.pop("class_", kw.pop("track_class", 6)), component, **kw)
    if name == "german":
        return german(kw.pop("level", "low"), component, **kw)
    if name == "chinese":
        return chinese(component, **kw)
    if name == "sncf":
        return sncf(kw.pop("level", "good"), component, **kw)
    if name == "sato":
        return sato(component, **kw)
    return table(kw.pop("source"), component, **kw)


def available_components(name: str) -> tuple[str, ...]:
    """Components the spectrum family ``name`` defines."""
    check_choice("spectrum", name, SPECTRA)
    return ("vertical",) if name in _VERTICAL_ONLY else COMPONENTS
