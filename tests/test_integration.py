"""The shared Exudyn solve pieces (bridges.integration).

References: (1) the settings of both callers equal, field by field over Exudyn's whole settings
dictionary, those the two separate builders set before they were merged (their bodies are written
out here as they were: bridges.exudyn_solver.simulation_settings and
trainmbs.simulation.exudyn_settings at b352aa4); (2) the sensor reader on hand-made stored data
with a duplicated t = 0 row and a sensor that stored fewer rows.
"""
import exudyn as exu
import numpy as np
import pytest

from bridges.exudyn_solver import simulation_settings
from bridges.integration import SensorHistories, dynamic_settings, unique_time_rows


def old_bridge_settings(dt, end_time, spectral_radius=1.0):
    s = exu.SimulationSettings()
    s.timeIntegration.numberOfSteps = int(round(end_time / dt))
    s.timeIntegration.endTime = s.timeIntegration.numberOfSteps * dt
    s.timeIntegration.generalizedAlpha.spectralRadius = spectral_radius
    s.timeIntegration.newton.useModifiedNewton = True
    s.timeIntegration.newton.relativeTolerance = 1e-8
    s.timeIntegration.verboseMode = 0
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    s.solution.file.write = False
    s.solution.sensors.writePeriod = dt
    s.show.computationTime = False
    return s


def old_train_settings(step, spectral_radius, relative_tolerance, output_rate, end_time):
    s = exu.SimulationSettings()
    n = max(1, int(round(end_time / step)))
    s.timeIntegration.numberOfSteps = n
    s.timeIntegration.endTime = n * step
    s.timeIntegration.generalizedAlpha.spectralRadius = spectral_radius
    s.timeIntegration.newton.useModifiedNewton = True
    s.timeIntegration.newton.relativeTolerance = relative_tolerance
    s.timeIntegration.newton.absoluteTolerance = 1e-2
    s.timeIntegration.verboseMode = 0
    s.timeIntegration.adaptiveStep = True
    s.timeIntegration.minimumStepSize = step / 64
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    s.solution.file.write = False
    s.solution.sensors.writePeriod = max(step, 1.0 / output_rate)
    s.show.computationTime = False
    return s


def flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flat(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = v
    return out


def assert_same(a, b):
    fa, fb = flat(a.GetDictionary()), flat(b.GetDictionary())
    assert fa.keys() == fb.keys()
    differ = {k: (fa[k], fb[k]) for k in fa if not np.array_equal(np.asarray(fa[k]), np.asarray(fb[k]))}
    assert not differ


@pytest.mark.parametrize("dt, end, rho", [(1e-3, 1.5, 0.8), (2.5e-4, 0.7311, 1.0), (1e-3, 2.0, 1.0)])
def test_bridge_settings_equal_the_former_builder_in_every_field(dt, end, rho):
    assert_same(simulation_settings(dt, end, spectral_radius=rho), old_bridge_settings(dt, end, rho))


@pytest.mark.parametrize("step, rho, rel, rate, end", [(1e-3, 0.8, 1e-4, 1000.0, 2.77), (5e-4, 1.0, 1e-6, 200.0, 0.3),
                                                       (1e-3, 0.5, 1e-4, 5000.0, 1e-4)])
def test_train_settings_equal_the_former_builder_in_every_field(step, rho, rel, rate, end):
    """The call the train simulator makes (its [solver] step, ρ∞, relative tolerance, output rate)."""
    new = dynamic_settings(step, end, spectral_radius=rho, relative_tolerance=rel, absolute_tolerance=1e-2,
                           write_period=max(step, 1.0 / rate), minimum_step=step / 64)
    assert_same(new, old_train_settings(step, rho, rel, rate, end))


class FakeStore:
    """Stands in for a MainSystem: stored sensor data by sensor number."""

    def __init__(self, data):
        self.data = data

    def GetSensorStoredData(self, k):
        return self.data[k]


def test_sensor_histories_drop_the_repeated_initial_row_and_pad_a_shorter_sensor():
    t = np.arange(5) * 0.01
    values = np.column_stack([10 * np.arange(5.0), np.arange(5.0)])
    ref = np.vstack([np.r_[0.0, values[0]], np.column_stack([t, values])])    # t = 0 written twice
    ref[1, 1:] = 7.0                            # of a repeated row the first one is kept
    short = np.column_stack([np.r_[0.0, 0.0, t[1:3]], np.r_[-1.0, -1.0, 2.0, 3.0]])
    h = SensorHistories(FakeStore({0: ref, 1: short, 2: np.zeros(0)}), reference=0)
    assert np.array_equal(h.t, t)
    assert np.array_equal(h(0), values)
    got = h(1)
    assert got.shape == (5, 1)
    assert np.array_equal(got[:3, 0], [-1.0, 2.0, 3.0]) and np.all(np.isnan(got[3:]))
    assert h(2).shape == (5, 1) and np.all(np.isnan(h(2)))     # a sensor that stored nothing


def test_unique_time_rows_keeps_the_first_of_repeated_rows():
    d = np.array([[0.0, 1.0], [0.0, 2.0], [0.1, 3.0], [0.2, 4.0]])
    assert np.array_equal(unique_time_rows(d), [[0.0, 1.0], [0.1, 3.0], [0.2, 4.0]])
    assert unique_time_rows(np.array([0.3, 5.0])).tolist() == [[0.3, 5.0]]      # one row stored flat
