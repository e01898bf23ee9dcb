"""Trains on bridges shaken by earthquakes (issue 6 §2–3, partial): scenario section, trigger,
moving approach track, clean derailment verdict."""
import json
import math

import numpy as np
import pytest

from bridges import DefinitionError
from trainmbs.scenario import scenario_from_mapping

BASE = {
    "name": "quake",
    "bridge": {"spans": [25.0], "section": {"width": 5.0, "height": 1.8}, "modes": {"count": 6}},
    "trains": [{"cars": ["ICE3-TRAILER"], "speed_kmh": 36.0, "start_position": 10.0}],
    "run": {"duration": 2.0},
    "output": {"recording": False},
}


def scenario(**eq):
    d = json.loads(json.dumps(BASE))
    d["earthquake"] = eq
    return scenario_from_mapping(d)


@pytest.mark.slow
def test_synthetic_quake_run_reports_the_motion_and_the_train_rides_it(tmp_path):
    from trainmbs.runner import run_trains
    s = run_trains(scenario(kind="synthetic", pga=2.0, duration=3.0, t1=0.3, t2=1.5, c=1.0, seed=2,
                            components=[0.0, 1.0, 0.5]), tmp_path / "o")
    assert s["status"] == "completed" and s["earthquake"]["kind"] == "synthetic"
    assert max(s["earthquake"]["pga_m_s2"][:2]) == pytest.approx(2.0, rel=1e-3)     # exact scaling
    # the quake loads the wheels: the loads vary, the safety verdicts are evaluated
    assert s["wheel_load_N"]["max"] > 1.02 * s["wheel_load_N"]["static_max"]
    assert "passed" in s["running_safety"]


def test_trigger_position_sets_the_start_time():
    sc = scenario(kind="synthetic", pga=1.0, trigger_position=20.0)
    trains = sc.make_trains()
    head = trains[0].axle_positions().max()
    t0 = sc.earthquake.start(trains)
    assert t0 == pytest.approx((20.0 - head) / 10.0, abs=2e-3)          # 36 km/h = 10 m/s


def test_strong_vertical_shaking_ends_the_run_with_a_derailment_verdict(tmp_path):
    """A 2 Hz vertical ground motion of 25 m/s² (2.5 g, i.e. the ground drops faster than gravity
    for a third of each cycle) throws the car off the rails: the run ends cleanly with the verdict,
    the wheel and the time — and the files are written."""
    from trainmbs.runner import run_trains
    t = np.arange(3001) * 1e-3
    az = 25.0 * np.minimum(t / 0.3, 1.0) * np.sin(2 * math.pi * 2.0 * t)
    p = tmp_path / "gm.csv"
    np.savetxt(p, np.column_stack([t, 0 * t, 0 * t, az]), delimiter=",", header="t,ax,ay,az", comments="")
    sc = scenario(kind="csv", file=str(p))
    s = run_trains(sc, tmp_path / "o")
    assert s["status"] == "derailed"
    assert s["derailment"]["lift_m"] > 0.028 and 0.0 < s["derailment"]["time_s"] < 2.0
    assert s["wheel_lift_count"] > 0
    assert (tmp_path / "o" / "timeseries.nc").exists()


@pytest.mark.parametrize("eq, field", [
    ({"kind": "at2"}, "earthquake.x"),
    ({"kind": "synthetic"}, "earthquake.pga"),
    ({"kind": "csv"}, "earthquake.file"),
    ({"kind": "fema"}, "earthquake.record"),
    ({"kind": "synthetic", "pga": 1.0, "t1": 5.0, "t2": 2.0}, "earthquake.t2"),
    ({"kind": "quake"}, "earthquake.kind"),
])
def test_earthquake_section_errors(eq, field):
    with pytest.raises(DefinitionError) as exc:
        scenario(**eq)
    assert exc.value.field == field


