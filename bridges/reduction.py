"""Modal reduction shared by all FE families: sparse support-fixed eigenmodes, mode selection,
Craig–Bampton, modal damping.

EN 1990 A2.4.4.2.1 gives the default cut-off max(30 Hz, 1.5 f1, f3); EN 1991-2 Table 6.6 the default
damping ratios.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import en1991
from .definition import Damping, ModeSelection
from .base.errors import DefinitionError
from .modal_basis import Support

DENSE_EIGEN_MAX_DOFS = 600
"""Largest system [free DOFs] solved by the dense eigensolver (scipy.linalg.eigh); larger ones use
sparse shift-invert Lanczos (ARPACK), which is faster there."""
EIGEN_SHIFT = 1e-6
"""Shift of the shift-invert solve below zero, as a fraction of the largest diag(K)/diag(M) [-]:
small enough not to disturb the lowest modes, large enough that a (near-)singular K factorises."""


@dataclass(frozen=True)
class Modes:
    """Eigenpairs on the full DOF vector: frequencies [Hz] and mass-normalised shapes (ndof × n)."""

    frequencies: np.ndarray
    shapes: np.ndarray


def _eig_dense(k: sp.spmatrix, m: sp.spmatrix, n: int) -> tuple[np.ndarray, np.ndarray]:
    w, v = sla.eigh(k.toarray(), m.toarray(), subset_by_index=[0, n - 1])
    return w, v


def _eig_sparse(k: sp.spmatrix, m: sp.spmatrix, n: int, shift: float) -> tuple[np.ndarray, np.ndarray]:
    # a fixed, generic start vector: ARPACK's random one made near-degenerate pairs (e.g. a box
    # girder's torsion and distortion modes) come out in different mixtures from run to run
    v0 = np.random.default_rng(0).standard_normal(k.shape[0])
    w, v = spla.eigsh(k.tocsc(), k=n, M=m.tocsc(), sigma=shift, which="LM", v0=v0)
    order = np.argsort(w)
    return w[order], v[:, order]


def eigen_solve(k: sp.spmatrix, m: sp.spmatrix, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Lowest ``n`` eigenpairs of K φ = ω² M φ (sparse shift-invert; dense for small systems),
    mass-normalised."""
    ndof = k.shape[0]
    if n >= ndof:
        raise DefinitionError("modes.count", f"{n} modes requested, the mesh has {ndof} free DOFs",
                              f"<= {ndof - 1}")
    if ndof <= DENSE_EIGEN_MAX_DOFS:
        w, v = _eig_dense(k, m, n)
    else:
        # shift slightly below zero so that a (near-)singular K still factorises
        scale = abs(k.diagonal()).max() / max(abs(m.diagonal()).max(), 1e-300)
        w, v = _eig_sparse(k, m, n, -EIGEN_SHIFT * scale)
    mm = np.einsum("in,in->n", v, m @ v)
    v = v / np.sqrt(mm)
    w = np.clip(w, 0.0, None)
    return np.sqrt(w) / (2 * np.pi), v


def select_modes(k: sp.spmatrix, m: sp.spmatrix, selection: ModeSelection) -> tuple[np.ndarray, np.ndarray]:
    """Solve for the modes ``selection`` asks for (count, cut-off, or the EN 1990 A2 rule)."""
    ndof = k.shape[0]
    if selection.count is not None:
        return eigen_solve(k, m, selection.count)

    batch = min(max(12, 3), ndof - 1)
    while True:
        f, v = eigen_solve(k, m, batch)
        cutoff = (selection.cutoff_frequency if selection.cutoff_frequency is not None
                  else en1991.acceleration_cutoff(f[0], f[min(2, len(f) - 1)]))
        if f[-1] > cutoff or batch >= ndof - 1:
            break
        batch = min(2 * batch, ndof - 1)
    keep = f <= cutoff
    if not np.any(keep):
        keep[0] = True
    if f[-1] <= cutoff and batch >= ndof - 1:
        raise DefinitionError("modes.cutoff_frequency", f"{cutoff:g} Hz needs more modes than the mesh has "
                              f"({ndof - 1})", "a lower cut-off or a finer mesh")
    return f[keep], v[:, keep]


def full_modes(free: np.ndarray, ndof: int, shapes_free: np.ndarray) -> np.ndarray:
    """Expand free-DOF shapes (n_free × n) to the full DOF vector with zeros at constrained DOFs."""
    out = np.zeros((ndof, shapes_free.shape[1]))
    out[free] = shapes_free
    return out


