"""Matplotlib plots of results (Agg backend: headless).

Each plot has a ``figure_*`` function that builds the Figure (tests read its lines and labels) and a
``plot_*`` function that writes it. Legends sit outside the axes so they never cover a curve.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

#: short names of the running-safety criteria, for marking unsafe quake-map cells
CRITERION_MARKS = {"derailed": "derailed", "stopped": "stopped", "derailment_quotient_2m": "Y/Q",
                   "wheel_unloading": "ΔQ/Q", "lateral_force_2m": "H", "wheel_lift": "lift",
                   "flange_climb": "climb", "carbody_vertical_m_s2": "car az", "carbody_lateral_m_s2": "car ay"}


def _save(fig: Figure, path: str | Path) -> Path:
    """Lay out, write (PNG at 120 dpi, or by the suffix) and close the figure."""
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _legend_outside(ax, **kw) -> None:
    """Legend to the right of the axes (outside the plotting area)."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=7, **kw)


def figure_run(table: pd.DataFrame, title: str = "", limit: float | None = None, track_type: str = "") -> Figure:
    """Midspan deflections (dynamic and static) [mm] and the largest deck acceleration [m/s²] over
    time for one run, with the EN 1990 A2.4.4.2.1 deck-acceleration limit [m/s²] if given;
    ``table`` as :meth:`MovingLoadResult.to_frame` (``time_s``, ``span{j}.mid.uz`` [m] and
    ``….static``, ``deck_acceleration_max_m_s2``)."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    t = table["time_s"].to_numpy()
    for col in [c for c in table.columns if c.endswith(".mid.uz")]:
        ax1.plot(t, 1e3 * table[col].to_numpy(), label=f"{col.split('.')[0]} dynamic")
        ax1.plot(t, 1e3 * table[f"{col}.static"].to_numpy(), "--", lw=0.8, label=f"{col.split('.')[0]} static")
    ax1.set_ylabel("midspan deflection [mm]\n(up positive)")
    ax1.grid(alpha=0.3)
    _legend_outside(ax1)
    if "deck_acceleration_max_m_s2" in table:
        ax2.plot(t, table["deck_acceleration_max_m_s2"].to_numpy(), lw=0.8, label="max |deck acceleration|")
    if limit is not None:
        kind = f" ({track_type.replace('_', ' ')})" if track_type else ""
        ax2.axhline(limit, color="r", ls="--", label=f"EN 1990 A2 limit {limit:g} m/s²{kind}")
        ax2.set_ylim(0, max(1.1 * limit, ax2.get_ylim()[1]))
    ax2.set_ylabel("max |deck acceleration| [m/s²]")
    ax2.set_xlabel("time [s]")
    ax2.grid(alpha=0.3)
    _legend_outside(ax2)
    fig.suptitle(title)
    return fig


def plot_run(table: pd.DataFrame, path: str | Path, title: str = "", limit: float | None = None,
             track_type: str = "") -> Path:
    """Write :func:`figure_run` to ``path``."""
    return _save(figure_run(table, title, limit, track_type), path)


def figure_envelope(table: pd.DataFrame, limit: float, title: str = "",
                    design_speed_kmh: float | None = None) -> Figure:
    """Peak deck acceleration [m/s²] vs speed [km/h] per train with the EN 1990 A2 limit line and
    the design speed and 1.2 × design speed (EN 1991-2 6.4.6.2: the sweep's upper end)."""
    fig, ax = plt.subplots(figsize=(11, 5))
    for name, grp in table.groupby("train", sort=False):
        ax.plot(grp["speed_kmh"], grp["peak_deck_acceleration_m_s2"], lw=1, label=str(name))
    env = table.groupby("speed_kmh")["peak_deck_acceleration_m_s2"].max()
    ax.plot(env.index, env.to_numpy(), "k", lw=2.2, label="envelope")
    ax.axhline(limit, color="r", ls="--", label=f"limit {limit:g} m/s²")
    if design_speed_kmh:
        ax.axvline(design_speed_kmh, color="0.3", ls=":", lw=1.4, label=f"design speed {design_speed_kmh:g} km/h")
        ax.axvline(1.2 * design_speed_kmh, color="0.3", ls="-.", lw=1.4,
                   label=f"1.2 × design speed {1.2 * design_speed_kmh:g} km/h")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("peak deck acceleration [m/s²]")
    ax.set_ylim(0, max(limit * 1.2, float(np.nanmax(env.to_numpy())) * 1.05))
    ax.grid(alpha=0.3)
    _legend_outside(ax, ncol=1 if table["train"].nunique() <= 12 else 2)
    ax.set_title(title)
    return fig


def plot_envelope(table: pd.DataFrame, limit: float, path: str | Path, title: str = "",
                  design_speed_kmh: float | None = None) -> Path:
    """Write :func:`figure_envelope` to ``path``."""
    return _save(figure_envelope(table, limit, title, design_speed_kmh), path)


def figure_psd(curves: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]], title: str = "") -> Figure:
    """Sample PSDs against their targets, one panel per component: ``curves`` of (component,
    Ω [rad/m], sample S, target S) [m²/(rad/m)], log-log, with the wavelength on a top axis."""
    n = max(len(curves), 1)
    cols = 2 if n > 1 else 1
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6 * cols, 3.6 * rows), squeeze=False)
    for ax, (label, om, sample, target) in zip(axes.flat, curves):
        ax.loglog(om, sample, lw=0.8, alpha=0.8, label="sample (Welch)")
        ax.loglog(om, target, "--", color="k", lw=1.4, label="target")
        ax.set_title(label)
        ax.set_xlabel("Ω [rad/m]")
        ax.set_ylabel("S(Ω) [m²/(rad/m)]")
        top = ax.secondary_xaxis("top", functions=(lambda o: 2 * np.pi / np.maximum(o, 1e-12),
                                                   lambda lam: 2 * np.pi / np.maximum(lam, 1e-12)))
        top.set_xlabel("wavelength λ [m]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="lower left")
    for ax in list(axes.flat)[len(curves):]:
        ax.set_visible(False)
    fig.suptitle(title)
    return fig


def plot_psd(curves: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]], path: str | Path, title: str = "") -> Path:
    """Write :func:`figure_psd` to ``path``."""
    return _save(figure_psd(curves, title), path)


