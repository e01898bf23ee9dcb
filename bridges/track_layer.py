"""The track layer's structural model: two rails on pads, sleepers and ballast (or a slab, or a Winkler bed).

A finite-element model of a straight track segment x ∈ [x0, x1] [m] (Yang–Yau–Wu ch. 9–10; Zhai, Wang & Cai,
VSD 47(11) 2009, §2.2): two Euler–Bernoulli rails with vertical and lateral bending and Saint-Venant torsion
(no axial), Hermite-cubic elements, ``elements_per_bay`` elements between sleepers, consistent mass incl. the
torsional inertia ρ·Ip. Variants (``kind``):

* ``"ballasted"``: rail pads (vertical, lateral, roll) at every sleeper between the rail node and the rail
  seat of a rigid sleeper (lateral, vertical, roll dofs); under each rail seat a vertical and a lateral
  ballast spring/damper to the base — per sleeper end, so the ballast gives the sleeper its roll stiffness
  and, on a deck, each end follows the deck below it (deck torsion) — and optional vertical shear springs
  between neighbouring sleeper ends;
* ``"slab"``: the pads directly on the base (no sleepers, no ballast);
* ``"winkler"``: a continuous foundation (per metre, consistent foundation matrix) for validation against
  closed forms; it has no discrete base attachments.

Conventions: x along the track, y lateral, z up. Rail node dofs ``(v, w, θx, θy, θz)``: lateral, vertical
displacement [m], rotations [rad] with θz = ∂v/∂x and θy = −∂w/∂x (right-handed). Sleeper dofs
``(v, w, θx)``. Rail ``r`` runs at y = ``rail_y[r]`` = (+d/2, −d/2). Global numbering: rail r, node i,
component c → ``5·(r·n_nodes + i) + c``; sleeper j, component c → ``10·n_nodes + 3·j + c``.

Every spring/damper is one row of a sparse map G (relative displacement δ = G q, minus the base motion for
springs to the base), so K = Kᵣ + Gᵀ diag(k) G and D = Gᵀ diag(c) G, and the recovered force is k δ + c δ̇.
In train runs the layer is an Exudyn body coupled to the deck modes and the contacts by
``trainmbs.elastic_track``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numba as nb
import numpy as np
import scipy.sparse as sp

from .base.errors import DefinitionError
from .base.schema import check, from_mapping, load_toml, spec

KINDS = ("ballasted", "slab", "winkler")
RAIL_DOFS = ("v", "w", "theta_x", "theta_y", "theta_z")
SLEEPER_DOFS = ("v", "w", "theta_x")
LATERAL, VERTICAL = 0, 1


@dataclass(frozen=True)
class RailSection:
    """Rail steel and section: E, G [Pa], rho [kg/m³], A [m²], Iy (vertical bending) and Iz (lateral
    bending) [m⁴], J torsion constant [m⁴]; Ip = Iy + Iz is the polar moment for the torsional inertia;
    ``head_height`` [m] from the roll axis to the rail top (the lever of a lateral wheel force on the rail).
    Bounds: any steel, and sections up to ten times the heaviest crane rails."""
    E: float = spec(unit="Pa", gt=0, le=1e12)
    G: float = spec(unit="Pa", gt=0, le=1e12)
    rho: float = spec(unit="kg/m³", gt=0, le=25000)
    A: float = spec(unit="m²", gt=0, le=0.1)
    Iy: float = spec(unit="m⁴", gt=0, le=1e-3)
    Iz: float = spec(unit="m⁴", gt=0, le=1e-3)
    J: float = spec(unit="m⁴", gt=0, le=1e-3)
    head_height: float = spec(0.0, unit="m", ge=0, le=0.5)

    def __post_init__(self) -> None:
        check(self)

    @property
    def mass_per_length(self) -> float:
        """ρA [kg/m]."""
        return self.rho * self.A


@dataclass(frozen=True)
class SpringSet:
    """Stiffness [N/m] and damping [N·s/m] of one support element in the lateral and vertical direction,
    and in roll [N·m/rad, N·m·s/rad] (pads; zero for ballast). For the Winkler bed the same fields are per
    metre of rail [N/m², N·s/m², N·m/(rad·m), N·m·s/(rad·m)]. Bounds: 1e12 N/m is a thousand times the
    stiffest rail pad (≈ 1e9 N/m), 1e9 N·s/m far beyond any support damping."""
    k_vertical: float = spec(unit="N/m", ge=0, le=1e12)
    c_vertical: float = spec(unit="N·s/m", ge=0, le=1e9)
    k_lateral: float = spec(unit="N/m", ge=0, le=1e12)
    c_lateral: float = spec(unit="N·s/m", ge=0, le=1e9)
    k_roll: float = spec(0.0, unit="N·m/rad", ge=0, le=1e12)
    c_roll: float = spec(0.0, unit="N·m·s/rad", ge=0, le=1e9)
    k_shear: float = spec(0.0, unit="N/m", ge=0, le=1e12)
    c_shear: float = spec(0.0, unit="N·s/m", ge=0, le=1e9)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class SleeperParams:
    """Rigid sleeper: mass [kg] (lateral and vertical) and roll inertia about the track axis [kg·m²]
    (monoblock sleepers weigh 200–400 kg; the bounds allow slab segments of a few tonnes)."""
    mass: float = spec(unit="kg", gt=0, le=1e4)
    roll_inertia: float = spec(unit="kg·m²", gt=0, le=1e5)

    def __post_init__(self) -> None:
        check(self)


@dataclass(frozen=True)
class TrackLayerParams:
    """One track layer: ``kind`` in :data:`KINDS`, rail section, rail centre-line distance [m] (0.6–1.7 m
    gauges), sleeper (pad) spacing [m], pads, sleepers and ballast (``ballasted``), foundation per metre
    (``winkler``), rail elements per bay."""
    name: str
    kind: str
    rail: RailSection
    rail_distance: float = spec(1.5, unit="m", ge=0.5, le=2.5)
    sleeper_spacing: float = spec(0.6, unit="m", gt=0.1, le=2.0)
    pad: SpringSet | None = None
    sleeper: SleeperParams | None = None
    ballast: SpringSet | None = None
    foundation: SpringSet | None = None
    elements_per_bay: int = spec(2, ge=1, le=16)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise DefinitionError("track.kind", f"{self.kind!r} is unknown", f"one of {KINDS}")
        need = {"ballasted": ("pad", "sleeper", "ballast"), "slab": ("pad",), "winkler": ("foundation",)}
        for field in need[self.kind]:
            if getattr(self, field) is None:
                raise DefinitionError(f"track.{field}", f"missing for kind {self.kind!r}", "a parameter table")
        check(self)
        if int(self.elements_per_bay) != self.elements_per_bay:
            raise DefinitionError("elements_per_bay", repr(self.elements_per_bay), "an integer from 1 to 16")


def library_path() -> Path:
    """The shipped parameter library ``bridges/data/track_layers.toml``."""
    return Path(str(resources.files("bridges") / "data" / "track_layers.toml"))


@lru_cache(maxsize=8)
def _library(path: str) -> dict[str, Any]:
    return load_toml(path)


def load_track_layer(name: str, path: str | Path | None = None, **overrides: Any) -> TrackLayerParams:
    """Parameter set ``name`` from the library TOML (or ``path``); ``overrides`` replace top-level fields."""
    data = _library(str(path or library_path()))
    layers = data.get("layer", {})
    if name not in layers:
        raise DefinitionError("track.layer", f"{name!r} is not in the library", f"one of {sorted(layers)}")
    entry = {k: v for k, v in layers[name].items() if k != "description"}
    rails = data.get("rail", {})
    rail = entry.get("rail")
    if rail not in rails:
        raise DefinitionError(f"layer.{name}.rail", f"{rail!r} unknown", f"one of {sorted(rails)}")
    entry["rail"] = {k: v for k, v in rails[rail].items() if k != "source"}
    params = from_mapping(TrackLayerParams, {"name": name, **entry}, f"layer.{name}")
    return replace(params, **overrides)


# ---------------------------------------------------------------- element matrices (Euler–Bernoulli)

def _bending_k(EI: float, L: float) -> np.ndarray:
    """Hermite bending stiffness for (w1, w1', w2, w2') [N/m, N, N·m]."""
    return EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                                 [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])


def _bending_m(mu: float, L: float) -> np.ndarray:
    """Consistent Hermite matrix ∫ μ NᵀN dx for (w1, w1', w2, w2'): mass (μ = ρA) or Winkler bed (μ = k)."""
    return mu * L / 420 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                                    [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])


def _linear(a: float, L: float, stiffness: bool) -> np.ndarray:
    """Linear two-node torsion matrix: a/L [[1,−1],[−1,1]] (stiffness) or a·L/6 [[2,1],[1,2]] (mass/bed)."""
    if stiffness:
        return a / L * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return a * L / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])


# element dof columns (node a: 0–4, node b: 5–9) of each field; w' = −θy gives the sign
_LAT, _VER, _TOR = np.array([0, 4, 5, 9]), np.array([1, 3, 6, 8]), np.array([2, 7])
_VSIGN = np.array([1.0, -1.0, 1.0, -1.0])


def _element(blocks: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """10 × 10 element matrix from its lateral, vertical (in w, w') and torsion blocks."""
    lat, ver, tor = blocks
    out = np.zeros((10, 10))
    out[np.ix_(_LAT, _LAT)] = lat
    out[np.ix_(_VER, _VER)] = ver * np.outer(_VSIGN, _VSIGN)
    out[np.ix_(_TOR, _TOR)] = tor
    return out


@nb.njit(cache=True)
def rail_weights(xi: float, L: float, W: np.ndarray, dW: np.ndarray) -> None:
    """Weights W (3 × 10) of (lateral, vertical, roll) of a rail point at ξ ∈ [0, 1] of an element of
    length L [m] on the element's 10 coordinates (node a: 0–4, node b: 5–9), and their x-derivatives dW
    [1/m]: Hermite cubics for (v, θz) and (w, −θy), linear for θx. Compiled: the contact placement calls
    it per contact and step (``trainmbs.contact_kernel``)."""
    n = (1 - 3 * xi**2 + 2 * xi**3, L * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, L * (xi**3 - xi**2))
    dn = ((-6 * xi + 6 * xi**2) / L, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / L, 3 * xi**2 - 2 * xi)
    W[:, :] = 0.0
    dW[:, :] = 0.0
    for k in range(4):
        W[0, _LAT[k]] = n[k]
        dW[0, _LAT[k]] = dn[k]
        W[1, _VER[k]] = n[k] * _VSIGN[k]
        dW[1, _VER[k]] = dn[k] * _VSIGN[k]
    W[2, _TOR[0]], W[2, _TOR[1]] = 1.0 - xi, xi
    dW[2, _TOR[0]], dW[2, _TOR[1]] = -1.0 / L, 1.0 / L


# ---------------------------------------------------------------- the assembled model

@dataclass(frozen=True)
class SpringRows:
    """Discrete springs/dampers: δ = G q relative displacement (minus the base motion when ``to_base``),
    stiffness k [N/m or N·m/rad], damping c; x [m], y [m] of each, ``direction`` 0 lateral / 1 vertical /
    2 roll, ``primary`` the track dof each acts on (for rigid-sleeper ends the translational one)."""
    G: sp.csr_matrix
    k: np.ndarray
    c: np.ndarray
    x: np.ndarray
    y: np.ndarray
    direction: np.ndarray
    primary: np.ndarray

    def forces(self, q: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        """Element forces k δ + c δ̇ [N or N·m] (base fixed), one per row; positive = element stretched."""
        f = self.k * (self.G @ q)
        return f if qd is None else f + self.c * (self.G @ qd)


@dataclass(frozen=True)
class BaseAttachments:
    """Every spring/damper to the base: dof index (``dof``, the track dof it acts on), x [m], y offset [m],
    ``direction`` (0 lateral, 1 vertical; 2 roll for the slab's pads, k [N·m/rad], c [N·m·s/rad]), ``k``
    [N/m], ``c`` [N·s/m], and ``G`` (n_a × n, CSR) the exact
    track-side displacement G q at each attachment (a single 1 at ``dof`` except at rigid-sleeper ends,
    where it is w + y θx). With base motion u_b the force on the base is k(G q − u_b) + c(G q̇ − u̇_b), and
    the track equations gain Gᵀ(k u_b + c u̇_b) on the right-hand side (K, D already hold Gᵀ diag(k, c) G)."""
    dof: np.ndarray
    x: np.ndarray
    y: np.ndarray
    direction: np.ndarray
    k: np.ndarray
    c: np.ndarray
    G: sp.csr_matrix


@dataclass(frozen=True)
class TrackLayer:
    """Assembled track segment (base fixed). ``M, K, D``: n × n CSR [kg, N/m, N·s/m and rotational units].
    ``node_x`` (n_nodes,) rail node positions [m]; ``sleeper_x`` (n_sleepers,) support positions [m];
    ``rail_y`` (2,) [m]; ``dof_table`` (n, 4) int: (kind 0 rail / 1 sleeper, rail or −1, node or sleeper
    index, component); ``pads``, ``ballast``, ``shear``: :class:`SpringRows` for force recovery;
    ``base_attachments``: :class:`BaseAttachments`."""
    params: TrackLayerParams
    x0: float
    x1: float
    node_x: np.ndarray
    sleeper_x: np.ndarray
    rail_y: np.ndarray
    M: sp.csr_matrix
    K: sp.csr_matrix
    D: sp.csr_matrix
    dof_table: np.ndarray
    pads: SpringRows
    ballast: SpringRows
    shear: SpringRows
    base_attachments: BaseAttachments

    @property
    def n_dofs(self) -> int:
        return self.M.shape[0]

    @property
    def n_nodes(self) -> int:
        return len(self.node_x)

    def rail_dof(self, rail: int, node: np.ndarray | int, component: int) -> np.ndarray | int:
        """Global index of rail ``rail`` node ``node`` component ``component`` (see :data:`RAIL_DOFS`)."""
        return 5 * (rail * self.n_nodes + np.asarray(node)) + component

    def sleeper_dof(self, sleeper: np.ndarray | int, component: int) -> np.ndarray | int:
        """Global index of sleeper ``sleeper`` component ``component`` (see :data:`SLEEPER_DOFS`)."""
        return 10 * self.n_nodes + 3 * np.asarray(sleeper) + component

    def pad_forces(self, q: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        """Pad forces [N; N·m for roll], one per row of :attr:`pads` (select by its x, y, direction)."""
        return self.pads.forces(q, qd)

    def ballast_forces(self, q: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        """Ballast forces [N] (base fixed), one per row of :attr:`ballast`; empty for slab/Winkler."""
        return self.ballast.forces(q, qd)

    def rail_point(self, rail: int, x: float) -> tuple[np.ndarray, np.ndarray]:
        """(idx (10,), W (3 × 10)): (lateral, vertical, roll) of rail ``rail`` at ``x`` [m] = W @ q[idx]
        (Hermite interpolation of v and w, linear of θx). The transpose W.T @ F distributes a point force
        (F_y, F_z, M_x) consistently onto q[idx]. The roll is linear within an element, so the kink of θx
        under a point torque is resolved only at nodes (peak roll low by up to ~8 % mid-element at Le = 0.275 m)."""
        if rail not in (0, 1):
            raise DefinitionError("rail", f"{rail}", "0 or 1")
        if not self.x0 - 1e-9 <= x <= self.x1 + 1e-9:
            raise DefinitionError("rail_point.x", f"{x} m is outside the track segment",
                                  f"[{self.x0}, {self.x1}] m")
        le = self.node_x[1] - self.node_x[0]
        e = min(int((x - self.x0) // le), self.n_nodes - 2)
        xi = min(max((x - self.node_x[e]) / le, 0.0), 1.0)
        W = np.zeros((3, 10))
        rail_weights(xi, le, W, np.zeros((3, 10)))
        idx = 5 * (rail * self.n_nodes + e) + np.arange(10)
        return idx, W


def _springs(rows: list[tuple], n: int) -> SpringRows:
    """SpringRows from (entries [(dof, weight), ...] arrays, k, c, x, y, direction) groups."""
    if not rows:
        e = np.zeros(0)
        return SpringRows(sp.csr_matrix((0, n)), e, e, e, e, e.astype(int), e.astype(int))
    r_, c_, v_, k, c, x, y, d, p = [], [], [], [], [], [], [], [], []
    start = 0
    for dofs, weights, kk, cc, xx, yy, dd in rows:
        m = dofs.shape[0]
        r_.append(np.repeat(start + np.arange(m), dofs.shape[1]))
        c_.append(dofs.ravel())
        v_.append(weights.ravel())
        k.append(np.full(m, kk)), c.append(np.full(m, cc)), x.append(xx), y.append(np.broadcast_to(yy, (m,)))
        d.append(np.full(m, dd)), p.append(dofs[:, 0])
        start += m
    G = sp.csr_matrix((np.concatenate(v_), (np.concatenate(r_), np.concatenate(c_))), shape=(start, n))
    G.eliminate_zeros()
    return SpringRows(G, *(np.concatenate(a) for a in (k, c, x, y)), np.concatenate(d).astype(int),
                      np.concatenate(p).astype(int))


def _add(G: sp.csr_matrix, w: np.ndarray) -> sp.csr_matrix:
    return (G.T @ sp.diags(w) @ G).tocsr()


def build_track_layer(params: TrackLayerParams, x0: float, x1: float) -> TrackLayer:
    """Assemble the track segment [x0, x1] [m]; its length must be a whole number of sleeper bays."""
    a = params.sleeper_spacing
    bays = (x1 - x0) / a
    if not x1 > x0 or abs(bays - round(bays)) > 1e-6 * max(bays, 1):
        raise DefinitionError("track.x1", f"segment [{x0}, {x1}] m is not a whole number of {a} m bays",
                              "x1 − x0 = n · sleeper_spacing, n >= 1")
    n_bays, epb = int(round(bays)), int(params.elements_per_bay)
    n_el = n_bays * epb
    nn = n_el + 1
    le = a / epb
    node_x = x0 + le * np.arange(nn)
    rail = params.rail
    has_sleepers = params.kind == "ballasted"
    n_sl = n_bays + 1 if params.kind != "winkler" else 0
    sleeper_x = x0 + a * np.arange(n_sl)
    n = 10 * nn + (3 * n_sl if has_sleepers else 0)
    rail_y = np.array([params.rail_distance / 2, -params.rail_distance / 2])

    # rail beams: identical elements, so one 10 × 10 matrix scattered over all elements of both rails
    ke = _element((_bending_k(rail.E * rail.Iz, le), _bending_k(rail.E * rail.Iy, le),
                   _linear(rail.G * rail.J, le, True)))
    me = _element((_bending_m(rail.mass_per_length, le), _bending_m(rail.mass_per_length, le),
                   _linear(rail.rho * (rail.Iy + rail.Iz), le, False)))
    first = 5 * (np.arange(2)[:, None] * nn + np.arange(n_el)[None, :]).ravel()    # node a of each element
    edofs = first[:, None] + np.arange(10)[None, :]
    rows, cols = np.repeat(edofs, 10, axis=1).ravel(), np.tile(edofs, (1, 10)).ravel()

    def scatter(mat: np.ndarray) -> sp.csr_matrix:
        return sp.csr_matrix((np.tile(mat.ravel(), len(first)), (rows, cols)), shape=(n, n))

    K, M = scatter(ke), scatter(me)
    D = sp.csr_matrix((n, n))
    if params.kind == "winkler":
        f = params.foundation
        K = K + scatter(_element((_bending_m(f.k_lateral, le), _bending_m(f.k_vertical, le),
                                  _linear(f.k_roll, le, False))))
        D = D + scatter(_element((_bending_m(f.c_lateral, le), _bending_m(f.c_vertical, le),
                                  _linear(f.c_roll, le, False))))

    seat_nodes = epb * np.arange(n_sl)
    pad_rows, ballast_rows, shear_rows = [], [], []
    if n_sl:
        p = params.pad
        for r in (0, 1):
            rd = 5 * (r * nn + seat_nodes)
            one = np.ones((n_sl, 1))
            if has_sleepers:
                s = 10 * nn + 3 * np.arange(n_sl)
                y = rail_y[r]
                lat = (np.c_[rd, s], np.c_[one, -one])
                ver = (np.c_[rd + 1, s + 1, s + 2], np.c_[one, -one, -y * one])
                rol = (np.c_[rd + 2, s + 2], np.c_[one, -one])
            else:
                lat, ver, rol = (rd[:, None], one), ((rd + 1)[:, None], one), ((rd + 2)[:, None], one)
            pad_rows += [(*lat, p.k_lateral, p.c_lateral, sleeper_x, rail_y[r], LATERAL),
                         (*ver, p.k_vertical, p.c_vertical, sleeper_x, rail_y[r], VERTICAL),
                         (*rol, p.k_roll, p.c_roll, sleeper_x, rail_y[r], 2)]
            if has_sleepers:
                b = params.ballast
                ballast_rows += [(s[:, None], one, b.k_lateral, b.c_lateral, sleeper_x, rail_y[r], LATERAL),
                                 (np.c_[s + 1, s + 2], np.c_[one, rail_y[r] * one], b.k_vertical, b.c_vertical,
                                  sleeper_x, rail_y[r], VERTICAL)]
                if b.k_shear or b.c_shear:
                    m1 = np.ones((n_sl - 1, 1))
                    shear_rows.append((np.c_[s[:-1] + 1, s[:-1] + 2, s[1:] + 1, s[1:] + 2],
                                       np.c_[m1, rail_y[r] * m1, -m1, -rail_y[r] * m1], b.k_shear, b.c_shear,
                                       0.5 * (sleeper_x[:-1] + sleeper_x[1:]), rail_y[r], VERTICAL))
        if has_sleepers:
            sl = params.sleeper
            diag = np.tile([sl.mass, sl.mass, sl.roll_inertia], n_sl)
            M = M + sp.csr_matrix((diag, (10 * nn + np.arange(3 * n_sl),) * 2), shape=(n, n))
    pads, ballast, shear = _springs(pad_rows, n), _springs(ballast_rows, n), _springs(shear_rows, n)
    for s_ in (pads, ballast, shear):
        K, D = K + _add(s_.G, s_.k), D + _add(s_.G, s_.c)
    base = ballast if has_sleepers else pads
    attachments = BaseAttachments(base.primary, base.x, base.y, base.direction, base.k, base.c, base.G)

    table = np.full((n, 4), -1, dtype=int)
    i = np.arange(10 * nn)
    table[i, 0], table[i, 1], table[i, 2], table[i, 3] = 0, i // (5 * nn), (i // 5) % nn, i % 5
    j = np.arange(10 * nn, n)
    table[j, 0], table[j, 2], table[j, 3] = 1, (j - 10 * nn) // 3, (j - 10 * nn) % 3
    return TrackLayer(params, float(x0), float(x1), node_x, sleeper_x, rail_y, M.tocsr(), K.tocsr(), D.tocsr(),
                      table, pads, ballast if has_sleepers else _springs([], n), shear, attachments)
