"""The CLI and the Python runner on a small scenario: files written, values consistent, errors
reported with exit code 2 naming the field."""
import json

import pandas as pd
import pytest

from trainmbs.cli import main
from trainmbs.runner import run_moving_load

SMALL = """
name = "small"
[bridge]
spans = [12.0]
[bridge.section]
width = 4.0
height = 1.2
[bridge.modes]
count = 4
[moving_load]
train = "{train}"
speed_kmh = 200.0
solver = "{solver}"
tail = 0.2
[sweep]
trains = ["HSLM-A1", "HSLM-A2"]
speed_min_kmh = 200.0
speed_max_kmh = 240.0
speed_step_kmh = 20.0
workers = 1
[output]
format = "{fmt}"
points = [[6.0, 0.0], [3.0, 1.5]]
"""


def write(tmp_path, train="HSLM-A1", solver="modal", fmt="csv"):
    p = tmp_path / "s.toml"
    p.write_text(SMALL.format(train=train, solver=solver, fmt=fmt))
    return p


def test_run_writes_summary_table_and_plot(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(write(tmp_path)), "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    table = pd.read_csv(out / "results.csv")
    assert (out / "response.png").stat().st_size > 1000
    assert s["train"] == "HSLM-A1" and s["speed_kmh"] == pytest.approx(200.0)
    assert s["peak_deck_acceleration_m_s2"] > 0
    # the table holds the histories behind the summary's peaks
    assert abs(table["span0.mid.uz"]).max() == pytest.approx(-s["span0.mid.uz.peak_dynamic_m"], rel=1e-9)
    assert "span0.mid.uz" in s["variables"] and s["real_time_factor"] > 0
    # the requested deck point at midspan equals the midspan response up to the quasi-static
    # truncation of 4 modes (two vertical ones), which the mode-acceleration response avoids: ≈ 2 %
    assert abs(table["deck(6,0).uz"] - table["span0.mid.uz"]).max() < 0.05 * abs(table["span0.mid.uz"]).max()
    assert "deck(3,1.5).az" in table and "deck(3,1.5).az" in s["variables"]


@pytest.mark.slow
def test_python_runner_with_exudyn_solver_and_parquet(tmp_path):
    s = run_moving_load(write(tmp_path, solver="exudyn", fmt="parquet"), tmp_path / "o")
    t = pd.read_parquet(tmp_path / "o" / "results.parquet")
    assert s["solver"] == "exudyn" and len(t) > 100


def test_csv_train_relative_to_scenario(tmp_path):
    (tmp_path / "axles.csv").write_text("position_m,load_N\n0,200000\n3,200000\n")
    s = run_moving_load(write(tmp_path, train="axles.csv"), tmp_path / "o")
    # lever rule: rear axle over the bearing, front axle 3 m in: R = P + P·(1 − 3/12) = 350 kN;
    # axle positions are sampled every v·dt ≈ 5 cm, so the sampled peak may miss the support by up
    # to one step: P·ds/L/R ≈ 2e-3 at most
    assert s["span0.start.Rz.peak_static_N"] == pytest.approx(3.5e5, rel=2e-3)


def test_sweep_writes_envelope(tmp_path):
    out = tmp_path / "sw"
    assert main(["sweep", str(write(tmp_path)), "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    t = pd.read_csv(out / "sweep.csv")
    assert len(t) == 2 * 3 and s["runs"] == 6
    assert s["peak_deck_acceleration_m_s2"] == pytest.approx(t["peak_deck_acceleration_m_s2"].max())
    assert s["passed"] == (s["peak_deck_acceleration_m_s2"] <= 3.5)
    assert (out / "envelope.png").exists()


def test_bad_scenario_exits_2_naming_field(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[bridge]\nspans = [0.0]\n")
    assert main(["run", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "bridge.spans[0]" in err and "> 0 m" in err
    assert not (tmp_path / "o").exists()


# --- issue 11/12: options and input errors before any progress bar -----------------------------
@pytest.mark.parametrize("argv, option, message", [
    (["quake-map", "--pga", "0.5:1:0"], "--pga", "is not an increasing range"),      # was ZeroDivisionError
    (["quake-map", "--pga", "nan,1"], "--pga", "non-finite"),
    (["quake-map", "--pga", "40"], "--pga", "0 … 30 m/s²"),
    (["quake-map", "--speeds", "0:1e9:0.001"], "--speeds", "at most 1000"),
    (["quake-map", "--speeds", "0:300"], "--speeds", "not a list of numbers"),
    (["quake-map", "--workers", "-1"], "--workers", ">= 0"),
    (["irregularity", "--length", "2e7"], "--length", "<= 100000 m"),              # tried to allocate GiB
    (["irregularity", "--length", "nan"], "--length", "not finite"),
    (["irregularity", "--length", "-5"], "--length", "> 0 m"),
    (["sweep", "--workers", "1e300"], "--workers", "not a whole number"),
])
def test_bad_options_exit_2_naming_the_option(argv, option, message, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(argv + ["--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and f"argument {option}" in err and message in err
    assert not (tmp_path / "o").exists()


def test_existing_file_as_out_exits_2(tmp_path, capsys):
    (tmp_path / "o").write_text("x")
    with pytest.raises(SystemExit) as exc:
        main(["run", "--out", str(tmp_path / "o")])
    assert exc.value.code == 2 and "is an existing file" in capsys.readouterr().err


def test_sweep_input_error_prints_before_any_progress_bar(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[sweep]\nspeed_step_kmh = 0.0\n")
    assert main(["sweep", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: sweep.speed_step_kmh") and "sweep:" not in err
