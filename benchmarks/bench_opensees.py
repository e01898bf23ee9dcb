"""Benchmark: the HSLM-A sweep in OpenSeesPy (the usual engineer's set-up) against our fast modal path.

    python benchmarks/bench_opensees.py            # convergence study + 10 trains x every 4th speed (150 runs)
    python benchmarks/bench_opensees.py --every 1  # the full 570-run sweep (~20 min for OpenSees)
    python benchmarks/bench_opensees.py --quick    # short study, HSLM-A1/A10, every 8th speed
    python benchmarks/bench_opensees.py --dx 0.5 --dt 5e-4 --skip-convergence

openseespy is a benchmark-only dependency (`pip install openseespy`). Its wheel bundles libblas.so.3
in openseespylinux/lib, which the loader does not find; this script re-executes itself with that
folder on LD_LIBRARY_PATH (see /work/shared/reference/peers.md).

OpenSees model: 2D elasticBeamColumn (Euler-Bernoulli) elements of length dx, lumped mass, pinned +
roller, axle loads split onto the two nodes of their element with linear shape functions, one Path
time series per node given at the exact breakpoints of that piecewise-linear load history (so the
load itself has no time-sampling error), Newmark average acceleration, Linear -factorOnce, BandSPD,
Rayleigh damping alpha M + beta K with zeta = 1 % at f1 and f3 (3rd vertical bending mode, from
eigen), peak |vertical acceleration| over all deck nodes by one EnvelopeNode recorder.

Ours on the same physics: the OpenSees beam has neither shear deformation nor rotary inertia, so the
deck is given to trainmbs as an equivalent "general" section with the box's A, I, J, shear areas
x1000 (Euler-Bernoulli limit) and all mass (19 725 kg/m) as superimposed mass 1 mm above the
centroid (negligible rotary inertia). Two variants of ours are timed in the same run:
  ours-EN      : the package defaults (EN 1991-2 damping 1 % in every mode, EN 1990 A2 cut-off)
  ours-matched : the same Rayleigh damping as OpenSees, modes up to 400 Hz (7 vertical modes) and
                 the OpenSees time step: the like-for-like comparison of the two solvers. (Deck
                 accelerations from moving loads converge slowly with the modal content: that is
                 why EN 1990 A2 sets a cut-off and why ours-EN differs from an all-mode FE run.)
Both use run_sweep(..., workers=1) (one core); OpenSees runs on one core too.
"""
from __future__ import annotations

import os as _os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # one core: no BLAS threads
    _os.environ.setdefault(_v, "1")

import importlib.util
import os
import sys

# --- make the openseespy wheel importable (bundled libblas) ---------------------------------------
_spec = importlib.util.find_spec("openseespylinux")
if _spec is not None and _spec.submodule_search_locations:
    _lib = os.path.join(list(_spec.submodule_search_locations)[0], "lib")
    if os.path.isdir(_lib) and _lib not in os.environ.get("LD_LIBRARY_PATH", "").split(":"):
        env = dict(os.environ)
        env["LD_LIBRARY_PATH"] = _lib + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
        os.execve(sys.executable, [sys.executable] + sys.argv, env)

import argparse  # noqa: E402
import math  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import deck_20m, kmh_speeds, print_facts  # noqa: E402

os.environ.setdefault("TRAINMBS_CACHE", tempfile.mkdtemp(prefix="trainmbs_bench_"))
ACC = "peak_deck_acceleration_m_s2"
TAIL = 1.0
ZETA = 0.01
CUTOFF_MATCHED = 400.0


