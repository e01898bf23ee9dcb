"""Contact geometry of a rigid wheelset on a straight track vs lateral shift, and Hertz ellipses.

For each lateral displacement y of the wheelset (track frame: Y to the LEFT, Z up; zero yaw) the
wheelset roll φ and axle height z are solved so that the minimum vertical gap between wheel and rail is
zero on both sides. Roll convention: φ > 0 lifts the left wheel (right-hand rotation about the forward
track axis X). The roll is solved, not set to zero, because a rigid wheelset shifted sideways rolls
until both wheels touch; with zero roll one wheel would lift off its rail and Δr = r_L − r_R
(and the EN 15302 conicity from it) would not be that of the running wheelset (``roll=False`` keeps the
unrolled table for checks against cones). With zero yaw the contact lies in the axle's vertical plane,
where a wheel (a body of revolution) is exactly its generating profile, so the 2-D profile search is
exact. Vertical-gap minima are
contact points (equal slopes) when the gap is zero.

Per side (index 0 = left, 1 = right) the table holds the contact point on the wheel (lateral coordinate
from the tape circle) and on the rail (own coordinate u), rolling radius r, contact angle δ (angle of the
common tangent to the track plane, positive when rising towards the field side), the lateral profile
curvatures, the Hertz curvature sums A (rolling direction: cos α / r, Meusnier, α = profile angle to the
axle) and B (lateral), the Hertz semi-axes per N^{1/3} and the Hertz constant G (δ_H = G·N^{2/3},
Johnson 1985 / data.md §3.1), and a second local gap minimum (two-point, e.g. tread + flange, contact
when its gap ≤ ``two_point_tol``).
"""
from __future__ import annotations

import copy

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.special import ellipe, ellipk

from bridges.base.errors import DefinitionError
from bridges.base.schema import check, spec

from .profiles import TrackSpec, WheelProfile, s1002, standard_track, track_defaults

E_STEEL = 2.1e11   # Pa, data.md §3.1
NU_STEEL = 0.3


# ------------------------------------------------------------------------------------------ Hertz
def _ratio(m: np.ndarray) -> np.ndarray:
    """Johnson's curvature ratio (larger/smaller) as a function of m = e² of the ellipse."""
    K, E = ellipk(m), ellipe(m)
    return (E / (1.0 - m) - K) / (K - E)


def hertz(A: np.ndarray | float, B: np.ndarray | float, N: np.ndarray | float = 1.0,
          E: float = E_STEEL, nu: float = NU_STEEL) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Hertz contact of two identical elastic solids (Johnson, Contact Mechanics, 1985, §4.2).

    ``A`` [1/m]: relative curvature sum in the rolling direction x, ``B`` [1/m]: lateral (y);
    ``N`` [N] normal load. Returns (a, b, δ, G): semi-axes a along x and b along y [m], approach δ [m]
    and the Hertz constant G = δ/N^{2/3} [m/N^{2/3}]. NaN where A or B is not positive.
    Eccentricity e from B/A = [E(e)/(1−e²) − K(e)]/[K(e) − E(e)] (larger over smaller curvature);
    major semi-axis³ = 3N(K−E)/(2πE*·e²·A_min), minor = major·√(1−e²), δ = 3NK/(2πE*·major),
    1/E* = 2(1−ν²)/E (data.md §3.1).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    A, B, N = np.broadcast_arrays(A, B, np.asarray(N, dtype=float))
    ok = (A > 0) & (B > 0) & np.isfinite(A) & np.isfinite(B)
    lo_c = np.where(ok, np.minimum(A, B), 1.0)
    hi_c = np.where(ok, np.maximum(A, B), 1.0)
    target = hi_c / lo_c
    # bisection in q = log10(1 − m): m from 1 − 1e-15 (very elongated) to 0 (circle)
    q_lo, q_hi = np.full(A.shape, -15.0), np.zeros(A.shape)
    for _ in range(64):
        q = 0.5 * (q_lo + q_hi)
        big = _ratio(1.0 - 10.0 ** q) > target   # too eccentric: move towards the circle
        q_lo = np.where(big, q, q_lo)
        q_hi = np.where(big, q_hi, q)
    m = 1.0 - 10.0 ** (0.5 * (q_lo + q_hi))
    m = np.where(target <= 1.0 + 1e-12, 0.0, m)
    K, Ee = ellipk(m), ellipe(m)
    e_star = E / (2.0 * (1.0 - nu ** 2))
    # K − E → π m/4 as m → 0, so (K − E)/m stays finite
    km = np.where(m > 1e-8, (K - Ee) / np.where(m > 0, m, 1.0), math.pi / 4.0)
    major = (3.0 * N * km / (2.0 * math.pi * e_star * lo_c)) ** (1.0 / 3.0)
    minor = major * np.sqrt(1.0 - m)
    delta = 3.0 * N * K / (2.0 * math.pi * e_star * major)
    x_major = A <= B          # smaller curvature in the rolling direction: long axis along x
    a = np.where(x_major, major, minor)
    b = np.where(x_major, minor, major)
    G = delta / np.where(N > 0, N, 1.0) ** (2.0 / 3.0)
    nan = ~ok
    return (np.where(nan, np.nan, a), np.where(nan, np.nan, b), np.where(nan, np.nan, delta),
            np.where(nan, np.nan, G))


