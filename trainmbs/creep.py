"""Tangential wheel–rail contact: Kalker linear creep coefficients and Shen–Hedrick–Elkins saturation.

Kalker's coefficients C11, C22, C23, C33 (Kalker 1967; 1990 Table E.3) are read from
``trainmbs/data/kalker.toml`` and interpolated linearly in g = a/b on the a ≤ b branch and linearly in
g = b/a on the a > b branch (a = semi-axis in the rolling direction), then linearly in ν between the
tabulated Poisson ratios (0, 0.25, 0.5).  Outside the table the values blend multiplicatively into
Kalker's asymptotes, so that the ratio table/asymptote is continuous at g = 0.1 and tends to 1 as g → 0:

* a/b → 0:  C11 = π²/(4(1−ν)),  C22 = π²/4,  C23 = π√g/(3(1−ν))·[1 + ν(ln(16/g) − 5)],
  C33 = π²/(16(1−ν)g)  (leading order; the C33 form is [M], not checked against the primary source);
* b/a → 0 (Λ = ln(16/g²)):  C11 = 2π/(g(Λ−2ν))·[1 + (3−ln 4)/(Λ−2ν)],
  C22 = 2π/(g·D)·[1 + (1−ν)(3−ln 4)/D] with D = (1−ν)Λ + 2ν,  C23 = 2π/(3g^{3/2}((1−ν)Λ − 2 + 4ν));
  C33 is held at its b/a = 0.1 value.

Creep forces (data.md §3.2, Kalker's linear theory), in the contact frame x (rolling), y (lateral),
z (contact normal, into the wheel); forces and spin moment act on the **wheel**, creepages are the
velocity of the wheel's contact particle relative to the rail's divided by the rolling speed V::

    ξx = (v_wheel,x − v_rail,x)/V,   ξy = (v_wheel,y − v_rail,y)/V,   φ = (ω_wheel,z − ω_rail,z)/V  [1/m]
    Fx = −f11·ξx
    Fy = −f22·ξy − f23·φ
    Mz =  f23·ξy − f33·φ
    f11 = G·a·b·C11, f22 = G·a·b·C22, f23 = G·(ab)^{3/2}·C23, f33 = G·(ab)²·C33

Saturation (Shen, Hedrick & Elkins 1983): F = √(Fx²+Fy²), β = F/(μN),
F' = μN(β − β²/3 + β³/27) for β ≤ 3, μN otherwise; every component, Mz included, is scaled by F'/F.
The law is C¹ at β = 3.  Pure-Python scalar versions (``*_scalar``) are the reference for a compiled
implementation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from bridges.base.errors import DefinitionError
from bridges.base.schema import load_toml

_NAMES = ("C11", "C22", "C23", "C33")


@dataclass(frozen=True)
class KalkerTable:
    """Kalker coefficient table: Poisson ratios ``nu`` (n_nu,), abscissa ``x`` (n_x,) where
    x = a/b for a ≤ b and x = 2 − b/a for a > b (so both branches are linear in their own g), and
    ``C`` (4, n_x, n_nu) for C11, C22, C23, C33 [-]."""

    nu: np.ndarray
    x: np.ndarray
    C: np.ndarray
    source: str = ""


def _rows(data: dict[str, Any], key: str, nnu: int) -> tuple[list[float], np.ndarray]:
    rows = data.get(key)
    if not isinstance(rows, list) or len(rows) < 2:
        raise DefinitionError(key, "expected a list of at least two rows {g, C11, C22, C23, C33}")
    gs, cs = [], []
    for i, r in enumerate(rows):
        path = f"{key}[{i}]"
        if not isinstance(r, dict) or set(r) != {"g", *_NAMES}:
            raise DefinitionError(path, "each row needs exactly the keys g, C11, C22, C23, C33")
        g = r["g"]
        if not isinstance(g, (int, float)) or not 0.0 < g <= 1.0:
            raise DefinitionError(f"{path}.g", f"{g!r} is out of range", "0 < g <= 1")
        vals = []
        for n in _NAMES:
            v = r[n]
            if (not isinstance(v, list) or len(v) != nnu
                    or not all(isinstance(c, (int, float)) and c > 0 for c in v)):
                raise DefinitionError(f"{path}.{n}", f"expected {nnu} positive numbers (one per nu)")
            vals.append([float(c) for c in v])
        gs.append(float(g))
        cs.append(vals)
    return gs, np.array(cs)  # (nrow, 4, nnu)


def load_kalker_table(path: str | Path | None = None) -> KalkerTable:
    """Read and validate a Kalker table in the ``kalker.toml`` layout (default: the packaged one)."""
    if path is None:
        return _default_table()
    return _parse_table(load_toml(path))


@lru_cache(maxsize=1)
def _default_table() -> KalkerTable:
    return _parse_table(load_toml(Path(str(resources.files("trainmbs") / "data" / "kalker.toml"))))


def _parse_table(data: dict[str, Any]) -> KalkerTable:
    nu = data.get("nu")
    if (not isinstance(nu, list) or len(nu) < 1
            or not all(isinstance(v, (int, float)) and 0.0 <= v <= 0.5 for v in nu)
            or any(b <= a for a, b in zip(nu, nu[1:]))):
        raise DefinitionError("nu", "expected an ascending list of Poisson ratios", "0 <= nu <= 0.5")
    g1, c1 = _rows(data, "a_le_b", len(nu))
    g2, c2 = _rows(data, "a_gt_b", len(nu))
    if any(b <= a for a, b in zip(g1, g1[1:])) or g1[-1] != 1.0:
        raise DefinitionError("a_le_b", "g = a/b must ascend and end at 1.0")
    if any(b >= a for a, b in zip(g2, g2[1:])) or g2[0] != 1.0:
        raise DefinitionError("a_gt_b", "g = b/a must start at 1.0 and descend")
    if not np.allclose(c1[-1], c2[0]):
        raise DefinitionError("a_gt_b[0]", "the circular row (g = 1) must equal a_le_b's last row")
    x = np.array(g1 + [2.0 - g for g in g2[1:]])
    C = np.concatenate([c1, c2[1:]], axis=0).transpose(1, 0, 2)  # (4, nx, nnu)
    return KalkerTable(np.array(nu, float), x, C, str(data.get("source", "")))


def _asym_small_a(g: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Kalker asymptotes for a/b = g → 0; shape (4, ...)."""
    pi = math.pi
    c11 = np.broadcast_to(pi**2 / (4.0 * (1.0 - nu)), g.shape)
    c22 = np.broadcast_to(pi**2 / 4.0, g.shape)
    c23 = pi * np.sqrt(g) / (3.0 * (1.0 - nu)) * (1.0 + nu * (np.log(16.0 / g) - 5.0))
    c33 = pi**2 / (16.0 * (1.0 - nu) * g)
    return np.stack([c11, c22, c23, c33])


