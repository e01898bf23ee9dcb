"""Wheel–rail models registered in trainmbs.contact_models: the vertical-only model against the
guidance model for a car in the vertical plane, and its refusal of cars free to move sideways."""
import numpy as np
import pytest

from bridges import BridgeDefinition, Damping, DefinitionError, ModeSelection, Section
from bridges.beam_model import build_beam_basis
from trainmbs.assembly import build_model, static_equilibrium
from trainmbs.consist import SpeedProfile, Train
from trainmbs.contact_models import MODELS
from trainmbs.metrics import analyse
from trainmbs.simulation import simulate
from trainmbs.solver_settings import SolverSettings
from trainmbs.vehicle_types import load_vehicle

SPAN = 20.0
BRIDGE = BridgeDefinition(spans=(SPAN,), section=Section(shape="box", width=5.0, height=1.5),
                          superimposed_mass=3000.0, modes=ModeSelection(count=4),
                          damping=Damping(kind="modal", ratio=0.01))


def run(basis, car, lateral, v=60.0):
    train = Train("t", (load_vehicle(car),), 0, 1, -1.0, SpeedProfile(speed=v))
    model = build_model([train], basis, lateral=lateral)
    static_equilibrium(model)
    raw = simulate(model, (SPAN + 2.0 + train.length) / v, SolverSettings())
    return raw, analyse(raw, basis)[0]


def test_vertical_only_equals_guidance_for_a_car_in_the_vertical_plane():
    """A car_2d (SHINKANSEN-300) at 216 km/h over a 20 m span: its bodies are restrained to the
    vertical plane, so the guidance model's lateral springs never stretch and carry no force;
    without them (model "vertical") every wheel load and the deck response must be the same. The
    tolerance, 1e-6 of the dynamic wheel-load range, is the Newton tolerance (1e-4 relative on the
    step increment) carried over ~400 steps with margin; a lateral spring that did act (e.g. the
    ~75 MN/m guidance on a 1 mm offset) would change the loads by kN."""
    assert "vertical" in MODELS
    basis = build_beam_basis(BRIDGE)
    g, sg = run(basis, "SHINKANSEN-300", "guidance")
    v, sv = run(basis, "SHINKANSEN-300", "vertical")
    assert g.status == v.status == "completed"
    swing = np.ptp(g.Q)
    assert swing > 5e3                                   # the run does load the wheels dynamically
    assert np.max(np.abs(v.Q - g.Q)) < 1e-6 * swing
    assert np.max(np.abs(v.Y)) == 0.0                    # nothing holds a wheel laterally
    dg, dv = sg["deck"]["peak_displacement_m"], sv["deck"]["peak_displacement_m"]
    assert dv == pytest.approx(dg, rel=1e-6)


def test_vertical_only_refuses_a_car_free_to_move_sideways():
    """A 3D car on contacts without lateral restraint has no lateral stiffness: refused before any
    solving, naming the scenario field."""
    with pytest.raises(DefinitionError, match=r"run\.lateral.*ICE3-TRAILER|run\.lateral.*car_3d"):
        run(None, "ICE3-TRAILER", "vertical")
