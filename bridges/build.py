"""One entry point from a bridge definition to its (cached) modal basis, whatever the FE family."""
from __future__ import annotations

import math

from .cache import cached
from .definition import BridgeDefinition
from .modal_basis import ModalBasis


def _build(defn: BridgeDefinition) -> ModalBasis:
    if defn.model == "solid":
        from .solid_model import build_solid_basis
        return build_solid_basis(defn)
    from .beam_model import build_beam_basis
    return build_beam_basis(defn)


def build_basis(defn: BridgeDefinition, use_cache: bool = True) -> ModalBasis:
    """Modal basis of ``defn`` (beam spine or solid girder), from the disk cache when possible."""
    return cached(defn, _build, use_cache)[0]


def elastic_support_components(defn: BridgeDefinition) -> list[tuple[int, str]]:
    """(bearing index, stiffness field) of every translation a bearing ties to the ground through a
    spring rather than a rigid constraint. A Craig–Bampton interface holds only the rigid ones, so
    these cannot follow their own support's ground motion (the spring's ground end moves with the
    frame): multi-support input rejects them. In the solid model the vertical constraint is rigid
    only when the torsion is rigid too (otherwise both act as one spring pair on the soffit line)."""
    out = []
    for i, b in enumerate(defn.bearing_list()):
        kx, ky, kz, kt = b.stiffness()
        for name, k in (("kx", kx), ("ky", ky), ("kz", kz)):
            if 0.0 < k < math.inf:
                out.append((i, name))
        if defn.model == "solid" and math.isinf(kz) and not math.isinf(kt):
            out.append((i, "k_torsion"))
    return out
