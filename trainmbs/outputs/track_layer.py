"""Track-layer histories of runs with flexible rails (``trainmbs.elastic_track``), at the history
points of the layer (``[track] points``; default each bridge midspan and span joint): rail vertical
displacement and acceleration per rail, sleeper vertical acceleration, rail-pad and ballast vertical
forces per rail seat (compression negative: forces are k·δ + c·δ̇ with δ the spring's extension). A slab
has no sleepers (their acceleration is zero) and no ballast (no ballast output)."""
from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ..feature import Rows
from ..histories import RawHistories
from .base import Output, OutputHistory


class LayerOutput(Output):
    """One quantity of the layer's records: ``key`` (the record), the columns of each point
    (``per_point``: 3 = rail 0, rail 1, sleeper; 2 = rail 0, rail 1), which of them (``take``)."""

    key: ClassVar[str] = ""
    per_point: ClassVar[int] = 2
    take: ClassVar[tuple[int, ...]] = (0, 1)
    units: ClassVar[str] = ""
    long_name: ClassVar[str] = ""

    def collect(self, raw: RawHistories, rows: Rows) -> None:
        from ..elastic_track import ElasticSupport
        support = self.model.support
        if not isinstance(support, ElasticSupport) or not support.output_points():
            return
        support.finish()
        pts = support.output_points()
        rows = support.record.rows(raw.t, self.key)
        if rows.ndim < 2 or rows.shape[1] == 0:           # e.g. no ballast on a slab
            return
        v = rows.reshape(len(raw.t), len(pts), self.per_point)[:, :, list(self.take)]
        labels = [f"track{support.layers[j].track}@{x:g}m" for j, x in pts]
        dims: tuple[str, ...] = ("time", "track_point")
        coords: dict[str, list] = {"track_point": labels}
        if len(self.take) == 2:
            dims += ("rail",)
            coords["rail"] = [0, 1]
        else:
            v = v[:, :, 0]
        raw.outputs[self.name] = OutputHistory(dims, v, self.units, self.long_name, coords)

    @classmethod
    def summary(cls, history: OutputHistory) -> dict[str, Any]:
        a = np.nan_to_num(history.values)
        unit = {"m": "m", "m/s²": "m_s2", "N": "N"}[history.units]
        return {f"max_abs_{unit}": float(np.max(np.abs(a))) if a.size else 0.0}


class RailDisplacement(LayerOutput):
    name = "rail_displacement"
    key, per_point, take, units, long_name = "u", 3, (0, 1), "m", "rail vertical displacement"


class RailAcceleration(LayerOutput):
    name = "rail_acceleration"
    key, per_point, take, units, long_name = "acc", 3, (0, 1), "m/s²", "rail vertical acceleration"


class SleeperAcceleration(LayerOutput):
    name = "sleeper_acceleration"
    key, per_point, take, units, long_name = "acc", 3, (2,), "m/s²", "sleeper vertical acceleration"


class PadForce(LayerOutput):
    name = "pad_force"
    key, per_point, take, units, long_name = "pad", 2, (0, 1), "N", "rail-pad vertical force (tension positive)"


class BallastForce(LayerOutput):
    name = "ballast_force"
    key, per_point, take, units, long_name = "ballast", 2, (0, 1), "N", "ballast vertical force per rail seat (tension positive)"
