"""The guidance model (default): no lateral slip — every contact point follows its rail laterally
and longitudinally through stiff linear springs, the vertical law is the vehicle's own (Hertz or
spring unit). The hypothesis of Yang & Wu (2001) for vertical vehicle–bridge studies."""
from __future__ import annotations

from .base import WheelRailModel


class Guidance(WheelRailModel):
    """Wheels held on their rails laterally; lift-off and derailment from the contact gap."""

    name = "guidance"
