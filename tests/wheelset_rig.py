"""Test rig shared by the wheelset tests: one wheelset rolling on rigid straight track with Hertz
normal contacts, the longitudinal guidance at the axle centre and the spin held (kinematic spin);
the lateral element under test is added by the caller."""
from __future__ import annotations

from dataclasses import dataclass

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
from exudyn.rigidBodyUtilities import RigidBodyInertia

from trainmbs.track_geometry import TrackLine
from trainmbs.consist import SpeedProfile
from trainmbs.contact import CompiledLaws, ContactLaw, RailContact, add_guidance
from trainmbs.vehicle_types import GRAVITY

#: wheelset mass [kg], yaw inertia [kg m²], wheel radius [m], half contact spacing [m]
M, IZ, R0, B = 1800.0, 1100.0, 0.46, 0.75
#: static wheel load [N]
W = M * GRAVITY / 2


@dataclass
class Rig:
    sc: exu.SystemContainer
    mbs: exu.MainSystem
    ground: int
    body: dict
    profile: SpeedProfile
    body_marker: int
    keep: list
    wheels: object | None = None      # trainmbs.wheel_contact.ProfileContacts

    def update(self) -> None:
        """Per-step update of the per-wheel profile contact (yaw, table segments, saturation)."""
        self.wheels.update(self.mbs, self.mbs.systemData.GetTime())


def wheelset_rig(v: float, y0: float, hertz_G: float, wheel_table=None, friction: float = 0.3,
                 yaw0: float = 0.0, load: float = 0.0, damping: float = 0.0) -> Rig:
    """The wheelset at speed v [m/s], lateral offset y0 [m], Hertz constant G [m/N^(2/3)] (settled
    into the rails by its static compression); not yet assembled. With ``wheel_table`` the wheels
    run on the per-wheel profile contact (``trainmbs.wheel_contact``, friction μ) instead, starting
    on the table's height at y0 and at yaw ``yaw0`` [rad], with
    contact damping [N·s/m]; call ``Rig.update`` every step. ``load`` [N]: an extra vertical force
    on the axle (shared by the wheels)."""
    w = W + 0.5 * load
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    delta = hertz_G * w ** (2 / 3)
    z0, roll = R0 - delta, 0.0
    if wheel_table is not None:
        # on both wheels' table heights: rolled by their difference, compressed by the weight share
        hl, hr = wheel_table.height_at(np.array([y0, -y0]))[0]
        g = wheel_table.contact_G(y0) + wheel_table.contact_G(-y0)
        z0 = R0 + 0.5 * (hl + hr) - 0.5 * g * w ** (2 / 3)
        roll = float(hl - hr) / (2 * B)
    from exudyn.rigidBodyUtilities import RotationMatrixX, RotationMatrixZ
    body = mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=M, inertiaTensor=np.diag([IZ, 120.0, IZ])),
                               referencePosition=[0.0, y0, z0], initialVelocity=[v, 0.0, 0.0],
                               referenceRotationMatrix=RotationMatrixZ(yaw0) @ RotationMatrixX(roll),
                               gravity=[0.0, 0.0, -GRAVITY], returnDict=True)
    laws = CompiledLaws(mbs)
    laws.clock.SetValue(1.0)
    profile = SpeedProfile(speed=v)
    guide = laws.guidance(profile, 1)
    law = ContactLaw("hertz", hertz_G ** -1.5, 0.0, R0, ky=0.0, cy=0.0)
    keep: list = [laws]
    wheels = None
    markers = [mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body["bodyNumber"], localPosition=[0.0, y, 0.0]))
               for y in (B, -B)]
    wheel_laws = (None, None)
    if wheel_table is not None:
        from trainmbs.wheel_contact import ProfileContacts, WheelContactSettings
        wheels = ProfileContacts(wheel_table, WheelContactSettings(friction, damping))
        wheel_laws = wheels.add_wheelset(mbs, body["nodeNumber"], tuple(markers), profile, 1, laws.clock)
    for rail, y in ((0, B), (1, -B)):
        wl = wheel_laws[rail]
        rail_marker = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, y, 0.0]))
        rc = RailContact(mbs, rail_marker, None, TrackLine(f"r{rail}", y, 0.0), markers[rail], law, laws, 0.0, guide,
                         guide=False, wheel_law=wl)
        keep.append(rc)
        if wl is not None:
            wheels.attach(wl, rc)
    # longitudinal guidance at the axle centre only: guiding each wheel would add a yaw stiffness 2 k_x b²
    mc = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body["bodyNumber"], localPosition=[0.0, 0.0, 0.0]))
    mgc = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground, localPosition=[0.0, 0.0, R0]))
    add_guidance(mbs, mgc, mc, 0.0, 1e8, 4e5, guide)
    mg = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
    mb = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body["bodyNumber"], localPosition=[0.0, 0.0, 0.0]))
    mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[mg, mb], constrainedAxes=[0, 0, 0, 0, 1, 0],
                                         rotationMarker0=RotationMatrixZ(yaw0)))   # kinematic spin
    if load:
        mbs.AddLoad(eii.LoadForceVector(markerNumber=mc, loadVector=[0.0, 0.0, -load]))
    return Rig(sc, mbs, ground, body, profile, mb, keep, wheels)


def rig_settings(end: float, steps: int) -> exu.SimulationSettings:
    """Generalized-α (ρ∞ = 0.9), sparse solver, sensors stored every 1 ms, no solution file."""
    s = exu.SimulationSettings()
    s.timeIntegration.numberOfSteps, s.timeIntegration.endTime = steps, end
    s.timeIntegration.generalizedAlpha.spectralRadius = 0.9
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    s.solution.file.write = False
    s.solution.sensors.writePeriod = 1e-3
    return s
