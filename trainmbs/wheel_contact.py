"""Per-wheel profile contact: normal and creep forces of each wheel in its own contact plane, compiled.

Every wheel's contact connector (wheel centre ↔ the moving rail point on the deck or the approach
track, ``trainmbs.contact.RailContact``) carries the whole wheel–rail force, so its reaction reaches
the deck where the wheel is, and the creepages see the deck's lateral, torsional and longitudinal
motion through the rail point's velocity. Each wheel has one contact point per branch of the
single-wheel table (``wheel_rail.wheel_table``: tread, flange root, flank), each with the forces
below; several carry load at once in two-point contact. With u = σ·y the wheel's lateral position relative to its (irregular)
rail, σ = +1 left, −1 right:

* normal: vertical penetration δz = h(u) − Δz, normal penetration δz·cos δ, Hertz N = (δn/G)^{3/2}
  with G of the contact point; the wheel gets the vertical force Q_n = N cos δ (+ contact damping)
  and the lateral force −σ·Q_n·h′(u) = −N sin δ towards the track centre (the inclined normal force:
  gravitational stiffness, flange force, flange climb as the wheel rises along h);
* creepages (Kalker; Garg & Dukkipati ch. 4), with V the forward speed, ψ, ψ̇ the wheelset's yaw and
  yaw rate (explicit, from the step start) and the spin kinematic at the free-rolling rate
  Ω = V(1 + ρ̄)/r0 (ρ̄ the free-rolling value, :class:`WheelsetState`):
  ξx = (ẋ_rel − V(1 + ρ − ρ̄))/|V| (ẋ_rel: the wheel centre's longitudinal velocity relative to the
  rail's material point, so ψ̇·b and the deck's longitudinal motion are in it),
  ξy = (ẏ_rel − Vψ)/(|V| cos δ) in the contact plane, φ = ψ̇ cos δ/|V| − σ·sgn(V)·sin δ/r0;
* creep forces Fx = −f11 ξx, Fy = −f22 ξy − f23 φ with f = k(u)·N^{2/3} (f23 = k23·N), scaled by the
  Shen–Hedrick–Elkins factor ε(β), β = |F|/(μN) (``trainmbs.creep``), Fy acting along the contact
  plane's lateral tangent (0, cos δ, σ sin δ): its vertical part is what makes a flanging wheel with a
  positive angle of attack climb at Nadal's Y/Q.

Explicit from the step start (:class:`ProfileContacts`, vectorised over all wheels): ψ, ψ̇, ρ̄, the
table segment, each contact point's angle δ and Hertz stiffness C cos^2.5 δ (slowly varying along a
branch; the slope h′ of the lateral force and the penetration are the step's), each contact point's creepage magnitude |f·ξ|/N^{2/3} of the saturation (evaluated with
the same formulas) and the N^{1/3} of the spin coefficient f23 = k23·N; implicit in the step: the
positions and velocities, hence the normal forces N, the creepages and the creep forces ε·f(N)·ξ with
ε of the step's N (saturated: |F| = μN of the step, whatever N does within it). (A compiled expression is evaluated as a
tree without shared subexpressions: these inside the step would cost several times the rest.) Contact points with no
penetration are skipped (lazy IfThenElse). The spin moment about the contact normal is not applied
(a Cartesian connector carries forces only).
"""
from __future__ import annotations

from dataclasses import dataclass

import exudyn as exu
import numpy as np
from exudyn.advancedUtilities import CreateSymbolicUserFunction

from .contact import symbolic_travel
from .wheel_rail.wheel_table import BRANCH_COEFFICIENTS, WheelTable

esym = exu.symbolic

@dataclass(frozen=True)
class WheelContactSettings:
    """Friction coefficient μ [-] of the creep saturation and the contact damping cz [N·s/m] of the
    penetration rate (per contact point, ramped in over the first 10 µm of penetration; its force
    acts, like the normal force, with the vertical part cz·ṗ and the lateral part −σ h′ cz·ṗ)."""

    friction: float = 0.3
    damping: float = 0.0


