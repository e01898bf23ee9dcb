"""trainmbs: railway vehicle–bridge interaction on flexible FE bridges, built on Exudyn.

``Scenario`` and ``load_scenario`` are loaded on first use, so that ``import trainmbs.cli`` (and
``trainmbs --help``) does not pay for scipy, exudyn and the scenario machinery."""
from __future__ import annotations

from typing import Any

__all__ = ["Scenario", "load_scenario"]
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    """Lazy access to the scenario API (PEP 562)."""
    if name in __all__:
        from . import scenario
        return getattr(scenario, name)
    raise AttributeError(f"module 'trainmbs' has no attribute {name!r}")