# ------------------------------------------------------------------------------------- wheelsets
@dataclass(frozen=True)
class WheelsetSpec:
    """A rigid wheelset: one wheel profile on both wheels (mirrored), nominal rolling radius at the
    tape circle ``radius`` [m] and flange-back spacing [m] (inner faces; EN 13260 1360 mm)."""

    wheel: WheelProfile
    radius: float = spec(0.46, unit="m", gt=0.1, lt=1.0)
    flange_back_spacing: float = spec(1.360, unit="m", gt=0.5, lt=2.0)

    def __post_init__(self) -> None:
        check(self)

    @property
    def tape_half_spacing(self) -> float:
        """Lateral distance [m] from the wheelset centre to each tape circle."""
        return 0.5 * self.flange_back_spacing + self.wheel.tape_circle_offset


def standard_wheelset(wheel: WheelProfile | None = None) -> WheelsetSpec:
    """S1002 (or ``wheel``) wheelset with the radius and flange-back spacing of ``track.toml``."""
    t = track_defaults()
    return WheelsetSpec(wheel=wheel or s1002(), radius=t["wheel_radius"],
                        flange_back_spacing=t["flange_back_spacing"])


# --------------------------------------------------------------------------------- contact table
@dataclass(frozen=True, eq=False)
class ContactTable:
    """Contact geometry vs wheelset lateral displacement ``y`` [m] (positive to the left).

    Arrays of shape (n,) or (n, 2) with column 0 = left, 1 = right wheel: ``roll`` [rad] (positive =
    left side up), axle-centre height ``z`` [m] above the rail-top level; contact position on the wheel
    ``y_wheel`` [m] (from the tape circle, positive to the field side) and on the rail ``y_rail`` [m]
    (own coordinate, positive to the field side), in the track frame ``Y``, ``Z`` [m]; rolling radius ``r``
    [m]; contact angle ``delta`` [rad]; lateral profile curvatures ``curv_wheel``, ``curv_rail`` [1/m]
    (positive = convex); Hertz sums ``A``, ``B`` [1/m]; semi-axes per N^{1/3} ``a_coef`` (rolling) and
    ``b_coef`` (lateral) [m/N^{1/3}]; Hertz constant ``hertz_G`` [m/N^{2/3}]; second local gap minimum:
    ``gap2`` [m], ``y_wheel2`` [m], ``r2`` [m], ``delta2`` [rad] (NaN if none) and ``two_point``
    (gap2 ≤ ``two_point_tol`` [m]).
    """

    y: np.ndarray
    roll: np.ndarray
    z: np.ndarray
    y_wheel: np.ndarray
    y_rail: np.ndarray
    Y: np.ndarray
    Z: np.ndarray
    r: np.ndarray
    delta: np.ndarray
    curv_wheel: np.ndarray
    curv_rail: np.ndarray
    A: np.ndarray
    B: np.ndarray
    a_coef: np.ndarray
    b_coef: np.ndarray
    hertz_G: np.ndarray
    gap2: np.ndarray
    y_wheel2: np.ndarray
    r2: np.ndarray
    delta2: np.ndarray
    two_point: np.ndarray
    two_point_tol: float
    radius: float

    @property
    def delta_r(self) -> np.ndarray:
        """Rolling-radius difference r_L − r_R [m]."""
        return self.r[:, 0] - self.r[:, 1]

    def semi_axes(self, N: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hertz semi-axes a (rolling), b (lateral) [m] at normal load ``N`` [N] per wheel."""
        c = np.cbrt(np.asarray(N, dtype=float))
        return self.a_coef * c, self.b_coef * c

    def interp(self, name: str, y: float | np.ndarray) -> np.ndarray:
        """Linear interpolation of table column ``name`` at lateral displacement(s) ``y`` [m]."""
        data = getattr(self, name)
        y = np.asarray(y, dtype=float)
        if data.ndim == 1:
            return np.interp(y, self.y, data)
        return np.stack([np.interp(y, self.y, data[:, k]) for k in range(data.shape[1])], axis=-1)

    def two_point_ranges(self, side: int) -> list[tuple[float, float]]:
        """Closed y intervals [m] of the table where wheel ``side`` (0 left, 1 right) has two-point
        contact."""
        flag = self.two_point[:, side]
        out, start = [], None
        for i, f in enumerate(flag):
            if f and start is None:
                start = i
            if not f and start is not None:
                out.append((float(self.y[start]), float(self.y[i - 1])))
                start = None
        if start is not None:
            out.append((float(self.y[start]), float(self.y[-1])))
        return out


class _Side:
    """Sampled wheel of one side and its rail, in the track frame."""

    def __init__(self, ws: WheelsetSpec, track: TrackSpec, side: int, ds: float) -> None:
        w = ws.wheel
        lo = w.y_min + (5e-4 if w.has_flange else 0.0)  # keep off the vertical tangent of the flange back
        self.S = np.arange(lo, w.y_max + 0.5 * ds, ds)
        self.S = self.S[self.S <= w.y_max]
        self.zw = w.z(self.S)
        with np.errstate(all="ignore"):
            self.zp = w.slope(self.S)
        self.r0, self.d = ws.radius, ws.tape_half_spacing
        self.r = ws.radius + self.zw
        sign = 1.0 if side == 0 else -1.0
        self.sign = sign
        self.s = sign * (ws.tape_half_spacing + self.S)
        Yr, Zr, ur = track.rail_surface("left" if side == 0 else "right")
        self.Yr, self.Zr, self.ur = Yr, Zr, ur
        self.dZr = np.gradient(Zr, Yr)
        self.wheel = w
        self.rail = track.rail
        self.ds = ds

    def part(self, lo: float, hi: float) -> "_Side":
        """The same wheel restricted to the profile points lo ≤ S < hi [m] (one contact branch,
        e.g. tread or flange, of a two-point contact)."""
        out = copy.copy(self)
        keep = (self.S >= lo) & (self.S < hi)
        out.S, out.zw, out.zp, out.r, out.s = (a[keep] for a in (self.S, self.zw, self.zp, self.r, self.s))
        return out

    def gaps(self, y: np.ndarray, phi: np.ndarray, zc: np.ndarray | float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Vertical gaps (n_y, n_S) [m] and the wheel points' Y."""
        c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
        Y = y[:, None] + self.s[None, :] * c + self.r[None, :] * s
        Z = np.asarray(zc).reshape(-1, 1) + self.s[None, :] * s - self.r[None, :] * c
        Zr = np.interp(Y, self.Yr, self.Zr, left=np.nan, right=np.nan)
        g = Z - Zr
        return np.where(np.isfinite(g), g, np.inf), Y

    def min_gap(self, y: np.ndarray, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Minimum gap at zc = 0 and its derivative with respect to roll (envelope theorem)."""
        g, Y = self.gaps(y, phi)
        j = np.argmin(g, axis=1)
        rows = np.arange(len(y))
        m = g[rows, j]
        sj, rj = self.s[j], self.r[j]
        slope = np.interp(Y[rows, j], self.Yr, self.dZr)
        c, s = np.cos(phi), np.sin(phi)
        dm = sj * c + rj * s - slope * (-sj * s + rj * c)
        return m, dm


def _refine(g: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Parabolic offset (in samples, |·| ≤ 1) of the minimum of rows of ``g`` near index ``j``."""
    n = g.shape[1]
    rows = np.arange(g.shape[0])
    jm, jp = np.clip(j - 1, 0, n - 1), np.clip(j + 1, 0, n - 1)
    g0, gm, gp = g[rows, j], g[rows, jm], g[rows, jp]
    den = gm - 2.0 * g0 + gp
    ok = (j > 0) & (j < n - 1) & np.isfinite(gm) & np.isfinite(gp) & (den > 0)
    off = np.where(ok, 0.5 * (gm - gp) / np.where(ok, den, 1.0), 0.0)
    return np.clip(off, -1.0, 1.0)


def _contact_quantities(side: _Side, S: np.ndarray, y: np.ndarray, phi: np.ndarray, zc: np.ndarray):
    """Analytic contact quantities at wheel positions ``S`` (one per row)."""
    w = side.wheel
    with np.errstate(all="ignore"):
        zw, zp, zpp = w.z(S), w.slope(S), w.d2z(S)
    r = side.r0 + zw
    s = side.sign * (side.d + S)
    c, sn = np.cos(phi), np.sin(phi)
    Y = y + s * c + r * sn
    Z = zc + s * sn - r * c
    # contact angle: profile slope in the wheelset frame dZ/ds = −zp (left) / +zp (right), plus roll
    alpha = np.arctan(-zp)                       # profile angle to the axle, rising to the field side
    delta = alpha + phi if side.sign > 0 else alpha - phi
    u = np.interp(Y, side.Yr, side.ur)
    vp, vpp = side.rail.slope(u), side.rail.d2z(u)
    curv_w = -zpp / (1.0 + zp ** 2) ** 1.5
    curv_r = -vpp / (1.0 + vp ** 2) ** 1.5
    return dict(r=r, Y=Y, Z=Z, delta=delta, alpha=alpha, u=u, curv_w=curv_w, curv_r=curv_r)


def _solve_roll(L: _Side, R: _Side, y: np.ndarray, phi_max: float = 0.03,
                tol: float = 1e-13, max_iter: int = 80) -> np.ndarray:
    """Roll φ [rad] with equal minimum gaps on both wheels (safeguarded Newton; h(φ) increasing)."""
    lo, hi = np.full(y.shape, -phi_max), np.full(y.shape, phi_max)

    def h_of(phi):
        mL, dL = L.min_gap(y, phi)
        mR, dR = R.min_gap(y, phi)
        h = np.where(np.isinf(mL) & np.isinf(mR), 0.0, mL - mR)
        return np.nan_to_num(h, nan=0.0, posinf=1.0, neginf=-1.0), dL - dR

    h_lo, _ = h_of(lo)
    h_hi, _ = h_of(hi)
    if np.any(h_lo >= 0) or np.any(h_hi <= 0):
        bad = float(y[np.argmax((h_lo >= 0) | (h_hi <= 0))])
        raise DefinitionError("y", f"no wheelset roll within ±{phi_max} rad puts both wheels on the rails "
                              f"at y = {bad:g} m", "lateral shifts that keep both wheels over the rail heads")
    phi = np.zeros(y.shape)
    for _ in range(max_iter):
        h, dh = h_of(phi)
        if np.all(np.abs(h) < tol):
            break
        lo = np.where(h < 0, phi, lo)
        hi = np.where(h > 0, phi, hi)
        with np.errstate(all="ignore"):
            step = phi - h / dh
        good = np.isfinite(step) & (dh > 0) & (step > lo) & (step < hi)
        phi = np.where(np.abs(h) < tol, phi, np.where(good, step, 0.5 * (lo + hi)))
    return phi


def _secondary(side: _Side, g: np.ndarray, j1: np.ndarray, min_sep: float, prominence: float):
    """Second local minimum of each gap row, at least ``min_sep`` [m] from the primary along the wheel
    and separated from it by a gap rise of at least ``prominence`` [m]. Returns (index, gap)."""
    n_y, n = g.shape
    inner = (g[:, 1:-1] <= g[:, :-2]) & (g[:, 1:-1] < g[:, 2:]) & np.isfinite(g[:, 1:-1])
    idx = np.full(n_y, -1)
    gap = np.full(n_y, np.nan)
    k_sep = int(math.ceil(min_sep / side.ds))
    for i in range(n_y):
        cand = np.nonzero(inner[i])[0] + 1
        cand = cand[np.abs(cand - j1[i]) >= k_sep]
        if cand.size == 0:
            continue
        for c in cand[np.argsort(g[i, cand])]:
            a, b = sorted((int(c), int(j1[i])))
            if np.max(g[i, a:b + 1]) - g[i, c] >= prominence:
                idx[i], gap[i] = c, g[i, c]
                break
    return idx, gap


@lru_cache(maxsize=64)
def contact_table(wheelset: WheelsetSpec, track: TrackSpec, y_max: float = 0.012, dy: float = 2.5e-4,
                  roll: bool = True, two_point_tol: float = 1e-4, ds: float = 2e-5,
                  E: float = E_STEEL, nu: float = NU_STEEL) -> ContactTable:
    """Contact-geometry table for ``wheelset`` on ``track`` at y = −y_max … y_max in steps ``dy`` [m].

    ``roll``: solve the wheelset roll so that both wheels touch (otherwise roll = 0 and the wheelset
    rests on the side touching first). ``ds`` [m]: wheel sampling step (contact points are refined by a
    parabola through the three lowest samples and evaluated analytically). ``two_point_tol`` [m]:
    vertical gap of a second, separate local gap minimum (≥ 2 mm away along the wheel, rising ≥ 1 µm in
    between) below which the wheel is in two-point contact. Cached per argument set (in memory).
    """
    if not (y_max > 0 and dy > 0 and y_max / dy <= 20000):
        raise DefinitionError("dy", "bad lateral grid", "0 < dy, y_max/dy <= 20000")
    if not (0 < ds <= 5e-4):
        raise DefinitionError("ds", f"{ds!r} out of range", "0 < ds <= 5e-4 m")
    n = int(round(y_max / dy))
    y = np.linspace(-n * dy, n * dy, 2 * n + 1)
    L, R = _Side(wheelset, track, 0, ds), _Side(wheelset, track, 1, ds)
    if roll:
        phi = _solve_roll(L, R, y)
    else:
        phi = np.zeros_like(y)
    mL, _ = L.min_gap(y, phi)
    mR, _ = R.min_gap(y, phi)
    zc = -np.minimum(mL, mR)

    cols: dict[str, list[np.ndarray]] = {k: [] for k in (
        "y_wheel", "y_rail", "Y", "Z", "r", "delta", "curv_wheel", "curv_rail", "A", "B", "a_coef",
        "b_coef", "hertz_G", "gap2", "y_wheel2", "r2", "delta2", "two_point")}
    for side in (L, R):
        g, _ = side.gaps(y, phi, zc)
        j = np.argmin(g, axis=1)
        S = side.S[j] + _refine(g, j) * ds
        q = _contact_quantities(side, S, y, phi, zc)
        A = 0.5 * np.cos(q["alpha"]) / q["r"]
        B = 0.5 * (q["curv_w"] + q["curv_r"])
        a1, b1, _, G = hertz(A, B, 1.0, E, nu)
        j2, gap2 = _secondary(side, g, j, min_sep=2e-3, prominence=1e-6)
        has2 = j2 >= 0
        j2c = np.where(has2, j2, j)
        S2 = np.where(has2, side.S[j2c] + _refine(g, j2c) * ds, np.nan)
        q2 = _contact_quantities(side, np.where(has2, S2, S), y, phi, zc)
        for k, v in (("y_wheel", S), ("y_rail", q["u"]), ("Y", q["Y"]), ("Z", q["Z"]), ("r", q["r"]),
                     ("delta", q["delta"]), ("curv_wheel", q["curv_w"]), ("curv_rail", q["curv_r"]),
                     ("A", A), ("B", B), ("a_coef", a1), ("b_coef", b1), ("hertz_G", G),
                     ("gap2", gap2), ("y_wheel2", S2), ("r2", np.where(has2, q2["r"], np.nan)),
                     ("delta2", np.where(has2, q2["delta"], np.nan)),
                     ("two_point", has2 & (gap2 <= two_point_tol))):
            cols[k].append(v)
    arrays = {k: np.stack(v, axis=1) for k, v in cols.items()}
    for arr in list(arrays.values()) + [y, phi, zc]:
        arr.setflags(write=False)
    return ContactTable(y=y, roll=phi, z=zc, two_point_tol=two_point_tol, radius=wheelset.radius, **arrays)


def manchester_table(inclination: float = 0.025, **kw) -> ContactTable:
    """S1002 on 60E1 (gauge 1435 mm, flange-back 1360 mm, r0 = 0.46 m): the Manchester contact
    benchmark configuration (Shackleton & Iwnicki 2008; data.md §7)."""
    return contact_table(standard_wheelset(), standard_track(inclination), **kw)
