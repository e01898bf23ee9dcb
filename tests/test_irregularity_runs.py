"""Track irregularities in train runs (issue 5 §3): base excitation of a sprung mass, growth of
car-body accelerations with the FRA class, the CLI profile generator and recorded profiles."""
import json
import math

import numpy as np
import pytest

from bridges.base.schema import load_toml
from irregularities import DefectConfig, IrregularityConfig
from trainmbs.assembly import build_model, static_equilibrium
from trainmbs.consist import SpeedProfile, Train
from trainmbs.scenario import default_scenario_path, scenario_from_mapping
from trainmbs.simulation import simulate
from trainmbs.solver_settings import SolverSettings
from trainmbs.track import IrregularityHook, track_profiles
from trainmbs.vehicle_types import vehicle_from_mapping


def test_sprung_mass_over_sinusoid_reaches_base_excitation_amplitude():
    """1-DOF base excitation: |X/Y| = √((k² + (cω)²)/((k − mω²)² + (cω)²)) with ω = 2πv/λ. The
    damper sees the base velocity only through the irregularity rate v·r′(s), so this checks that
    term too."""
    m, k, zeta = 5750.0, 1595e3, 0.2
    c = 2 * zeta * math.sqrt(k * m)
    veh = vehicle_from_mapping({"name": "SM", "kind": "sprung_mass", "length": 5.0,
                                "car_body": {"mass": m, "Ixx": 1.0, "Iyy": 1.0, "Izz": 1.0, "cog_height": 1.0,
                                             "size": [1.0, 1.0, 1.0]},
                                "secondary": {"kz": k, "cz": c, "height": 0.0}})
    a, lam, v = 2e-3, 12.0, 30.0
    cfg = IrregularityConfig(kind="none", ramp=0.0,
                             defects=(DefectConfig(kind="sinusoid", amplitude=a, wavelength=lam, start=1.0),))
    train = Train("t", (veh,), 0, 1, 0.0, SpeedProfile(speed=v))
    t_end = 4.0
    profiles = track_profiles(cfg, [train], t_end)
    model = build_model([train], None, irregularity=IrregularityHook(profiles))
    static_equilibrium(model)
    raw = simulate(model, t_end, SolverSettings(step=1e-3))
    z = raw.car_acc[:, 0, 2]                      # vertical acceleration of the mass
    w = 2 * math.pi * v / lam
    ratio = math.sqrt((k**2 + (c * w) ** 2) / ((k - m * w**2) ** 2 + (c * w) ** 2))
    steady = raw.t > 2.5                          # transient decays as exp(−ζ ω_n t): < 1e-3 by then
    amp_acc = 0.5 * (z[steady].max() - z[steady].min())
    # generalized-α at h = 1 ms (ω h = 0.016) and the 1 ms sampling of the peaks: 1 %
    assert amp_acc == pytest.approx(ratio * a * w**2, rel=0.01)


def default_with_irregularity(track_class):
    d = load_toml(default_scenario_path())
    d["irregularity"] = {"kind": "spectrum", "spectrum": "fra", "track_class": track_class, "seed": 3,
                         "band": [5.0, 150.0]}
    d["run"] = {"duration": 1.6}
    d["output"] = {"recording": False}
    return scenario_from_mapping(d)


@pytest.mark.slow
def test_car_body_acceleration_grows_from_fra_class_6_to_4(tmp_path):
    """The default train (8 ICE3-type 3D cars, 300 km/h) over the default viaduct and its
    approaches, the same seed for every class (wavelengths 5–150 m, where car bodies respond):
    the car-body acceleration RMS grows monotonically as the track gets worse."""
    from trainmbs.runner import run_trains
    import xarray as xr
    rms = []
    for cls in (6, 5, 4):
        s = run_trains(default_with_irregularity(cls), tmp_path / f"c{cls}")
        ds = xr.open_dataset(tmp_path / f"c{cls}" / "timeseries.nc", engine="h5netcdf")
        acc = ds["car_body_acceleration"].sel(axis="z").values
        rms.append(float(np.sqrt(np.mean(acc**2))))
        ds.close()
        assert (tmp_path / f"c{cls}" / "irregularity_track0.csv").exists()
        assert s["irregularity"]["kind"] == "spectrum"
    assert rms[0] < rms[1] < rms[2], rms


