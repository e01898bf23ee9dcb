"""3D Timoshenko beam spine of a railway deck, reduced to a :class:`ModalBasis`.

Two-node elements along x with 6 DOFs per node (ux, uy, uz, θx, θy, θz). Bending uses the
interdependent (shear-locking-free) Timoshenko interpolation (cubic deflection, quadratic rotation;
Friedman & Kosmatka 1993), axial and torsion are linear. Cross-sections are rigid: a point at
(y, z) of the section moves u = u_c + θ × r. The consistent mass and every FFRF inertia term are
integrated with the same quadrature (4 Gauss points along each element × section points that match
the area moments up to second order), so they are exact for that displacement field — not lumped.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .definition import Bearing, BridgeDefinition
from .base.errors import DefinitionError
from .modal_basis import DeckGeometry, FFRFInertia, Line, ModalBasis, Response, ffrf_from_mass_points
from .reduction import bearing_supports, craig_bampton, modal_damping, support_fixed_modes

_G, _W = np.polynomial.legendre.leggauss(4)
GAUSS_XI, GAUSS_W = 0.5 * (1.0 + _G), 0.5 * _W


@dataclass(frozen=True)
class BeamMesh:
    """Nodes (x [m]) and two-node elements of the spine; ``supports`` lists (node, Bearing)."""

    x: np.ndarray
    elements: np.ndarray
    element_span: np.ndarray
    supports: tuple[tuple[int, Bearing], ...]

    @property
    def ndof(self) -> int:
        """Number of DOFs (6 per node)."""
        return 6 * len(self.x)


def build_mesh(defn: BridgeDefinition) -> BeamMesh:
    """Nodes every ≤ ``mesh.element_length`` with an even element count per span (midspan node)."""
    xs, elems, espan, supports = [], [], [], []
    bearings = defn.bearing_list()
    x0 = 0.0
    for j, length in enumerate(defn.spans):
        n = max(4, 2 * math.ceil(length / defn.mesh.element_length / 2))
        local = x0 + np.linspace(0.0, length, n + 1)
        if defn.is_chain or j == 0:
            start = len(xs)
            xs.extend(local)
        else:
            start = len(xs) - 1
            xs.extend(local[1:])
        for e in range(n):
            elems.append((start + e, start + e + 1))
            espan.append(j)
        if defn.is_chain:
            supports += [(start, bearings[2 * j]), (start + n, bearings[2 * j + 1])]
        else:
            if j == 0:
                supports.append((start, bearings[0]))
            supports.append((start + n, bearings[j + 1]))
        x0 += length
    return BeamMesh(np.array(xs), np.array(elems), np.array(espan), tuple(supports))


@dataclass(frozen=True)
class SectionProps:
    """Beam properties: E, G [Pa]; A [m²], Iy, Iz, J [m⁴]; shear areas Ay, Az [m²]; density rho
    [kg/m³]; superimposed mass ms [kg/m] at height zs [m] spread over width ws [m]."""

    E: float
    G: float
    A: float
    Iy: float
    Iz: float
    J: float
    Ay: float
    Az: float
    rho: float
    ms: float
    zs: float
    ws: float

    @classmethod
    def of(cls, defn: BridgeDefinition) -> "SectionProps":
        """Properties of the definition's deck."""
        s, mat = defn.section, defn.material
        ay, az = s.shear_areas
        return cls(mat.E, mat.G, s.area, s.inertia_y, s.inertia_z, s.torsion_constant, ay, az,
                   mat.rho, defn.superimposed_mass, s.z_top, defn.superimposed_width or s.width)

    def mass_points(self) -> tuple[np.ndarray, np.ndarray]:
        """Section points (k × 2: y, z) [m] and masses per unit length (k) [kg/m] whose moments up to
        second order equal those of the deck plus the superimposed mass."""
        a, b = math.sqrt(self.Iz / self.A), math.sqrt(self.Iy / self.A)
        yz = [(a, b), (-a, b), (a, -b), (-a, -b)]
        m = [self.rho * self.A / 4] * 4
        if self.ms > 0:
            c = self.ws / (2 * math.sqrt(3.0))
            yz += [(c, self.zs), (-c, self.zs)]
            m += [self.ms / 2, self.ms / 2]
        return np.array(yz), np.array(m)


