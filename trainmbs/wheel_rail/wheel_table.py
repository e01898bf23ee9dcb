"""Single-wheel contact law tables: contact geometry of one wheel on its rail vs lateral position.

The running contact treats each wheel on its own (the wheelset's roll enters through the wheel
centres' heights, not through the table). The wheel profile is split into contact branches at the
middle of every gap (> 2 mm) that the single contact point jumps over as the wheel moves across the
rail (S1002 on 60E1 at 1:40: 3.2 → −9.0 mm of the tape circle near y = 0.5 mm, tread → flange root
−17 → −30 mm near y = 5.2 mm, flange root → 70° flank −30 → −39 mm near y = 6.6 mm). Each branch is a
contact point of its own — multi-point contact: several can carry load at once and the load passes
from one to the next as the penetrations decide, where a single contact point would see a kink.

For the lateral position y of the wheel relative to its rail (y > 0 towards the wheel's flange, i.e. the
left wheel moving left) and each branch b, the wheel is lowered onto the rail at zero roll and the table
holds the rise of its centre ``height`` [m] at which branch b touches (relative to the centred tread
contact; −1 m where the branch cannot touch), its slope dh/dy = tan δ (envelope theorem: the slope of
the common tangent), the contact angle δ [rad], the rolling-radius change ρ = (r − r0)/r0 [-], the
Hertz constant G of the contact point (curvature sums A, B; Johnson 1985 §4.2, data.md §3.1) and the
Kalker creep factors k11, k22 [N^{1/3}] and k23 [m] with f11 = k11·N^{2/3}, f22 = k22·N^{2/3},
f23 = k23·N (a/b does not change with N, so the C_ij depend on y only; data.md §3.2).

Between grid points the running law uses the cubic Hermite interpolation of (height, slope), so that
the lateral force −Q·dh/dy of the inclined normal force is continuous, and linear interpolation of the
rest. Past ``y_derail`` (the flange tip over the rail crown) the wheel has climbed the rail.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..creep import kalker_coefficients
from .geometry import E_STEEL, NU_STEEL, WheelsetSpec, _contact_quantities, _refine, _Side, hertz, standard_wheelset
from .profiles import TrackSpec, standard_track

#: the steepest contact slope kept, tan 80° [-]
MAX_SLOPE = float(np.tan(np.radians(80.0)))
#: per branch and segment: height cubic (h0..h3), δ, Hertz C = G^{-3/2}, ρ (value, slope each), k11, k22, k23
BRANCH_COEFFICIENTS = ("h0", "h1", "h2", "h3", "d0", "d1", "C0", "C1", "p0", "p1", "k11", "k22", "k23")


@dataclass(frozen=True, eq=False)
class WheelTable:
    """Single-wheel contact data on the grid ``y`` [m] (lateral position relative to the rail,
    positive towards the flange), arrays (n, n_branches) for the contact branches (field side
    first): centre rise
    ``height`` [m], ``slope`` = dh/dy [-], contact angle ``delta`` [rad], ``rho`` = (r − r0)/r0 [-],
    Hertz constant ``hertz_G`` [m/N^{2/3}], Kalker factors ``k11``, ``k22`` [N^{1/3}], ``k23`` [m]
    (f = k·N^{2/3}, k23·N); nominal radius ``radius`` [m], the wheel coordinates ``splits`` [m]
    between the branches, flange-tip position ``y_derail`` [m] and the first flange contact
    ``y_flange`` [m] (where the contact point leaves the tread for the flange)."""

    y: np.ndarray
    height: np.ndarray
    slope: np.ndarray
    delta: np.ndarray
    rho: np.ndarray
    hertz_G: np.ndarray
    k11: np.ndarray
    k22: np.ndarray
    k23: np.ndarray
    radius: float
    splits: tuple[float, ...]
    y_derail: float
    y_flange: float

    def segments(self, y: np.ndarray) -> np.ndarray:
        """Grid segment index k (y_k ≤ y < y_k+1, clamped to the table) of each position y [m]."""
        return np.clip(np.searchsorted(self.y, y, side="right") - 1, 0, len(self.y) - 2)

    @property
    def n_branches(self) -> int:
        """Number of contact branches."""
        return self.height.shape[1]

    @property
    def coefficients(self) -> np.ndarray:
        """Per segment (n−1, 1 + n_branches·13): y_k, then per branch the :data:`BRANCH_COEFFICIENTS` in
        t = y − y_k: cubic Hermite height, δ, C = G^{-3/2} and ρ (value, slope) and the segment means
        of k11, k22, k23."""
        return _coefficients(self)

    def branch_values(self, y: np.ndarray, segment: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The running law's per-branch values at positions y [m], arrays (..., n_branches), on the
        grid segments ``segment`` (default: each y's own): ``height`` [m] and ``slope`` [-] of the cubic
        Hermite interpolation (its curvature terms held at the segment's ends outside it, as in the
        compiled law), linear ``delta`` [rad], Hertz stiffness ``C`` = G^{-3/2} [N/m^1.5] and ``rho``
        [-], and the segment means ``k11``, ``k22`` [N^{1/3}], ``k23`` [m]."""
        y = np.asarray(y, float)
        c = self.coefficients[self.segments(y) if segment is None else segment]
        t = (y - c[..., 0])[..., None]
        tc = np.clip(t, 0.0, self.y[1] - self.y[0])
        b = c[..., 1:].reshape(*c.shape[:-1], self.n_branches, len(BRANCH_COEFFICIENTS))
        v = {k: b[..., i] for i, k in enumerate(BRANCH_COEFFICIENTS)}
        return {"height": v["h0"] + t * v["h1"] + tc * tc * (v["h2"] + tc * v["h3"]),
                "slope": v["h1"] + tc * (2.0 * v["h2"] + 3.0 * tc * v["h3"]),
                "delta": v["d0"] + v["d1"] * t, "C": v["C0"] + v["C1"] * t, "rho": v["p0"] + v["p1"] * t,
                "k11": v["k11"], "k22": v["k22"], "k23": v["k23"]}

    def height_at(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Contact height [m] (the higher branch) and its slope [-] of the running law's cubic Hermite
        interpolation at y [m]."""
        v = self.branch_values(y)
        k = np.argmax(v["height"], axis=-1)[..., None]
        return np.take_along_axis(v["height"], k, -1)[..., 0], np.take_along_axis(v["slope"], k, -1)[..., 0]

    def contact_G(self, y: float) -> float:
        """Hertz constant [m/N^{2/3}] of the branch in contact (the highest) at y [m]."""
        i = int(np.argmin(np.abs(self.y - y)))
        return float(self.hertz_G[i, int(np.argmax(self.height[i]))])


@lru_cache(maxsize=8)
def _coefficients(tab: WheelTable) -> np.ndarray:
    y = tab.y
    d = np.diff(y)[:, None]
    h, s = tab.height, tab.slope
    dh = np.diff(h, axis=0) / d
    c2 = (3 * dh - 2 * s[:-1] - s[1:]) / d
    c3 = (s[:-1] + s[1:] - 2 * dh) / d ** 2

    def lin(v):
        return v[:-1], np.diff(v, axis=0) / d

    def mean(v):
        return 0.5 * (v[:-1] + v[1:])

    per_branch = [h[:-1], s[:-1], c2, c3, *lin(tab.delta), *lin(tab.hertz_G ** -1.5), *lin(tab.rho),
                  mean(tab.k11), mean(tab.k22), mean(tab.k23)]
    out = np.column_stack([y[:-1]] + [col[:, b] for b in range(tab.n_branches) for col in per_branch])
    out.setflags(write=False)
    return out


def _branch(side: _Side, y: np.ndarray, ds: float) -> dict[str, np.ndarray]:
    """Single-point contact of ``side`` (zero roll) at each y: height, contact point S and the
    analytic contact quantities; chunked over y to bound memory."""
    with np.errstate(invalid="ignore"):       # rows where the branch is off the rail head: inf gaps
        return _branch_rows(side, y, ds)


def _branch_rows(side: _Side, y: np.ndarray, ds: float) -> dict[str, np.ndarray]:
    heights, points, rows = [], [], []
    for chunk in np.array_split(np.arange(len(y)), max(1, len(y) // 200)):
        yc = y[chunk]
        phi = np.zeros_like(yc)
        g, _ = side.gaps(yc, phi, 0.0)
        j = np.argmin(g, axis=1)
        S = side.S[j] + _refine(g, j) * ds
        m = g[np.arange(len(yc)), j]
        rows.append(_contact_quantities(side, S, yc, phi, np.where(np.isfinite(m), -m, 0.0)))
        heights.append(-m)
        points.append(S)
    out = {k: np.concatenate([r[k] for r in rows]) for k in rows[0]}
    out["height"], out["S"] = np.concatenate(heights), np.concatenate(points)
    return out


@lru_cache(maxsize=16)
def wheel_table(wheelset: WheelsetSpec | None = None, track: TrackSpec | None = None, y_min: float = -0.03,
                y_max: float = 0.045, dy: float = 1e-4, ds: float = 2e-5, shear_modulus: float = 8.0e10,
                poisson: float = 0.28) -> WheelTable:
    """Left-wheel table of ``wheelset`` on ``track`` (default S1002 on 60E1 at 1:40, the Manchester
    configuration) on y = y_min … y_max [m] in steps ``dy``; the right wheel is its mirror image.
    ``shear_modulus`` [Pa] and ``poisson`` [-] of the Kalker coefficients (steel 8e10, 0.28)."""
    ws = wheelset or standard_wheelset()
    tr = track or standard_track()
    whole = _Side(ws, tr, 0, ds)
    y = np.arange(int(round(y_min / dy)), int(round(y_max / dy)) + 1) * dy
    single = _branch(whole, y, ds)
    if not np.all(np.isfinite(single["height"])):
        bad = float(y[np.argmax(~np.isfinite(single["height"]))])
        raise ValueError(f"wheel off the rail head at y = {bad:g} m: narrow y_min, y_max")
    # branch splits: the middles of the jumps of the contact point along the wheel
    S = single["S"]
    jump = np.nonzero(np.abs(np.diff(S)) > 2e-3)[0]
    splits = tuple(sorted(float(0.5 * (S[k] + S[k + 1])) for k in jump))
    edges = (-np.inf,) + splits + (np.inf,)
    parts = [_branch(whole.part(lo, hi), y, ds) for lo, hi in zip(edges[:-1], edges[1:])]
    i0 = int(np.argmin(np.abs(y)))
    h_ref = float(single["height"][i0])
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("height", "slope", "delta", "rho", "hertz_G", "k11", "k22", "k23")}
    for q in parts:
        ok = np.isfinite(q["height"])
        # the slope from the heights (where a branch's lowest point is its end, e.g. the tread's edge
        # at the flange root, it is not tan of the wheel's profile angle); δ = atan(slope), so the
        # normal force is normal to the branch's height curve
        # where the branch cannot touch (off the rail head) its height falls away from the nearest
        # valid one at the slope limit (continuous, with moderate cubics: a jump there would give
        # cubics that explode when Newton iterates step outside their segment)
        height = q["height"] - h_ref
        if ok.any() and not ok.all():
            iv = np.nonzero(ok)[0]
            near = iv[np.clip(np.searchsorted(iv, np.arange(len(y))), 0, len(iv) - 1)]
            left = iv[np.clip(np.searchsorted(iv, np.arange(len(y))) - 1, 0, len(iv) - 1)]
            near = np.where(np.abs(left - np.arange(len(y))) < np.abs(near - np.arange(len(y))), left, near)
            height = np.where(ok, height, height[near] - MAX_SLOPE * np.abs(y - y[near]))
        elif not ok.any():
            height = np.full(len(y), -0.1)
        # slopes beyond 80° (a flange back facing the rail) are clamped: such a point never carries load
        slope = np.clip(np.gradient(height, y), -MAX_SLOPE, MAX_SLOPE)
        A = 0.5 * np.cos(q["alpha"]) / q["r"]
        B = 0.5 * (q["curv_w"] + q["curv_r"])
        a, b, _, G = hertz(A, B, 1.0, E_STEEL, NU_STEEL)
        good = ok & np.isfinite(G)

        def fill(v):
            return np.interp(y, y[good], v[good]) if good.any() else np.full(len(y), float(np.nanmean(v)))

        a, b, G = fill(a), fill(b), fill(G)
        c11, c22, c23, _ = kalker_coefficients(a / b, poisson)
        ab = a * b
        cols["height"].append(height)
        cols["slope"].append(slope)
        cols["delta"].append(np.arctan(slope))
        cols["rho"].append(fill((q["r"] - ws.radius) / ws.radius))
        cols["hertz_G"].append(G)
        cols["k11"].append(shear_modulus * ab * c11)
        cols["k22"].append(shear_modulus * ab * c22)
        cols["k23"].append(shear_modulus * ab ** 1.5 * c23)
    arrays = {k: np.stack(v, axis=1) for k, v in cols.items()}
    for arr in arrays.values():
        arr.setflags(write=False)
    big = jump[np.argmax(np.abs(np.diff(S))[jump])] if jump.size and ws.wheel.has_flange else None
    return WheelTable(y=y, radius=ws.radius, splits=splits, y_derail=float(y[int(np.argmax(single["height"]))]),
                      y_flange=float(y[big + 1]) if big is not None else float(y[-1]), **arrays)
