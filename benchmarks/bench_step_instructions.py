"""Per-step cost of a train run in instructions (independent of machine load), for A/B comparisons
of two commits on a noisy box.

Run the default scenario for two durations under callgrind and take the difference:

    valgrind --tool=callgrind python benchmarks/bench_step_instructions.py guidance 0.05
    valgrind --tool=callgrind python benchmarks/bench_step_instructions.py guidance 0.25

per step = (total(0.25) − total(0.05)) / 200 ("Collected" line of each run). With the second
argument the simulated time [s]; the first is the lateral model (guidance, creep, profile).
"""
from __future__ import annotations

import os
import sys

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from bridges import build_basis  # noqa: E402
from trainmbs.assembly import build_model, static_equilibrium  # noqa: E402
from trainmbs.scenario import load_scenario  # noqa: E402
from trainmbs.simulation import simulate  # noqa: E402


def main() -> None:
    lateral, seconds = sys.argv[1], float(sys.argv[2])
    sc, _ = load_scenario()
    model = build_model(sc.make_trains(), build_basis(sc.bridge), spin=sc.run.spin, lateral=lateral)
    static_equilibrium(model)
    raw = simulate(model, seconds, sc.solver)
    print(raw.steps, raw.status)


if __name__ == "__main__":
    main()