def figure_quake_map(table: pd.DataFrame, allowable: pd.DataFrame, title: str = "") -> Figure:
    """Safe (green) and unsafe (red) cells of a PGA [m/s²] × speed [km/h] grid, each unsafe cell
    marked with its governing criterion (``governing`` column, :data:`CRITERION_MARKS`), and the
    allowable speed per PGA as a line with markers (a PGA without any safe speed has none)."""
    fig, ax = plt.subplots(figsize=(9, 5))
    safe = table["safe"].astype(bool)
    ax.scatter(table.loc[safe, "speed_kmh"], table.loc[safe, "pga_m_s2"], c="tab:green", marker="o", label="safe")
    ax.scatter(table.loc[~safe, "speed_kmh"], table.loc[~safe, "pga_m_s2"], c="tab:red", marker="x", label="unsafe")
    for row in table.loc[~safe].itertuples():
        crit = getattr(row, "governing", None)
        if isinstance(crit, str):
            ax.annotate(CRITERION_MARKS.get(crit, crit), (row.speed_kmh, row.pga_m_s2), xytext=(5, 4),
                        textcoords="offset points", fontsize=7, color="tab:red")
    allow = allowable.sort_values("pga_m_s2")
    ax.plot(allow["allowable_speed_kmh"], allow["pga_m_s2"], "k-", marker="D", ms=8, mfc="none", mew=1.5, lw=1.5,
            label="allowable speed")
    ax.set_xlabel("train speed [km/h]")
    ax.set_ylabel("peak ground acceleration [m/s²]")
    ax.margins(0.12)
    ax.grid(alpha=0.3)
    _legend_outside(ax)
    ax.set_title(title)
    return fig


def plot_quake_map(table: pd.DataFrame, allowable: pd.DataFrame, path: str | Path, title: str = "") -> Path:
    """Write :func:`figure_quake_map` to ``path``."""
    return _save(figure_quake_map(table, allowable, title), path)