def _plane(xi: np.ndarray, length: float, phi: float) -> tuple[np.ndarray, ...]:
    """Interdependent Timoshenko shapes for DOFs (w1, ψ1, w2, ψ2), ψ the bending rotation dw/dx
    in the shear-free limit: deflection N, rotation R and their x-derivatives (m × 4 each)."""
    mu = 1.0 / (1.0 + phi)
    x, x2, x3 = xi, xi**2, xi**3
    n = mu * np.stack([2 * x3 - 3 * x2 - phi * x + 1 + phi,
                       length * (x3 - (2 + phi / 2) * x2 + (1 + phi / 2) * x),
                       -2 * x3 + 3 * x2 + phi * x,
                       length * (x3 - (1 - phi / 2) * x2 - (phi / 2) * x)], axis=-1)
    dn = mu * np.stack([6 * x2 - 6 * x - phi,
                        length * (3 * x2 - (4 + phi) * x + 1 + phi / 2),
                        -6 * x2 + 6 * x + phi,
                        length * (3 * x2 - (2 - phi) * x - phi / 2)], axis=-1) / length
    r = mu * np.stack([6 * (x2 - x) / length, 3 * x2 - (4 + phi) * x + 1 + phi,
                       -6 * (x2 - x) / length, 3 * x2 - (2 - phi) * x], axis=-1)
    dr = mu * np.stack([6 * (2 * x - 1) / length, 6 * x - (4 + phi),
                        -6 * (2 * x - 1) / length, 6 * x - (2 - phi)], axis=-1) / length
    return n, r, dn, dr


# element DOF columns of each bending plane; the x–z plane uses ψ = −θy
_YCOLS, _ZCOLS = np.array([1, 5, 7, 11]), np.array([2, 4, 8, 10])
_ZSIGN = np.array([1.0, -1.0, 1.0, -1.0])


