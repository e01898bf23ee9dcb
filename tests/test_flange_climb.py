"""Flange climb of a wheelset pushed into flange contact vs Nadal's formula (issue 4 §4).

A loaded S1002 wheelset on 60E1 rails at 1:40 (per-wheel profile contact, ``trainmbs.wheel_contact``)
rolls at 5 m/s with its yaw held at an angle of attack ψ0 = 50 mrad (ramped in over 1 s) that runs the
left wheel into the left rail; then a lateral force on the axle grows slowly until the left wheel
climbs the rail. On the 70° flank the flange contact carries the wheel; the positive angle of attack
makes the wheel's lateral creepage ξy = −ψ0/cos δ ≈ −0.15 — far into saturation — so the creep force
on the wheel is μN along the contact plane, pointing up the flank. The wheel is held on the flank as
long as Y/Q ≤ (tan δ − μ)/(1 + μ tan δ) (Nadal 1908) and climbs when Y/Q exceeds it: the largest Y/Q
the wheel sustains is Nadal's value for δ = 70° and the friction used.

Measured is the Y/Q of the left wheel while it climbs the flank (its median over 6.85–7.8 mm), checked
within −0.5 %/+1 % of Nadal; the largest Y/Q of the whole run (including the transient when the
contact passes from the flange root to the flank) within +3 %. Below Nadal is impossible beyond the
ramp's dynamics (the creep force cannot exceed μN; −0.5 %). Above: the longitudinal creepage
of the flanging wheel (its rolling radius is 13 mm larger, ξx between 0 and −ρ = −0.028, the free
rolling sharing it with the other wheel) and the spin (φ = −sin δ/r0) turn the saturated resultant
away from the lateral direction by at most 9° — its lateral share ≥ 0.988, i.e. μ_lateral ≥ 0.988 μ,
Nadal +0.4 % (μ = 0.3) / +0.7 % (μ = 0.5) — plus the ramp's inertia and damping forces. With the
friction force pointing the other way the limit would be (tan δ + μ)/(1 − μ tan δ) (negative: no climb
at all), with μ = 0 tan δ = 2.75: the test fails for a wrong creep direction, a missing saturation or
a wrong normal direction. Measured while climbing: 1.3449 vs 1.3416 (μ = 0.3, +0.24 %), 0.9513 vs
0.9468 (μ = 0.5, +0.48 %); largest Y/Q +0.67 % and +2.1 % (the root–flank transient). The contact damping (1e5 N·s/m of the penetration rate) keeps the undamped flange
contact from chattering; the spring–mass rig has no suspension to do it.
"""
from __future__ import annotations

import math

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
import pytest
from wheelset_rig import rig_settings, wheelset_rig

from trainmbs.safety import nadal_limit
from trainmbs.wheel_rail.wheel_table import wheel_table

PSI0, V, LOAD, H_MAX = 0.05, 5.0, 100e3, 150e3
T_YAW, T_END = 1.0, 6.0
DAMPING = 1e5


def climb(mu: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Run the rig; returns the left wheel's Y [N] (on the rail, outwards), Q [N] and its lateral
    position relative to the rail [m], up to the climb, and how many contact points were found
    in penetration when they entered the step (the compiled law skips points with a gap)."""
    tab = wheel_table()
    rig = wheelset_rig(V, 0.0, 5e-8, wheel_table=tab, friction=mu, load=LOAD, damping=DAMPING)
    mbs = rig.mbs
    # yaw spring to the angle of attack, lateral force on the axle
    yaw = rig.coordinate_spring(5, 1e8, 1e5)
    push = mbs.AddLoad(eii.LoadCoordinate(markerNumber=rig.coordinate_marker(1), load=0.0))

    def pre(mbs, t):
        rig.update()
        mbs.SetObjectParameter(yaw, "offset", PSI0 * min(t / T_YAW, 1.0))
        mbs.SetLoadParameter(push, "load", H_MAX * min(max(t - T_YAW, 0.0) / (T_END - T_YAW), 1.0))
        # stop once the wheel is well up the flange (it would go on over the rail)
        return rig.element.disp[0, 1] < 0.012

    mbs.SetPreStepUserFunction(pre)
    mbs.Assemble()
    rig.update()
    s = rig_settings(T_END, int(T_END * 1000))
    s.timeIntegration.newton.useModifiedNewton = True
    exu.SolveDynamic(mbs, s)
    _, F, D = rig.contact_rows()                 # every step: the left wheel's contact
    f, u = F[:, 0], D[:, 0]
    return f[:, 1], -f[:, 2], u[:, 1], rig.wheels.missed


@pytest.mark.parametrize("mu", [0.3, 0.5])
def test_wheel_climbs_the_flange_at_the_nadal_limit(mu):
    Y, Q, y, missed = climb(mu)
    nadal = nadal_limit(math.radians(70.0), mu)
    assert missed == 0                          # the flange and flank points entered in time
    assert y.max() > 0.010                      # the wheel did climb past the 70° flank (6.7–8 mm)
    on_rail = Q > 0.2 * Q[0]
    yq = np.where(on_rail, Y / np.where(on_rail, Q, 1.0), 0.0)
    # while the wheel climbs the flank (its Y/Q at climbing), and the largest it ever carried
    climbing = (y > 0.00685) & (y < 0.0078)
    assert climbing.sum() > 20
    at_climb = float(np.median(yq[climbing]))
    assert 0.995 < at_climb / nadal < 1.01, (at_climb, nadal)
    assert yq.max() < 1.03 * nadal, (yq.max(), nadal)
