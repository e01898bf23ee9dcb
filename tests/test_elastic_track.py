"""Trains on the track layer (trainmbs.elastic_track): the coupled Exudyn model against Zimmermann's
beam on elastic supports (a car standing on the rails), the stiff-layer limit against the rigidly
attached rails, and the [track] scenario section's input checks."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from bridges import BridgeDefinition, Damping, ModeSelection, Section
from bridges.base.errors import DefinitionError
from bridges.beam_model import build_beam_basis
from bridges.track_layer import SpringSet, load_track_layer
from trainmbs.assembly import build_model, static_equilibrium
from trainmbs.consist import SpeedProfile, Train
from trainmbs.elastic_track import LayerRun
from trainmbs.scenario import scenario_from_mapping
from trainmbs.simulation import simulate
from trainmbs.solver_settings import SolverSettings
from trainmbs.track_settings import TrackSettings, layer_mass_per_length
from trainmbs.vehicle_kinds import GRAVITY
from trainmbs.vehicle_types import load_vehicle


def _zimmermann(p):
    """Zimmermann's continuous beam for the layer's discrete supports: k = k_seat/a [N/m²] with the pad
    and the ballast of a rail seat in series, β [1/m], and the influence line η(x) [m/N]."""
    a, EI = p.sleeper_spacing, p.rail.E * p.rail.Iy
    k = 1.0 / (1.0 / p.pad.k_vertical + 1.0 / p.ballast.k_vertical) / a
    beta = (k / (4 * EI)) ** 0.25

    def eta(x):
        s = np.abs(x)
        return beta / (2 * k) * np.exp(-beta * s) * (np.cos(beta * s) + np.sin(beta * s))
    return k, beta, eta


@pytest.mark.parametrize("method", ["condensed", "coupled"])
def test_a_standing_car_deflects_the_rails_as_zimmermanns_beam(method):
    """An ICE3 trailer standing on the ballasted layer (no bridge): its wheel loads carry its weight
    (1e-6, static equilibrium), and the rail deflection under every wheel — from the layer's coordinates
    (the condensed solution's, and the coupled Exudyn body's) at the contact points — equals the superposition Σ_j Q_j η(x_i − x_j) of Zimmermann's
    influence line over the wheels on that rail plus the layer's self-weight sag, within 3 % (the continuous model of the 0.55 m
    supports differs from the discrete one by ~0.1 % under a sleeper and ~2 % mid-bay, where the
    wheels stand at arbitrary positions; test_track_layer checks the FE rail against it at 2 %).
    A wrong sign, weight or rail column is off by the whole deflection."""
    p = load_track_layer("ballasted_UIC60", elements_per_bay=1)
    car = load_vehicle("ICE3-TRAILER")
    train = Train("t", (car,), 0, 1, 0.0, SpeedProfile(speed=0.0))
    model = build_model([train], None, layer=LayerRun(p, 0.1, method=method))
    static_equilibrium(model)
    el = model.element
    el.evaluate()
    Q = -el.force[:, 2]
    assert Q.sum() == pytest.approx(car.total_mass * GRAVITY, rel=1e-6)
    layer = model.support.layers[0]
    qr = model.support.layer_coordinates(0)
    s = model.rail_contacts.positions(0.0)
    rails = np.array([c.rail for c in model.contacts])
    k, _, eta = _zimmermann(p)
    # the layer's own weight: the rail's ρA g through pad and ballast in series (k per metre), each
    # sleeper's half weight on the ballast spring of its rail seat alone
    sag = p.rail.mass_per_length * GRAVITY / k + p.sleeper.mass * GRAVITY / 2 / p.ballast.k_vertical
    for i in range(len(s)):
        idx, W = layer.layer.rail_point(int(rails[i]), float(s[i]))
        w = W[1] @ qr[idx]
        same = rails == rails[i]
        ref = -np.sum(Q[same] * eta(s[i] - s[same])) - sag
        assert w == pytest.approx(ref, rel=0.03), (i, w, ref)
        assert w < -0.3e-3                                    # the rail does deflect (≈ 0.9 mm)


def _span(superimposed: float):
    return build_beam_basis(BridgeDefinition(spans=(20.0,), section=Section(shape="box", width=5.0, height=1.5),
                                             superimposed_mass=superimposed, modes=ModeSelection(count=4),
                                             damping=Damping(kind="modal", ratio=0.01)))


def _mid_shape(basis) -> np.ndarray:
    """Vertical mode values at the deck's rail-line point nearest midspan (x = 10 m)."""
    pts = np.asarray(basis.points).reshape(-1, 3)
    shapes = np.asarray(basis.shapes).reshape(-1, 3, basis.n_modes)
    idx = basis.rail_line(0, 0).point_indices()
    return shapes[idx[np.argmin(np.abs(pts[idx, 0] - 10.0))], 2]


