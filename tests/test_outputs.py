"""Result files a reader can use without the code: units in every summary key, exact zeros, signed
deck peaks, mode labels, the netCDF layout, and plots that show what their legends promise."""
import math

import numpy as np
import pytest

from bridges import BridgeDefinition, Damping, Material, ModeSelection, Section, Track
from bridges.beam_model import build_beam_basis
from bridges.modal_basis import mode_labels
from test_beam_frequencies import timoshenko_ss
from test_train_bridge import SCENARIO

BOX = Section(shape="box", width=4.0, height=2.4, web_thickness=0.4, flange_thickness=0.4)
CONCRETE = Material(E=34e9, nu=0.2, rho=2500.0)


def test_mode_labels_follow_the_closed_form_families():
    """30 m simply supported box girder: the modes at the closed-form Timoshenko vertical (n = 1, 2)
    and lateral bending frequencies and the Saint-Venant torsion frequency (test_beam_frequencies'
    references; the FE modes lie within 0.2 % of them) carry those labels."""
    d = BridgeDefinition(spans=(30.0,), section=BOX, material=CONCRETE, modes=ModeSelection(count=10),
                         damping=Damping(kind="modal", ratio=0.0), tracks=(Track(rail_height=0.0),))
    b = build_beam_basis(d)
    labels = mode_labels(b)
    assert len(labels) == b.n_modes
    E, G, rho, L, A = CONCRETE.E, CONCRETE.G, CONCRETE.rho, 30.0, BOX.area
    ay, az = BOX.shear_areas
    bending = [timoshenko_ss(E, G, rho, A, BOX.inertia_y, az, L),
               timoshenko_ss(E, G, rho, A, BOX.inertia_y, az, L, n=2),
               timoshenko_ss(E, G, rho, A, BOX.inertia_z, ay, L)]
    ft = math.sqrt(G * BOX.torsion_constant / (rho * (BOX.inertia_y + BOX.inertia_z))) / (2 * L)
    names = ["vertical bending 1", "vertical bending 2", "lateral bending 1", "torsion 1"]
    for target, label in zip(bending + [ft], names):
        k = int(np.argmin(np.abs(b.frequencies - target)))
        assert abs(b.frequencies[k] / target - 1) < 2e-3 and labels[k] == label, (target, b.frequencies, labels)


def test_trainmbs_modes_prints_the_labels(tmp_path, capsys):
    from trainmbs.cli import main
    p = tmp_path / "b.toml"
    p.write_text("[bridge]\nspans = [12.0]\n[bridge.section]\nwidth = 4.0\nheight = 1.6\n[bridge.modes]\ncount = 4\n")
    assert main(["modes", str(p)]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.strip().startswith("mode")]
    assert len(lines) == 4 and lines[0].endswith("vertical bending 1")


# ---------------------------------------------------------------------------------- units in keys

#: keys of dimensionless numbers (ratios, counts, indices, criteria values against their limits)
DIMENSIONLESS = {"daf", "dQ_over_Q", "yq_max", "yq_2m_max", "dq_q_max", "ratio", "value", "limit", "nadal_limit",
                 "real_time_factor", "steps", "modes", "runs", "track", "direction", "events", "blocks",
                 "wheel_lift_count", "damping_ratios", "derailment_quotient", "wheel_unloading",
                 "lateral_force_factor", "flange_friction", "max_daf", "cancellation_span_ratios"}


def unitless_numbers(data, path=(), unit=None):
    """Paths of numbers that have neither a unit suffix (own key or an enclosing block's) nor a
    dimensionless key."""
    from bridges.base.units import key_unit
    bad = []
    if isinstance(data, dict):
        for k, v in data.items():
            bad += unitless_numbers(v, path + (str(k),), key_unit(str(k)) or unit)
    elif isinstance(data, (list, tuple)):
        for i, v in enumerate(data):
            bad += unitless_numbers(v, path + (i,), unit)
    elif isinstance(data, (int, float)) and not isinstance(data, bool):
        names = {p.split(".")[-1] for p in path if isinstance(p, str)}     # "span0.mid.uz.daf" → daf
        if unit is None and not names & DIMENSIONLESS:
            bad.append("/".join(map(str, path)))
    return bad


