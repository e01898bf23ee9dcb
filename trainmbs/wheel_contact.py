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

import numba as nb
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
        h = min(max(t - self._t_last, 0.0), 0.01)            # the step (from the last update)
        self._t_last = t
        speed = np.array([abs(float(p.velocity(t))) for p in self._profiles])
        vabs = np.maximum(speed[self._ws_profile], 0.1)
        tab = self.table
        cols = np.array([_COLUMN[k] for k in LAW_COEFFICIENTS], np.int64)
        self.missed += _explicit_update(
            h, np.ascontiguousarray(rel), np.ascontiguousarray(vrel), np.asarray(psi_ws, float),
            np.asarray(psid_ws, float), vabs, self._ws_direction, self.sigma, self._wheelset, tab.y,
            tab.coefficients, cols, float(tab.radius), _MAX_DELTA, self.segments, self.active, self.coef,
            self.state, self.shared, self.yk, self.y, self.gap)

    def derailed(self) -> int | None:
        """Index of a wheel whose flange tip has passed the rail crown, if any."""
        over = np.nonzero(self.sigma * self.y > self.table.y_derail)[0]
        return int(over[0]) if over.size else None


_NBC = len(BRANCH_COEFFICIENTS)
# the columns of a branch's coefficients in a table row (after y_k), compile-time constants
(_H0, _H1, _H2, _H3, _D0, _D1, _C0, _C1, _P0, _P1, _K11, _K22, _K23) = (
    BRANCH_COEFFICIENTS.index(k) for k in ("h0", "h1", "h2", "h3", "d0", "d1", "C0", "C1", "p0", "p1", "k11", "k22", "k23"))


@nb.njit(cache=True)
def _explicit_update(h, rel, vrel, psi_ws, psid_ws, vabs, ws_dir, sigma, wheelset, ygrid, coefs, cols, radius,
                     max_delta, segments, active, coef, state, shared, yk, y, gap_out):
    """The explicit state of every wheel for the coming step (see :class:`ProfileContacts`), in
    place; returns the number of contact points found in penetration as they entered the step."""
    nw, nb = active.shape
    nseg = coefs.shape[0]
    dy = ygrid[1] - ygrid[0]
    iH0, iH1, iH2, iH3, iD0, iD1, iC0, iC1 = _H0, _H1, _H2, _H3, _D0, _D1, _C0, _C1
    iP0, iP1, iK11, iK22, iK23 = _P0, _P1, _K11, _K22, _K23
    height = np.empty((nw, nb))
    rho = np.empty((nw, nb))
    k11 = np.empty((nw, nb))
    k22 = np.empty((nw, nb))
    k23 = np.empty((nw, nb))
    cosd = np.empty((nw, nb))
    sind = np.empty((nw, nb))
    stiff = np.empty((nw, nb))
    normal = np.empty((nw, nb))
    new_active = np.zeros((nw, nb), np.bool_)
    missed = 0
    for i in range(nw):
        u = sigma[i] * rel[i, 1]
        # the segment where the wheel will be in the middle of the coming step
        ym = u + 0.5 * h * sigma[i] * vrel[i, 1]
        seg = np.searchsorted(ygrid, ym, side="right") - 1
        seg = min(max(seg, 0), nseg - 1)
        row = coefs[seg]
        tt = u - row[0]
        tc = min(max(tt, 0.0), dy)
        moved = seg != segments[i]
        top = -1e300
        for b in range(nb):
            c = 1 + b * _NBC
            hh = row[c + iH0] + tt * row[c + iH1] + tc * tc * (row[c + iH2] + tc * row[c + iH3])
            slope = row[c + iH1] + tc * (2.0 * row[c + iH2] + 3.0 * tc * row[c + iH3])
            g = rel[i, 2] - hh
            closing = abs(slope * (sigma[i] * vrel[i, 1]) - vrel[i, 2])
            act = g < 1e-4 + 4.0 * max(h, 1e-3) * closing        # GATE_GAP, GATE_STEPS
            if act and not active[i, b]:
                moved = True
                if h > 0 and g < 0:
                    missed += 1
            new_active[i, b] = act
            height[i, b] = hh
            top = max(top, hh)
            delta = min(max(row[c + iD0] + row[c + iD1] * tt, -max_delta), max_delta)
            cosd[i, b], sind[i, b] = np.cos(delta), np.sin(delta)
            stiff[i, b] = max(row[c + iC0] + row[c + iC1] * tt, 0.0)
            rho[i, b] = row[c + iP0] + row[c + iP1] * tt
            k11[i, b], k22[i, b], k23[i, b] = row[c + iK11], row[c + iK22], row[c + iK23]
            pen = max(-g, 0.0)
            normal[i, b] = stiff[i, b] * cosd[i, b] ** 1.5 * pen ** 1.5
        segments[i] = seg
        if moved:
            yk[i] = row[0]
            for b in range(nb):
                if new_active[i, b]:
                    for j in range(cols.shape[0]):
                        coef[i, b, j] = row[1 + b * _NBC + cols[j]]
        y[i] = rel[i, 1]
        gap_out[i] = rel[i, 2] - top
    # per wheelset: yaw, yaw rate, free-rolling ρ̄ (Σ f11·ξx = 0), V·sgn, 1/|V|
    nws = psi_ws.shape[0]
    rho_mean = np.zeros(nws)
    for k in range(nws):
        den = 0.0
        num = 0.0
        for i in (2 * k, 2 * k + 1):
            for b in range(nb):
                f11 = k11[i, b] * normal[i, b] ** (2.0 / 3.0)
                den += f11
                num += f11 * rho[i, b]
        rho_mean[k] = num / (den if den > 0 else 1.0)
    new = np.empty((nw, nb, 6))
    for i in range(nw):
        k = wheelset[i]
        vs, inv_v = ws_dir[k] * vabs[k], 1.0 / vabs[k]
        shared[i, 0], shared[i, 1], shared[i, 2], shared[i, 3] = psi_ws[k], rho_mean[k], vs, inv_v
        d = ws_dir[k]
        for b in range(nb):
            xi_x = (vrel[i, 0] - vs * (1.0 + rho[i, b] - rho_mean[k])) * inv_v
            xi_y = (vrel[i, 1] - vs * psi_ws[k]) * inv_v / cosd[i, b]
            spin = d * k23[i, b] * normal[i, b] ** (1.0 / 3.0) * (psid_ws[k] * cosd[i, b] * inv_v
                                                                  - (sigma[i] * d / radius) * sind[i, b])
            new[i, b, 0] = 1.0 if new_active[i, b] else 0.0
            new[i, b, 1] = cosd[i, b]
            new[i, b, 2] = sind[i, b]
            new[i, b, 3] = stiff[i, b] * cosd[i, b] ** 2.5
            new[i, b, 4] = np.hypot(k11[i, b] * xi_x, k22[i, b] * xi_y + spin)
            new[i, b, 5] = spin
    # the points not evaluated in the step keep their old values (only the gate changes); changes
    # below 1e-4 of the value, or 1e-6 of the largest of its kind, are skipped
    scale = np.zeros(6)
    for i in range(nw):
        for b in range(nb):
            for j in range(6):
                scale[j] = max(scale[j], abs(new[i, b, j]))
    for i in range(nw):
        for b in range(nb):
            active[i, b] = new_active[i, b]
            state[i, b, 0] = new[i, b, 0]
            if new_active[i, b]:
                for j in range(1, 6):
                    if abs(new[i, b, j] - state[i, b, j]) > 1e-4 * abs(new[i, b, j]) + 1e-6 * scale[j]:
                        state[i, b, j] = new[i, b, j]
    return missed
