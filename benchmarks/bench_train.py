"""Real-time factor of train runs: the default scenario (8 ICE3-type 3D cars, 300 km/h, 3 × 30 m
viaduct) on one core, and how the cost grows with the number of cars and bridge modes.

RTF = simulated seconds / wall seconds of the time integration (static equilibrium and post-
processing excluded, reported separately). Run: python benchmarks/bench_train.py [--quick]
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from _common import machine_facts  # noqa: E402

import numpy as np  # noqa: E402

from bridges import ModeSelection, build_basis  # noqa: E402
from trainmbs.assembly import build_model, static_equilibrium  # noqa: E402
from trainmbs.scenario import load_scenario  # noqa: E402
from trainmbs.simulation import simulate  # noqa: E402


def run(sc, n_cars: int | None = None, n_modes: int | None = None, seconds: float | None = None,
        lateral: str | None = None, rigid: bool = False) -> dict:
    """One run of the default scenario's train; ``rigid``: on rigid track instead of the viaduct
    (the same train and time: the deck coupling's share of the cost)."""
    bridge = sc.bridge if n_modes is None else dataclasses.replace(sc.bridge, modes=ModeSelection(count=n_modes))
    basis = None if rigid else build_basis(bridge)
    trains = sc.make_trains()
    if n_cars is not None:
        trains = [dataclasses.replace(trains[0], cars=trains[0].cars[:n_cars])]
    t0 = time.perf_counter()
    model = build_model(trains, basis, spin=sc.run.spin, lateral=lateral or sc.run.lateral)
    static_equilibrium(model)
    t_setup = time.perf_counter() - t0
    tr = trains[0]
    end = seconds or (bridge.length - tr.axle_positions().min()) / tr.profile.speed + sc.run.tail
    raw = simulate(model, end, sc.solver)
    return {"cars": len(tr.cars), "modes": 0 if basis is None else basis.n_modes, "simulated_s": round(end, 3), "steps": raw.steps,
            "wall_s": round(raw.wall_seconds, 2), "ms_per_step": round(1e3 * raw.wall_seconds / raw.steps, 3),
            "rtf": round(end / raw.wall_seconds, 3), "setup_s": round(t_setup, 3), "status": raw.status,
            "lateral": lateral or sc.run.lateral}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="1 s of simulated time per case")
    ap.add_argument("--lateral", action="store_true", help="only compare the lateral wheel–rail models")
    args = ap.parse_args()
    for k, v in machine_facts().items():
        print(f"{k}: {v}")
    sc, _ = load_scenario()
    secs = 1.0 if args.quick else None
    print("\nlateral wheel–rail model (default scenario, 2 s each, one run):")
    for lateral in ("guidance", "creep", "profile"):
        print(run(sc, seconds=secs or 2.0, lateral=lateral))
    print("the same train on rigid track (no deck):")
    for lateral in ("guidance", "profile"):
        print(run(sc, seconds=secs or 2.0, lateral=lateral, rigid=True))
    if args.lateral:
        return
    print("\ndefault scenario:")
    base = run(sc, seconds=secs)
    print(base)
    print("\ngrowth with cars (default bridge modes):")
    cars = [run(sc, n_cars=n, seconds=secs or 2.0) for n in (1, 2, 4, 8)]
    for r in cars:
        print(r)
    print(f"fitted exponent of ms/step in cars: {growth_exponent(cars, 'cars'):.2f}")
    print("\ngrowth with modes (8 cars):")
    modes = [run(sc, n_modes=m, seconds=secs or 2.0) for m in (6, 10, 18, 30, 60)]
    for r in modes:
        print(r)
    print(f"fitted exponent of ms/step in modes: {growth_exponent(modes, 'modes'):.2f}")


def growth_exponent(rows: list[dict], key: str) -> float:
    """Least-squares slope of log(ms/step) over log(``key``): cost ∝ key^slope."""
    x = np.log([r[key] for r in rows])
    y = np.log([r["ms_per_step"] for r in rows])
    return float(np.polyfit(x, y, 1)[0])


if __name__ == "__main__":
    main()
