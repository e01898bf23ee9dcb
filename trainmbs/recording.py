"""Feeding a run to the rerun recorder: the scene of a model and one frame of its state.

The recorder (``viz``) only receives numpy arrays; this module reads them from the Exudyn state:
body poses from the ODE2 coordinates (Euler parameters → quaternions), the deck deflection from the
modal coordinates, wheel loads from the active contact connectors, car-body accelerations.
"""
from __future__ import annotations

import numpy as np

from viz.scene import BodyGeometry, BridgeGeometry, Scene, TrackDrawing

from .assembly import Model
from .vehicle_kinds import Role

#: drawing colour of each body role (RGB)
COLORS = {Role.CAR_BODY: (205, 70, 55), Role.BOGIE: (70, 70, 80), Role.WHEELSET: (150, 150, 160),
          Role.WHEEL: (150, 150, 160)}
#: vertical deck displacement and acceleration stations along the deck centre line [m] spacing
DECK_STATION = 1.0
#: height of the piers drawn under the supports [m] (drawing only)
PIER_HEIGHT = 8.0
#: approach track drawn beyond the trains' start positions and the bridge ends [m]
APPROACH_DRAWN = 30.0


def build_scene(model: Model) -> tuple[Scene, np.ndarray | None]:
    """The recording scene of ``model`` and the deck stations' vertical mode values (n_x × n)."""
    bodies = []
    for b in model.bodies:
        hx, hy, hz = (0.5 * v for v in b.size)
        if b.kind == "cylinder":
            r = 0.5 * b.size[0]
            bodies.append(BodyGeometry(b.name, "cylinder", (r, hy, r), COLORS[b.role]))
        else:
            bodies.append(BodyGeometry(b.name, "box", (hx, hy, hz), COLORS[b.role]))
    series = {}
    if model.contacts:
        series["wheel/Q_kN"] = [c.point.label for c in model.contacts]
    cars = [car for cars in model.cars for car in cars if car.car_body is not None]
    if cars:
        series["car/acc_z_m_s2"] = [car.name for car in cars]
    bridge, shapes = None, None
    basis = model.basis
    if basis is not None:
        deck = basis.deck
        length = deck.length
        x = np.linspace(0.0, length, int(np.ceil(length / DECK_STATION)) + 1)
        shapes = basis.deck_point_shapes(x)
        piers = tuple((float(xs), PIER_HEIGHT) for xs in sorted({s.x for s in basis.supports}))
        rails = tuple((ln.y, ln.z) for ln in basis.rail_lines())
        # along x of the (straight) tracks: where the contacts start and the bridge ends
        trains_x = [float(c.track.position(c.s0)[0, 0]) for c in model.contacts] or [0.0]
        approach = (min(min(trains_x), 0.0) - APPROACH_DRAWN, max(max(trains_x), length) + APPROACH_DRAWN)
        bridge = BridgeGeometry(x=x, width=deck.width, z_top=deck.z_top, z_bottom=deck.z_bottom, piers=piers,
                                rails=rails, approach=approach)
        series["deck/uz_mm"] = [n for n in basis.responses if n.endswith(".uz")]
        series["deck/az_m_s2"] = [n.replace(".uz", ".az") for n in basis.responses if n.endswith(".uz")]
    return Scene(bodies=tuple(bodies), bridge=bridge, series=series, tracks=_tracks(model)), shapes


def _tracks(model: Model) -> tuple[TrackDrawing, ...]:
    """The flexible track segments of a run on a track layer (``trainmbs.elastic_track``): rail nodes,
    rail tops and sleepers of each."""
    from .elastic_track import ElasticSupport
    if not isinstance(model.support, ElasticSupport):
        return ()
    out = []
    for lb in model.support.layers:
        rails = model.geometry(lb.track).rails
        L = lb.layer
        out.append(TrackDrawing(x=L.node_x, rails=((rails[0].y, rails[0].z), (rails[1].y, rails[1].z)),
                                sleepers=L.sleeper_x if L.params.kind == "ballasted" else np.zeros(0)))
    return tuple(out)