def no_spelling_variants(data):
    """Keys spelling km/h or kN some other way (the scheme: speed_kmh, forces in N)."""
    keys = []
    if isinstance(data, dict):
        for k, v in data.items():
            keys += [k] if ("km_h" in str(k) or "kN" in str(k) or str(k).endswith("_seconds")) else []
            keys += no_spelling_variants(v)
    elif isinstance(data, list):
        for v in data:
            keys += no_spelling_variants(v)
    return keys


def test_snap_zeros_uses_the_scale_of_each_unit():
    """ZERO_FLOOR = 1e-9 of the unit's scale: 1e-4 N (wheel load 1e5 N), 1e-2 N·m, ~1e-8 m/s², 1e-9
    for ratios; values above stay exactly as they are."""
    from bridges.base.units import snap_zeros
    out = snap_zeros({"H_N": 8.9e-8, "P0_N": 2e-3, "lateral_m_s2": 6.6e-13, "yq": 5.7e-13, "dq": 0.056,
                      "peak_Nm": {"span0.mid.Mx": 3e-3, "span0.mid.My": 2.3e6}, "lift_s": [[1e-3, 0.5]]})
    assert out == {"H_N": 0.0, "P0_N": 2e-3, "lateral_m_s2": 0.0, "yq": 0.0, "dq": 0.056,
                   "peak_Nm": {"span0.mid.Mx": 0.0, "span0.mid.My": 2.3e6}, "lift_s": [[1e-3, 0.5]]}


# the runner scenario of test_train_bridge, shortened to 0.4 s on a 12 m span, without recording
RUN = (SCENARIO.replace("spans = [20.0]", "spans = [12.0]").replace("tail = 0.1", "duration = 0.4")
       .replace("recording = true", "recording = false"))


@pytest.fixture(scope="module")
def train_run(tmp_path_factory):
    import json

    import xarray as xr

    from trainmbs.runner import run_trains
    out = tmp_path_factory.mktemp("run")
    (out / "s.toml").write_text(RUN)
    run_trains(out / "s.toml", out)
    ds = xr.open_dataset(out / "timeseries.nc", engine="h5netcdf")
    yield json.loads((out / "summary.json").read_text()), ds, out
    ds.close()


def test_train_run_summary_units_zeros_signs_and_labels(train_run):
    s, ds, _ = train_run
    assert unitless_numbers(s) == [] and no_spelling_variants(s) == []
    assert s["trains"][0]["speed_kmh"] == 250.0
    # forces in N: the wheel-load block is the dataset's Q (N) itself
    assert s["wheel_load_N"]["max"] == pytest.approx(float(ds["Q"].max()), rel=1e-12)
    axle = s["running_safety"]["axles"][0]
    assert axle["P0_N"] > 1e5 and axle["H_limit_N"] == pytest.approx(0.85 * (10e3 + axle["P0_N"] / 3), rel=1e-12)
    # straight ideal track, guidance model: lateral quantities vanish by symmetry and are written
    # as exact zeros (round-off left them at 1e-13 m/s², 1e-8 N before)
    rs = s["running_safety"]
    assert s["car_body_acceleration_max_m_s2"]["lateral"] == 0.0 and rs["carbody_lateral_m_s2"]["value"] == 0.0
    assert axle["H_max_N"] == 0.0 and rs["derailment_quotient_2m"]["value"] == 0.0
    assert all(w["yq_max"] == 0.0 for w in rs["wheels"])
    # signed peaks (conventions: displacements up-positive, sagging moments positive, reactions up)
    deck = s["deck"]
    uz = ds["deck_displacement"].sel(displacement_response="span0.mid.uz").values
    assert deck["peak_m"]["span0.mid.uz"] == pytest.approx(uz.min(), rel=1e-12) and uz.min() < 0 < -uz.min()
    assert deck["peak_displacement_m"] == deck["peak_m"]["span0.mid.uz"] < 0
    assert deck["peak_static_m"]["span0.mid.uz"] < 0 < deck["peak_Nm"]["span0.mid.My"]
    assert deck["peak_N"]["span0.start.Rz"] > 0 and deck["peak_static_N"]["span0.end.Rz"] > 0
    ratio = deck["peak_m"]["span0.mid.uz"] / deck["peak_static_m"]["span0.mid.uz"]
    assert deck["daf"]["span0.mid.uz"] == pytest.approx(ratio)
    assert s["mode_labels"][0] == "vertical bending 1" and len(s["mode_labels"]) == s["modes"]


