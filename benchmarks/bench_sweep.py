"""Benchmark: full EN 1991-2 HSLM-A sweep on a 20 m simply supported deck, fast modal path vs Exudyn.

    python benchmarks/bench_sweep.py                  # modal: full 570 runs; Exudyn: every 4th speed (150 runs)
    python benchmarks/bench_sweep.py --quick          # modal full; Exudyn: HSLM-A1 and A10, every 8th speed
    python benchmarks/bench_sweep.py --exudyn-every 1 # the full Exudyn sweep (~25-30 min on the 2-core box)

HSLM-A1 ... A10, 140-420 km/h every 5 km/h (57 speeds, 570 runs), run_sweep(..., workers=1) i.e. one
core, automatic time step (1/(40 f_max), <= 1 ms), 1 s free-vibration tail. The Exudyn subset time
is extrapolated to the full sweep in proportion to the number of time steps (cost ~ steps).
Agreement: relative difference of the peak deck acceleration per run, on the runs both paths did.
"""
from __future__ import annotations

import os as _os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # one core: no BLAS threads
    _os.environ.setdefault(_v, "1")

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import DECK20_DOC, deck_20m, kmh_speeds, print_facts  # noqa: E402

os.environ.setdefault("TRAINMBS_CACHE", tempfile.mkdtemp(prefix="trainmbs_bench_"))
ACC = "peak_deck_acceleration_m_s2"


