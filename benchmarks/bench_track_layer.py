"""Cost and results of the track layer (issue 16) against rigid rails on the default viaduct.

Runs the built-in default scenario (optionally with the first ``--cars`` cars of its train) through
``trainmbs run`` once with rigid rails and once per ``--steps`` value with ``[track] layer``, each in its own
process one after the other, and prints the wall time of the solve, ms/step, the real-time factor, ΔQ/Q,
the deck acceleration peak and the layer's peaks.

    python benchmarks/bench_track_layer.py                      # 8-car default, 1 ms
    python benchmarks/bench_track_layer.py --cars 2 --steps 0.001,0.0005 --methods condensed,coupled
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from trainmbs.scenario import default_scenario_path

CONSIST = ["ICE3-MOTOR", "ICE3-TRAILER", "ICE3-MOTOR", "ICE3-TRAILER", "ICE3-TRAILER", "ICE3-MOTOR", "ICE3-TRAILER",
           "ICE3-MOTOR"]


def scenario(cars: int, layer: str, step: float, method: str = "condensed") -> str:
    """The default scenario's text with ``cars`` cars, ``layer`` ("" = rigid, solved by ``method``) and
    solver step [s]."""
    text = default_scenario_path().read_text()
    if cars < 8:
        text = text.replace('consist = "ICE3-8"', f"cars = {json.dumps(CONSIST[:cars])}")
    text = text.replace("plots = true", "plots = false\nrecording = false")
    text += f"\n[solver]\nstep = {step}\n"
    if layer:
        text += f'\n[track]\nlayer = "{layer}"\nmethod = "{method}"\nelements_per_bay = 1\n'
    return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cars", type=int, default=8)
    ap.add_argument("--layer", default="ballasted_UIC60")
    ap.add_argument("--steps", default="0.001", help="solver steps [s] of the layer runs, comma-separated")
    ap.add_argument("--methods", default="condensed", help="layer methods, comma-separated: condensed, coupled")
    args = ap.parse_args()
    runs = [("rigid", "", 0.001, "")] + [(f"{m} h={h}", args.layer, float(h), m) for m in args.methods.split(",")
                                         for h in args.steps.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        for name, layer, h, method in runs:
            f = Path(tmp) / "s.toml"
            f.write_text(scenario(args.cars, layer, h, method))
            out = Path(tmp) / name.replace(" ", "_")
            subprocess.run([sys.executable, "-m", "trainmbs", "run", str(f), "--out", str(out)], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            s = json.loads((out / "summary.json").read_text())
            solve = s["phases_s"]["solve"]
            outputs = s.get("outputs", {})
            extra = ", ".join(f"{k} {list(v.values())[0]:.4g}" for k, v in outputs.items() if k != "bogie_acceleration")
            print(f"{name:16s} {args.cars} cars: solve {solve:7.2f} s, {1e3 * solve / s['steps']:6.2f} ms/step, "
                  f"RTF {s['simulated_s'] / solve:.3f}, dQ/Q {s['wheel_unloading_max']['dQ_over_Q']:.4f}, "
                  f"deck acc {s['deck']['peak_acceleration_m_s2']:.4f} m/s², DAF span0 mid "
                  f"{s['deck']['daf']['span0.mid.uz']:.4f}"
                  + (f"; {extra}" if extra else ""), flush=True)


if __name__ == "__main__":
    main()