class ProfileWheelLaw:
    """The compiled contact law of one wheel (side σ = +1 left, −1 right) of a wheelset on the table
    ``table``: one contact point per branch of the table (tread, flange root, flank: multi-point
    contact), each with its own normal and creep force; ``user_function`` is what
    :class:`trainmbs.contact.RailContact` takes. ``shared`` holds the wheelset's named variables
    ψ, ψ̇, ρ̄ (the two wheels of a wheelset share them)."""

    def __init__(self, mbs: exu.MainSystem, table: WheelTable, side: int, shared: dict, profile,
                 direction: int, clock, settings: WheelContactSettings = WheelContactSettings()) -> None:
        n = id(self)
        self.table, self.sigma, self.direction = table, 1.0 if side == 0 else -1.0, direction
        branches = range(table.n_branches)
        self.names = ["yk"] + [f"{k}_{b}" for b in branches for k in BRANCH_COEFFICIENTS]
        self.var = {k: esym.Real(f"{k}_{n}", 0.0) for k in self.names}
        self.m0 = [esym.Real(f"m0{b}_{n}", 0.0) for b in branches]
        self.cos = [esym.Real(f"cos{b}_{n}", 1.0) for b in branches]
        self.sin = [esym.Real(f"sin{b}_{n}", 0.0) for b in branches]
        self.kv = [esym.Real(f"kv{b}_{n}", 0.0) for b in branches]
        self.creep = [esym.Real(f"creep{b}_{n}", 0.0) for b in branches]
        self.conv_y, self.conv_z = esym.Real(f"wcy_{n}", 0.0), esym.Real(f"wcz_{n}", 0.0)
        sg, r0, mu = self.sigma, table.radius, settings.friction
        step = float(table.y[1] - table.y[0])
        conv_y, conv_z, cz = self.conv_y, self.conv_z, settings.damping
        one = clock if clock is not None else esym.Real(1.0)
        var, psi, psid, rho_mean = self.var, shared["psi"], shared["psid"], shared["rho_mean"]
        zero = esym.Real(0.0)

        def contact_point(b, tt, displacement, velocity, vabs, vs):
            """Forces on the wheel (x, y, z) [N] of contact branch b, zero without penetration."""
            v = {k: var[f"{k}_{b}"] for k in BRANCH_COEFFICIENTS}
            # the cubic's curvature terms only within the segment [0, Δ] (linear beyond: a Newton
            # iterate far outside would otherwise meet the cubic of a kinked segment, e.g. where a
            # branch leaves the rail head)
            tc = esym.min(esym.max(tt, zero), esym.Real(step))
            dz = v["h0"] + tt * v["h1"] + tc * tc * (v["h2"] + tc * v["h3"]) - displacement[2]
            hp = v["h1"] + tc * (2.0 * v["h2"] + 3.0 * tc * v["h3"])
            # contact angle and Hertz stiffness from the step start (they vary slowly along a branch;
            # the lateral force −σ·Q·h′ takes the slope of the step): c, s = cos δ, sin δ, kv = C cos^2.5 δ
            c, sn, kv = self.cos[b], self.sin[b], self.kv[b]
            fv = kv * dz ** 1.5
            if cz > 0:
                # damping of the penetration rate (along the contact normal: a flange contact is
                # damped laterally too), ramped in over the first 10 µm of penetration: no force jump
                # when a contact point touches (a jump stalls Newton at every two-point contact)
                rate = sg * hp * (velocity[1] - conv_y) - (velocity[2] - conv_z)
                fv = fv + cz * esym.min(dz * 1e5, esym.Real(1.0)) * rate
                normal = esym.max(fv, zero) / c
            else:
                normal = fv / c
            xi_x = (velocity[0] - vs * (1.0 + v["p0"] + v["p1"] * tt - rho_mean)) / vabs
            xi_y = (velocity[1] - conv_y - vs * psi) / (vabs * c)
            spin = psid * c / vabs - (sg * direction / r0) * sn
            # Kalker coefficients f = k·N^(2/3) of the step's normal force N (the spin term's N^(1/3)
            # from the step start, self.m0[b]); Shen–Hedrick–Elkins with the creepages' magnitude from
            # the step start, self.creep[b] = |f·ξ|/N^(2/3) [N^(1/3)]: β = creep/(μ N^(1/3)) and
            # ε·N^(2/3) = min((1 − b/3 + b²/27)·N^(2/3) with b = min(β, 3), μN/creep) (= N^(2/3)/β)
            m0, m = self.m0[b], normal ** (1.0 / 3.0)
            low = esym.min(self.creep[b] / (mu * m + esym.Real(1e-9)), esym.Real(3.0))
            scale = -one * esym.min((1.0 + low * (low / 27.0 - 1.0 / 3.0)) * m * m,
                                    mu * normal / (self.creep[b] + esym.Real(1e-12)))
            # with the creepage magnitude from the step start, a creepage that jumps within the step
            # would get the unsaturated force: each component is also bounded by μN of the step
            bound = mu * normal
            fx = esym.max(esym.min(scale * v["k11"] * xi_x, bound), -bound)
            fy = esym.max(esym.min(scale * (v["k22"] * xi_y + direction * v["k23"] * m0 * spin), bound), -bound)
            gate = dz > 0.0
            return (esym.IfThenElse(gate, fx, zero),
                    esym.IfThenElse(gate, -sg * fv * hp + fy * c, zero),
                    esym.IfThenElse(gate, fv + sg * fy * sn, zero))

        def uf(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            tt = sg * displacement[1] - var["yk"]
            _, speed = symbolic_travel(profile, t * one)
            vabs = esym.max(esym.abs(speed), esym.Real(0.1))
            vs = direction * vabs
            f = [contact_point(b, tt, displacement, velocity, vabs, vs) for b in branches]
            # spring convention: the connector applies −(returned vector) to the wheel
            return [-sum((fb[k] for fb in f[1:]), f[0][k]) for k in range(3)]

        self.user_function = (CreateSymbolicUserFunction(mbs, uf, "springForceUserFunction",
                                                         itemTypeName="ObjectConnectorCartesianSpringDamper"),
                              self.conv_y, self.conv_z)

    def set_segment(self, k: int) -> None:
        """Load the table coefficients of grid segment k."""
        for name, val in zip(self.names, self.table.coefficients[k]):
            self.var[name].SetValue(float(val))


class ProfileContacts:
    """All profile-contact wheels of a model (or a rig) and their per-step explicit state.

    ``add_wheelset`` creates the two wheel laws of a wheelset (Euler-parameter node ``node``) for
    the wheel markers ``markers`` (left, right); after the :class:`trainmbs.contact.RailContact` of
    each wheel exists, ``attach`` binds it. ``update(mbs, t)`` reads every wheel's and rail point's
    position and velocity (marker outputs), and sets ψ, ψ̇, ρ̄, the table segments and the
    saturation factors; ``y`` and ``gap`` hold each wheel's lateral position relative to its rail [m]
    and its gap above the rail (negative = compression) [m] at the last update."""

    def __init__(self, table: WheelTable, settings: WheelContactSettings = WheelContactSettings()) -> None:
        self.table, self.settings = table, settings
        self.wheelsets: list[dict] = []
        self.wheels: list[tuple[ProfileWheelLaw, int, object]] = []   # law, wheel marker, RailContact
        self.y = np.zeros(0)
        self.gap = np.zeros(0)
        self._t_last = 0.0
        # per wheel, fixed at build time: side σ, direction, wheelset
        self._sigma, self._direction, self._wheelset = np.zeros(0), np.zeros((0, 1)), np.zeros(0, int)
        self.segments = np.zeros(0, int)          # each wheel's current table segment
        # per wheel and branch: N0^(1/3), |f·ξ|/N0^(2/3), cos δ, sin δ, C cos^2.5 δ
        self._explicit = np.zeros((0, table.n_branches, 5))

    def add_wheelset(self, mbs: exu.MainSystem, node: int, markers: tuple[int, int], profile, direction: int,
                     clock) -> tuple[ProfileWheelLaw, ProfileWheelLaw]:
        n = len(self.wheelsets)
        shared = {k: esym.Real(f"{k}_{id(self)}_{n}", 0.0) for k in ("psi", "psid", "rho_mean")}
        ref = np.asarray(mbs.GetNode(node)["referenceCoordinates"], float)[3:7]
        self.wheelsets.append(dict(node=node, ref=ref, shared=shared, index=-1, profile=profile))
        laws = tuple(ProfileWheelLaw(mbs, self.table, side, shared, profile, direction, clock, self.settings)
                     for side in (0, 1))
        centre = int(self.table.segments(np.array([0.0]))[0])
        for law, marker in zip(laws, markers):
            law.set_segment(centre)
            self.wheels.append((law, marker, None))
        nw = len(self.wheels)
        self.y, self.gap = np.zeros(nw), np.zeros(nw)
        self._sigma = np.array([w.sigma for w, _, _ in self.wheels])
        self._direction = np.array([[w.direction] for w, _, _ in self.wheels], float)
        self._wheelset = np.repeat(np.arange(len(self.wheelsets)), 2)
        self.segments = np.append(self.segments, [centre, centre])
        self._explicit = np.zeros((nw, self.table.n_branches, 5))
        return laws

    def attach(self, law: ProfileWheelLaw, rail_contact) -> None:
        """Bind the rail contact that carries ``law``."""
        for i, (w, m, _) in enumerate(self.wheels):
            if w is law:
                self.wheels[i] = (w, m, rail_contact)

    def update(self, mbs: exu.MainSystem, t: float) -> None:
        pos_t, vel_t = exu.OutputVariableType.Position, exu.OutputVariableType.Velocity
        nw = len(self.wheels)
        rel = np.empty((nw, 3))
        vrel = np.empty((nw, 3))
        for i, (law, marker, rc) in enumerate(self.wheels):
            rm = rc.point.bridge_marker if rc.on_bridge else rc.ground_marker
            rel[i] = np.asarray(mbs.GetMarkerOutput(marker, pos_t)) - mbs.GetMarkerOutput(rm, pos_t)
            vrel[i] = np.asarray(mbs.GetMarkerOutput(marker, vel_t)) - mbs.GetMarkerOutput(rm, vel_t)
            rel[i, 1] -= rc.ry
            rel[i, 2] -= rc.offset_z + rc.r
            vrel[i, 1] -= rc._conv[0]
            vrel[i, 2] -= rc._conv[1]
        q = np.asarray(mbs.systemData.GetODE2Coordinates())
        qd = np.asarray(mbs.systemData.GetODE2Coordinates_t())
        tab, sigma, direction, per = self.table, self._sigma, self._direction, self._wheelset
        u = sigma * rel[:, 1]
        # the segment where the wheel will be in the middle of the coming step (less extrapolation)
        h = min(max(t - self._t_last, 0.0), 0.01)            # the step (from the last update)
        self._t_last = t
        seg = tab.segments(u + 0.5 * h * sigma * vrel[:, 1])
        for i in np.nonzero(seg != self.segments)[0]:
            self.wheels[i][0].set_segment(int(seg[i]))
        self.segments = seg
        v = tab.branch_values(u, seg)                          # (wheel, branch)
        pen = np.maximum(v["height"] - rel[:, 2:3], 0.0)
        cos, sin = np.cos(v["delta"]), np.sin(v["delta"])
        normal = v["C"] * cos ** 1.5 * pen ** 1.5
        f11 = v["k11"] * normal ** (2.0 / 3.0)
        self.y, self.gap = rel[:, 1], rel[:, 2] - v["height"].max(axis=1)
        state = np.empty((len(self.wheelsets), 4))           # ψ, ψ̇, ρ̄, speed per wheelset
        for k, ws in enumerate(self.wheelsets):
            i = ws["index"]
            if i < 0:
                i = ws["index"] = int(mbs.GetNodeODE2Index(ws["node"]))
            e0, e1, e2, e3 = ws["ref"] + q[i + 3:i + 7]
            d0, d1, d2, d3 = qd[i + 3:i + 7]
            w = slice(2 * k, 2 * k + 2)
            den = f11[w].sum()
            state[k] = (np.arctan2(2 * (e0 * e3 + e1 * e2), 1 - 2 * (e2 * e2 + e3 * e3)),
                        2 * (-e3 * d0 - e2 * d1 + e1 * d2 + e0 * d3),
                        (f11[w] * v["rho"][w]).sum() / den if den > 0 else 0.0,
                        ws["profile"].velocity(t))
            for name, value in zip(("psi", "psid", "rho_mean"), state[k]):
                ws["shared"][name].SetValue(float(value))
        psi, psid, rho_mean, speed = (state[per, j:j + 1] for j in range(4))
        vabs = np.maximum(np.abs(speed), 0.1)
        vs = direction * vabs
        xi_x = (vrel[:, 0:1] - vs * (1.0 + v["rho"] - rho_mean)) / vabs
        xi_y = (vrel[:, 1:2] - vs * psi) / (vabs * cos)
        spin = psid * cos / vabs - (sigma[:, None] * direction / tab.radius) * sin
        m0 = normal ** (1.0 / 3.0)
        creep = np.hypot(v["k11"] * xi_x, v["k22"] * xi_y + direction * v["k23"] * m0 * spin)
        new = np.stack([m0, creep, cos, sin, v["C"] * cos ** 2.5], axis=-1)
        changed = np.abs(new - self._explicit) > 1e-6 * (np.abs(new) + 1e-3)
        for i, k, j in zip(*np.nonzero(changed)):
            law = self.wheels[i][0]
            (law.m0, law.creep, law.cos, law.sin, law.kv)[j][k].SetValue(float(new[i, k, j]))
        self._explicit = np.where(changed, new, self._explicit)

    def derailed(self) -> int | None:
        """Index of a wheel whose flange tip has passed the rail crown, if any."""
        over = np.nonzero(self._sigma * self.y > self.table.y_derail)[0]
        return int(over[0]) if over.size else None