@pytest.mark.slow
def test_quake_map_grid_allowable_speeds_and_idle_train(tmp_path):
    """2 PGAs × 2 speeds (idle and 36 km/h), one car on a 25 m span, 2 s synthetic lateral +
    vertical quake: a weak quake is safe at both speeds, a violent one (20 m/s², the ground drops
    faster than gravity) is not; the allowable speed follows and the idle column is reported."""
    from trainmbs.cli import main
    d = json.loads(json.dumps(BASE))
    d["earthquake"] = {"kind": "synthetic", "pga": 1.0, "duration": 2.0, "t1": 0.2, "t2": 1.2, "c": 1.0,
                       "seed": 1, "components": [0.0, 1.0, 1.0], "start_time": 0.1}
    d["run"] = {"duration": 2.0}
    import tomllib  # noqa: F401  (the scenario is written as TOML below)
    lines = ['name = "quake map"', "[bridge]", "spans = [25.0]", "[bridge.section]", "width = 5.0", "height = 1.8",
             "[bridge.modes]", "count = 6", "[[trains]]", 'cars = ["ICE3-TRAILER"]', "speed_kmh = 36.0",
             "start_position = -2.0", "[earthquake]", 'kind = "synthetic"', "pga = 1.0", "duration = 2.0",
             "t1 = 0.2", "t2 = 1.2", "c = 1.0", "seed = 1", "components = [0.0, 1.0, 1.0]", "start_time = 0.1",
             "[run]", "duration = 2.0"]
    p = tmp_path / "q.toml"
    p.write_text("\n".join(lines) + "\n")
    out = tmp_path / "map"
    # exit 4: the map completed but has unsafe points (PGA 20 m/s²), the documented code since issue 12
    assert main(["quake-map", str(p), "--out", str(out), "--pga", "1,20", "--speeds", "0,36", "--workers", "1"]) == 4
    import pandas as pd
    t = pd.read_csv(out / "quake_map.csv")
    assert len(t) == 4
    assert t[t.pga_m_s2 == 1.0]["safe"].all()
    assert not t[t.pga_m_s2 == 20.0]["safe"].any()
    assert t[t.pga_m_s2 == 20.0]["governing"].notna().all() and t[t.pga_m_s2 == 1.0]["governing"].isna().all()
    s = json.loads((out / "summary.json").read_text())
    assert s["per_pga"] == [{"pga_m_s2": 1.0, "allowable_speed_kmh": 36.0, "idle_train_safe": True},
                            {"pga_m_s2": 20.0, "allowable_speed_kmh": None, "idle_train_safe": False}]
    assert (out / "quake_map.png").stat().st_size > 1000


def test_record_shorter_than_the_window_is_a_clear_error(tmp_path):
    t = np.arange(201) * 0.01
    p = tmp_path / "gm.csv"
    np.savetxt(p, np.column_stack([t, 0 * t, np.sin(t), 0 * t]), delimiter=",", header="t,ax,ay,az", comments="")
    sc = scenario(kind="csv", file=str(p), window=[1.0, 5.0])
    with pytest.raises(DefinitionError) as exc:
        sc.earthquake.motion(1e-3)
    assert exc.value.field == "earthquake.window" and "lasts 2 s" in str(exc.value)


def test_wave_passage_needs_a_craig_bampton_bridge():
    with pytest.raises(DefinitionError) as exc:
        scenario(kind="synthetic", pga=1.0, wave_speed=500.0)
    assert exc.value.field == "earthquake.wave_speed"


@pytest.mark.slow
def test_craig_bampton_bridge_train_run_matches_support_fixed_basis(tmp_path):
    """The same car crossing the span on the support-fixed basis and on a Craig–Bampton basis
    (supports held through the constraint coordinates): same midspan deflection within 1 %; and a
    wave-passage quake on the CB bridge runs (each bearing line its own delayed record)."""
    from trainmbs.runner import run_trains
    import xarray as xr
    d = json.loads(json.dumps(BASE))
    d["run"] = {"duration": 3.0}
    d["trains"][0].update(start_position=-1.0, speed_kmh=72.0)
    fixed = run_trains(scenario_from_mapping(d), tmp_path / "fixed")
    d["bridge"]["modes"] = {"count": 6, "method": "craig_bampton"}
    cb = run_trains(scenario_from_mapping(d), tmp_path / "cb")
    a, b = fixed["deck"]["peak_m"]["span0.mid.uz"], cb["deck"]["peak_m"]["span0.mid.uz"]
    assert b == pytest.approx(a, rel=0.01)
    d["earthquake"] = {"kind": "synthetic", "pga": 1.0, "duration": 2.0, "t1": 0.2, "t2": 1.0, "c": 1.0,
                       "wave_speed": 300.0, "components": [0.0, 1.0, 0.5]}
    q = run_trains(scenario_from_mapping(d), tmp_path / "wave")
    assert q["status"] == "completed"