# ------------------------------------------------------------------------------------------------
class OpenSeesDeck:
    def __init__(self, L, E, A, I, m, dx, dt, zeta=ZETA, workdir=None):
        import openseespy.opensees as ops
        self.ops = ops
        self.L, self.E, self.A, self.I, self.m = L, E, A, I, m
        self.n = max(2, int(round(L / dx)))
        self.dx = L / self.n
        self.dt = dt
        self.zeta = zeta
        self.x = np.arange(self.n + 1) * self.dx
        self.file = os.path.join(workdir or tempfile.mkdtemp(prefix="ops_"), "env.out")
        self._model()
        lam = np.array(ops.eigen(min(12, 2 * self.n)))
        f = np.sqrt(np.abs(lam)) / (2 * np.pi)
        vert = []
        for k in range(len(f)):
            vy = max(abs(ops.nodeEigenvector(i, k + 1, 2)) for i in range(self.n + 1))
            vx = max(abs(ops.nodeEigenvector(i, k + 1, 1)) for i in range(self.n + 1))
            if vy > vx:
                vert.append(f[k])
        self.vertical = np.array(vert)
        w1, w3 = 2 * np.pi * self.vertical[0], 2 * np.pi * self.vertical[2]
        self.alpha = 2 * zeta * w1 * w3 / (w1 + w3)
        self.beta = 2 * zeta / (w1 + w3)

    def _model(self):
        ops = self.ops
        ops.wipe()
        ops.model("basic", "-ndm", 2, "-ndf", 3)
        for i, xi in enumerate(self.x):
            ops.node(i, float(xi), 0.0)
        ops.fix(0, 1, 1, 0)
        ops.fix(self.n, 0, 1, 0)
        ops.geomTransf("Linear", 1)
        for e in range(self.n):
            ops.element("elasticBeamColumn", e + 1, e, e + 1, self.A, self.E, self.I, 1, "-mass", self.m)

    def node_histories(self, positions, loads, v):
        """Per interior node: exact breakpoints (t) and nodal force values [N] (downward negative)."""
        d = np.asarray(positions, float)
        P = np.asarray(loads, float)
        out = []
        for j in range(1, self.n):
            xj = self.x[j]
            t = np.concatenate([(xj - self.dx + d) / v, (xj + d) / v, (xj + self.dx + d) / v])
            t = np.unique(t)
            s = v * t[:, None] - d[None, :] - xj
            hat = np.clip(1.0 - np.abs(s) / self.dx, 0.0, None)
            out.append((t, -(hat @ P)))
        return out

    def run(self, positions, loads, v, tail=TAIL):
        ops = self.ops
        self._model()
        ops.rayleigh(self.alpha, self.beta, 0.0, 0.0)
        for j, (t, f) in zip(range(1, self.n), self.node_histories(positions, loads, v)):
            t = np.concatenate([[0.0], t]) if t[0] > 0 else t
            f = np.concatenate([[0.0], f]) if len(f) < len(t) else f
            ops.timeSeries("Path", j, "-time", *t.tolist(), "-values", *f.tolist())
            ops.pattern("Plain", j, j)
            ops.load(j, 0.0, 1.0, 0.0)
        ops.recorder("EnvelopeNode", "-file", self.file, "-node", *range(1, self.n), "-dof", 2, "accel")
        ops.constraints("Plain")
        ops.numberer("RCM")
        ops.system("BandSPD")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.algorithm("Linear", "-factorOnce")
        ops.analysis("Transient")
        duration = (self.L + max(positions)) / v + tail
        nsteps = int(math.ceil(duration / self.dt))
        ok = ops.analyze(nsteps, self.dt)
        if ok != 0:
            raise RuntimeError(f"OpenSees analyze failed ({ok})")
        ops.remove("recorders")  # flush
        env = np.loadtxt(self.file, ndmin=2)
        return float(np.max(np.abs(env))), nsteps


def ops_sweep(deck, trains, speeds_ms):
    rows, steps = [], 0
    t0 = time.perf_counter()
    for tr in trains:
        for v in speeds_ms:
            t1 = time.perf_counter()
            a, ns = deck.run(tr.positions, tr.loads, float(v))
            rows.append((tr.name, round(float(v) * 3.6, 6), a, time.perf_counter() - t1))
            steps += ns
    return rows, time.perf_counter() - t0, steps


# ------------------------------------------------------------------------------------------------
def eb_equivalent_deck(**over):
    """The 20 m benchmark box as an Euler-Bernoulli 'general' section, mass at the centroid."""
    from bridges import Material, Section
    box = deck_20m().section
    m = deck_20m().mass_per_length
    sec = Section("general", width=box.width, height=box.height, A=box.area, Iy=box.inertia_y,
                  Iz=box.inertia_z, J=box.torsion_constant, shear_area_y=1e3 * box.area,
                  shear_area_z=1e3 * box.area, centroid_height=box.height - 1e-3)
    mat = Material(E=34e9, nu=0.2, rho=1e-3)
    return deck_20m(section=sec, material=mat, superimposed_mass=m - 1e-3 * box.area, **over), m