def _stiff(p, spacing: float, factor: float):
    """``p`` on supports every ``spacing`` [m], pads and ballast ``factor`` × stiffer per metre of track,
    the same damping and sleeper mass per metre."""
    r = spacing / p.sleeper_spacing

    def springs(ss):
        return dataclasses.replace(ss, **{k: getattr(ss, k) * r * (factor if k.startswith("k") else 1.0)
                                          for k in ("k_vertical", "k_lateral", "k_roll", "c_vertical", "c_lateral",
                                                    "c_roll")})
    return dataclasses.replace(p, sleeper_spacing=spacing, pad=springs(p.pad), ballast=springs(p.ballast),
                               sleeper=dataclasses.replace(p.sleeper, mass=p.sleeper.mass * r,
                                                           roll_inertia=p.sleeper.roll_inertia * r))


@pytest.mark.slow
def test_a_stiff_layer_converges_to_the_rigidly_attached_rails():
    """An ICE3 trailer at 72 km/h over a 20 m span, the deck carrying the same mass in both runs (the
    layer's rails and sleepers taken off its superimposed mass): on supports every 0.2 m with pads and
    ballast 100× stiffer per metre than the library's, the deck's midspan deflection equals that of the
    rigidly attached rails within 1 % of its peak (measured 0.75 %), and the wheel loads within 1 % of their
    peak while no wheel is within 3 m after a deck end (measured 0.55 %). There the rigid rails kink with
    the deck's end rotation, which a rail on supports rounds off: 3.3 % just after the far end, decaying in
    the unsprung masses. (At the library's 0.55 m the supports' stiffness, periodic along a bay, still
    excites the wheels at v/a by several %; stiffening the rails instead makes them carry part of the
    deck's load to the ground, 6 % of the static deflection at 30× EI.) The library layer differs by more
    than 1 %, so the test tells them apart."""
    p0 = load_track_layer("ballasted_UIC60", elements_per_bay=1)
    stiff = _stiff(p0, 0.2, 100.0)
    v = 20.0
    car = load_vehicle("ICE3-TRAILER")

    def run(layer):
        train = Train("t", (car,), 0, 1, -1.0, SpeedProfile(speed=v))
        T = (22.0 + train.length) / v
        basis = _span(3000.0 - (layer_mass_per_length(layer) if layer is not None else 0.0))
        model = build_model([train], basis, layer=LayerRun(layer, T) if layer is not None else None)
        static_equilibrium(model)
        raw = simulate(model, T, SolverSettings())
        assert raw.status == "completed"
        u = raw.q @ _mid_shape(basis)
        # from the state at t = 0: with the layer the deck also carries the rails' and sleepers' weight,
        # which the rigid model leaves in the dead-load state its modes are measured from
        return raw, u - u[0]

    (rigid, ur), (layer, ul), (soft, us) = run(None), run(stiff), run(p0)
    n = min(len(rigid.t), len(layer.t), len(soft.t))
    assert np.max(np.abs(ul[:n] - ur[:n])) < 0.01 * np.max(np.abs(ur)), np.max(np.abs(ul[:n] - ur[:n])) / np.max(np.abs(ur))
    near = np.zeros(n, bool)
    for x_end in (0.0, 20.0):
        near |= np.any((rigid.s[:n] > x_end - 0.5) & (rigid.s[:n] < x_end + 3.0), axis=1)
    Qr, Ql, Qs = rigid.Q[:n][~near], layer.Q[:n][~near], soft.Q[:n][~near]
    scale = np.max(np.abs(Qr))
    assert np.max(np.abs(Ql - Qr)) < 0.01 * scale, np.max(np.abs(Ql - Qr)) / scale
    assert np.max(np.abs(Qs - Qr)) > 0.01 * scale                  # the library layer is told apart


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ballasted_UIC60", "slab_UIC60"])
def test_the_condensed_layer_equals_the_coupled_body(name):
    """The same run — an ICE3 trailer at 180 km/h over a 20 m span on the library layer — with the layer
    condensed onto the wheels and the deck each step (trainmbs.condensed_track: the layer integrated by
    its own generalized-α, Green's function between the rail points, one factorization) and as one
    Exudyn body with them (trainmbs.elastic_track: Exudyn's integration of the whole system): wheel
    loads within 0.1 % of their peak (measured 0.025 %: the rail points' own 1 kg and the Newton
    tolerance differ), the deck's modal coordinates within 0.1 % (measured 2.5e-5), and the layer's rail
    displacement histories within 0.5 %. Ballasted and slab track (pads on the deck; measured 0.018 %)."""
    p = load_track_layer(name, elements_per_bay=1)
    car = load_vehicle("ICE3-TRAILER")
    v = 50.0
    out = {}
    for method in ("condensed", "coupled"):
        train = Train("t", (car,), 0, 1, -1.0, SpeedProfile(speed=v))
        T = (22.0 + train.length) / v
        basis = _span(3000.0 - layer_mass_per_length(p))
        model = build_model([train], basis, layer=LayerRun(p, T, method=method))
        static_equilibrium(model)
        raw = simulate(model, T, SolverSettings())
        assert raw.status == "completed"
        out[method] = raw
    a, b = out["condensed"], out["coupled"]
    n = min(len(a.t), len(b.t))
    scale = np.max(np.abs(b.Q))
    assert np.max(np.abs(a.Q[:n] - b.Q[:n])) < 1e-3 * scale, np.max(np.abs(a.Q[:n] - b.Q[:n])) / scale
    assert np.max(np.abs(a.q[:n] - b.q[:n])) < 1e-3 * np.max(np.abs(b.q)), np.max(np.abs(a.q[:n] - b.q[:n]))
    ua, ub = a.outputs["rail_displacement"].values[:n], b.outputs["rail_displacement"].values[:n]
    assert np.nanmax(np.abs(ua - ub)) < 5e-3 * np.nanmax(np.abs(ub)), np.nanmax(np.abs(ua - ub)) / np.nanmax(np.abs(ub))
    assert ("ballast_force" in a.outputs) == (name != "slab_UIC60")


