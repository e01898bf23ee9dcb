"""The ``[irregularity]`` scenario section and :func:`build`, which turns it into a TrackIrregularity.

Example (TOML)::

    [irregularity]
    kind = "spectrum"          # "none" | "spectrum" | "file"
    spectrum = "german"        # "fra" | "german" | "chinese" | "sncf" | "sato" | "table"
    level = "low"              # german: "low"|"high"; sncf: "good"|"poor"
    band = [1.0, 80.0]         # (lambda_min, lambda_max) [m]; default: the spectrum's band
    seed = 7
    ramp = 20.0                # cosine ramp-in length [m]
    dx = 0.25                  # profile step [m]
    method = "cosine_sum"      # or "ifft"
    components = ["vertical", "cross_level"]

    [[irregularity.defects]]
    kind = "cosine_dip"
    depth = 0.002
    length = 0.5
    position = 40.0
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Mapping

import numpy as np

from bridges.base.errors import DefinitionError
from bridges.base.schema import check, check_choice, from_mapping, spec

from .defects import CosineDip, Direction, Rail, Sinusoid, Step
from .profiles import MAX_DEFAULT_BINS, TrackIrregularity, default_bins, ifft_profile, spectral_representation
from .spectra import COMPONENTS, LEVELS, Spectrum, SpectrumName, available_components, spectrum, table

MAX_BINS = 8 * MAX_DEFAULT_BINS
"""Most cosine-sum bins (8 × the largest default, profiles.default_bins)."""
MAX_POINTS = 4_000_000
"""Most profile points of one track (1000 km at the default dx = 0.25 m)."""
MAX_WORK_BYTES = 2 << 30
"""Largest working memory of one cosine-sum profile [bytes], estimated before allocating."""
SEED_STREAM = {c: i for i, c in enumerate(COMPONENTS)}
"""Component → second seed word: component c uses PCG64([seed, SEED_STREAM[c]]), so leaving a
component out does not change the others."""


@dataclass(frozen=True)
class DefectConfig:
    """One deterministic defect (see :mod:`.defects`). ``kind`` "sinusoid" (amplitude, wavelength,
    start, length [m]), "cosine_dip" (depth, length, position [m]) or "step" (height, position,
    smoothing [m]); ``direction`` "vertical"|"lateral", ``rail`` "both"|"left"|"right"."""

    # magnitudes up to 0.1 m (three times the EN 13848-5 immediate-action limits of longitudinal level
    # and alignment); lengths and positions within 100 km of the bridge
    kind: Literal["sinusoid", "cosine_dip", "step"]
    amplitude: float | None = spec(None, unit="m", ge=-0.1, le=0.1)
    wavelength: float | None = spec(None, unit="m", gt=0, le=1000)
    start: float = spec(0.0, unit="m", ge=-1e5, le=1e5)
    length: float | None = spec(None, unit="m", gt=0, le=1e5)
    depth: float | None = spec(None, unit="m", ge=0, le=0.1)      # a dip: its lowest point is −depth
    height: float | None = spec(None, unit="m", ge=-0.1, le=0.1)
    position: float | None = spec(None, unit="m", ge=-1e5, le=1e5)
    smoothing: float = spec(0.05, unit="m", gt=0, le=1000)
    direction: Direction = "vertical"
    rail: Rail = "both"

    _NEEDS = {"sinusoid": ("amplitude", "wavelength"), "cosine_dip": ("depth", "length", "position"),
              "step": ("height", "position")}

    def __post_init__(self) -> None:
        check(self)
        for name in self._NEEDS[self.kind]:
            if getattr(self, name) is None:
                raise DefinitionError(name, f"required for a {self.kind} defect",
                                      ", ".join(self._NEEDS[self.kind]))

    def to_defect(self) -> Sinusoid | CosineDip | Step:
        """The defect object."""
        tgt = {"direction": self.direction, "rail": self.rail}
        if self.kind == "sinusoid":
            return Sinusoid(self.amplitude, self.wavelength, self.start,
                            math.inf if self.length is None else self.length, 0.0, **tgt)
        if self.kind == "cosine_dip":
            return CosineDip(self.depth, self.length, self.position, **tgt)
        return Step(self.height, self.position, self.smoothing, **tgt)


@dataclass(frozen=True)
class IrregularityConfig:
    """Track irregularity of a scenario (all lengths in m).

    ``kind`` "none" (perfect track), "spectrum" (random, seeded) or "file" (CSV with position_m,
    z_left_m, z_right_m, y_left_m, y_right_m). For "spectrum": ``spectrum`` family, ``track_class``
    1..6 (FRA), ``level`` (German "low"|"high", SNCF "good"|"poor"; default the first),
    ``band`` (λ_min, λ_max) (default the spectrum's), ``seed`` ≥ 0, ``method`` "cosine_sum"|"ifft",
    ``n_bins`` (cosine sum; default see profiles.default_bins), ``components`` (default all the
    family defines), ``tables`` component → CSV for spectrum "table". ``ramp`` cosine ramp-in over the
    first metres, ``dx`` grid step; ``defects`` are added to any kind."""

    kind: Literal["none", "spectrum", "file"] = "none"
    spectrum: SpectrumName = "fra"
    track_class: int = spec(6, unit="-", ge=1, le=6)
    level: str | None = None
    band: tuple[float, float] | None = spec(None, unit="m", gt=0, le=1000)   # spectra end at λ ≤ 300 m
    seed: int = spec(0, unit="-", ge=0, le=2**63 - 1)
    ramp: float = spec(20.0, unit="m", ge=0, le=1e4)
    dx: float = spec(0.25, unit="m", gt=0, le=10)      # (tiny steps: the profile size is limited in build)
    method: Literal["cosine_sum", "ifft"] = "cosine_sum"
    n_bins: int | None = spec(None, unit="-", ge=1, le=MAX_BINS)
    components: tuple[str, ...] | None = None
    file: str | None = None
    tables: dict[str, str] | None = None
    defects: tuple[DefectConfig, ...] = ()

    def __post_init__(self) -> None:
        check(self)
        if self.band is not None and not self.band[0] < self.band[1]:
            raise DefinitionError("band", f"{list(self.band)} is not a wavelength band",
                                  "[lambda_min, lambda_max] with 0 < lambda_min < lambda_max, in m")
        if self.level is not None:
            if self.spectrum not in LEVELS:
                raise DefinitionError("level", f"spectrum {self.spectrum!r} has no levels",
                                      "only for 'german' and 'sncf'")
            check_choice("level", self.level, LEVELS[self.spectrum])
        if self.components is not None:
            if not self.components:
                raise DefinitionError("components", "must not be empty", ", ".join(COMPONENTS))
            for i, c in enumerate(self.components):
                check_choice(f"components[{i}]", c, self.allowed_components())
        if self.kind == "file" and not self.file:
            raise DefinitionError("file", "required for kind 'file'", "path of a CSV profile")
        if self.kind == "spectrum" and self.spectrum == "table":
            if not self.tables:
                raise DefinitionError("tables", "required for spectrum 'table'",
                                      "a table component = \"path.csv\"")
            for c in self.tables:
                check_choice(f"tables.{c}", c, COMPONENTS)
            if self.components is None:
                object.__setattr__(self, "components", tuple(c for c in COMPONENTS if c in self.tables))
            for c in self.components:
                if c not in self.tables:
                    raise DefinitionError(f"tables.{c}", "component listed but no table given",
                                          ", ".join(self.tables))

    def allowed_components(self) -> tuple[str, ...]:
        """Components the chosen spectrum family defines."""
        if self.spectrum == "table":
            return tuple(self.tables or COMPONENTS)
        return available_components(self.spectrum)

    def spectra(self, base: Path | None = None) -> dict[str, Spectrum]:
        """Component → Spectrum for kind "spectrum" (table paths relative to ``base``)."""
        comps = self.components if self.components is not None else self.allowed_components()
        out = {}
        for c in comps:
            if self.spectrum == "table":
                p = Path(self.tables[c])
                out[c] = table(p if p.is_absolute() or base is None else base / p, c)
            elif self.spectrum == "fra":
                out[c] = spectrum("fra", c, class_=self.track_class)
            elif self.spectrum in LEVELS:
                out[c] = spectrum(self.spectrum, c, level=self.level or LEVELS[self.spectrum][0])
            else:
                out[c] = spectrum(self.spectrum, c)
        return out


def config_from_mapping(data: Mapping[str, Any], path: str = "irregularity") -> IrregularityConfig:
    """Validate a TOML ``[irregularity]`` table (unknown keys rejected; errors prefixed by ``path``)."""
    return from_mapping(IrregularityConfig, data, path)


def _check_cosine_sum_memory(n_bins: int, n_points: float) -> None:
    """Refuse a cosine sum whose matrices (profiles._cosine_sum: (512 + 3·blocks) × bins complex
    numbers) would exceed :data:`MAX_WORK_BYTES`."""
    need = 16.0 * n_bins * (512 + 3 * math.ceil(n_points / 512))
    if need > MAX_WORK_BYTES:
        raise DefinitionError("irregularity.n_bins", f"{n_bins} bins over {n_points:.3g} points need "
                              f"{need / 2**30:.1f} GiB", f"<= {MAX_WORK_BYTES / 2**30:g} GiB: fewer bins or a shorter run")


def build(config: IrregularityConfig, length_m: float, start_m: float = 0.0,
          base: Path | None = None) -> TrackIrregularity:
    """The TrackIrregularity covering [start_m, start_m + length_m] [m] for ``config``.

    "none": zeros on the grid. "spectrum": each component from its own stream PCG64([seed, i])
    (i = index in vertical, alignment, cross_level, gauge), combined into the two rails, ramped in over
    ``ramp`` m from start_m. "file": the CSV on its own grid (positions as written; not shifted or
    re-sampled; outside its range the track is ideal), ramped in from its first point. Defects are
    added last. Relative paths are resolved against ``base``."""
    if not (math.isfinite(length_m) and length_m > 0):
        raise DefinitionError("length_m", f"{length_m!r} is out of range", "> 0 m")
    n_points = length_m / config.dx + 1
    if config.kind != "file" and n_points > MAX_POINTS:
        raise DefinitionError("irregularity.dx", f"{length_m:g} m of track at {config.dx:g} m is {n_points:.3g} points",
                              f"<= {MAX_POINTS} points: dx >= {length_m / MAX_POINTS:g} m or a shorter run")
    if config.kind == "file":
        p = Path(config.file)
        track = TrackIrregularity.from_csv(p if p.is_absolute() or base is None else base / p)
    elif config.kind == "none":
        n = int(math.ceil(length_m / config.dx - 1e-9))
        track = TrackIrregularity.zero(start_m + config.dx * np.arange(n + 1))
    else:
        profiles = {}
        spectra = config.spectra(base)
        for comp, spec_ in spectra.items():
            seed = [config.seed, SEED_STREAM[comp]]
            if config.method == "ifft":
                profiles[comp] = ifft_profile(spec_, length_m, config.dx, seed, config.band, x0=start_m)
            else:
                _check_cosine_sum_memory(config.n_bins or default_bins(spec_, config.band), n_points)
                profiles[comp] = spectral_representation(spec_, length_m, config.dx, seed, config.band,
                                                         config.n_bins, x0=start_m)
        names = ", ".join(f"{s.name} {c}" for c, s in spectra.items())
        track = TrackIrregularity.from_components(**profiles, source=f"{names}; seed {config.seed}")
    track = track.with_ramp(config.ramp)
    return track.with_defects(*(d.to_defect() for d in config.defects))
