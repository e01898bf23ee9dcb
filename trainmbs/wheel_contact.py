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
* creep forces Fx = −f11 ξx, Fy = −f22 ξy − f23 φ with f = k(u)·N^{2/3} (f23 = k23·N), saturated by
  Shen–Hedrick–Elkins at μN (``trainmbs.creep``), Fy acting along the contact plane's lateral
  tangent (0, cos δ, σ sin δ): its vertical part is what makes a flanging wheel with a positive
  angle of attack climb at Nadal's Y/Q.

The spin moment about the contact normal is not applied (a Cartesian connector carries forces only).
The table's coefficients are exchanged (named symbolic variables) only when a wheel enters another grid
segment; ψ and ψ̇ are set every step.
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


class WheelsetState:
    """Yaw ψ [rad], yaw rate ψ̇ [rad/s] of one wheelset (Euler-parameter node) and its free-rolling
    rolling-radius change ρ̄ = Σ f11 ρ / Σ f11 [-] over the loaded contact points of both wheels (from
    the step start), as named symbolic variables shared by its two wheel laws. The spin is kinematic
    at Ω = V(1 + ρ̄)/r0: the longitudinal creep forces of the wheelset sum to zero (a free, not
    braked or driven, wheelset whatever its mean rolling radius)."""

    def __init__(self, mbs: exu.MainSystem, node: int) -> None:
        n = id(self)
        self.psi, self.psid = esym.Real(f"psi_{n}", 0.0), esym.Real(f"psid_{n}", 0.0)
        self.rho_mean = esym.Real(f"rhom_{n}", 0.0)
        self.mbs, self.node = mbs, node
        self.ref = np.asarray(mbs.GetNode(node)["referenceCoordinates"], float)[3:7]
        self._index = -1

    @property
    def index(self) -> int:
        if self._index < 0:
            self._index = int(self.mbs.GetNodeODE2Index(self.node))
        return self._index

    def update(self, q: np.ndarray, qd: np.ndarray, rolling: list[tuple[float, float]]) -> tuple[float, float]:
        """Set ψ, ψ̇ from the coordinates q and velocities qd of the system and ρ̄ = Σ f11 ρ / Σ f11
        [-] from the wheels' (Σ f11 ρ, Σ f11) (:meth:`ProfileWheelLaw.place`)."""
        num, den = sum(r[0] for r in rolling), sum(r[1] for r in rolling)
        self.rho_mean.SetValue(num / den if den > 0 else 0.0)
        i = self.index
        e0, e1, e2, e3 = self.ref + q[i + 3:i + 7]
        d0, d1, d2, d3 = qd[i + 3:i + 7]
        psi = float(np.arctan2(2 * (e0 * e3 + e1 * e2), 1 - 2 * (e2 * e2 + e3 * e3)))
        psid = float(2 * (-e3 * d0 - e2 * d1 + e1 * d2 + e0 * d3))
        self.psi.SetValue(psi)
        self.psid.SetValue(psid)
        return psi, psid