def test_track_section_checks_its_input(tmp_path):
    """[track]: an unknown layer names track.layer and the library's names; a fractional element
    count names track.elements_per_bay; a deck without room for the layer's mass names
    bridge.superimposed_mass with the needed figure; a missing library names track.library."""
    with pytest.raises(DefinitionError, match=r"track\.layer.*ballasted_UIC60"):
        TrackSettings(layer="nope").params()
    with pytest.raises(DefinitionError, match=r"track\.elements_per_bay"):
        scenario_from_mapping({"track": {"layer": "ballasted_UIC60", "elements_per_bay": 1.5}})
    with pytest.raises(DefinitionError, match=r"track\.margin"):
        scenario_from_mapping({"track": {"layer": "ballasted_UIC60", "margin": 1.0}})
    with pytest.raises(DefinitionError, match=r"track\.library"):
        TrackSettings(layer="ballasted_UIC60", library=str(tmp_path / "none.toml")).params()
    # a library that is no UTF-8 text, or no TOML, names track.library too (not the file's path as a field)
    (tmp_path / "bin.toml").write_bytes(b"\x00\xff\x10binary")
    (tmp_path / "bad.toml").write_text("[layer.x\n")
    for name in ("bin.toml", "bad.toml"):
        with pytest.raises(DefinitionError) as err:
            TrackSettings(layer="x", library=name).params(tmp_path)
        assert err.value.field == "track.library", err.value.field
    ts = TrackSettings(layer="ballasted_UIC60")
    p = ts.params()
    need = layer_mass_per_length(p)
    assert need == pytest.approx(2 * 60.21 + 340.0 / 0.55, rel=1e-3)       # rails 60.21 kg/m, sleepers 340 kg / 0.55 m
    with pytest.raises(DefinitionError, match=r"bridge\.superimposed_mass.*>= 739"):
        ts.bridge(BridgeDefinition(spans=(20.0,), superimposed_mass=500.0), p, 1)
    b = ts.bridge(BridgeDefinition(spans=(20.0,), superimposed_mass=4000.0), p, 1)
    assert b.superimposed_mass == pytest.approx(4000.0 - need)
    assert TrackSettings(layer="ballasted_UIC60", deduct_mass=False).bridge(b, p, 1) is b
    assert isinstance(p.pad, SpringSet)


