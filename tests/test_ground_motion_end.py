"""The ground comes to rest without a jolt at the end of a record (issue 11, part 1): processed
records (cosine taper + baseline with v(end) = 0) drive the ground with displacement, velocity and
acceleration consistent at every time, the bridge alone matches an independent modal solution
during and after the record, an idle train is not thrown at the record's end, and quake-map cells
see the whole record."""
import functools
import json
import math

import numpy as np
import pytest
from scipy import signal
from test_seismic_bridge import BRIDGE, exudyn_seismic

from bridges.beam_model import build_beam_basis
from bridges.ground_motion import GroundMotion, synthetic
from bridges.ground_drive import GroundDrive
from trainmbs.scenario import scenario_from_mapping

STRONG = dict(seed=2, t1=0.3, t2=1.5, c=1.0, components=(0.0, 1.0, 0.5))   # strong motion 0.3 … ~2 s


@functools.cache
def _full_record(dt: float) -> GroundMotion:
    return synthetic(3.0, dt, 2.0, **STRONG)


def cut_record(cut: float, dt: float = 1e-3) -> GroundMotion:
    """A 3 s, 2 m/s² synthetic lateral + vertical record cut at ``cut`` [s] (as recorded: not processed)."""
    return GroundMotion(dt, _full_record(dt).acc[:int(round(cut / dt)) + 1], "cut")


@pytest.mark.parametrize("cut", [0.4, 1.0, 1.7, 3.0])
def test_drive_has_no_step_at_either_end_and_is_self_consistent(cut):
    """Ground velocity and acceleration 1 ns before and after the record's start and end agree
    to 1e-6 of their peaks (continuous: the difference is ~ jerk × 2 ns; the old drive jumped by
    0.12 m/s at a 1.7 s cut);
    after the end the ground stands still at its final displacement; inside the record, central
    differences of d and v (ε = 1e-6 s, off the sample grid) equal v and a to 1e-6 of their peaks
    (the truncation error of the difference is ~ε²·jerk/6). The same holds for a delayed copy
    (wave passage) and a drive started later (trigger)."""
    base = GroundDrive(cut_record(cut), t_start=0.3)
    for drive in (base, base.delayed(0.01234)):
        t0, t1 = drive.t[0], drive.t[-1]
        grid = np.linspace(t0, t1, 2001)
        peak_v = np.max(np.abs([drive.velocity(t) for t in grid]))
        for edge in (t0, t1):
            assert np.max(np.abs(drive.velocity(edge + 1e-9) - drive.velocity(edge - 1e-9))) < 1e-6 * peak_v
        peak_a = np.max(np.abs([drive.acceleration(t) for t in grid]))
        for edge in (t0, t1):
            assert np.max(np.abs(drive.acceleration(edge + 1e-9) - drive.acceleration(edge - 1e-9))) < 1e-6 * peak_a
        for t in (t1 + 1e-6, t1 + 0.5, t1 + 100.0):
            d, v, a = drive.state(t)
            assert np.all(v == 0) and np.all(a == 0) and np.allclose(d, drive.state(t1)[0], rtol=0, atol=1e-15)
        assert np.all(np.array(drive.state(t0 - 1.0)) == 0)
        eps = 1e-6
        for t in np.random.default_rng(0).uniform(t0 + 0.01, t1 - 0.01, 50):
            dm, vm, _ = drive.state(t - eps)
            dp, vp, _ = drive.state(t + eps)
            _, v, a = drive.state(t)
            assert np.max(np.abs((dp - dm) / (2 * eps) - v)) < 1e-6 * peak_v
            assert np.max(np.abs((vp - vm) / (2 * eps) - a)) < 1e-6 * peak_a