class ProfileWheelLaw:
    """The compiled contact law of one wheel (side σ = +1 left, −1 right) on the table ``table``:
    one contact point per branch of the table (tread, flange root, flank: multi-point contact), each
    with its own normal and creep force; ``user_function`` is what
    :class:`trainmbs.contact.RailContact` takes."""

    def __init__(self, mbs: exu.MainSystem, table: WheelTable, side: int, yaw: WheelsetState, profile,
                 direction: int, clock, settings: WheelContactSettings = WheelContactSettings()) -> None:
        n = id(self)
        self.table, self.sigma, self.yaw = table, 1.0 if side == 0 else -1.0, yaw
        branches = range(table.n_branches)
        self.names = ["yk"] + [f"{k}_{b}" for b in branches for k in BRANCH_COEFFICIENTS]
        self.var = {k: esym.Real(f"{k}_{n}", 0.0) for k in self.names}
        self.conv_y, self.conv_z = esym.Real(f"wcy_{n}", 0.0), esym.Real(f"wcz_{n}", 0.0)
        self.segment = -1
        self.y = 0.0
        sg, r0, mu = self.sigma, table.radius, settings.friction
        conv_y, conv_z, cz = self.conv_y, self.conv_z, settings.damping
        one = clock if clock is not None else esym.Real(1.0)
        var = self.var

        def contact_point(b, tt, displacement, velocity, vabs, vs):
            """Forces on the wheel (x, y, z) [N] of contact branch b."""
            v = {k: var[f"{k}_{b}"] for k in BRANCH_COEFFICIENTS}
            h = v["h0"] + tt * (v["h1"] + tt * (v["h2"] + tt * v["h3"]))
            hp = v["h1"] + tt * (2.0 * v["h2"] + 3.0 * tt * v["h3"])
            dz = h - displacement[2]
            delta = v["d0"] + v["d1"] * tt
            c, s = esym.cos(delta), esym.sin(delta)
            kv = (v["C0"] + v["C1"] * tt) * c ** 2.5
            pen = esym.max(dz, esym.Real(0.0))
            # damping of the penetration rate (along the contact normal: a flange contact is damped
            # laterally too), ramped in over the first 10 µm of penetration: no force jump when a
            # contact point touches (a jump stalls Newton at every two-point contact)
            rate = sg * hp * (velocity[1] - conv_y) - (velocity[2] - conv_z)
            fv = esym.IfThenElse(dz > 0.0, kv * pen ** 1.5 + cz * esym.min(pen * 1e5, esym.Real(1.0)) * rate,
                                 esym.Real(0.0))
            normal = esym.max(fv, esym.Real(0.0)) / c
            xi_x = (velocity[0] - vs * (1.0 + v["p0"] + v["p1"] * tt - yaw.rho_mean)) / vabs
            xi_y = (velocity[1] - conv_y - vs * yaw.psi) / (vabs * c)
            spin = yaw.psid * c / vabs - (sg * direction / r0) * s
            n23 = normal ** (2.0 / 3.0)
            fx = -v["k11"] * n23 * xi_x
            fy = -v["k22"] * n23 * xi_y - direction * v["k23"] * normal * spin
            beta = esym.sqrt(fx * fx + fy * fy + esym.Real(1e-12)) / (mu * normal + esym.Real(1e-9))
            eps = esym.IfThenElse(beta <= 3.0, 1.0 - beta / 3.0 + beta * beta / 27.0, 1.0 / beta) * one
            return eps * fx, -sg * fv * hp + eps * fy * c, fv + sg * eps * fy * s

        def uf(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            tt = sg * displacement[1] - var["yk"]
            _, speed = symbolic_travel(profile, t * one)
            vabs = esym.max(esym.abs(speed), esym.Real(0.1))
            vs = direction * vabs
            f = [contact_point(b, tt, displacement, velocity, vabs, vs) for b in branches]
            # spring convention: the connector applies −(returned vector) to the wheel
            return [-sum(fb[k] for fb in f) for k in range(3)]

        self.user_function = (CreateSymbolicUserFunction(mbs, uf, "springForceUserFunction",
                                                         itemTypeName="ObjectConnectorCartesianSpringDamper"),
                              self.conv_y, self.conv_z)

    def place(self, y: float, dz: float) -> tuple[float, float]:
        """Select the table segment of the wheel's lateral position y [m] relative to its rail; with
        the vertical displacement dz [m] of its connector, returns Σ f11·ρ and Σ f11 [N] over the
        contact branches (their loads from the same Hertz law), for the free-rolling ρ̄."""
        u = self.sigma * y
        k = int(self.table.segments(np.array([u]))[0])
        c = self.table.coefficients[k]
        if k != self.segment:
            for name, val in zip(self.names, c):
                self.var[name].SetValue(float(val))
            self.segment = k
        t = u - c[0]
        b = c[1:].reshape(-1, len(BRANCH_COEFFICIENTS))
        pen = np.maximum(b[:, 0] + t * (b[:, 1] + t * (b[:, 2] + t * b[:, 3])) - dz, 0.0)
        cos = np.cos(b[:, 4] + b[:, 5] * t)
        normal = (b[:, 6] + b[:, 7] * t) * cos ** 1.5 * pen ** 1.5
        f11 = b[:, 10] * normal ** (2.0 / 3.0)
        return float(f11 @ (b[:, 8] + b[:, 9] * t)), float(f11.sum())

    def derailed(self, y: float) -> bool:
        """The flange tip has passed the rail crown."""
        return self.sigma * y > self.table.y_derail
