"""``trainmbs irregularity``: generate the scenario's track-irregularity profile set and compare
each component's sample PSD with its target spectrum (Welch, one-sided)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bridges.base.errors import DefinitionError
from bridges.base.units import labelled_mapping
from irregularities import build, sample_psd
from irregularities.profiles import ifft_profile, spectral_representation
from irregularities.config import SEED_STREAM

from .scenario import Scenario, load_scenario


def generate(scenario: str | Path | Scenario | None, out: str | Path, length: float = 2000.0,
             start: float = 0.0) -> dict[str, Any]:
    """Write ``irregularity.csv`` (rails z/y left/right over ``length`` m from ``start``), the
    component PSD check ``irregularity_psd.png`` and return a summary with RMS values [m]."""
    if isinstance(scenario, Scenario):
        sc, base = scenario, None
    else:
        sc, base = load_scenario(scenario)
    cfg = sc.irregularity
    if cfg.kind != "spectrum":
        raise DefinitionError("irregularity.kind", f"{cfg.kind!r} has no spectrum to generate", "'spectrum'")
    if not length > 0:
        raise DefinitionError("length", f"{length!r} m", "> 0 m")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    track = build(cfg, length, start, base)
    track.to_csv(out / "irregularity.csv")
    curves, rms = [], {}
    for comp, spec in cfg.spectra(base).items():
        seed = [cfg.seed, SEED_STREAM[comp]]
        gen = ifft_profile if cfg.method == "ifft" else spectral_representation
        kw = {} if cfg.method == "ifft" else {"n_bins": cfg.n_bins}
        prof = gen(spec, length, cfg.dx, seed, cfg.band, x0=start, **kw)
        om, s = sample_psd(prof, nperseg=min(4096, len(prof.x)))
        band = cfg.band or spec.band
        keep = (om >= 2 * np.pi / band[1]) & (om <= 2 * np.pi / band[0])
        curves.append((comp, om[keep], s[keep], spec.psd(om[keep])))
        rms[comp] = {"sample_m": float(prof.rms()), "target_m": float(np.sqrt(spec.variance(band)))}
    from viz.plots import plot_psd
    plot_psd(curves, out / "irregularity_psd.png",
             f"{cfg.spectrum} {'class ' + str(cfg.track_class) if cfg.spectrum == 'fra' else cfg.level or ''} — seed {cfg.seed}")
    return {"length_m": length, "dx_m": cfg.dx, "rms": rms, "files": ["irregularity.csv", "irregularity_psd.png"],
            "config": labelled_mapping(cfg)}