def _asym_small_b(g: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Kalker asymptotes for b/a = g → 0; C33 is returned as NaN (held at the table edge)."""
    pi = math.pi
    lam = np.log(16.0 / g**2)
    k = 3.0 - math.log(4.0)
    c11 = 2.0 * pi / ((lam - 2.0 * nu) * g) * (1.0 + k / (lam - 2.0 * nu))
    d = (1.0 - nu) * lam + 2.0 * nu
    c22 = 2.0 * pi / (g * d) * (1.0 + (1.0 - nu) * k / d)
    c23 = 2.0 * pi / (3.0 * g**1.5 * ((1.0 - nu) * lam - 2.0 + 4.0 * nu))
    return np.stack([c11, c22, c23, np.full(np.broadcast_shapes(g.shape, np.shape(nu)), np.nan)])


def _table_at(table: KalkerTable, x: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Linear interpolation in x (clamped to the table) and in ν; shape (4, ...)."""
    xs = np.clip(x, table.x[0], table.x[-1])
    # per-ν columns interpolated in x: (4, n_nu, ...)
    cols = np.stack([np.stack([np.interp(xs, table.x, table.C[k, :, j]) for j in range(len(table.nu))])
                     for k in range(4)])
    if len(table.nu) == 1:
        return cols[:, 0]
    j = np.clip(np.searchsorted(table.nu, nu, side="right") - 1, 0, len(table.nu) - 2)
    n0, n1 = table.nu[j], table.nu[j + 1]
    w = (nu - n0) / (n1 - n0)
    c0 = np.take_along_axis(cols, np.broadcast_to(j, xs.shape)[None, None], axis=1)[:, 0]
    c1 = np.take_along_axis(cols, np.broadcast_to(j + 1, xs.shape)[None, None], axis=1)[:, 0]
    return (1.0 - w) * c0 + w * c1


def kalker_coefficients(a_over_b: Any, nu: float | Any,
                        table: KalkerTable | None = None) -> tuple[Any, Any, Any, Any]:
    """Kalker's linear creep coefficients (C11, C22, C23, C33) [-] for the semi-axis ratio a/b
    (a in the rolling direction) and Poisson ratio ν (Kalker 1990 Table E.3; data.md §3.2).

    Vectorised over ``a_over_b`` and ``nu`` (broadcast).  Linear in a/b for a ≤ b, in b/a for a > b,
    linear in ν between tabulated ratios; asymptotic blending outside 0.1 ≤ a/b ≤ 10 (module doc).
    """
    tab = table if table is not None else _default_table()
    r = np.asarray(a_over_b, dtype=float)
    v = np.asarray(nu, dtype=float)
    if not np.all(np.isfinite(r)) or np.any(r <= 0.0):
        raise DefinitionError("a_over_b", "semi-axis ratio must be positive and finite", "a/b > 0")
    if not np.all(np.isfinite(v)) or np.any(v < tab.nu[0]) or np.any(v > tab.nu[-1]):
        raise DefinitionError("nu", "Poisson ratio outside the table",
                              f"{tab.nu[0]:g} <= nu <= {tab.nu[-1]:g}")
    r, v = np.broadcast_arrays(r, v)
    x = np.where(r <= 1.0, r, 2.0 - 1.0 / r)
    C = _table_at(tab, x, v)
    lo = x < tab.x[0]
    if np.any(lo):
        g = np.where(lo, r, 1.0)
        g0 = np.full_like(g, tab.x[0])
        edge = _table_at(tab, g0, v)
        ratio = edge / _asym_small_a(g0, v)
        blend = _asym_small_a(g, v) * (1.0 + (ratio - 1.0) * g / g0)
        C = np.where(lo, blend, C)
    hi = x > tab.x[-1]
    if np.any(hi):
        gb = np.where(hi, 1.0 / r, 1.0)
        gb0 = np.full_like(gb, 2.0 - tab.x[-1])
        edge = _table_at(tab, np.full_like(gb, tab.x[-1]), v)
        ratio = edge / _asym_small_b(gb0, v)
        blend = _asym_small_b(gb, v) * (1.0 + (ratio - 1.0) * gb / gb0)
        blend[3] = edge[3]
        C = np.where(hi, blend, C)
    if C.shape[1:] == ():
        return tuple(float(c) for c in C)  # type: ignore[return-value]
    return C[0], C[1], C[2], C[3]


def creep_coefficients(a: Any, b: Any, G: float | Any, nu: float | Any,
                       table: KalkerTable | None = None) -> tuple[Any, Any, Any, Any]:
    """Creep coefficients f11 = G·ab·C11 [N], f22 = G·ab·C22 [N], f23 = G·(ab)^{3/2}·C23 [N·m],
    f33 = G·(ab)²·C33 [N·m²] for semi-axes a (rolling direction) and b [m] and combined shear
    modulus G [Pa] (data.md §3.2).  Vectorised."""
    a_ = np.asarray(a, dtype=float)
    b_ = np.asarray(b, dtype=float)
    if np.any(~(a_ > 0)) or np.any(~(b_ > 0)):
        raise DefinitionError("a, b", "contact semi-axes must be positive", "> 0 m")
    if np.any(~(np.asarray(G, dtype=float) > 0)):
        raise DefinitionError("G", "shear modulus must be positive", "> 0 Pa")
    c11, c22, c23, c33 = kalker_coefficients(a_ / b_, nu, table)
    ab = a_ * b_
    out = (G * ab * c11, G * ab * c22, G * ab**1.5 * c23, G * ab**2 * c33)
    if np.ndim(out[0]) == 0:
        return tuple(float(o) for o in out)  # type: ignore[return-value]
    return out


def linear_creep_forces(xi_x: Any, xi_y: Any, phi: Any,
                        f: tuple[Any, Any, Any, Any]) -> tuple[Any, Any, Any]:
    """Kalker linear creep forces on the wheel (Fx, Fy [N], Mz [N·m]) from the longitudinal and
    lateral creepages ξx, ξy [-] and spin φ [1/m] with f = (f11, f22, f23, f33); sign convention in
    the module docstring.  Vectorised (numpy broadcasting)."""
    f11, f22, f23, f33 = f
    xi_x, xi_y, phi = np.asarray(xi_x, float), np.asarray(xi_y, float), np.asarray(phi, float)
    return -f11 * xi_x, -f22 * xi_y - f23 * phi, f23 * xi_y - f33 * phi


def shen_hedrick_elkins(Fx: Any, Fy: Any, Mz: Any, N: Any, mu: float | Any) -> tuple[Any, Any, Any]:
    """Shen–Hedrick–Elkins (1983) saturation of linear creep forces [N] and spin moment [N·m] for the
    normal force N [N] and friction coefficient μ [-] (data.md §3.2).  N ≤ 0 gives zero forces.
    Vectorised (numpy broadcasting)."""
    Fx, Fy, Mz = np.asarray(Fx, float), np.asarray(Fy, float), np.asarray(Mz, float)
    muN = np.maximum(np.asarray(mu, float) * np.asarray(N, float), 0.0)
    F = np.hypot(Fx, Fy)
    with np.errstate(divide="ignore", invalid="ignore"):
        beta = np.where(muN > 0.0, F / np.where(muN > 0.0, muN, 1.0), np.inf)
        # eps = F'/F written in beta to stay finite as F -> 0
        eps_low = 1.0 - beta / 3.0 + beta**2 / 27.0
        eps_high = np.where(beta > 0.0, 1.0 / beta, 0.0)
    eps = np.where(beta <= 3.0, eps_low, eps_high)
    eps = np.where(muN > 0.0, eps, 0.0)
    return eps * Fx, eps * Fy, eps * Mz


# ---------------------------------------------------------------- scalar references (pure Python)

def linear_creep_forces_scalar(xi_x: float, xi_y: float, phi: float,
                               f11: float, f22: float, f23: float, f33: float) -> tuple[float, float, float]:
    """Pure-Python reference of :func:`linear_creep_forces` for one contact."""
    return -f11 * xi_x, -f22 * xi_y - f23 * phi, f23 * xi_y - f33 * phi


def shen_hedrick_elkins_scalar(Fx: float, Fy: float, Mz: float, N: float,
                               mu: float) -> tuple[float, float, float]:
    """Pure-Python reference of :func:`shen_hedrick_elkins` for one contact."""
    muN = mu * N
    if muN <= 0.0:
        return 0.0, 0.0, 0.0
    F = math.sqrt(Fx * Fx + Fy * Fy)
    if F == 0.0:
        return Fx, Fy, Mz
    beta = F / muN
    Fs = muN * (beta - beta * beta / 3.0 + beta**3 / 27.0) if beta <= 3.0 else muN
    eps = Fs / F
    return eps * Fx, eps * Fy, eps * Mz
