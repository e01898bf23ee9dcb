"""The normal (and guidance) law of one wheel–rail contact point: pure data, chosen by the vehicle
kind and adapted by the wheel–rail model (Zhai; Yang–Yau–Wu ch. 10)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class ContactLaw:
    """Normal law ``kind`` "hertz" (C_H [N/m^1.5], contact damping cz [N·s/m], separation) or
    "linear" (kz [N/m], cz [N·s/m], no separation); guidance springs kx, ky [N/m] and dampers cx, cy
    [N·s/m]; ``radius`` [m] is the offset from the body point (axle centre) to the contact point."""

    kind: Literal["hertz", "linear"]
    stiffness: float
    cz: float
    radius: float
    kx: float = 5e7
    ky: float = 5e7
    cx: float = 2e5
    cy: float = 2e5

    def vectors(self) -> tuple[list[float], list[float]]:
        """Stiffness and damping vectors (x, y, z) of the normal/lateral connectors (no x part:
        the longitudinal guidance is a connector of its own to the track coordinate)."""
        return [0.0, self.ky, self.stiffness], [0.0, self.cy, self.cz]
