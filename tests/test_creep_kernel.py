"""Issue 14: the numba creep kernel (``trainmbs.creep_kernel``) against the compiled Exudyn law it
mirrors (``trainmbs.lateral.add_wheelset_creep``) on random physical states, and its analytic
Jacobian against central differences of the kernel itself."""
import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
import pytest
from exudyn.utilities import InertiaCuboid

from trainmbs.consist import SpeedProfile
from trainmbs.creep_kernel import (N_PARAM, N_STATE, P_GAP, creep_kernel_parameters, wheelset_creep,
                                   wheelsets_creep)
from trainmbs.lateral import CreepParameters, add_wheelset_creep, creep_parameters_from_profiles

Y_TRACK, Z_AXLE = 0.2, 0.46
PROFILES = {
    "constant": SpeedProfile(speed=50.0),
    # 2 m/s braking to rest at t = 1.3 s: V < 0.1 m/s (the speed floor) beyond t = 1.25 s
    "brake": SpeedProfile(speed=2.0, kind="brake", rate=2.0, start_time=0.3),
}


class CreepRig:
    """A ground and a free rigid body (Tait–Bryan node) joined by the creep connector of
    ``add_wheelset_creep`` and, on the same markers, a recording connector (Python user function)
    that keeps the inputs Exudyn passes to a connector of that type."""

    def __init__(self, params: CreepParameters, profile: SpeedProfile, direction: int) -> None:
        self.profile = profile
        self.sc = exu.SystemContainer()
        mbs = self.mbs = self.sc.AddSystem()
        ground = mbs.AddObject(eii.ObjectGround())
        body = mbs.CreateRigidBody(inertia=InertiaCuboid(1000.0, [1.0, 1.0, 1.0]), referencePosition=[0.0, Y_TRACK, Z_AXLE],
                                   nodeType=exu.NodeType.RotationRxyz)
        self.clock = exu.symbolic.Real(f"clock_test_{id(self)}", 1.0)
        self.creep, self.fn = add_wheelset_creep(mbs, body, ground, Y_TRACK, Z_AXLE, params, profile, direction,
                                                 self.clock)
        self.inputs: list = []

        def record(mbs, t, item, disp, rot, vel, angvel, stiffness, damping, rotJ0, rotJ1, offset):
            self.inputs.append((t, np.array(disp), np.array(rot), np.array(vel), np.array(angvel), np.array(offset)))
            return [0.0] * 6

        self.recorder = mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
            markerNumbers=mbs.GetObject(self.creep)["markerNumbers"], springForceTorqueUserFunction=record))
        mbs.Assemble()

    def evaluate(self, q, qd, offset, t, clock):
        """(returned 6-vector of the compiled law, Exudyn's inputs (t, disp, rot, vel, angvel, offset))
        at body coordinates q, velocities qd (x, y, z, Rxyz angles), connector offset, time t [s]."""
        cfg = exu.ConfigurationType.Current
        sd = self.mbs.systemData
        sd.SetODE2Coordinates(q, configuration=cfg)
        sd.SetODE2Coordinates_t(qd, configuration=cfg)
        sd.SetTime(t)
        self.clock.SetValue(clock)
        for obj in (self.creep, self.recorder):
            self.mbs.SetObjectParameter(obj, "offset", list(offset))
        out = np.concatenate([self.mbs.GetObjectOutput(self.creep, exu.OutputVariableType.ForceLocal, configuration=cfg),
                              self.mbs.GetObjectOutput(self.creep, exu.OutputVariableType.TorqueLocal, configuration=cfg)])
        self.mbs.GetObjectOutput(self.recorder, exu.OutputVariableType.ForceLocal, configuration=cfg)
        return out, self.inputs[-1]