def test_timeseries_units_split_responses_mode_coordinate_and_compression(train_run):
    import h5py
    s, ds, out = train_run
    for name, var in {**ds.data_vars, **{k: ds[k] for k in ("time", "frequency")}}.items():
        assert var.attrs.get("units"), name
    for kind, unit in (("displacement", "m"), ("moment", "N·m"), ("reaction", "N")):
        assert ds[f"deck_{kind}"].attrs["units"] == unit == ds[f"deck_{kind}_static"].attrs["units"]
        assert ds[f"deck_{kind}"].dims == ("time", f"{kind}_response")
    assert list(ds["reaction_response"].values) == ["span0.start.Rz", "span0.end.Rz"]
    assert "deck_response" not in ds
    q = ds["modal_coordinates"]
    assert q.dims == ("time", "mode") and list(q["mode"].values) == [1, 2, 3, 4]
    assert list(q["mode_label"].values) == s["mode_labels"]
    assert q["frequency"].values == pytest.approx(s["frequencies_hz"])
    with h5py.File(out / "timeseries.nc") as f:
        assert all(f[k].compression == "gzip" for k in ds.data_vars)


def test_moving_load_and_sweep_summaries_carry_units(tmp_path):
    from trainmbs.runner import run_moving_load, run_sweep_scenario
    p = tmp_path / "s.toml"
    p.write_text("[bridge]\nspans = [12.0]\n[bridge.modes]\ncount = 4\n"
                 '[moving_load]\ntrain = "HSLM-A1"\nspeed_kmh = 200.0\nsolver = "modal"\ntail = 0.2\n'
                 '[sweep]\ntrains = ["HSLM-A1", "HSLM-A2"]\nspeed_min_kmh = 200.0\ndesign_speed_kmh = 200.0\n'
                 'speed_step_kmh = 20.0\nworkers = 1\n[output]\nformat = "csv"\nplots = false\n')
    ml = run_moving_load(p, tmp_path / "ml")
    assert unitless_numbers(ml) == [] and no_spelling_variants(ml) == []
    assert ml["speed_kmh"] == pytest.approx(200.0) and ml["mode_labels"][0] == "vertical bending 1"
    assert ml["span0.mid.uz.peak_dynamic_m"] < 0 < ml["span0.mid.My.peak_dynamic_Nm"]
    assert ml["span0.mid.uz.peak_static_m"] < 0 < ml["span0.start.Rz.peak_static_N"]
    _, sw = run_sweep_scenario(p, tmp_path / "sw")
    echo = sw.pop("bridge_definition")            # the input, with the spec's units in its keys
    assert echo["spans_m"] == [12.0] and echo["superimposed_mass_kg_m"] >= 0
    assert unitless_numbers(sw) == [] and no_spelling_variants(sw) == []
    assert sw["design_speed_kmh"] == 200.0 and sw["worst_speed_kmh"] in (200.0, 220.0, 240.0)
    assert set(sw["worst_per_train"][0]) >= {"train", "speed_kmh", "peak_deck_acceleration_m_s2"}


# ---------------------------------------------------------------------------------- plots

def _legend_clear_of_axes(fig, ax):
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return not ax.get_legend().get_window_extent(r).overlaps(ax.get_window_extent(r))


def test_train_run_plot_has_the_deck_limit_and_a_legend_beside_the_curves(train_run):
    import matplotlib.pyplot as plt

    from trainmbs.metrics import response_frame
    from viz.plots import figure_run
    _, ds, out = train_run
    assert (out / "response.png").stat().st_size > 1000
    fig = figure_run(response_frame(ds), "run", limit=3.5, track_type="ballasted")
    ax_u, ax_a = fig.axes
    limits = [ln for ln in ax_a.get_lines() if "EN 1990" in ln.get_label()]
    assert len(limits) == 1 and set(limits[0].get_ydata()) == {3.5} and "3.5 m/s²" in limits[0].get_label()
    assert ax_a.get_ylim()[1] > 3.5                          # the limit is inside the view
    assert _legend_clear_of_axes(fig, ax_u) and _legend_clear_of_axes(fig, ax_a)
    plt.close(fig)


