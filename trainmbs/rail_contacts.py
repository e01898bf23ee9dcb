"""The contact points of the trains on their rails: where each is along its track at each step,
and their normal and lateral forces, gaps and positions as histories.

Every step (PreStep) all contact points move along their rail lines (vectorised per rail line):
on the deck through the track support's moving points, on the approaches through the ground
markers; the rail irregularity r(s) enters the contact offset and the convective rail velocities
ṡ·∂u/∂s and ṡ·r′(s) the compiled laws' damping. Which wheel–rail model owns a contact (its normal
law, lateral restraint, lift and lateral force) is the contact's ``model``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from .consist import Train
from .contact import RailContact
from .feature import Feature, Rows
from .histories import RawHistories
from .track_geometry import TrackGeometry
from .track_support import TrackSupport
from .vehicle_kinds import ContactPoint

if TYPE_CHECKING:
    from .contact_models.base import WheelRailModel

#: rail irregularity hook: (track, rail, s [m] array) -> (vertical r [m], dr/ds [-], lateral ry [m],
#: dry/ds [-]) arrays
Irregularity = Callable[[int, int, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


@dataclass
class ContactInfo:
    """A contact of a train: its :class:`RailContact`, the car point, the train and car index, the
    contact's position s along its track at t = 0 [m], its track geometry and the wheel–rail model
    that owns it."""

    contact: RailContact
    point: ContactPoint
    train: int
    car: int
    s0: float
    track: TrackGeometry
    model: WheelRailModel

    @property
    def rail(self) -> int:
        """0 left, 1 right."""
        return self.point.rail


def travel(trains: list[Train], t: float | np.ndarray) -> np.ndarray:
    """Signed distance travelled by each train at time(s) t [s] (trains × times)."""
    return np.array([tr.direction * np.atleast_1d(tr.profile.distance(t)) for tr in trains])


class RailContacts(Feature):
    """All contact points of a run (added with :meth:`add`), moved along their rails each step."""

    def __init__(self, mbs: exu.MainSystem, trains: list[Train], support: TrackSupport,
                 irregularity: Irregularity | None) -> None:
        self.mbs, self.trains, self.support, self.irregularity = mbs, trains, support, irregularity
        self.contacts: list[ContactInfo] = []
        self._groups: list = []
        self._s0 = self._train = None
        self.dy: np.ndarray | None = None      # lateral wheel–rail displacement histories [m] of the last collect
        self._sensors: list = []

    def add(self, contact: ContactInfo) -> int:
        """Add a contact; returns its index."""
        self.contacts.append(contact)
        self._groups = []
        return len(self.contacts) - 1

    # --- positions -----------------------------------------------------------------------------
    def _arrays(self) -> tuple[np.ndarray, np.ndarray]:
        if self._s0 is None or len(self._s0) != len(self.contacts):
            self._s0 = np.array([c.s0 for c in self.contacts])
            self._train = np.array([c.train for c in self.contacts], int)
        return self._s0, self._train

    def positions(self, t: float) -> np.ndarray:
        """Contact positions along their tracks at time t [s]."""
        s0, tc = self._arrays()
        return s0 + (travel(self.trains, t)[:, 0] if self.trains else np.zeros(0))[tc]

    def positions_array(self, t: np.ndarray) -> np.ndarray:
        """Position histories along the tracks [m] of every contact at times t [s] (nt × n)."""
        if not self.contacts:
            return np.zeros((len(t), 0))
        tr = travel(self.trains, t)
        return np.stack([c.s0 + tr[c.train] for c in self.contacts], axis=1)

    def speeds(self, t: float) -> np.ndarray:
        """ds/dt of every contact [m/s] (signed by the train's direction)."""
        _, tc = self._arrays()
        v = np.array([tr.direction * float(tr.profile.velocity(t)) for tr in self.trains])
        return v[tc] if self.contacts else np.zeros(0)

    # --- per step ------------------------------------------------------------------------------
    def update(self, t: float, static: bool) -> None:
        """Put every contact point where it is at time t [s] (t = 0 during static solutions), with
        the rail irregularity in the contact offset and the convective rail velocities."""
        if not self._groups:
            groups: dict[tuple[int, int], list[int]] = {}
            for i, c in enumerate(self.contacts):
                groups.setdefault((c.track.index, c.rail), []).append(i)
            self._groups = [(self.contacts[idx[0]].track, rail, np.array(idx), [self.contacts[i].contact for i in idx])
                            for (_, rail), idx in groups.items()]
        s_c = self.positions(t)
        sdot = self.speeds(t) if not static else np.zeros(len(s_c))
        self.support.begin_step(static)
        for track, rail, idx, contacts in self._groups:
            s = s_c[idx]
            if self.irregularity is not None:
                r, dr, ry, dry = self.irregularity(track.index, rail, s)
            else:
                r = dr = ry = dry = np.zeros(len(idx))
            sd = sdot[idx]
            sl, rl, ryl = s.tolist(), np.asarray(r, float).tolist(), np.asarray(ry, float).tolist()
            nodes, weights, on, slope_y, slope_z = self.support.locate(track.rails[rail], s)
            if on is not None:
                if slope_z is not None:
                    cz = (sd * (slope_z + dr)).tolist()
                    cy = (sd * (slope_y + dry)).tolist()
                else:
                    cz, cy = (sd * dr).tolist(), (sd * dry).tolist()
                nodes, weights, on = nodes.tolist(), weights.tolist(), on.tolist()
                for k, c in enumerate(contacts):
                    c.ry_rate = float(sd[k] * dry[k])
                    if on[k]:
                        c.apply(True, nodes[k], weights[k], sl[k], rl[k], ryl[k])
                        c.set_convective(cy[k], cz[k])
                    else:
                        c.apply(False, None, None, sl[k], rl[k], ryl[k])
                        c.set_convective(float(sd[k] * dry[k]), float(sd[k] * dr[k]))
            else:
                cz, cy = (sd * dr).tolist(), (sd * dry).tolist()
                for k, c in enumerate(contacts):
                    c.ry_rate = cy[k]
                    c.apply(False, None, None, sl[k], rl[k], ryl[k])
                    c.set_convective(cy[k], cz[k])

    # --- histories -----------------------------------------------------------------------------
    def add_sensors(self, mbs: exu.MainSystem) -> None:
        def sensor(k: int, kind: exu.OutputVariableType) -> int:
            return mbs.AddSensor(eii.SensorObject(objectNumber=k, outputVariableType=kind, storeInternal=True))
        self._sensors = []
        for c in self.contacts:
            # undamped Hertz contacts: the force follows from the gap (same law as the compiled one),
            # so only displacements are stored; damped or linear laws also store the forces
            law = c.contact.law
            need_force = law.kind != "hertz" or law.cz > 0 or c.model.stores_forces
            forces = [sensor(k, exu.OutputVariableType.Force) for k in c.contact.connectors] if need_force else None
            disp = [sensor(k, exu.OutputVariableType.Displacement) for k in c.contact.connectors]
            self._sensors.append((forces, disp))

    def collect(self, raw: RawHistories, rows: Rows) -> None:
        t = raw.t
        n = len(self.contacts)
        raw.Q, raw.gap, raw.Y = np.zeros((len(t), n)), np.zeros((len(t), n)), np.zeros((len(t), n))
        raw.s = self.positions_array(t)
        raw.contacts = tuple(c.point.label for c in self.contacts)
        raw.tracks = np.array([c.track.index for c in self.contacts], int)
        raw.rails = np.array([c.rail for c in self.contacts], int)
        self.dy = np.zeros((len(t), n))
        steps = np.arange(len(t))
        for i, ((fs, ds), c) in enumerate(zip(self._sensors, self.contacts)):
            # which connector was active: the bridge one while the point is on the bridge
            active = c.track.on_bridge(c.rail, raw.s[:, i]).astype(int) if len(ds) == 2 else np.zeros(len(t), int)
            disp = [rows(k) for k in ds]
            dz = np.stack([d[:, 2] for d in disp], axis=1)[steps, active]
            dy = np.stack([d[:, 1] for d in disp], axis=1)[steps, active]
            self.dy[:, i] = dy
            raw.gap[:, i] = c.model.wheel_lift(c, dy, dz)
            force = None if fs is None else sum(rows(k) for k in fs)
            raw.Y[:, i] = c.model.lateral_force(c, dy, force)
            if force is None:
                raw.Q[:, i] = c.contact.law.stiffness * np.clip(-dz, 0.0, None) ** 1.5
            else:
                raw.Q[:, i] = -force[:, 2]
