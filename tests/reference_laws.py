"""Reference implementations for the contact kernels' tests: the wheel–rail laws as Exudyn
symbolic (compiled-expression) user functions — the form trainmbs evaluated them in before the
contact element (issue 14), kept as independent implementations the numba kernels
(``trainmbs.profile_kernel``, ``trainmbs.creep_kernel``) are checked against to round-off."""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
from exudyn.advancedUtilities import CreateSymbolicUserFunction

from trainmbs.lateral import CreepParameters
from trainmbs.symbolic_ops import symbolic_travel
from trainmbs.wheel_contact import (_COLUMN, BRANCH_COEFFICIENTS, EXPLICIT, LAW_COEFFICIENTS, WheelContactSettings,
                                    WheelTable)

esym = exu.symbolic


class ProfileWheelLaw:
    """The compiled contact law of one wheel (side σ = +1 left, −1 right) of a wheelset on the table
    ``table``: one contact point per branch of the table (tread, flange root, flank: multi-point
    contact), each with its own normal and creep force; ``user_function`` is what
    :class:`trainmbs.contact.RailContact` takes. ``shared`` holds the wheelset's named variables
    ψ, ρ̄ and the forward speed's V·sgn and 1/|V| (the two wheels of a wheelset share them).

    The law is written as vector expressions so that each contact point's normal force, creep
    vector and saturation are evaluated once per call (a compiled expression is a tree without
    shared subexpressions, but a scalar times a vector is evaluated once)."""

    def __init__(self, mbs: exu.MainSystem, table: WheelTable, side: int, shared: dict, direction: int,
                 clock, settings: WheelContactSettings = WheelContactSettings()) -> None:
        n = id(self)
        self.table, self.sigma, self.direction = table, 1.0 if side == 0 else -1.0, direction
        # read by trainmbs.profile_kernel.law_inputs (the law's other named variables and constants)
        self.shared, self.clock, self.settings = shared, clock, settings
        branches = range(table.n_branches)
        self.yk = esym.Real(f"yk_{n}", 0.0)
        self.coef = [{k: esym.Real(f"{k}{b}_{n}", 0.0) for k in LAW_COEFFICIENTS} for b in branches]
        self.state = [{k: esym.Real(f"{k}{b}_{n}", 1.0 if k == "cos" else 0.0) for k in EXPLICIT} for b in branches]
        self.conv_y, self.conv_z = esym.Real(f"wcy_{n}", 0.0), esym.Real(f"wcz_{n}", 0.0)
        sg, mu, cz = self.sigma, settings.friction, settings.damping
        step = float(table.y[1] - table.y[0])
        conv_y, conv_z = self.conv_y, self.conv_z
        one = clock if clock is not None else esym.Real(1.0)
        psi, rho_mean, vs, inv_v = (shared[k] for k in ("psi", "rho_mean", "vs", "inv_v"))
        zero = esym.Real(0.0)

        def contact_point(b, tt, displacement, velocity):
            """Force on the wheel (x, y, z) [N] of contact branch b (a vector expression)."""
            v, st = self.coef[b], self.state[b]
            active = st["active"] > 0.5

            def gated(x):
                return esym.IfThenElse(active, x, zero)

            # the cubic's curvature terms only within the segment [0, Δ] (linear beyond: a Newton
            # iterate far outside would otherwise meet the cubic of a kinked segment, e.g. where a
            # branch leaves the rail head)
            tc = esym.min(esym.max(tt, zero), esym.Real(step))
            dz = v["h0"] + tt * v["h1"] + tc * tc * (v["h2"] + tc * v["h3"]) - displacement[2]
            hp = gated(v["h1"] + tc * (2.0 * v["h2"] + 3.0 * tc * v["h3"]))
            # contact angle and Hertz stiffness from the step start (they vary slowly along a branch;
            # the lateral force −σ·Q·h′ takes the slope of the step): c, s = cos δ, sin δ, kv = C cos^2.5 δ
            c, sn = st["cos"], st["sin"]
            pen = esym.max(dz, zero)
            fv = st["kv"] * pen ** 1.5
            if cz > 0:
                # damping of the penetration rate (along the contact normal: a flange contact is
                # damped laterally too), ramped in over the first 10 µm of penetration: no force jump
                # when a contact point touches (a jump stalls Newton at every two-point contact)
                rate = sg * hp * (velocity[1] - conv_y) - (velocity[2] - conv_z)
                fv = esym.max(fv + cz * esym.min(pen * 1e5, esym.Real(1.0)) * rate, zero)
            fv = gated(fv)
            normal = fv / c
            # creepage vector times the Kalker coefficients per N^(2/3): (k11 ξx, k22 ξy + k23 N0^(1/3) φ)
            # with the spin φ and N0 from the step start (st["spin"] = k23 N0^(1/3) φ·sgn)
            xi_x = (velocity[0] - vs * (1.0 + v["p0"] + v["p1"] * tt - rho_mean)) * inv_v
            xi_y = (velocity[1] - conv_y - vs * psi) * inv_v / c
            w = esym.Vector([gated(v["k11"] * xi_x), gated(v["k22"] * xi_y + st["spin"])])
            # Shen–Hedrick–Elkins: ε·N^(2/3) with β = creep0/(μ m), m = N^(1/3), creep0 = |w| from the
            # step start: (1 − β/3 + β²/27)·m² = (m − creep0/(6μ))² + creep0²/(108μ²) below β = 3,
            # μN/creep0 beyond (the smaller of the two); the force never exceeds μN of the step:
            # μN/|w| when the step's creepage is larger than the step start's
            m, creep0 = normal ** (1.0 / 3.0), st["creep"]
            scale = one * esym.min((m - creep0 / (6.0 * mu)) ** 2.0 + creep0 * creep0 / (108.0 * mu * mu),
                                   mu * normal / (esym.max(w.NormL2(), creep0) + esym.Real(1e-12)))
            plane = esym.Matrix([[1.0, 0.0], [0.0, c], [0.0, sg * sn]])
            return fv * esym.Vector([zero, -sg * hp, esym.Real(1.0)]) - scale * (plane * w)

        def uf(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            tt = sg * displacement[1] - self.yk
            f = [contact_point(b, tt, displacement, velocity) for b in branches]
            # spring convention: the connector applies −(returned vector) to the wheel
            total = f[0]
            for fb in f[1:]:
                total = total + fb
            return -1.0 * total

        self.user_function = (CreateSymbolicUserFunction(mbs, uf, "springForceUserFunction",
                                                         itemTypeName="ObjectConnectorCartesianSpringDamper"),
                              self.conv_y, self.conv_z)

    def set_coefficients(self, row: np.ndarray, branches) -> None:
        """Load segment y_k and the law's coefficients of ``branches`` from ``row`` (a row of
        :attr:`WheelTable.coefficients`)."""
        self.yk.SetValue(float(row[0]))
        for b in branches:
            values = row[1 + b * len(BRANCH_COEFFICIENTS):1 + (b + 1) * len(BRANCH_COEFFICIENTS)]
            for k in LAW_COEFFICIENTS:
                self.coef[b][k].SetValue(float(values[_COLUMN[k]]))




@dataclass(frozen=True)
class WheelLawInputs:
    """The kernel's inputs of n wheels but d and v, in :func:`wheel_laws`' order: segment
    coefficients (n, nb, 8), explicit state (n, nb, 6), shared ψ [rad], ρ̄ [-], V·sgn [m/s], 1/|V|
    [s/m] (n, 4), convective rail rates [m/s] (n, 2), y_k [m], clock [-], σ [-], μ [-], cz [N·s/m],
    table step Δ [m] (n,)."""

    coef: np.ndarray
    state: np.ndarray
    shared: np.ndarray
    conv: np.ndarray
    yk: np.ndarray
    clock: np.ndarray
    sigma: np.ndarray
    friction: np.ndarray
    damping: np.ndarray
    step: np.ndarray

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays in :func:`wheel_laws`' argument order (after d, v)."""
        return (self.coef, self.state, self.shared, self.conv, self.yk, self.clock, self.sigma,
                self.friction, self.damping, self.step)


def law_inputs(laws: Sequence[ProfileWheelLaw]) -> WheelLawInputs:
    """The current values of the named symbolic variables of ``laws`` and their constants, as
    set by :class:`trainmbs.wheel_contact.ProfileContacts` (a clock of None is 1)."""
    coef = np.array([[[br[k].Evaluate() for k in LAW_COEFFICIENTS] for br in law.coef] for law in laws], float)
    state = np.array([[[br[k].Evaluate() for k in EXPLICIT] for br in law.state] for law in laws], float)
    shared = np.array([[law.shared[k].Evaluate() for k in ("psi", "rho_mean", "vs", "inv_v")] for law in laws], float)
    conv = np.array([[law.conv_y.Evaluate(), law.conv_z.Evaluate()] for law in laws], float)

    def per_wheel(get) -> np.ndarray:
        return np.array([get(law) for law in laws], float)

    return WheelLawInputs(coef=coef, state=state, shared=shared, conv=conv,
                          yk=per_wheel(lambda w: w.yk.Evaluate()),
                          clock=per_wheel(lambda w: 1.0 if w.clock is None else w.clock.Evaluate()),
                          sigma=per_wheel(lambda w: w.sigma),
                          friction=per_wheel(lambda w: w.settings.friction),
                          damping=per_wheel(lambda w: w.settings.damping),
                          step=per_wheel(lambda w: w.table.y[1] - w.table.y[0]))


def add_wheelset_creep(mbs: exu.MainSystem, wheelset_body: int, ground: int, y_track: float, z_axle: float,
                       params: CreepParameters, profile, direction: int, clock=None) -> tuple[int, object]:
    """Add the lateral creep element of one wheelset; returns the connector number and its compiled
    function (keep it alive as long as the system). ``profile`` is the train's SpeedProfile (V
    enters compiled, as in the guidance)."""
    p = params
    kg = p.gravitational_stiffness()
    gap, kf = p.flange_clearance, p.flange_stiffness
    one = clock if clock is not None else esym.Real(1.0)

    def uf(mbs, t, itemNumber, displacement, rotation, velocity, angularVelocity, stiffness, damping,
           rotJ0, rotJ1, offset):
        _, speed = symbolic_travel(profile, t * one)
        v = esym.max(esym.abs(speed), esym.Real(0.1))
        # offset[1]: lateral rail position (alignment) at the wheelset, offset[3]: its rate ṡ·y_r′
        y, psi = displacement[1] - offset[1], rotation[2]
        yd, psid = velocity[1] - offset[3], angularVelocity[2]
        flange = esym.IfThenElse(y > gap, kf * (y - gap), esym.IfThenElse(y < -gap, kf * (y + gap), esym.Real(0.0)))
        fc = -2.0 * p.f22 * (yd / v - direction * psi)                       # lateral creep, both wheels
        mc = -2.0 * p.f11 * p.b * (p.b * psid / v + direction * p.conicity * y / p.r0)
        beta = esym.sqrt((0.5 * fc) ** 2 + (mc / (2.0 * p.b)) ** 2 + esym.Real(1e-12)) / (p.friction * p.wheel_load)
        eps = esym.IfThenElse(beta <= 3.0, 1.0 - beta / 3.0 + beta * beta / 27.0, 1.0 / beta)
        zero = esym.Real(0.0) * y
        # the connector applies −(returned vector) to the wheelset (spring convention); the terms in
        # y and ψ also hold the wheelset in the static solution (velocities are zero there)
        return [zero, -(eps * fc - kg * y - flange), zero, zero, zero, -eps * mc]

    fn = CreateSymbolicUserFunction(mbs, uf, "springForceTorqueUserFunction",
                                    itemTypeName="ObjectConnectorRigidBodySpringDamper")
    m0 = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, y_track, z_axle]))
    m1 = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=wheelset_body, localPosition=[0.0, 0.0, 0.0]))
    obj = mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
        markerNumbers=[m0, m1], springForceTorqueUserFunction=fn,
        visualization=eii.VRigidBodySpringDamper(show=False)))
    return obj, fn