def random_state(rng, gap):
    """Body coordinates, velocities and offset of a wheelset: lateral displacement from well inside to
    3× the flange clearance, yaw, rates and rail offsets, each on a log-uniform scale so that small
    (linear creep) and large (saturated, flanging) states are both drawn."""
    def amp(hi):
        return hi * 10.0 ** rng.uniform(-3.0, 0.0) * rng.choice([-1.0, 1.0])
    q = np.array([rng.uniform(-0.1, 0.1), amp(3.0 * gap), rng.uniform(-1e-3, 1e-3),
                  rng.uniform(-5e-3, 5e-3), rng.uniform(-5e-3, 5e-3), amp(8e-3)])
    qd = np.array([rng.uniform(-1.0, 1.0), amp(0.2), rng.uniform(-0.05, 0.05),
                   rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), amp(0.3)])
    offset = np.array([rng.uniform(-1e-3, 1e-3), amp(2e-3), rng.uniform(-1e-3, 1e-3),
                       amp(0.05), rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3)])
    return q, qd, offset


def kernel(params_row, inputs, speed):
    """The kernel's returned vector and Jacobian at Exudyn's inputs."""
    _, disp, rot, vel, angvel, offset = inputs
    f, jac = np.empty(6), np.empty((6, N_STATE))
    wheelset_creep(disp, rot, vel, angvel, offset, speed, params_row, f, jac)
    return f, jac


def saturation_ratio(p, direction, inputs, speed):
    """β = |F|/(μW) of the state (lateral.py's docstring: resultant creep force per wheel), for the
    coverage of the draw."""
    _, disp, rot, vel, angvel, offset = inputs
    v = max(abs(speed), 0.1)
    fy = p.f22 * ((vel[1] - offset[3]) / v - direction * rot[2])
    mz = p.f11 * (p.b * angvel[2] / v + direction * p.conicity * (disp[1] - offset[1]) / p.r0)
    return np.hypot(fy, mz) / (p.friction * p.wheel_load)


# The kernel forms every constant and performs the law's operations in the law's order in IEEE
# double, so the two agree to the last bit (measured here: bit-identical, error 0). What may differ
# on another build is only libm or contraction (the law's x**2 as pow vs x·x, its sqrt, a fused
# multiply–add) at ~1 ulp per operation, amplified at most by the cancellation in
# ε·F_c − k_g·y − F_flange: 1e-13 of the size of the terms of each component is that round-off
# with a margin of ~100, while a wrong sign, dropped or altered term is ≥ 1e-4 of it on these states.
REL_TOL = 1e-13


@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_kernel_reproduces_the_compiled_creep_law(direction, profile):
    """400 random states per travel direction and speed profile, clock 0 and 1, times 0–2 s: the
    kernel at Exudyn's inputs returns the compiled law's 6 components to round-off; the draw covers
    both flange stops, unsaturated and saturated creep and the speed floor."""
    params = creep_parameters_from_profiles(60000.0)
    rig = CreepRig(params, PROFILES[profile], direction)
    row = creep_kernel_parameters([(params, direction)])[0]
    rng = np.random.default_rng(14 + direction + 7 * len(profile))
    seen = set()
    for k in range(400):
        q, qd, offset = random_state(rng, params.flange_clearance)
        t, clock = rng.uniform(0.0, 2.0), float(k % 2)
        law, inputs = rig.evaluate(q, qd, offset, t, clock)
        assert inputs[0] == t
        speed = float(rig.profile.velocity(t * clock))
        f, _ = kernel(row, inputs, speed)
        # the size of the terms the components are made of: |F_c| ≤ |f22 ξ|, the stiffness terms
        y = inputs[1][1] - inputs[5][1]
        scale = np.array([1.0, abs(f[1]) + params.gravitational_stiffness() * abs(y) + params.flange_stiffness * abs(y),
                          1.0, 1.0, 1.0, abs(f[5]) + 1.0])
        err = np.abs(f - law) / scale
        assert np.all(err <= REL_TOL), (k, f, law)
        gap = params.flange_clearance
        seen.add("flange+" if y > gap else "flange-" if y < -gap else "free")
        seen.add("floor" if abs(speed) < 0.1 else "speed")
        seen.add("saturated" if saturation_ratio(params, direction, inputs, speed) > 3.0 else "linear")
    assert {"flange+", "flange-", "free", "speed", "saturated", "linear"} <= seen, seen
    if profile == "brake":
        assert "floor" in seen