def test_bridge_during_and_after_a_cut_record_matches_modal_superposition():
    """Bridge alone, record cut at 1.7 s in the strong motion, 1 s of free vibration after it:
    Exudyn FFRF with the frame on the drive vs the support-fixed modes under uniform base
    acceleration, q̈ + 2ζωq̇ + ω²q = −Γᵀa_g, each mode solved exactly for the piecewise-linear
    a_g the drive reports (scipy ``lsim``, matrix exponential). Midspan y and z relative
    displacement within 0.2 % of the peak, during and after the record: the trapezoidal rule at
    h = 0.5 ms gives 0.15 % (y) / 0.04 % (z), 4× that at 1 ms (h², integrator error only). The old
    drive's velocity step at the end gave 18 % (z) to 300 % (y) after the record."""
    h = 5e-4
    basis = build_beam_basis(BRIDGE)
    record = cut_record(1.7, h)
    drive = GroundDrive(record)                          # what the frame follows in exudyn_seismic
    t, q = exudyn_seismic(basis, record, drive.t[-1] + 1.0)
    forces = -np.array([drive.acceleration(x) for x in t]) @ basis.ffrf.participation
    q_ref = np.zeros_like(q)
    for i, (w, z) in enumerate(zip(basis.omega, basis.damping_ratios)):
        mode = signal.lti([[0.0, 1.0], [-w * w, -2.0 * z * w]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
        q_ref[:, i] = signal.lsim(mode, forces[:, i], t)[1]
    idx, wts, _ = basis.lines["deck.centre"].locate(np.array([12.5]))
    after = t > drive.t[-1]
    assert after.sum() > 1000
    for axis in (1, 2):
        phi = np.einsum("k,kn->n", wts[0], basis.shapes[axis::3][idx[0]])
        got, ref = q @ phi, q_ref @ phi
        peak = np.max(np.abs(ref))
        assert np.max(np.abs(got - ref)[~after]) < 2e-3 * peak
        assert np.max(np.abs(got - ref)[after]) < 2e-3 * peak


BASE = {
    "name": "quake end",
    "bridge": {"spans": [25.0], "section": {"width": 5.0, "height": 1.8}, "modes": {"count": 6}},
    "trains": [{"cars": ["ICE3-TRAILER"], "speed_kmh": 0.0, "start_position": 25.0}],
    "output": {"recording": False},
}


@pytest.mark.slow
def test_idle_train_is_not_unloaded_when_the_record_ends(tmp_path):
    """An idle ICE3 trailer on the 25 m span, a weak (1 m/s²) 1.2 s lateral + vertical synthetic
    quake from t = 0.1 s, 0.5 s after it: the largest wheel unloading ΔQ/Q after the record stays
    within its largest value during the shaking (the ground only comes to rest; the old drive's
    velocity step lifted a wheel, ΔQ/Q = 1.0 right after the end, 0.08 during)."""
    import xarray as xr
    from trainmbs.runner import run_trains
    d = json.loads(json.dumps(BASE))
    d["earthquake"] = {"kind": "synthetic", "pga": 1.0, "duration": 1.2, "t1": 0.2, "t2": 0.8, "c": 2.0, "seed": 1,
                       "components": [0.0, 1.0, 1.0], "start_time": 0.1}
    d["run"] = {"duration": 1.8}
    s = run_trains(scenario_from_mapping(d), tmp_path / "o")
    assert s["status"] == "completed"
    ds = xr.open_dataset(tmp_path / "o" / "timeseries.nc")
    Q, t = ds["Q"].values, ds["time"].values
    dq = np.max((Q[0] - Q) / Q[0], axis=1)
    end = 0.1 + 1.2
    during, after = dq[t <= end].max(), dq[t > end].max()
    assert (t > end).sum() > 400 and during > 0.02          # the quake does load the wheels
    assert after <= during


def test_quake_map_cells_see_the_whole_record_plus_the_tail(tmp_path, monkeypatch):
    """A 3 s record longer than the scenario's 2 s run: every cell (idle, and moving cells
    triggered when the head reaches midspan) lasts at least from t = 0 to the quake's start plus
    3 s plus ``run.tail``; the start is computed here from the train's head and speed (the old
    cells ran 2 s and cut the record)."""
    import trainmbs.runner
    from trainmbs.quake_map import _cell
    t = np.arange(301) * 0.01
    p = tmp_path / "gm.csv"
    np.savetxt(p, np.column_stack([t, 0 * t, np.sin(2 * math.pi * t), 0 * t]), delimiter=",",
               header="t,ax,ay,az", comments="")
    d = json.loads(json.dumps(BASE))
    d["trains"][0].update(speed_kmh=36.0, start_position=-2.0)
    d["earthquake"] = {"kind": "csv", "file": str(p)}
    d["run"] = {"duration": 2.0, "tail": 0.5}
    sc = scenario_from_mapping(d)
    seen = {}

    def fake_run(cell, out, **kw):
        seen[out.name] = cell.run.duration
        return {"status": "completed", "running_safety": {}}

    monkeypatch.setattr(trainmbs.runner, "run_trains", fake_run)
    head = float(sc.make_trains()[0].axle_positions().max())
    for speed, start in ((0.0, 0.0), (36.0, (12.5 - head) / 10.0), (72.0, (12.5 - head) / 20.0)):
        _cell((sc, None, 1.0, speed, tmp_path))
        assert seen[f"pga1_v{speed:g}"] >= start + 3.0 + 0.5 - 2e-3         # 1 ms trigger search grid


def test_automatic_run_duration_covers_a_late_quake():
    """With ``run.duration = 0`` a train run lasts until the train has left the bridge *and* the
    quake's record has ended, plus ``run.tail``: a 3 s record starting at 5 s ends at 8 s, long
    after the 25 m span's passage at 36 km/h (~4 s); the run lasts 8 s + tail (before: passage +
    tail, which cut the record at ~4.5 s)."""
    from trainmbs.runner import _auto_duration
    d = json.loads(json.dumps(BASE))
    d["trains"][0].update(speed_kmh=36.0, start_position=-2.0)
    d["earthquake"] = {"kind": "synthetic", "pga": 1.0, "duration": 3.0, "seed": 1, "start_time": 5.0}
    d["run"] = {"duration": 0.0, "tail": 0.5}
    sc = scenario_from_mapping(d)
    trains = sc.make_trains()
    drive = sc.earthquake.drive(trains, sc.solver.step)
    passage = _auto_duration(sc, trains)
    assert passage < 6.0
    assert _auto_duration(sc, trains, drive) == pytest.approx(drive.t_end + 0.5, abs=1e-9)
    assert drive.t_end == pytest.approx(8.0, abs=2e-3)
