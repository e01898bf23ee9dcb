"""Registered result outputs of train runs (trainmbs.outputs): the bogie-frame accelerations
against the frames' own position histories."""
import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from bridges import BridgeDefinition, Damping, ModeSelection, Section
from bridges.beam_model import build_beam_basis
from trainmbs.assembly import build_model, static_equilibrium
from trainmbs.consist import SpeedProfile, Train
from trainmbs.metrics import analyse
from trainmbs.outputs import OUTPUTS
from trainmbs.simulation import simulate
from trainmbs.solver_settings import SolverSettings
from trainmbs.vehicle_kinds import Role
from trainmbs.vehicle_types import load_vehicle


def test_bogie_acceleration_integrates_to_the_frame_positions():
    """An ICE3 trailer braking at 1.5 m/s² from 50 m/s over a 20 m span: each bogie frame's
    recorded acceleration, integrated twice in time (trapezoidal rule, with the frame's initial
    velocity), gives the displacement of its CoG that a position sensor of our own records — to
    1e-4 of the displacement range (vertical ~2 mm, longitudinal ~40 m; the trapezoid's h²·a''/12
    error over the run is ~1e-6 of it), where a wrong body, axis or sign is off by the whole range;
    and the mean longitudinal acceleration is the braking rate (0.2 %: the pitch of the braking
    car adds small oscillations about it)."""
    assert "bogie_acceleration" in OUTPUTS
    basis = build_beam_basis(BridgeDefinition(spans=(20.0,), section=Section(shape="box", width=5.0, height=1.5),
                                              superimposed_mass=3000.0, modes=ModeSelection(count=4),
                                              damping=Damping(kind="modal", ratio=0.01)))
    v, rate = 50.0, 1.5
    train = Train("t", (load_vehicle("ICE3-TRAILER"),), 0, 1, -1.0, SpeedProfile(speed=v, kind="brake", rate=rate))
    model = build_model([train], basis)
    static_equilibrium(model)
    bogies = [b for b in model.bodies if b.role is Role.BOGIE]
    raw = simulate(model, (22.0 + train.length) / v, SolverSettings())
    assert raw.status == "completed"
    summary, ds = analyse(raw, basis)
    acc = ds["bogie_acceleration"].values                      # time × bogie × axis
    assert list(ds["bogie"].values) == [b.name for b in bogies]
    h = float(raw.t[1] - raw.t[0])
    for j, b in enumerate(bogies):
        p = model.stepper.positions(b.body, raw.t)
        for axis, v0 in ((0, v), (2, 0.0)):
            vel = v0 + cumulative_trapezoid(acc[:, j, axis], dx=h, initial=0.0)
            disp = cumulative_trapezoid(vel, dx=h, initial=0.0)
            moved = p[:, axis] - p[0, axis]
            assert np.ptp(moved) > 1e-3                          # the frames do move
            assert np.max(np.abs(disp - moved)) < 1e-4 * np.ptp(moved)
        assert np.mean(acc[:, j, 0]) == pytest.approx(-rate, rel=2e-3)
    assert summary["outputs"]["bogie_acceleration"]["vertical_max_m_s2"] == np.max(np.abs(acc[:, :, 2]))
