"""Per-wheel profile contact: normal and creep forces of each wheel in its own contact plane.

The law is evaluated for all wheels in the contact element (``trainmbs.profile_kernel``); this
module holds its per-step explicit state (:class:`ProfileContacts`). Every wheel's contact (wheel
centre ↔ the moving rail point on the deck or the approach track) carries the whole wheel–rail force, so its reaction reaches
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

The saturation bounds the creep force vector, |F| ≤ μN of the step (friction circle): at full
sliding |F| = μN along the step's creepage.

Explicit from the step start (:class:`ProfileContacts`, vectorised over all wheels): ψ, ψ̇, ρ̄, the
speed V, the table segment, each contact point's angle δ and Hertz stiffness C cos^2.5 δ (slowly
varying along a branch; the slope h′ of the lateral force and the penetration are the step's), its
creepage magnitude |f·ξ|/N^{2/3} of the saturation (evaluated with the same formulas) and its spin
term f23·φ/N^{2/3}; implicit in the step: the positions and velocities, hence the normal forces N,
the creepages and the creep forces ε·f(N)·ξ with ε of the step's N, and the bound μN/|f·ξ| of the
step's creepage. Only contact points whose gap at the step start is small enough to close within
the step are evaluated (a gate set per step, :data:`GATE_GAP`; the others cost a comparison). The
spin moment about the contact normal is not applied (the contact carries forces only).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .wheel_rail.wheel_table import BRANCH_COEFFICIENTS, MAX_SLOPE, WheelTable


@dataclass(frozen=True)
class WheelContactSettings:
    """Friction coefficient μ [-] of the creep saturation and the contact damping cz [N·s/m] of the
    penetration rate (per contact point, ramped in over the first 10 µm of penetration; its force
    acts, like the normal force, with the vertical part cz·ṗ and the lateral part −σ h′ cz·ṗ)."""

    friction: float = 0.3
    damping: float = 0.0


#: the segment coefficients the law reads (set when a wheel changes segment)
LAW_COEFFICIENTS = ("h0", "h1", "h2", "h3", "p0", "p1", "k11", "k22")
#: each contact point's explicit state from the step start (set every step)
EXPLICIT = ("active", "cos", "sin", "kv", "creep", "spin")
#: a contact point is evaluated in the step while its gap at the step start is below
#: GATE_GAP + GATE_STEPS · h · (its closing rate) [m]: it cannot close a wider gap within the step
GATE_GAP, GATE_STEPS = 1e-4, 4.0
_COLUMN = {k: BRANCH_COEFFICIENTS.index(k) for k in LAW_COEFFICIENTS}   # their columns in a table row
_MAX_DELTA = float(np.arctan(MAX_SLOPE))     # the table's steepest contact angle [rad]


class ProfileContacts:
    """All profile-contact wheels of a model (or a rig) and their per-step explicit state, as the
    arrays the contact element's kernel reads (``trainmbs.profile_kernel``, indexed by wheel).

    ``add_wheelset`` registers a wheelset's two wheels (left, right) with its travel direction and
    speed profile. ``update(t, rel, vrel, psi, psid)`` takes every wheel's position and velocity
    relative to its rail point (the contact connector's displacement and its velocity less the
    convective rail rates), and each wheelset's yaw ψ [rad] and yaw rate [rad/s] at the step start,
    and sets ψ, ρ̄, the speed, the table segments, which contact points the step evaluates and their
    explicit state; ``y`` and ``gap`` hold each wheel's lateral position relative to its rail [m]
    and its gap above the rail (negative = compression) [m] at the last update."""

    def __init__(self, table: WheelTable, settings: WheelContactSettings = WheelContactSettings()) -> None:
        self.table, self.settings = table, settings
        nb = table.n_branches
        self.n_wheelsets = 0
        self.y = np.zeros(0)
        self.gap = np.zeros(0)
        self._t_last = 0.0
        self.sigma = np.zeros(0)                  # per wheel: +1 left, −1 right
        self._direction, self._wheelset = np.zeros((0, 1)), np.zeros(0, int)
        self.segments = np.zeros(0, int)          # each wheel's current table segment
        self.active = np.zeros((0, nb), bool)     # contact points evaluated in the step
        self.missed = 0           # contact points found in penetration when they entered the step
        self._ws_direction, self._ws_profile = np.zeros(0), np.zeros(0, int)
        self._profiles: list = []
        # the kernel's arrays (per wheel)
        self.coef = np.zeros((0, nb, len(LAW_COEFFICIENTS)))
        self.state = np.zeros((0, nb, len(EXPLICIT)))
        self.shared = np.zeros((0, 4))
        self.yk = np.zeros(0)

    @property
    def scalars(self) -> tuple[float, float, float]:
        """μ, contact damping c_z [N·s/m] and the table step [m] of the kernel."""
        return self.settings.friction, self.settings.damping, float(self.table.y[1] - self.table.y[0])

    def add_wheelset(self, profile, direction: int) -> tuple[int, int]:
        """Register a wheelset running with speed ``profile`` in ``direction``; its wheel indices."""
        n = self.n_wheelsets
        self.n_wheelsets += 1
        self._ws_direction = np.append(self._ws_direction, float(direction))
        known = [k for k, p in enumerate(self._profiles) if p is profile]
        if not known:
            self._profiles.append(profile)
        self._ws_profile = np.append(self._ws_profile, known[0] if known else len(self._profiles) - 1)
        centre = int(self.table.segments(np.array([0.0]))[0])
        nw0 = len(self.sigma)
        self.sigma = np.append(self.sigma, [1.0, -1.0])
        self._wheelset = np.append(self._wheelset, [n, n]).astype(int)
        self._direction = self._ws_direction[self._wheelset][:, None]
        self.segments = np.append(self.segments, [centre, centre]).astype(int)
        nw, nb = len(self.sigma), self.table.n_branches
        self.y, self.gap = np.zeros(nw), np.zeros(nw)
        self.active = np.vstack([self.active, np.zeros((2, nb), bool)])
        self.coef = np.concatenate([self.coef, np.zeros((2, nb, len(LAW_COEFFICIENTS)))])
        self.state = np.concatenate([self.state, np.zeros((2, nb, len(EXPLICIT)))])
        self.state[nw0:, :, EXPLICIT.index("cos")] = 1.0
        self.shared = np.vstack([self.shared, np.zeros((2, 4))])
        self.yk = np.append(self.yk, [0.0, 0.0])
        self._set_coefficients(np.arange(nw0, nw), np.ones((2, nb), bool))
        return nw0, nw0 + 1

    def _set_coefficients(self, wheels: np.ndarray, branches: np.ndarray) -> None:
        """Load y_k and the law's coefficients of each wheel's current segment into the kernel's
        arrays, for the branches flagged in ``branches`` (wheels × branches)."""
        rows = self.table.coefficients[self.segments[wheels]]
        nc = len(BRANCH_COEFFICIENTS)
        self.yk[wheels] = rows[:, 0]
        cols = np.array([_COLUMN[k] for k in LAW_COEFFICIENTS])
        for b in range(self.table.n_branches):
            sel = branches[:, b]
            if np.any(sel):
                w = wheels[sel]
                self.coef[w, b, :] = rows[sel][:, 1 + b * nc + cols]

    def update(self, t: float, rel: np.ndarray, vrel: np.ndarray, psi_ws: np.ndarray, psid_ws: np.ndarray) -> None:
        tab, sigma, direction, per = self.table, self.sigma, self._direction, self._wheelset
        u = sigma * rel[:, 1]
        # the segment where the wheel will be in the middle of the coming step (less extrapolation)
        h = min(max(t - self._t_last, 0.0), 0.01)            # the step (from the last update)
        self._t_last = t
        seg = tab.segments(u + 0.5 * h * sigma * vrel[:, 1])
        v = tab.branch_values(u, seg)                          # (wheel, branch)
        gap = rel[:, 2:3] - v["height"]
        # contact points that can touch within the step (closing rate = −d gap/dt)
        closing = np.abs(v["slope"] * (sigma * vrel[:, 1])[:, None] - vrel[:, 2:3])
        active = gap < GATE_GAP + GATE_STEPS * max(h, 1e-3) * closing
        # a contact point entering the step already in penetration was missed by the gate
        if h > 0:
            self.missed += int(np.count_nonzero(active & ~self.active & (gap < 0)))
        # coefficients of the new segment, or of a contact point coming into the step
        moved = (seg != self.segments) | np.any(active & ~self.active, axis=1)
        self.segments, self.active = seg, active
        if np.any(moved):
            idx = np.nonzero(moved)[0]
            self._set_coefficients(idx, active[idx])
        pen = np.maximum(-gap, 0.0)
        # (a wheel beyond the table's ends, e.g. derailing, gets its end values continued linearly:
        # held within the table's range of contact angles and to non-negative stiffnesses)
        delta = np.clip(v["delta"], -_MAX_DELTA, _MAX_DELTA)
        cos, sin, stiff = np.cos(delta), np.sin(delta), np.maximum(v["C"], 0.0)
        normal = stiff * cos ** 1.5 * pen ** 1.5
        f11 = v["k11"] * normal ** (2.0 / 3.0)
        self.y, self.gap = rel[:, 1], rel[:, 2] - v["height"].max(axis=1)
        # per wheelset: yaw ψ and rate ψ̇, free-rolling ρ̄ (Σ f11·ξx = 0), the forward speed's
        # V·sgn and 1/|V|
        den = f11.reshape(-1, 2 * f11.shape[1]).sum(axis=1)
        speed = np.array([abs(float(p.velocity(t))) for p in self._profiles])
        vabs = np.maximum(speed[self._ws_profile], 0.1)
        state = np.stack([psi_ws, psid_ws,
                          (f11 * v["rho"]).reshape(len(den), -1).sum(axis=1) / np.where(den > 0, den, 1.0),
                          self._ws_direction * vabs, 1.0 / vabs], axis=1)
        self.shared[:] = state[per][:, [0, 2, 3, 4]]
        psi, psid, rho_mean, vs, inv_v = (state[per, j:j + 1] for j in range(5))
        xi_x = (vrel[:, 0:1] - vs * (1.0 + v["rho"] - rho_mean)) * inv_v
        xi_y = (vrel[:, 1:2] - vs * psi) * inv_v / cos
        spin = direction * v["k23"] * normal ** (1.0 / 3.0) * (psid * cos * inv_v
                                                              - (sigma[:, None] * direction / tab.radius) * sin)
        creep = np.hypot(v["k11"] * xi_x, v["k22"] * xi_y + spin)
        new = np.stack([active.astype(float), cos, sin, stiff * cos ** 2.5, creep, spin], axis=-1)
        # the points not evaluated in the step keep their old values (only the gate changes)
        # (changes below 1e-4 of the value, or 1e-6 of the largest of its kind, are skipped)
        scale = np.abs(new).max(axis=(0, 1))
        changed = (np.abs(new - self.state) > 1e-4 * np.abs(new) + 1e-6 * scale) & active[..., None]
        changed[..., 0] = new[..., 0] != self.state[..., 0]
        self.state[:] = np.where(changed, new, self.state)

    def derailed(self) -> int | None:
        """Index of a wheel whose flange tip has passed the rail crown, if any."""
        over = np.nonzero(self.sigma * self.y > self.table.y_derail)[0]
        return int(over[0]) if over.size else None