def test_irregularity_cli_writes_profiles_and_psd_plot(tmp_path):
    from trainmbs.cli import main
    p = tmp_path / "s.toml"
    p.write_text('[irregularity]\nkind = "spectrum"\nspectrum = "german"\nlevel = "low"\nseed = 7\n')
    out = tmp_path / "ir"
    assert main(["irregularity", str(p), "--out", str(out), "--length", "3000"]) == 0
    s = json.loads((out / "irregularity.json").read_text())
    # German low vertical over its 1–80 m band: 2.07 mm; a 3 km sample is within a few percent
    assert s["rms"]["vertical"]["target_m"] == pytest.approx(2.074e-3, rel=1e-3)
    assert s["rms"]["vertical"]["sample_m"] == pytest.approx(s["rms"]["vertical"]["target_m"], rel=0.08)
    assert (out / "irregularity_psd.png").stat().st_size > 1000
    from irregularities import TrackIrregularity
    tr = TrackIrregularity.from_csv(out / "irregularity.csv")
    assert tr.x[-1] - tr.x[0] == pytest.approx(3000.0, abs=0.5)


def test_irregularity_section_starts_at_the_train_and_ramps_in():
    """Trains start on ideal track: the section begins at the front axle of a +x train."""
    from trainmbs.vehicle_types import load_vehicle
    train = Train("t", (load_vehicle("ICE3-MOTOR"),), 0, 1, -5.0, SpeedProfile(speed=50.0))
    cfg = IrregularityConfig(kind="spectrum", spectrum="fra", track_class=5, seed=1, ramp=20.0)
    prof = track_profiles(cfg, [train], 2.0)[0]
    hook = IrregularityHook({0: prof})
    r, _, ry, _ = hook(0, 0, train.axle_positions())
    assert np.all(r == 0.0) and np.all(ry == 0.0)               # every wheel on ideal track at t = 0
    r_far, _, _, _ = hook(0, 0, np.array([40.0, 60.0]))
    assert np.any(np.abs(r_far) > 1e-5)                          # and irregular ahead


def test_lateral_alignment_defect_is_followed_by_the_wheelsets():
    """A 5 mm, 40 m lateral sinusoid (alignment) on both rails: the wheelsets follow the rails
    laterally (no-lateral-slip guidance), so every wheelset's lateral displacement equals the
    defect at its position — within 2 % of the amplitude: the guidance springs (2 × 50 MN/m per
    wheelset) also carry the bogies' yaw moment (yaw dampers, through the stiff primary of 85 MN/m
    longitudinal) as opposite lateral forces on the two wheelsets of a bogie, a few kN here
    (measured +0.8 / −0.6 / −1.2 / +1.0 %)."""
    import exudyn as exu
    from trainmbs.vehicle_types import load_vehicle
    a, lam, v = 5e-3, 40.0, 20.0
    cfg = IrregularityConfig(kind="none", ramp=0.0,
                             defects=(DefectConfig(kind="sinusoid", amplitude=a, wavelength=lam, start=5.0,
                                                   direction="lateral"),))
    train = Train("t", (load_vehicle("ICE3-TRAILER"),), 0, 1, 0.0, SpeedProfile(speed=v))
    t_end = 3.0
    profiles = track_profiles(cfg, [train], t_end)
    model = build_model([train], None, irregularity=IrregularityHook(profiles))
    static_equilibrium(model)
    simulate(model, t_end, SolverSettings())
    ws = [b for b in model.bodies if "/ws" in b.name]
    for b in ws:
        x, y = model.body_pose(b)[0][:2]
        expected = a * math.sin(2 * math.pi * (x - 5.0) / lam) if x >= 5.0 else 0.0
        assert abs(y - expected) < 0.02 * a, (x, y, expected)