class FrameReader:
    """Reads one recording frame from the current Exudyn state."""

    def __init__(self, model: Model, deck_shapes: np.ndarray | None) -> None:
        self.model = model
        mbs = model.mbs
        train = model.train
        bodies = model.bodies
        self.slots = np.array([[train.global_index(b.body, s) for s in range(6)] for b in bodies], int).reshape(-1, 6)
        self.ref = np.array([train.ref[b.body] for b in bodies], float).reshape(-1, 3)
        # the train each body travels with (its reference pose moves with that train's s(t))
        of_train = {id(b): ti for ti, cars in enumerate(model.cars) for car in cars for b in car.bodies}
        self.body_train = np.array([of_train[id(b)] for b in bodies], int)
        self.deck_shapes = deck_shapes
        self.modal = mbs.GetNodeODE2Index(model.bridge.modal_node) if model.bridge is not None else None
        self.n_modes = model.basis.n_modes if model.basis is not None else 0
        self.uz_names = [n for n in model.basis.responses if n.endswith(".uz")] if model.basis is not None else []
        self.uz_modal = (np.stack([model.basis.responses[n].modal for n in self.uz_names], axis=1)
                         if self.uz_names else None)
        self.cars = [car for cars in model.cars for car in cars if car.car_body is not None]
        self.car_slots = np.array([train.global_index(car.car_body.body, 2) for car in self.cars], int)

    def read(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, dict[str, np.ndarray], list | None]:
        """positions (n × 3) [m], quaternions (n × 4, xyzw), deck uz (n_x) [m], scalar groups, and per
        flexible track its rails' and sleepers' vertical displacements [m] (None: rigid rails)."""
        from .rail_contacts import travel
        mbs = self.model.mbs
        sd = mbs.systemData
        q = np.asarray(sd.GetODE2Coordinates())
        t = float(sd.GetTime())
        ok = self.slots >= 0
        u = np.where(ok, q[np.maximum(self.slots, 0)], 0.0)
        pos = self.ref + u[:, :3]
        if self.model.trains:
            pos[:, 0] += travel(self.model.trains, t)[self.body_train, 0]
        quat = _quaternions(u[:, 3:])
        scalars: dict[str, np.ndarray] = {}
        deck = None
        if self.modal is not None:
            qm = q[self.modal:self.modal + self.n_modes]
            qa = np.asarray(mbs.systemData.GetODE2Coordinates_tt())[self.modal:self.modal + self.n_modes]
            deck = self.deck_shapes @ qm
            scalars["deck/uz_mm"] = 1e3 * (self.uz_modal.T @ qm)
            scalars["deck/az_m_s2"] = self.uz_modal.T @ qa
        if self.model.contacts:
            # the contacts as last evaluated at a step start (this frame's state)
            scalars["wheel/Q_kN"] = -self.model.element.force[:, 2] / 1e3
        if self.cars:
            scalars["car/acc_z_m_s2"] = np.asarray(sd.GetODE2Coordinates_tt())[self.car_slots]
        from .elastic_track import ElasticSupport
        tracks = self.model.support.vertical_displacements() if isinstance(self.model.support, ElasticSupport) else None
        return pos, quat, deck, scalars, tracks


def _quaternions(angles: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w) of Tait–Bryan angles (n × 3) [rad], R = Rx(φ)·Ry(θ)·Rz(ψ):
    the product q_x(φ) ⊗ q_y(θ) ⊗ q_z(ψ), vectorised over the bodies."""
    h = 0.5 * np.asarray(angles, float)
    c, s = np.cos(h), np.sin(h)
    cx, cy, cz, sx, sy, sz = c[:, 0], c[:, 1], c[:, 2], s[:, 0], s[:, 1], s[:, 2]
    w = cx * cy * cz - sx * sy * sz
    x = sx * cy * cz + cx * sy * sz
    y = cx * sy * cz - sx * cy * sz
    z = cx * cy * sz + sx * sy * cz
    return np.column_stack((x, y, z, w))