class BeamElement:
    """Kinematics and matrices of one element of length ``length`` [m] with ``props``."""

    def __init__(self, length: float, props: SectionProps) -> None:
        self.length = length
        self.props = props
        self.phi_y = 12 * props.E * props.Iz / (props.G * props.Ay * length**2)
        self.phi_z = 12 * props.E * props.Iy / (props.G * props.Az * length**2)

    def centre_field(self, xi: np.ndarray) -> np.ndarray:
        """(m × 6 × 12): (u_c, θ) of the centroid axis at ξ from the 12 element DOFs."""
        xi = np.atleast_1d(np.asarray(xi, float))
        m = len(xi)
        out = np.zeros((m, 6, 12))
        ny, ry, _, _ = _plane(xi, self.length, self.phi_y)
        nz, rz, _, _ = _plane(xi, self.length, self.phi_z)
        out[:, 0, 0], out[:, 0, 6] = 1 - xi, xi
        out[:, 3, 3], out[:, 3, 9] = 1 - xi, xi
        out[:, 1, _YCOLS] = ny
        out[:, 5, _YCOLS] = ry
        out[:, 2, _ZCOLS] = nz * _ZSIGN
        out[:, 4, _ZCOLS] = -rz * _ZSIGN
        return out

    def point_field(self, xi: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        """(m × 3 × 12): displacement of section points (y, z) [m] at ξ (rigid section)."""
        c = self.centre_field(xi)
        y = np.broadcast_to(np.asarray(y, float), (c.shape[0],))
        z = np.broadcast_to(np.asarray(z, float), (c.shape[0],))
        out = c[:, 0:3, :].copy()
        out[:, 0] += z[:, None] * c[:, 4] - y[:, None] * c[:, 5]
        out[:, 1] += -z[:, None] * c[:, 3]
        out[:, 2] += y[:, None] * c[:, 3]
        return out

    def stiffness(self) -> np.ndarray:
        """Exact Timoshenko element stiffness (12 × 12) by Gauss quadrature of the strain energy."""
        p, length = self.props, self.length
        xi = GAUSS_XI
        _, ry, dny, dry = _plane(xi, length, self.phi_y)
        _, rz, dnz, drz = _plane(xi, length, self.phi_z)
        m = len(xi)
        b = np.zeros((m, 6, 12))
        b[:, 0, 0], b[:, 0, 6] = -1 / length, 1 / length                # axial strain
        b[:, 1, 3], b[:, 1, 9] = -1 / length, 1 / length                # twist rate
        b[:, 2, _ZCOLS] = drz * _ZSIGN                                    # curvature x–z
        b[:, 3, _ZCOLS] = (dnz - rz) * _ZSIGN                             # shear strain x–z
        b[:, 4, _YCOLS] = dry                                             # curvature x–y
        b[:, 5, _YCOLS] = dny - ry                                        # shear strain x–y
        d = np.array([p.E * p.A, p.G * p.J, p.E * p.Iy, p.G * p.Az, p.E * p.Iz, p.G * p.Ay])
        return length * np.einsum("g,gij,i,gik->jk", GAUSS_W, b, d, b)

    def mass_quadrature(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Quadrature of the element's mass: ξ, section (y, z) and mass [kg] per point."""
        yz, mpl = self.props.mass_points()
        k = len(mpl)
        xi = np.repeat(GAUSS_XI, k)
        mass = (np.repeat(GAUSS_W, k) * self.length) * np.tile(mpl, len(GAUSS_XI))
        return xi, np.tile(yz, (len(GAUSS_XI), 1)), mass

    def mass(self) -> np.ndarray:
        """Consistent mass (12 × 12) including rotary and torsional inertia [kg, kg·m, kg·m²]."""
        xi, yz, m = self.mass_quadrature()
        n = self.point_field(xi, yz[:, 0], yz[:, 1])
        return np.einsum("q,qij,qik->jk", m, n, n)


def _dofs(elem: np.ndarray) -> np.ndarray:
    a, b = elem
    return np.r_[6 * a: 6 * a + 6, 6 * b: 6 * b + 6]


@dataclass
class BeamModel:
    """Assembled spine: mesh, K and M (sparse, with bearing springs), fixed DOFs, elements."""

    defn: BridgeDefinition
    mesh: BeamMesh
    props: SectionProps
    elements: list[BeamElement]
    K: sp.csr_matrix
    M: sp.csr_matrix
    fixed: np.ndarray
    springs: dict[int, float]

    @classmethod
    def assemble(cls, defn: BridgeDefinition) -> "BeamModel":
        """Mesh and assemble the definition's spine."""
        mesh = build_mesh(defn)
        props = SectionProps.of(defn)
        elements = [BeamElement(mesh.x[b] - mesh.x[a], props) for a, b in mesh.elements]
        rows, cols, kv, mv = [], [], [], []
        cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        for el, conn in zip(elements, mesh.elements):
            key = round(el.length, 12)
            if key not in cache:
                cache[key] = (el.stiffness(), el.mass())
            ke, me = cache[key]
            d = _dofs(conn)
            rows.append(np.repeat(d, 12))
            cols.append(np.tile(d, 12))
            kv.append(ke.ravel())
            mv.append(me.ravel())
        n = mesh.ndof
        r, c = np.concatenate(rows), np.concatenate(cols)
        k = sp.coo_matrix((np.concatenate(kv), (r, c)), shape=(n, n)).tocsr()
        m = sp.coo_matrix((np.concatenate(mv), (r, c)), shape=(n, n)).tocsr()
        fixed, springs = [], {}
        for node, bearing in mesh.supports:
            for comp, stiff in zip((0, 1, 2, 3), bearing.stiffness()):
                dof = 6 * node + comp
                if math.isinf(stiff):
                    fixed.append(dof)
                elif stiff > 0:
                    springs[dof] = springs.get(dof, 0.0) + stiff
        if springs:
            d = np.array(list(springs))
            k = k + sp.coo_matrix((np.array(list(springs.values())), (d, d)), shape=(n, n)).tocsr()
        return cls(defn, mesh, props, elements, k, m, np.unique(np.array(fixed, dtype=int)), springs)

    @property
    def free(self) -> np.ndarray:
        """Unconstrained DOFs."""
        return np.setdiff1d(np.arange(self.mesh.ndof), self.fixed)

    def locate(self, x: float) -> tuple[int, float]:
        """Element index and ξ of position x [m] (the element that starts at or before x)."""
        x0 = self.mesh.x[self.mesh.elements[:, 0]]
        x1 = self.mesh.x[self.mesh.elements[:, 1]]
        e = int(np.clip(np.searchsorted(x0, x, side="right") - 1, 0, len(x0) - 1))
        return e, float(np.clip((x - x0[e]) / (x1[e] - x0[e]), 0.0, 1.0))

    def field_rows(self, e: int, xi: float, y: float, z: float) -> tuple[np.ndarray, np.ndarray]:
        """Global DOFs (12) and the 3 × 12 map to the displacement of point (ξ on e, y, z)."""
        return _dofs(self.mesh.elements[e]), self.elements[e].point_field(np.array([xi]), y, z)[0]



def _line_points(model: BeamModel, y: float, z: float, add_point,
                 split: frozenset[int] = frozenset()) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Points (node, mid, node) of every element along a line at (y, z), plus the points at ξ = ⅓
    and ⅔ for the cubic segments (node, ⅓, ⅔, node) through the recovered mode values
    (:func:`_recover_interior`; interpolation error ≤ 3e-4 of the 5th mode's amplitude at 1 m
    elements on a 20 m span, against 4e-3 for the quadratic, whose slope also kinks at the nodes);
    returns quadratic segments, cubic segments, x0, x1.

    At the nodes in ``split`` (section-force stations) the element that starts there gets its own
    point, so that static shear influence values can jump there (left and right limits)."""
    node_point: dict[int, int] = {}
    segs, cubic, x0, x1 = [], [], [], []
    for e, (a, b) in enumerate(model.mesh.elements):
        pa = node_point.get(a)
        if pa is None or a in split:
            pa = node_point[a] = add_point(e, 0.0, y, z)
        p1 = add_point(e, 1.0 / 3.0, y, z)
        pm = add_point(e, 0.5, y, z)
        p2 = add_point(e, 2.0 / 3.0, y, z)
        pb = node_point[b] = add_point(e, 1.0, y, z)
        segs.append((pa, pm, pb))
        cubic.append((pa, p1, p2, pb))
        x0.append(model.mesh.x[a])
        x1.append(model.mesh.x[b])
    return np.array(segs), np.array(cubic), np.array(x0), np.array(x1)


def section_nodes(model: BeamModel) -> dict[str, int]:
    """Nodes of the section-force stations ``defn.sections``, snapped to the nearest node inside
    the span that contains x (label "x<value>")."""
    out = {}
    for xs in model.defn.sections:
        span = min(int(np.searchsorted(np.array(model.defn.support_positions), xs, side="right")) - 1,
                   len(model.defn.spans) - 1)
        nodes = np.unique(model.mesh.elements[model.mesh.element_span == span])
        out[f"x{xs:g}"] = int(nodes[np.argmin(np.abs(model.mesh.x[nodes] - xs))])
    return out


#: sub-elements per element for the interior recovery (nodes at ξ = k/6 hold every line point)
RECOVERY_SUB = 6


def _recovery(length: float, props: SectionProps, omega: float) -> np.ndarray:
    """Interior DOFs ((RECOVERY_SUB − 1)·6 × 12) of an element split into RECOVERY_SUB
    sub-elements, vibrating at ``omega`` [rad/s] with its end DOFs given: dynamic condensation
    u_i = −(K_ii − ω² M_ii)⁻¹ (K_ib − ω² M_ib) u_b of the sub-element chain."""
    sub = BeamElement(length / RECOVERY_SUB, props)
    ks, ms = sub.stiffness(), sub.mass()
    n = 6 * (RECOVERY_SUB + 1)
    d = ks - omega**2 * ms
    a = np.zeros((n, n))
    for j in range(RECOVERY_SUB):
        a[6 * j: 6 * j + 12, 6 * j: 6 * j + 12] += d
    inner = np.arange(6, n - 6)
    ends = np.r_[0:6, n - 6:n]
    return -np.linalg.solve(a[np.ix_(inner, inner)], a[np.ix_(inner, ends)])


def _recover_interior(model: BeamModel, modes: np.ndarray, omegas: np.ndarray, pts: list,
                      point_elem: list, shapes: np.ndarray) -> None:
    """Mode values at line points inside the elements (0 < ξ < 1), in place in ``shapes``.

    The interdependent Timoshenko interpolation is exact for an element loaded at its ends only
    (statics), not for one carrying its own inertia load: with Φ = 12EI/(GA_s h²) ≫ 1 (elements
    shorter than about the depth) its deflection inside is nearly linear between the nodes, off
    the true mode shape by 1.7 % of the amplitude for the 5th mode of a 20 m, 1.5 m deep span at
    1 m elements, with slope kinks at every node that excite the higher modes when an axle runs
    over them (issue 11). The nodal values are exact to round-off, so each element is split into
    RECOVERY_SUB sub-elements and condensed dynamically at each mode's frequency; the line points
    sit on sub-element nodes, whose values are as exact as the element nodes'. Static influence
    values keep the element's own (statically exact) interpolation.
    """
    cache: dict[tuple[float, float], np.ndarray] = {}
    probe = BeamElement(1.0, model.props)
    for i, (e, xi) in enumerate(point_elem):
        if not 0.0 < xi < 1.0:
            continue
        j = int(round(xi * RECOVERY_SUB))
        if abs(j - xi * RECOVERY_SUB) > 1e-9:
            raise ValueError(f"line point at ξ = {xi} is not a recovery sub-node")
        el = model.elements[e]
        d = modes[_dofs(model.mesh.elements[e])]
        node = np.empty((6, modes.shape[1]))
        for m, w in enumerate(omegas):
            key = (round(el.length, 12), float(w))
            if key not in cache:
                cache[key] = _recovery(el.length, model.props, float(w))
            node[:, m] = cache[key][6 * (j - 1): 6 * j] @ d[:, m]
        # rigid section: displacement of (y, z) from the sub-node's 6 DOFs (as at ξ = 0 of any element)
        amap = probe.point_field(np.array([0.0]), pts[i][1], pts[i][2])[0][:, :6]
        shapes[3 * i: 3 * i + 3] = amap @ node


def _basis_shapes(model: BeamModel, modes: np.ndarray, omegas: np.ndarray):
    """Mesh points of the rail and deck lines with the modes (circular frequencies ``omegas``
    [rad/s], 0 for static constraint modes) evaluated there; inside the elements by
    :func:`_recover_interior`."""
    defn = model.defn
    split = frozenset(section_nodes(model).values())
    pts, rows_dofs, rows_maps, point_elem = [], [], [], []

    def add_point(e: int, xi: float, y: float, z: float) -> int:
        dofs, amap = model.field_rows(e, xi, y, z)
        a, b = model.mesh.elements[e]
        x = model.mesh.x[a] + xi * (model.mesh.x[b] - model.mesh.x[a])
        pts.append((x, y, z))
        rows_dofs.append(dofs)
        rows_maps.append(amap)
        point_elem.append((e, xi))
        return len(pts) - 1

    lines: dict[str, Line] = {}
    for track, rail, y, z in defn.rail_lines():
        name = f"track{track}.rail{rail}"
        segs, cubic, x0, x1 = _line_points(model, y, z, add_point, split)
        lines[name] = Line(name, segs, x0, x1, y, z, cubic)
    s = defn.section
    for name, y, z in (("deck.left", s.width / 2, s.z_top), ("deck.centre", 0.0, s.z_top),
                       ("deck.right", -s.width / 2, s.z_top), ("soffit.centre", 0.0, s.z_bottom)):
        segs, cubic, x0, x1 = _line_points(model, y, z, add_point)
        lines[name] = Line(name, segs, x0, x1, y, z, cubic)
    p = len(pts)
    shapes = np.zeros((3 * p, modes.shape[1]))
    for i, (dofs, amap) in enumerate(zip(rows_dofs, rows_maps)):
        shapes[3 * i: 3 * i + 3] = amap @ modes[dofs]
    _recover_interior(model, modes, omegas, pts, point_elem, shapes)
    return np.array(pts), shapes, lines, rows_dofs, rows_maps, point_elem


def _ffrf(model: BeamModel, modes: np.ndarray) -> FFRFInertia:
    """FFRF terms from the element mass quadrature (exact for the consistent mass)."""
    pos, psi_blocks = [], []
    masses = []
    for el, conn in zip(model.elements, model.mesh.elements):
        xi, yz, m = el.mass_quadrature()
        n = el.point_field(xi, yz[:, 0], yz[:, 1])
        phi_e = modes[_dofs(conn)]
        psi_blocks.append(np.einsum("qij,jn->qin", n, phi_e).reshape(-1, modes.shape[1]))
        x = model.mesh.x[conn[0]] + xi * el.length
        pos.append(np.column_stack([x, yz]))
        masses.append(m)
    return ffrf_from_mass_points(np.vstack(pos), np.concatenate(masses), np.vstack(psi_blocks))


def _responses(model: BeamModel, modes: np.ndarray, points: np.ndarray, lines: dict[str, Line],
               rows_dofs: list, rows_maps: list, point_elem: list) -> dict[str, Response]:
    """Midspan deflection and bending moment and the bearing reactions (end shear) of every span,
    each with modal coefficients and exact static influence values for loads at rail points."""
    defn, mesh = model.defn, model.mesh
    n_pts = len(points)
    free = model.free
    kff = model.K[free][:, free].tocsc()
    lu = spla.splu(kff)
    rail_pts = np.unique(np.concatenate([ln.point_indices() for n, ln in lines.items() if n.startswith("track")]))
    # static displacement for a unit downward force at every rail point
    loads = np.zeros((mesh.ndof, len(rail_pts)))
    for j, pnt in enumerate(rail_pts):
        np.add.at(loads[:, j], rows_dofs[pnt], -rows_maps[pnt][2])
    u = np.zeros_like(loads)
    u[free] = lu.solve(loads[free])

    def static_row(values: np.ndarray) -> np.ndarray:
        row = np.zeros(n_pts)
        row[rail_pts] = values
        return row

    def element_end_forces(e: int, node: int) -> tuple[np.ndarray, np.ndarray]:
        """Modal and static internal forces of element e at its end ``node`` (12-vectors); the
        static ones exclude the element's own loads (points attributed to e with 0 < ξ ≤ 1), so
        a load exactly at the node counts as lying left of the cut."""
        ke = model.elements[e].stiffness()
        edofs = _dofs(mesh.elements[e])
        static_end = ke @ u[edofs]
        for jj, pnt in enumerate(rail_pts):
            pe, pxi = point_elem[pnt]
            if pe == e and 0.0 < pxi <= 1.0:
                static_end[:, jj] += rows_maps[pnt][2]
        return ke @ modes[edofs], static_end

    def station(prefix: str, node: int, with_shear: bool) -> None:
        """Deflection, sagging moment (and shear) at a node, from the element ending there."""
        e = int(np.nonzero(mesh.elements[:, 1] == node)[0][0])
        x = float(mesh.x[node])
        dofs, amap = model.field_rows(e, 1.0, 0.0, 0.0)
        out[f"{prefix}.uz"] = Response(f"{prefix}.uz", "displacement", x, "m", amap[2] @ modes[dofs],
                                       static_row(amap[2] @ u[dofs]))
        modal_end, static_end = element_end_forces(e, node)
        # internal moment about y at the element's right end: sagging (soffit in tension) > 0
        out[f"{prefix}.My"] = Response(f"{prefix}.My", "moment", x, "N·m", -modal_end[10], static_row(-static_end[10]))
        if with_shear:
            # vertical force of the left part on the right part, up positive
            out[f"{prefix}.Vz"] = Response(f"{prefix}.Vz", "shear", x, "N", -modal_end[8], static_row(-static_end[8]))

    out: dict[str, Response] = {}
    for j in range(len(defn.spans)):
        span_nodes = mesh.elements[mesh.element_span == j]
        mid = int(span_nodes[len(span_nodes) // 2 - 1, 1])    # even element count: a midspan node
        station(f"span{j}.mid", mid, with_shear=False)
        # --- vertical bearing reactions at both span ends (end shear, Yang–Yau–Wu §2.5)
        for end, node in (("start", span_nodes[0, 0]), ("end", span_nodes[-1, 1])):
            dof = 6 * int(node) + 2
            if dof in model.springs:
                kz = model.springs[dof]
                modal_r = -kz * modes[dof]
                static_r = -kz * u[dof]
            else:
                # r = K u − f on the constrained row: the support's upward force on the deck
                krow = model.K[dof].toarray().ravel()
                modal_r = krow @ modes
                static_r = krow @ u - loads[dof]
            out[f"span{j}.{end}.Rz"] = Response(f"span{j}.{end}.Rz", "reaction", float(mesh.x[node]), "N",
                                                modal_r, static_row(static_r))
    for label, node in section_nodes(model).items():
        station(label, node, with_shear=True)
    return out


def check_mode_count(defn: BridgeDefinition, mesh: BeamMesh) -> None:
    """Reject a mode count the mesh cannot give, before any assembly or solve."""
    n_fixed = sum(math.isinf(k) for _, b in mesh.supports for k in b.stiffness())
    n_free = mesh.ndof - n_fixed
    if defn.modes.count is not None and defn.modes.count >= n_free:
        raise DefinitionError("modes.count", f"{defn.modes.count} modes requested, the mesh has {n_free} free DOFs",
                              f"<= {n_free - 1}, or a finer mesh.element_length")


def build_beam_basis(defn: BridgeDefinition) -> ModalBasis:
    """Assemble the spine, solve the support-fixed (or Craig–Bampton) modes, evaluate them at the
    rail and deck lines, and compute responses and FFRF inertia terms."""
    t0 = time.perf_counter()
    check_mode_count(defn, build_mesh(defn))
    model = BeamModel.assemble(defn)
    info: dict = {"family": "beam", "nodes": int(len(model.mesh.x)), "elements": int(len(model.elements)),
                  "dofs": int(model.mesh.ndof), "mass_per_length": defn.mass_per_length}
    interface = None
    if defn.modes.method == "craig_bampton":
        interface = np.array([6 * n + c for n, _ in model.mesh.supports for c in range(6)
                              if 6 * n + c in set(model.fixed.tolist())], dtype=int)
        fm, constraint = craig_bampton(model.K, model.M, interface, np.array([], int), defn.modes)
    else:
        fm = support_fixed_modes(model.K, model.M, model.fixed, defn.modes)
        constraint = np.zeros((model.mesh.ndof, 0))
    freqs = fm.frequencies
    bearing_lines = [(float(model.mesh.x[n]), range(6 * n, 6 * n + 6)) for n, _ in model.mesh.supports]
    supports, grouping = bearing_supports(bearing_lines, interface, len(freqs), 6)
    constraint = constraint @ grouping          # one DOF per support and direction: a permutation at most
    if interface is not None:
        info["craig_bampton_interface_dofs"] = interface[grouping.argmax(axis=0)].tolist()   # per coordinate
    modes = np.hstack([fm.shapes, constraint])
    n_constraint = int(constraint.shape[1])
    omegas = np.concatenate([2 * np.pi * np.asarray(freqs), np.zeros(n_constraint)])
    points, shapes, lines, rows_dofs, rows_maps, point_elem = _basis_shapes(model, modes, omegas)
    responses = _responses(model, modes, points, lines, rows_dofs, rows_maps, point_elem)
    ffrf = _ffrf(model, modes)
    zeta = modal_damping(defn.damping, freqs, min(defn.spans))
    info["build_seconds"] = time.perf_counter() - t0
    m_red = modes.T @ (model.M @ modes)
    k_red = modes.T @ (model.K @ modes)
    return ModalBasis(frequencies=freqs, damping_ratios=zeta, points=points, shapes=shapes, lines=lines,
                      responses=responses, ffrf=ffrf, m_red=m_red, k_red=k_red, supports=supports,
                      deck=DeckGeometry.of(defn), n_constraint=n_constraint, info=info)