def test_envelope_marks_design_speed_and_its_1_2_multiple():
    import matplotlib.pyplot as plt
    import pandas as pd

    from viz.plots import figure_envelope
    v = np.arange(200.0, 365.0, 5.0)
    t = pd.DataFrame({"train": np.repeat(["A1", "A2"], len(v)), "speed_kmh": np.r_[v, v],
                      "peak_deck_acceleration_m_s2": np.r_[np.sin(v / 40) ** 2, np.cos(v / 50) ** 2]})
    fig = figure_envelope(t, 3.5, "check", design_speed_kmh=300.0)
    ax = fig.axes[0]
    vertical = {float(ln.get_xdata()[0]): ln.get_label() for ln in ax.get_lines()
                if len(set(ln.get_xdata())) == 1}
    assert set(vertical) == {300.0, 360.0}
    assert "design speed 300" in vertical[300.0] and "1.2 × design speed 360" in vertical[360.0]
    assert _legend_clear_of_axes(fig, ax)
    plt.close(fig)


def test_psd_plot_has_one_panel_per_component():
    import matplotlib.pyplot as plt

    from viz.plots import figure_psd
    om = np.logspace(-1, 1, 50)
    comps = ["vertical", "alignment", "cross_level", "gauge"]
    fig = figure_psd([(c, om, (k + 1) * om**-2, (k + 1) * om**-2.1) for k, c in enumerate(comps)], "psd")
    panels = [ax for ax in fig.axes if ax.get_visible() and ax.get_lines()]
    assert [ax.get_title() for ax in panels] == comps
    assert all(len(ax.get_lines()) == 2 and ax.get_xscale() == ax.get_yscale() == "log" for ax in panels)
    plt.close(fig)


def test_quake_map_draws_the_allowable_speed_and_marks_each_unsafe_cell():
    """The grid of test_earthquake_runs: PGA 1 safe at 0 and 36 km/h, PGA 20 unsafe at both (one
    derailed, one by wheel unloading): one finite allowable-speed point, which must be visible."""
    import matplotlib.pyplot as plt
    import pandas as pd

    from trainmbs.quake_map import allowable_speeds, governing_criterion
    from viz.plots import figure_quake_map
    rs_fail = {"derailment_quotient_2m": {"value": 0.5, "limit": 0.8, "pass": True},
               "wheel_unloading": {"value": 0.9, "limit": 0.6, "pass": False},
               "lateral_force_2m": {"value": 1.2, "limit": 1.0, "pass": False}, "passed": False}
    assert governing_criterion("completed", rs_fail) == "wheel_unloading"        # 1.5 × limit vs 1.2 ×
    assert governing_criterion("completed", {**rs_fail, "wheel_lift": {"events": 2, "pass": False}}) == "wheel_lift"
    assert governing_criterion("derailed", rs_fail) == "derailed"
    assert governing_criterion("completed", {"wheel_unloading": {"value": 0.1, "limit": 0.6, "pass": True}}) is None
    t = pd.DataFrame({"pga_m_s2": [1.0, 1.0, 20.0, 20.0], "speed_kmh": [0.0, 36.0, 0.0, 36.0],
                      "safe": [True, True, False, False], "governing": [None, None, "wheel_unloading", "derailed"]})
    fig = figure_quake_map(t, allowable_speeds(t), "map")
    ax = fig.axes[0]
    line = next(ln for ln in ax.get_lines() if ln.get_label() == "allowable speed")
    x = np.asarray(line.get_xdata(), float)
    assert np.isfinite(x).sum() == 1 and line.get_marker() not in (None, "None", "", " ") and line.get_markersize() > 0
    marks = {(round(a.xy[0]), round(a.xy[1])): a.get_text() for a in ax.texts}
    assert marks == {(0, 20): "ΔQ/Q", (36, 20): "derailed"}
    assert _legend_clear_of_axes(fig, ax)
    plt.close(fig)