def support_fixed_modes(k: sp.spmatrix, m: sp.spmatrix, fixed: np.ndarray,
                        selection: ModeSelection) -> Modes:
    """Eigenmodes with the rigidly constrained DOFs ``fixed`` removed (sparse)."""
    ndof = k.shape[0]
    free = np.setdiff1d(np.arange(ndof), fixed)
    kf, mf = k[free][:, free], m[free][:, free]
    f, v = select_modes(kf, mf, selection)
    return Modes(f, full_modes(free, ndof, v))


def craig_bampton(k: sp.spmatrix, m: sp.spmatrix, interface: np.ndarray, fixed: np.ndarray,
                  selection: ModeSelection) -> tuple[Modes, np.ndarray]:
    """Hurty–Craig–Bampton basis: fixed-interface normal modes plus one static constraint mode per
    interface DOF (unit displacement there, others held, interior statically condensed).

    ``interface``: DOFs of the support lines that become interface coordinates; ``fixed``: DOFs held
    in every mode (none of ``interface``). Returns the fixed-interface modes and the constraint
    modes (ndof × n_interface), the latter not mass-normalised.
    """
    ndof = k.shape[0]
    held = np.union1d(interface, fixed)
    interior = np.setdiff1d(np.arange(ndof), held)
    kii = k[interior][:, interior].tocsc()
    kib = k[interior][:, interface]
    lu = spla.splu(kii)
    psi = np.zeros((ndof, len(interface)))
    psi[interface, np.arange(len(interface))] = 1.0
    psi[interior] = -lu.solve(kib.toarray())
    fixed_modes = support_fixed_modes(k, m, held, selection)
    return fixed_modes, psi


def bearing_supports(lines: Sequence[tuple[float, Sequence[int]]], interface: np.ndarray | None, first: int,
                     dofs_per_node: int) -> tuple[tuple[Support, ...], np.ndarray]:
    """The bearing lines as :class:`Support` objects and the grouping of the interface DOFs into
    rigid bearing-line interfaces.

    ``lines`` gives (x [m], DOFs held on the line) per bearing in order; ``interface`` the
    Craig–Bampton interface DOFs (None for support-fixed modes). The held DOFs of one line in one
    direction (DOF mod ``dofs_per_node``: x, y, z translations, then rotations) form one interface
    that moves as a whole (RBE2-like: a bearing line follows its ground as a rigid body, which is
    all the earthquake drives prescribe); its coordinate is ``first`` + its index. Returns the
    supports and G (n_interface × n_groups, 0/1) so that the grouped constraint modes are Ψ G. An
    interface DOF on no line is an error: its coordinate could never be prescribed."""
    interface = np.zeros(0, int) if interface is None else np.asarray(interface, int)
    owner: dict[int, int] = {}
    for k, (_, dofs) in enumerate(lines):
        for d in dofs:
            owner.setdefault(int(d), k)
    members: dict[tuple[int, int], list[int]] = {}
    for i, dof in enumerate(interface.tolist()):
        if dof not in owner:
            raise DefinitionError("interface_dofs", f"DOF {dof} lies on no bearing line", "DOFs of the supports")
        members.setdefault((owner[dof], dof % dofs_per_node), []).append(i)
    keys = sorted(members)
    grouping = np.zeros((len(interface), len(keys)))
    for g, key in enumerate(keys):
        grouping[members[key], g] = 1.0
    supports = tuple(Support(float(x), tuple(first + g for g, key in enumerate(keys) if key[0] == k),
                             tuple(key[1] for key in keys if key[0] == k))
                     for k, (x, _) in enumerate(lines))
    return supports, grouping


def modal_damping(damping: Damping, frequencies: np.ndarray, shortest_span: float) -> np.ndarray:
    """Damping ratio of each mode [-]: EN 1991-2 Table 6.6 (+ 6.4.6.3.1(3) if asked), a constant
    ratio, or Rayleigh α M + β K fitted to ``ratio`` at the two given frequencies."""
    f = np.asarray(frequencies, float)
    if damping.kind == "en1991":
    
        zeta = en1991.damping_ratio(damping.deck_type, shortest_span)
        if damping.additional:
            zeta += en1991.additional_damping(shortest_span)
        return np.full(f.shape, zeta)
    if damping.kind == "modal":
        return np.full(f.shape, damping.ratio)
    wa, wb = (2 * np.pi * np.asarray(damping.rayleigh_frequencies))
    alpha = 2 * damping.ratio * wa * wb / (wa + wb)
    beta = 2 * damping.ratio / (wa + wb)
    w = 2 * np.pi * np.maximum(f, 1e-12)
    return alpha / (2 * w) + beta * w / 2
