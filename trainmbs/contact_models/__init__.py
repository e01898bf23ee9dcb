"""Wheel–rail models by name: one module each, registered here.

To add a model: write a module with a :class:`~.base.WheelRailModel` subclass and add one line to
``MODELS`` ("module:Class", loaded on first use: the scenario is checked without Exudyn). Its name
is then valid as ``[run] lateral`` and as ``build_model(..., lateral=...)``."""
from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .base import WheelRailModel

#: the registry: model name → "module:Class" in this package
MODELS: dict[str, str] = {
    "guidance": "guidance:Guidance",
    "creep": "linear_creep:LinearCreep",
    "profile": "profile:ProfileContact",
    "vertical": "vertical:VerticalOnly",
}


def model_class(name: str) -> type[WheelRailModel]:
    """The wheel–rail model class registered as ``name``."""
    from bridges.base.schema import check_choice
    check_choice("lateral", name, MODELS)
    module, cls = MODELS[name].split(":")
    return getattr(import_module(f".{module}", __name__), cls)
