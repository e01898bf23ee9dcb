"""What an optional result output of a train run provides: a feature that adds its sensors and
puts one labelled history into the raw histories, and (optionally) its summary numbers.
:func:`trainmbs.metrics.analyse` writes every output's history into the dataset under its name and
its summary under the same key."""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..feature import Feature

if TYPE_CHECKING:
    from ..assembly import Model


@dataclass(frozen=True)
class OutputHistory:
    """One output's history: ``dims`` (the first is "time"), ``values`` [``units``], the labels of
    its other dimensions (``coords``: name → labels) and a ``long_name``."""

    dims: tuple[str, ...]
    values: np.ndarray
    units: str
    long_name: str
    coords: dict[str, list] = field(default_factory=dict)

    def truncated(self, n: int) -> "OutputHistory":
        """The first ``n`` output times."""
        return replace(self, values=self.values[:n])


class Output(Feature):
    """A result output (one instance per run, built by :func:`trainmbs.outputs.outputs_of`)."""

    name: ClassVar[str] = ""

    def __init__(self, model: Model) -> None:
        self.model = model

    @classmethod
    def summary(cls, history: OutputHistory) -> dict[str, Any] | None:
        """Summary numbers of ``history`` (keys with their unit suffix), or None."""
        return None