@pytest.mark.slow
def test_own_record_per_support(tmp_path):
    """Each bearing line of a CB span driven by its own record (here: still ground under one end,
    a lateral sine under the other): the run completes, and a wrong number of records is a clear
    error naming the field and the count."""
    from trainmbs.runner import run_trains
    t = np.arange(2001) * 1e-3
    files = []
    for k, a in enumerate((0.0, 1.0)):
        p = tmp_path / f"s{k}.csv"
        np.savetxt(p, np.column_stack([t, 0 * t, a * np.sin(2 * math.pi * 2 * t), 0 * t]), delimiter=",",
                   header="t,ax,ay,az", comments="")
        files.append(str(p))
    d = json.loads(json.dumps(BASE))
    d["bridge"]["modes"] = {"count": 6, "method": "craig_bampton"}
    d["earthquake"] = {"kind": "csv", "file": files[0], "support_files": files}
    s = run_trains(scenario_from_mapping(d), tmp_path / "o")
    assert s["status"] == "completed"
    d["earthquake"]["support_files"] = files[:1]
    with pytest.raises(DefinitionError) as exc:
        run_trains(scenario_from_mapping(d), tmp_path / "o2")
    assert exc.value.field == "earthquake.support_files" and "one per bearing line: 2" in str(exc.value)


def _lateral_quake(tmp_path, amplitude: float, frequency: float = 1.5) -> dict:
    """The 36 km/h ICE3 trailer on the 25 m span, full per-wheel wheel–rail contact
    (``lateral = "profile"``), under a lateral ground sine of ``amplitude`` [m/s²] ramped in over 0.5 s."""
    from trainmbs.runner import run_trains
    t = np.arange(3001) * 1e-3
    ay = amplitude * np.minimum(t / 0.5, 1.0) * np.sin(2 * math.pi * frequency * t)
    p = tmp_path / f"gm{amplitude:g}.csv"
    np.savetxt(p, np.column_stack([t, 0 * t, ay, 0 * t]), delimiter=",", header="t,ax,ay,az", comments="")
    d = json.loads(json.dumps(BASE))
    d["earthquake"] = {"kind": "csv", "file": str(p)}
    d["run"]["lateral"] = "profile"
    return run_trains(scenario_from_mapping(d), tmp_path / f"o{amplitude:g}")


def _finite_safety(s: dict, h_limit: float = 1e6) -> None:
    """Finite safety results and axle forces H below ``h_limit`` [N] (a blown-up state gives orders
    of magnitude more)."""
    rs = s["running_safety"]
    assert all(np.isfinite(a["H_max_N"]) and a["H_max_N"] < h_limit for a in rs["axles"])
    assert np.isfinite(rs["derailment_quotient_2m"]["value"])


@pytest.mark.slow
def test_lateral_quake_safety_comes_from_the_wheels_own_contact_forces(tmp_path):
    """0.3 g lateral at 1.5 Hz: the car rides it; the safety quantities are those of the full
    contact — the wheels move relative to the rails into flange contact (the guidance model would
    keep them at zero), Y and Q per wheel give a Y/Q and an axle force H well above the ride on
    smooth track, all finite."""
    s = _lateral_quake(tmp_path, 3.0)
    assert s["status"] == "completed"
    lat = s["wheel_rail_lateral_displacement"]
    assert lat["max_m"] > lat["flange_clearance_m"] and lat["flange_contact"]
    _finite_safety(s)
    rs = s["running_safety"]
    assert rs["derailment_quotient_2m"]["value"] > 0.1
    assert max(a["H_max_N"] for a in rs["axles"]) > 10e3


@pytest.mark.slow
def test_strong_lateral_quake_derails_the_car_with_a_clean_verdict(tmp_path):
    """1 g lateral at 1.5 Hz throws the car off the rails: a flange climbs over the rail crown and the
    run ends with the verdict "derailed", the wheel and the time; the safety results up to then are
    finite and fail (flange climb or wheel lift), the files are written. (0.6 g gives flange climbs
    and wheel lifts that the car survives.)"""
    s = _lateral_quake(tmp_path, 10.0)
    assert s["status"] == "derailed" and 0.5 < s["derailment"]["time_s"] < 2.0
    # the wheel is off the rail: its flange tip past the rail crown sideways (45 mm), or the wheel
    # lifted above the flange height (28 mm) — which of the two a violent event reaches first
    # depends on the details of the last steps
    d = s["derailment"]
    assert abs(d["lateral_m"]) > 0.04 or d["lift_m"] > 0.028
    # flange impacts of the thrown wheelsets reach ~1 MN: a 1.8 t wheelset hitting the flank
    # (contact stiffness ~1e10 N/m) at 0.25 m/s sideways peaks at v·√(k·m) ≈ 1 MN
    _finite_safety(s, h_limit=5e6)
    rs = s["running_safety"]
    assert not rs["passed"] and (rs["flange_climb"]["events"] + rs["wheel_lift"]["events"]) > 0
    assert (tmp_path / "o10" / "timeseries.nc").exists()