def ours(basis, trains, speeds_ms, dt=0.0):
    from bridges.dynamic_check import run_sweep
    run_sweep(basis, trains[:1], speeds_ms[:1], workers=1, dt=dt)  # warm-up
    sw = run_sweep(basis, trains, speeds_ms, workers=1, dt=dt)
    t = sw.table
    return {(r.train, round(r.speed_kmh, 6)): r.peak_deck_acceleration_m_s2 for r in t.itertuples()}, sw.wall_seconds


def compare(a: dict, b: dict, label: str, per_speed: bool = False):
    keys = sorted(set(a) & set(b), key=lambda k: (k[1], k[0]))
    rel = np.array([a[k] / b[k] - 1 for k in keys])
    i = int(np.argmax(np.abs(rel)))
    speeds = sorted({k[1] for k in keys})
    ea = {s: max(a[k] for k in keys if k[1] == s) for s in speeds}
    eb = {s: max(b[k] for k in keys if k[1] == s) for s in speeds}
    erel = np.array([ea[s] / eb[s] - 1 for s in speeds])
    j = int(np.argmax(np.abs(erel)))
    print(f"  {label}: per run max |dev| {np.abs(rel).max() * 100:6.2f} % ({keys[i][0]} @ {keys[i][1]:.0f} km/h), "
          f"median {np.median(np.abs(rel)) * 100:5.2f} %; envelope max |dev| {np.abs(erel).max() * 100:6.2f} % "
          f"(@ {speeds[j]:.0f} km/h), peak of envelope {max(ea.values()):.3f} vs {max(eb.values()):.3f} m/s2")
    if per_speed:
        print("    speed  env_a   env_b   dev%")
        for s, r in zip(speeds, erel):
            print(f"    {s:5.0f} {ea[s]:7.3f} {eb[s]:7.3f} {r * 100:+6.2f}")
    return np.abs(rel).max(), np.abs(erel).max()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--dx", type=float, default=None, help="OpenSees element length for the sweep [m]")
    ap.add_argument("--dt", type=float, default=None, help="OpenSees time step for the sweep [s]")
    ap.add_argument("--skip-convergence", action="store_true")
    ap.add_argument("--every", type=int, default=None, help="every n-th speed (default 1; quick 2)")
    ap.add_argument("--trains", type=str, default=None, help="HSLM-A numbers, e.g. 1,5,10 (default all; quick 1,5,10)")
    args = ap.parse_args()
    import openseespy
    import openseespy.opensees as ops  # noqa: F401
    from importlib.metadata import version
    print_facts({"openseespy": version("openseespy")})

    from bridges import Damping, ModeSelection, build_basis
    from bridges.load_trains import hslm_a_all
    all_trains = hslm_a_all()
    every = args.every or (8 if args.quick else 4)
    nums = [int(x) for x in (args.trains or ("1,10" if args.quick else ",".join(map(str, range(1, 11))))).split(",")]
    trains = [all_trains[k - 1] for k in nums]
    speeds = kmh_speeds()[::every] / 3.6

    defn, m = eb_equivalent_deck()
    b_en = build_basis(defn)
    s = defn.section
    wd = tempfile.mkdtemp(prefix="ops_")
    probe = OpenSeesDeck(20.0, 34e9, s.A, s.Iy, m, 0.25, 1e-3, workdir=wd)
    f1, f3 = probe.vertical[0], probe.vertical[2]
    # ours with OpenSees' Rayleigh damping and 3 vertical modes
    ours_f = b_en.frequencies
    defn_m, _ = eb_equivalent_deck(damping=Damping("rayleigh", ratio=ZETA, rayleigh_frequencies=(float(f1), float(f3))),
                                   modes=ModeSelection(cutoff_frequency=CUTOFF_MATCHED))
    b_m = build_basis(defn_m)
    print(f"deck: 20 m, A = {s.A:.3f} m2, I = {s.Iy:.4f} m4, E = 34 GPa, m = {m:.0f} kg/m, Euler-Bernoulli, "
          f"zeta = {ZETA * 100:.1f} %")
    print(f"  OpenSees (dx 0.25 m) vertical modes: {', '.join(f'{f:.3f}' for f in probe.vertical[:4])} Hz; "
          f"Rayleigh at f1 = {f1:.3f}, f3 = {f3:.3f} Hz (alpha {probe.alpha:.4f} 1/s, beta {probe.beta:.3e} s)")
    print(f"  ours-EN modes: {', '.join(f'{f:.3f}' for f in ours_f)} Hz (EN cut-off), damping {b_en.damping_ratios[0] * 100:.2f} %")
    print(f"  ours-matched modes: {', '.join(f'{f:.3f}' for f in b_m.frequencies)} Hz, "
          f"damping {', '.join(f'{z * 100:.2f}' for z in b_m.damping_ratios)} %")
    print(f"  EB analytic f1 = {math.pi / 2 / 400 * math.sqrt(34e9 * s.Iy / m):.3f} Hz\n")

    # --- convergence of OpenSees (refine dx and dt) on a probe set ------------------------------
    if not args.skip_convergence:
        conv_trains = [all_trains[0], all_trains[9]]
        conv_speeds = kmh_speeds()[::14 if not args.quick else 28] / 3.6
        grid = ([(1.0, 1e-3), (0.5, 5e-4), (0.25, 5e-4), (0.25, 2.5e-4), (0.125, 2.5e-4), (0.125, 1e-4)]
                if not args.quick else [(1.0, 1e-3), (0.5, 5e-4), (0.25, 2.5e-4)])
        print(f"## OpenSees convergence: HSLM-A1 and A10 at {', '.join(f'{v * 3.6:.0f}' for v in conv_speeds)} km/h "
              f"(reference: finest grid; ours-matched at dt = 1e-4 s)")
        res = {}
        for dx, dt in grid:
            deck = OpenSeesDeck(20.0, 34e9, s.A, s.Iy, m, dx, dt, workdir=wd)
            rows, w, st = ops_sweep(deck, conv_trains, conv_speeds)
            res[(dx, dt)] = ({(r[0], r[1]): r[2] for r in rows}, w, st)
        ref = res[grid[-1]][0]
        om, _ = ours(b_m, conv_trains, conv_speeds, dt=1e-4)
        for (dx, dt), (r, w, st) in res.items():
            rel = np.array([r[k] / ref[k] - 1 for k in ref])
            relo = np.array([r[k] / om[k] - 1 for k in ref])
            print(f"  dx {dx:5.3f} m, dt {dt:.1e} s: {w / len(r) * 1e3:7.1f} ms/run, {w / st * 1e6:5.1f} us/step; "
                  f"vs finest: max {np.abs(rel).max() * 100:6.2f} %, median {np.median(np.abs(rel)) * 100:5.2f} %; "
                  f"vs ours-matched: max {np.abs(relo).max() * 100:6.2f} %")
        print()

    dx = args.dx or 0.25
    dt = args.dt or 2.5e-4
    # --- the sweep, both codes, same run --------------------------------------------------------
    print(f"## sweep: {len(trains)} trains ({trains[0].name}...{trains[-1].name}) x {len(speeds)} speeds "
          f"({speeds[0] * 3.6:.0f}...{speeds[-1] * 3.6:.0f} km/h every {5 * every} km/h) = {len(trains) * len(speeds)} runs")
    print(f"  OpenSees settings: dx = {dx} m ({int(round(20 / dx))} elements), dt = {dt:g} s", flush=True)
    deck = OpenSeesDeck(20.0, 34e9, s.A, s.Iy, m, dx, dt, workdir=wd)
    rows, w_ops, st = ops_sweep(deck, trains, speeds)
    o = {(r[0], r[1]): r[2] for r in rows}
    en, w_en = ours(b_en, trains, speeds)
    mt, w_mt = ours(b_m, trains, speeds, dt=dt)
    nrun = len(rows)
    print(f"  OpenSees     : {w_ops:8.2f} s  ({w_ops / nrun * 1e3:7.1f} ms/run, {w_ops / st * 1e6:.1f} us/step, {st} steps)")
    print(f"  ours-EN      : {w_en:8.2f} s  ({w_en / nrun * 1e3:7.1f} ms/run)  -> OpenSees / ours = {w_ops / w_en:6.1f}x")
    print(f"  ours-matched : {w_mt:8.2f} s (dt {dt:g} s)  ({w_mt / nrun * 1e3:7.1f} ms/run)  -> OpenSees / ours = {w_ops / w_mt:6.1f}x")
    print("  agreement of the peak deck acceleration (a/b - 1):")
    compare(mt, o, "ours-matched vs OpenSees", per_speed=True)
    compare(en, o, "ours-EN      vs OpenSees")
    compare(en, mt, "ours-EN      vs ours-matched (effect of EN cut-off + constant damping)")


if __name__ == "__main__":
    main()