@pytest.mark.slow
def test_the_default_viaduct_on_the_track_layer_from_the_cli(tmp_path):
    """`trainmbs run` of the default viaduct with one ICE3 motor car at 300 km/h on ideal track, with
    rigid rails and with `[track] layer = "ballasted_UIC60"`: the wheel-unloading peak ΔQ/Q, which on
    rigid rails comes from the rail kinks at the pier joints (0.49 for two cars), drops to less than half
    on the flexible rails; the layer's histories are in timeseries.nc with their units and their peaks in
    summary.json; the recording draws the deformed rails and sleepers every frame."""
    import json
    import xarray as xr
    from trainmbs.cli import main
    from trainmbs.scenario import default_scenario_path
    base = default_scenario_path().read_text().replace('consist = "ICE3-8"', 'cars = ["ICE3-MOTOR"]')
    base = base.replace("plots = true", "plots = false")
    out = {}
    for name, extra in (("rigid", ""), ("layer", '\n[track]\nlayer = "ballasted_UIC60"\nelements_per_bay = 1\n')):
        f = tmp_path / f"{name}.toml"
        f.write_text((base if extra else base.replace("plots = false", "plots = false\nrecording = false")) + extra)
        assert main(["run", str(f), "--out", str(tmp_path / name)]) == 0
        out[name] = json.loads((tmp_path / name / "summary.json").read_text())
    dq = {k: v["wheel_unloading_max"]["dQ_over_Q"] for k, v in out.items()}
    assert dq["layer"] < 0.5 * dq["rigid"], dq
    ds = xr.open_dataset(tmp_path / "layer" / "timeseries.nc")
    for name, unit in (("rail_displacement", "m"), ("rail_acceleration", "m/s²"), ("sleeper_acceleration", "m/s²"),
                       ("pad_force", "N"), ("ballast_force", "N")):
        assert ds[name].attrs["units"] == unit
        assert np.nanmax(np.abs(ds[name].values)) > 0
        assert name in out["layer"]["outputs"]
    assert len(ds["track_point"]) == 7                         # 3 midspans and the 4 support lines
    # the recording draws the deformed rails and sleepers of the layer every frame
    from rerun.chunk import RrdReader
    rows = {}
    for c in RrdReader(tmp_path / "layer" / "recording.rrd").stream():
        if not c.is_static:
            rows[c.entity_path] = rows.get(c.entity_path, 0) + c.num_rows
    assert rows["/world/track/layer0/rails_deformed_x100"] == rows["/world/train0/car0/body"] > 50
    assert rows["/world/track/layer0/sleepers_deformed_x100"] == rows["/world/train0/car0/body"]


