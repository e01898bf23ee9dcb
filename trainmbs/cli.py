"""Command line: ``trainmbs run | sweep | modes | trains``."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from bridges.errors import DefinitionError, SolverError


def _bar(total: float, unit: str, desc: str):
    from tqdm import tqdm
    return tqdm(total=total, unit=unit, desc=desc, dynamic_ncols=True, file=sys.stderr,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} {unit} [{elapsed}<{remaining}]")


def _sim_progress():
    """A progress callback (t, t_end) drawing a tqdm bar of simulated time with ETA."""
    state = {"bar": None}

    def progress(t: float, end: float) -> None:
        if state["bar"] is None:
            state["bar"] = _bar(end, "s", "simulated")
        state["bar"].update(min(t, end) - state["bar"].n)

    def close() -> None:
        if state["bar"] is not None:
            state["bar"].close()
    return progress, close


def _count_progress(unit: str, desc: str):
    """A progress callback (done, total) drawing a tqdm bar of finished runs, and its close."""
    from tqdm import tqdm
    bar = tqdm(unit=unit, desc=desc, file=sys.stderr)

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)
    return progress, bar.close


def cmd_run(args: argparse.Namespace) -> int:
    from .runner import run_trains
    from .scenario import load_scenario
    sc, _ = load_scenario(args.scenario)
    if not sc.trains:
        return cmd_moving_load(args)
    progress, close = _sim_progress()
    try:
        summary = run_trains(args.scenario, args.out, progress=progress, spawn=args.spawn, connect=args.connect)
    finally:
        close()
    deck = summary.get("deck", {})
    print(f"{len(summary['trains'])} train(s), {summary['simulated_seconds']:.2f} s simulated: "
          f"deck {1e3 * deck.get('peak_displacement_m', 0):.2f} mm / {deck.get('peak_acceleration_m_s2', 0):.3f} m/s², "
          f"wheel loads {summary['wheel_load_kN']['min']:.1f}–{summary['wheel_load_kN']['max']:.1f} kN, "
          f"ΔQ/Q {summary['wheel_unloading_max']['dQ_over_Q']:.2f}, lifts {summary['wheel_lift_count']}, "
          f"RTF {summary['real_time_factor']:.2f} → {Path(args.out) / 'summary.json'}")
    return 0


def cmd_moving_load(args: argparse.Namespace) -> int:
    from .runner import run_moving_load
    progress, close = _sim_progress()
    try:
        summary = run_moving_load(args.scenario, args.out, progress=progress, solver=getattr(args, "solver", None))
    finally:
        close()
    print(f"{summary['train']} at {summary['speed_km_h']:.0f} km/h ({summary['solver']}): "
          f"peak deck acceleration {summary['peak_deck_acceleration_m_s2']:.3f} m/s², "
          f"RTF {summary['real_time_factor']:.2f} → {Path(args.out) / 'summary.json'}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .runner import run_sweep_scenario
    progress, close = _count_progress("train", "sweep")
    try:
        res, summary = run_sweep_scenario(args.scenario, args.out, progress=progress, solver=args.solver,
                                          workers=args.workers)
    finally:
        close()
    verdict = "PASS" if summary["passed"] else "FAIL"
    print(f"{verdict}: peak deck acceleration {summary['peak_deck_acceleration_m_s2']:.3f} m/s² "
          f"(limit {summary['limit_m_s2']:g}) by {summary['worst_train']} at {summary['worst_speed_km_h']:.0f} km/h; "
          f"{summary['runs']} runs in {summary['wall_seconds']:.1f} s → {Path(args.out) / 'summary.json'}")
    return 0


def cmd_irregularity(args: argparse.Namespace) -> int:
    from .irregularity_run import generate
    from .runner import write_json
    summary = generate(args.scenario, args.out, length=args.length)
    write_json(summary, Path(args.out) / "irregularity.json")
    parts = ", ".join(f"{c} {1e3 * v['sample_m']:.2f} mm (target {1e3 * v['target_m']:.2f})" for c, v in summary["rms"].items())
    print(f"RMS: {parts} → {Path(args.out) / 'irregularity.csv'}")
    return 0


def _grid(text: str, field: str) -> list[float]:
    """'a:b:step' or 'a,b,c' → values."""
    try:
        if ":" in text:
            a, b, step = (float(v) for v in text.split(":"))
            return [float(v) for v in np.arange(a, b + 0.5 * step, step)]
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise DefinitionError(field, f"{text!r} is not a list", "'a:b:step' or 'a,b,c'") from None


def cmd_quake_map(args: argparse.Namespace) -> int:
    from .quake_map import quake_map
    progress, close = _count_progress("run", "quake map")
    try:
        s = quake_map(args.scenario, args.out, _grid(args.pga, "--pga"), _grid(args.speeds, "--speeds"),
                      workers=args.workers, progress=progress)
    finally:
        close()
    print(f"{s['runs']} runs in {s['wall_seconds']:.0f} s; allowable speed [km/h] per PGA [m/s²]: "
          f"{s['allowable_speed_km_h']} → {Path(args.out) / 'summary.json'}")
    return 0


def cmd_modes(args: argparse.Namespace) -> int:
    from .runner import modal_basis
    from .scenario import load_scenario
    sc, _ = load_scenario(args.scenario)
    basis, seconds = modal_basis(sc)
    print(f"{sc.bridge.name}: {basis.n_modes} modes ({basis.info.get('family')} model, {seconds:.2f} s)")
    for i, (f, z) in enumerate(zip(basis.frequencies, basis.damping_ratios)):
        print(f"  mode {i + 1:3d}  {f:9.3f} Hz  ζ = {100 * z:.2f} %")
    return 0


def cmd_trains(args: argparse.Namespace) -> int:
    from bridges.load_trains import available_trains, load_train
    for name in available_trains():
        try:
            t = load_train(name)
            print(f"{name:16s} {t.n_axles:3d} axles  {t.length:7.2f} m  {t.total_load / 1e3:8.0f} kN")
        except DefinitionError:
            print(f"{name:16s} (needs the span length: HSLM-B, L < 7 m)")
    return 0


def parser() -> argparse.ArgumentParser:
    """The argument parser of the ``trainmbs`` command."""
    p = argparse.ArgumentParser(prog="trainmbs", description="Railway vehicle–bridge interaction simulator")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the scenario's trains over the bridge (default: built-in scenario)")
    r.add_argument("scenario", nargs="?", default=None, help="scenario TOML (default: built-in)")
    r.add_argument("--out", default="out", help="output folder (default: out)")
    r.add_argument("--spawn", action="store_true", help="also stream the recording to a new rerun viewer")
    r.add_argument("--connect", default=None, metavar="URL", help="also stream to a running rerun viewer")
    r.set_defaults(func=cmd_run)
    ml = sub.add_parser("moving-load", help="run the scenario's [moving_load] case (axle forces)")
    ml.add_argument("scenario", nargs="?", default=None)
    ml.add_argument("--out", default="out-moving-load")
    ml.add_argument("--solver", choices=["exudyn", "modal"], default=None, help="override [moving_load].solver")
    ml.set_defaults(func=cmd_moving_load)
    s = sub.add_parser("sweep", help="EN 1991-2 dynamic check: trains × speeds")
    s.add_argument("scenario", nargs="?", default=None)
    s.add_argument("--out", default="out-sweep")
    s.add_argument("--solver", choices=["exudyn", "modal"], default=None)
    s.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    s.set_defaults(func=cmd_sweep)
    ir = sub.add_parser("irregularity", help="generate the scenario's irregularity profiles and PSD check")
    ir.add_argument("scenario", nargs="?", default=None)
    ir.add_argument("--out", default="out-irregularity")
    ir.add_argument("--length", type=float, default=2000.0, help="profile length [m] (default 2000)")
    ir.set_defaults(func=cmd_irregularity)
    q = sub.add_parser("quake-map", help="earthquake running-safety map: PGA × speed grid")
    q.add_argument("scenario", nargs="?", default=None)
    q.add_argument("--out", default="out-quake-map")
    q.add_argument("--pga", default="0.5:3:0.5", help="PGA values [m/s²]: 'a:b:step' or 'a,b,c'")
    q.add_argument("--speeds", default="0:300:50", help="speeds [km/h]: 'a:b:step' or 'a,b,c' (0 = idle train)")
    q.add_argument("--workers", type=int, default=None)
    q.set_defaults(func=cmd_quake_map)
    m = sub.add_parser("modes", help="print the bridge's natural frequencies")
    m.add_argument("scenario", nargs="?", default=None)
    m.set_defaults(func=cmd_modes)
    t = sub.add_parser("trains", help="list the built-in load trains")
    t.set_defaults(func=cmd_trains)
    for writer in (r, ml, s, ir, q):
        writer.add_argument("--overwrite", action="store_true",
                            help="remove the results of a different earlier run in --out first")
    return p


def _run(args: argparse.Namespace) -> int:
    """The command, holding its --out folder (one run at a time, no stale results of another run)."""
    if not hasattr(args, "out"):
        return int(args.func(args))
    from .outdir import claim
    from .scenario import load_scenario
    load_scenario(args.scenario)        # bad input fails before the folder is created
    with claim(args.out, args.command, args.scenario, args.overwrite):
        return int(args.func(args))


def main(argv: list[str] | None = None) -> int:
    """Entry point; exit codes: 0 ok, 2 bad input, 3 solver failure, 130/143 interrupted by
    SIGINT (Ctrl-C) / SIGTERM (128 + signal number; the results up to then are written)."""
    from bridges.interrupt import Interrupted, SignalStop
    args = parser().parse_args(argv)
    try:
        with SignalStop():
            return _run(args)
    except DefinitionError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SolverError as exc:
        print(f"solver error: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt as exc:
        print(f"interrupted ({exc})" if isinstance(exc, Interrupted) else "interrupted", file=sys.stderr)
        return exc.exit_code if isinstance(exc, Interrupted) else 130


if __name__ == "__main__":
    sys.exit(main())