def n_steps(basis, trains, speeds_ms):
    from bridges.moving_loads import MovingLoadCase
    tot = 0
    for tr in trains:
        for v in speeds_ms:
            tot += len(MovingLoadCase(tr.positions, tr.loads, float(v)).times(basis))
    return tot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--exudyn-every", type=int, default=None, help="Exudyn: every n-th speed (default 4; quick 8)")
    ap.add_argument("--exudyn-trains", type=str, default=None,
                    help="comma-separated HSLM-A numbers for Exudyn (default all; quick 1,10)")
    ap.add_argument("--no-exudyn", action="store_true")
    ap.add_argument("--modal-reps", type=int, default=3, help="repetitions of the modal sweep (report min and median)")
    args = ap.parse_args()
    every = args.exudyn_every or (8 if args.quick else 4)
    sel = args.exudyn_trains or ("1,10" if args.quick else "1,2,3,4,5,6,7,8,9,10")
    print_facts()

    from bridges import build_basis
    from bridges.dynamic_check import run_sweep
    from bridges.load_trains import hslm_a_all

    defn = deck_20m()
    basis = build_basis(defn)
    trains = hslm_a_all()
    kmh = kmh_speeds()
    v = kmh / 3.6
    print(f"deck: {DECK20_DOC}")
    print(f"  modes kept: {basis.n_modes}: {', '.join(f'{f:.3f}' for f in basis.frequencies)} Hz "
          f"(damping {basis.damping_ratios[0] * 100:.2f} %), mass {defn.mass_per_length:.0f} kg/m")
    print(f"sweep: {len(trains)} trains x {len(v)} speeds ({kmh[0]:.0f}-{kmh[-1]:.0f} km/h, 5 km/h) = "
          f"{len(trains) * len(v)} runs, {n_steps(basis, trains, v)} time steps in total\n")

    # --- fast modal path, one core -------------------------------------------------------------
    run_sweep(basis, trains[:1], v[:2], solver="modal", workers=1)  # warm-up (imports, filter cache)
    walls = []
    for _ in range(max(1, 1 if args.quick else args.modal_reps)):
        sw = run_sweep(basis, trains, v, solver="modal", workers=1)
        walls.append(sw.wall_seconds)
    modal = sw.table
    print("## fast modal path (workers=1)")
    print(f"  wall: min {min(walls):.2f} s, median {np.median(walls):.2f} s over {len(walls)} sweeps "
          f"[{', '.join(f'{w:.2f}' for w in walls)}] -> {min(walls) / len(modal) * 1e3:.1f} ms/run; goal <= 10 s: "
          f"{'MET' if min(walls) <= 10 else 'NOT MET'}")
    summ = sw.summary()
    print(f"  peak deck acceleration {summ['peak_deck_acceleration_m_s2']:.3f} m/s2 ({summ['worst_train']} at "
          f"{summ['worst_speed_kmh']:.0f} km/h), limit {summ['limit_m_s2']} m/s2, passed={summ['passed']}")
    env = sw.envelope()
    print("  envelope (every 4th speed): " + ", ".join(
        f"{r.speed_kmh:.0f}:{r.peak_deck_acceleration_m_s2:.2f}" for r in env.iloc[::4].itertuples()))
    print()
    if args.no_exudyn:
        return

    # --- Exudyn path, one core, subset ----------------------------------------------------------
    nums = [int(x) for x in sel.split(",")]
    ex_trains = [trains[k - 1] for k in nums]
    ex_v = v[::every]
    steps_sub = n_steps(basis, ex_trains, ex_v)
    steps_full = n_steps(basis, trains, v)
    print(f"## Exudyn FFRF path (workers=1): trains {','.join(t.name for t in ex_trains)}, every {every}. speed "
          f"({len(ex_v)} speeds: {ex_v[0] * 3.6:.0f}...{ex_v[-1] * 3.6:.0f} km/h) = {len(ex_trains) * len(ex_v)} runs, "
          f"{steps_sub} steps", flush=True)
    t0 = time.perf_counter()
    done = [0]

    def prog(i, n):
        done[0] = i
        print(f"    {i}/{n} trains done, {time.perf_counter() - t0:.0f} s", flush=True)

    swe = run_sweep(basis, ex_trains, ex_v, solver="exudyn", workers=1, progress=prog)
    ex = swe.table
    w = swe.wall_seconds
    full_est = w * steps_full / steps_sub
    print(f"  wall: {w:.1f} s for {len(ex)} runs -> {w / len(ex):.2f} s/run, {w / steps_sub * 1e6:.0f} us/step")
    if len(ex) < len(modal):
        print(f"  EXTRAPOLATED full sweep ({len(modal)} runs, {steps_full} steps, scaled by steps): ~{full_est:.0f} s "
              f"= {full_est / 60:.1f} min")
    print(f"  ratio Exudyn / modal (same runs, per run): "
          f"{(w / len(ex)) / (min(walls) / len(modal)):.0f}x; full sweep: ~{full_est / min(walls):.0f}x")

    # --- agreement -----------------------------------------------------------------------------
    key = ["train", "speed_kmh"]
    m = modal.assign(speed_kmh=modal.speed_kmh.round(6))
    e = ex.assign(speed_kmh=ex.speed_kmh.round(6))
    j = e[key + [ACC, "span0.mid.uz.peak_dynamic_m"]].merge(m[key + [ACC, "span0.mid.uz.peak_dynamic_m"]],
                                                          on=key, suffixes=("_ex", "_mo"))
    rel = (j[f"{ACC}_ex"] / j[f"{ACC}_mo"] - 1.0).abs()
    reld = (j["span0.mid.uz.peak_dynamic_ex"] / j["span0.mid.uz.peak_dynamic_mo"] - 1.0).abs()
    k = int(rel.idxmax())
    print(f"  agreement over {len(j)} runs: peak deck acceleration max |rel. diff| = {rel.max() * 100:.3f} % "
          f"({j.train[k]} at {j.speed_kmh[k]:.0f} km/h: {j[f'{ACC}_ex'][k]:.4f} vs {j[f'{ACC}_mo'][k]:.4f} m/s2), "
          f"median {rel.median() * 100:.3f} %; midspan deflection max {reld.max() * 100:.3f} %")
    ee, me = e.groupby("speed_kmh")[ACC].max(), m.groupby("speed_kmh")[ACC].max().loc[e.speed_kmh.unique()]
    print(f"  envelope (max over the Exudyn trains' runs per speed vs modal over ALL trains) is not like-for-like "
          f"unless all trains ran; like-for-like envelope max |rel. diff| = "
          f"{(j.groupby('speed_kmh')[f'{ACC}_ex'].max() / j.groupby('speed_kmh')[f'{ACC}_mo'].max() - 1).abs().max() * 100:.3f} %")


if __name__ == "__main__":
    main()