@pytest.mark.slow
def test_the_segment_ends_do_not_matter_and_the_profile_contact_runs_on_the_layer():
    """Length rule: an ICE3 trailer at 180 km/h over a 20 m span on the library layer with the segment
    ending 15 m (the default: 5 m of the covered range + margin 10 m) and 45 m beyond the wheels: wheel
    loads and deck midspan equal within 1e-3 of their peaks (the rail's deflection decays as e^(−βx),
    β ≈ 1.1 /m: e^(−16) at 15 m; measured 1e-5); ends 1 m beyond the wheels (margin −4 m, set directly:
    below the allowed 3 m) change the wheel loads by more, so the test sees the ends. The full
    S1002/60E1 profile contact on the same layer runs through and its mean wheel load is the car's
    weight share within 1 %."""
    p = load_track_layer("ballasted_UIC60", elements_per_bay=1)
    car = load_vehicle("ICE3-TRAILER")
    v = 50.0

    def run(margin, lateral="guidance"):
        train = Train("t", (car,), 0, 1, -1.0, SpeedProfile(speed=v))
        T = (22.0 + train.length) / v
        basis = _span(3000.0 - layer_mass_per_length(p))
        model = build_model([train], basis, layer=LayerRun(p, T, margin=margin), lateral=lateral)
        static_equilibrium(model)
        raw = simulate(model, T, SolverSettings())
        assert raw.status == "completed"
        return raw, raw.q @ _mid_shape(basis)

    (r10, u10), (r40, u40), (r05, u05) = run(10.0), run(40.0), run(-4.0)
    n = min(len(r10.t), len(r40.t), len(r05.t))
    scale = np.max(np.abs(r40.Q))
    assert np.max(np.abs(r10.Q[:n] - r40.Q[:n])) < 1e-3 * scale, np.max(np.abs(r10.Q[:n] - r40.Q[:n])) / scale
    assert np.max(np.abs(u10[:n] - u40[:n])) < 1e-3 * np.max(np.abs(u40)), np.max(np.abs(u10[:n] - u40[:n]))
    assert np.max(np.abs(r05.Q[:n] - r40.Q[:n])) > 1e-3 * scale
    prof, _ = run(10.0, "profile")
    share = car.total_mass * GRAVITY / prof.Q.shape[1]
    assert np.mean(prof.Q) == pytest.approx(share, rel=0.01)


@pytest.mark.slow
def test_the_condensed_layer_equals_the_coupled_body_in_an_earthquake(tmp_path):
    """examples/quake.toml (one ICE3 car over the 2 × 20 m viaduct in a synthetic 0.2 g lateral and
    vertical earthquake) on the ballasted layer, condensed and coupled, from `run_trains`: the deck and
    the approach ground move the ballast (the frame's and the track body's translations in the
    condensed element), the run flushes its files mid-run (a flush inside a step must not advance the
    condensed layer); wheel loads within 0.2 % and lateral wheel forces within 1 % of their peaks
    (measured 0.045 % and 0.14 %), ΔQ/Q and the deck acceleration peak within 0.5 %."""
    import xarray as xr
    from trainmbs.runner import run_trains
    from trainmbs.scenario import load_scenario
    sc, base = load_scenario(Path(__file__).resolve().parents[1] / "examples" / "quake.toml")
    out = {}
    for method in ("condensed", "coupled"):
        s = dataclasses.replace(sc, track=TrackSettings(layer="ballasted_UIC60", method=method, elements_per_bay=1),
                                output=dataclasses.replace(sc.output, plots=False, recording=False))
        summary = run_trains(s, tmp_path / method, base=base)
        out[method] = (summary, xr.open_dataset(tmp_path / method / "timeseries.nc"))
    (sa, a), (sb, b) = out["condensed"], out["coupled"]
    n = min(a.sizes["time"], b.sizes["time"])
    for v, tol in (("Q", 2e-3), ("Y", 1e-2)):
        A, B = a[v].values[:n], b[v].values[:n]
        assert np.nanmax(np.abs(A - B)) < tol * np.nanmax(np.abs(B)), (v, np.nanmax(np.abs(A - B)) / np.nanmax(np.abs(B)))
    assert sa["wheel_unloading_max"]["dQ_over_Q"] == pytest.approx(sb["wheel_unloading_max"]["dQ_over_Q"], rel=5e-3)
    assert sa["deck"]["peak_acceleration_m_s2"] == pytest.approx(sb["deck"]["peak_acceleration_m_s2"], rel=5e-3)


def test_history_points_outside_the_layer_name_their_field():
    """[track] points beyond the run's layer segment (where no wheel runs) are refused before the model
    is solved, naming track.points[i] and the segment."""
    p = load_track_layer("ballasted_UIC60", elements_per_bay=1)
    train = Train("t", (load_vehicle("ICE3-TRAILER"),), 0, 1, 0.0, SpeedProfile(speed=0.0))
    with pytest.raises(DefinitionError, match=r"track\.points\[1\].*500 m is outside.*within \["):
        build_model([train], None, layer=LayerRun(p, 0.1, points=(0.0, 500.0)))
