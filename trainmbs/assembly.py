"""Assembly of the coupled Exudyn model: flexible bridge (FFRF), rigid approach track, trains.

Every contact point of every car gets a :class:`RailContact` on its rail line; moving-force cars
get moving loads. One PreStep function moves all contact points along their rails (vectorised per
rail line), switching between bridge and approach connectors, and applies the rail irregularity
r(s) through the contact offset. The model starts from static equilibrium (:func:`static_equilibrium`):
suspension preloads, Hertz penetrations and the bridge deflected under whatever stands on it.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from bridges.base.errors import SolverError
from bridges.ffrf import SOLVER_FAILURES, BridgeBody, add_bridge
from bridges.modal_basis import Line, ModalBasis
from bridges.moving_contact import MovingRailPoint

from .consist import Train
from .contact import CompiledLaws, RailContact
from .lateral import creep_parameters_from_profiles
from .vehicle_types import GRAVITY
from .vehicles import BodyInfo, CarBuilder, CarModel, ContactPoint, ForcePoint

#: rail irregularity hook: (track, rail, s [m] array) -> (vertical r [m], dr/ds [-], lateral ry [m],
#: dry/ds [-]) arrays
Irregularity = Callable[[int, int, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class TrackLine:
    """A rail line of rigid track (no bridge): lateral position y [m] and rail-top height z [m]."""

    name: str
    y: float
    z: float
    start: float = np.inf
    end: float = -np.inf


@dataclass
class ContactInfo:
    """A contact of a train: its :class:`RailContact`, the car point, the train index and the
    contact's position along x at t = 0 [m]."""

    contact: RailContact
    point: ContactPoint
    train: int
    car: int
    s0: float
    track: int


@dataclass
class LoadInfo:
    """A moving force of a moving-force car: rail point, Exudyn load, force [N], x at t = 0 [m]."""

    point: MovingRailPoint | None
    load: int | None
    force: ForcePoint
    train: int
    car: int
    s0: float
    track: int
    on: bool = False


@dataclass
class Model:
    """The assembled system and the handles the runner needs."""

    sc: exu.SystemContainer
    mbs: exu.MainSystem
    basis: ModalBasis | None
    bridge: BridgeBody | None
    ground: int
    trains: list[Train]
    cars: list[list[CarModel]]
    contacts: list[ContactInfo]
    loads: list[LoadInfo]
    irregularity: Irregularity | None = None
    laws: CompiledLaws | None = None
    static: bool = True
    step_hook: Callable[[float], None] | None = None
    _groups: list = field(default_factory=list)
    _s0: tuple | None = None
    step_error: Exception | None = None
    ground_motion: object | None = None
    keep: list = field(default_factory=list)
    creep_elements: list = field(default_factory=list)
    profile: object | None = None                    # trainmbs.wheel_contact.ProfileContacts
    wheel_pairs: list = field(default_factory=list)   # profile contact: (left, right) contact indices per wheelset
    flange_clearance: float | None = None        # m: where the flange touches (creep and profile models)
    _modal_index: int = 0
    _shape_y: np.ndarray | None = None
    _shape_z: np.ndarray | None = None

    @property
    def bodies(self) -> list[BodyInfo]:
        """All train bodies in order."""
        return [b for cars in self.cars for car in cars for b in car.bodies]

    def rail_lines(self, track: int) -> tuple:
        """Rail lines (left, right) of ``track``."""
        if self.basis is not None:
            return (self.basis.rail_line(track, 0), self.basis.rail_line(track, 1))
        return RIGID_TRACK_LINES(track)

    def _travel(self, t: float | np.ndarray) -> np.ndarray:
        """Signed distance travelled by each train at time(s) t [s] (trains × times)."""
        return np.array([tr.direction * np.atleast_1d(tr.profile.distance(t)) for tr in self.trains])

    def positions(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Contact and load positions along x at time t [s] (t = 0 during the static solution)."""
        if self._s0 is None:
            self._s0 = (np.array([c.s0 for c in self.contacts]), np.array([c.train for c in self.contacts], int),
                        np.array([ld.s0 for ld in self.loads]), np.array([ld.train for ld in self.loads], int))
        s0c, tc, s0l, tl = self._s0
        travel = self._travel(t)[:, 0] if self.trains else np.zeros(0)
        return s0c + travel[tc], s0l + travel[tl]

    def positions_array(self, t: np.ndarray) -> list[np.ndarray]:
        """Position histories along x [m] of every contact at times t [s]."""
        travel = self._travel(t)
        return [c.s0 + travel[c.train] for c in self.contacts]

    def speeds(self, t: float) -> np.ndarray:
        """ds/dt of every contact [m/s] (signed by the train's direction)."""
        v = np.array([tr.direction * float(tr.profile.velocity(t)) for tr in self.trains])
        return v[self._s0[1]] if self.contacts else np.zeros(0)

    def move(self, t: float) -> None:
        """Put every contact point and moving load where it is at time t [s], with the rail
        irregularity r(s) in the contact offset and the convective rail velocities ṡ·∂u/∂s and
        ṡ·r′(s) in the compiled laws."""
        tt = 0.0 if self.static else t
        s_c, s_l = self.positions(tt)
        sdot = self.speeds(tt) if not self.static else np.zeros(len(s_c))
        uy = uz = None
        if self.bridge is not None and not self.static:
            i0 = self._modal_index
            q = np.asarray(self.mbs.systemData.GetODE2Coordinates())[i0:i0 + self.basis.n_modes]
            uy, uz = self._shape_y @ q, self._shape_z @ q
        for line, idx, contacts in self._groups:
            s = s_c[idx]
            if self.irregularity is not None:
                r, dr, ry, dry = self.irregularity(self.contacts[idx[0]].track, self.contacts[idx[0]].point.rail, s)
            else:
                r = dr = ry = dry = np.zeros(len(idx))
            sd = sdot[idx]
            sl, rl, ryl = s.tolist(), np.asarray(r, float).tolist(), np.asarray(ry, float).tolist()
            if isinstance(line, Line):
                nodes, weights, dweights, on = line.locate_with_slope(s)
                if uz is not None:
                    cz = (sd * (np.einsum("mk,mk->m", dweights, uz[nodes]) + dr)).tolist()
                    cy = (sd * (np.einsum("mk,mk->m", dweights, uy[nodes]) + dry)).tolist()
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
        if self.creep_elements and self.irregularity is not None:
            # linear creep: the wheelset's track line follows the mean lateral rail position and rate
            for conn, left, right in self.creep_elements:
                cl, cr = self.contacts[left].contact, self.contacts[right].contact
                ry, rate = 0.5 * (cl.ry + cr.ry), 0.5 * (cl.ry_rate + cr.ry_rate)
                self.mbs.SetObjectParameter(conn, "offset", [0.0, float(ry), 0.0, float(rate), 0.0, 0.0])
        if self.profile is not None and self.mbs.systemIsConsistent:    # also between static solutions
            self.profile.update(self.mbs, tt)
        for ld, s in zip(self.loads, s_l.tolist()):
            if ld.point is None:
                continue
            line = ld.point.line
            on = line.start <= s <= line.end
            if on:
                ld.point.update(s)
            if on != ld.on:
                self.mbs.SetLoadParameter(ld.load, "loadVector", [0.0, 0.0, -ld.force.load if on else 0.0])
                ld.on = on


    def wheel_lift(self, i: int, dy: np.ndarray, dz: np.ndarray) -> np.ndarray:
        """Gap [m] of contact i between wheel and rail (positive = lifted) from its connector's
        lateral and vertical displacement dy, dz [m]: dz itself, or with the profile contact
        dz − h(u), the wheel centre's height above its rigid-contact position."""
        law = self.contacts[i].contact.wheel_law
        if law is None:
            return dz
        return dz - law.table.height_at(law.sigma * np.asarray(dy))[0]


def RIGID_TRACK_LINES(track: int, gauge_half: float = 0.75, z: float = 0.0) -> tuple[TrackLine, TrackLine]:
    """Rail lines of a rigid straight track (no bridge): rails at ±0.75 m, rail top at z = 0."""
    return (TrackLine(f"track{track}.rail0", gauge_half, z), TrackLine(f"track{track}.rail1", -gauge_half, z))


def build_model(trains: list[Train], basis: ModalBasis | None, irregularity: Irregularity | None = None,
                tread: str = "worn", spin: str = "kinematic", lateral: str = "guidance",
                ground_motion=None, support_drives=None) -> Model:
    """Assemble bridge, approaches and trains (not yet at equilibrium; see :func:`static_equilibrium`).

    ``lateral``: "guidance" (wheels follow the rails laterally, no-lateral-slip), "creep" (linear
    Kalker creep per wheelset with S1002/60E1 equivalent conicity and a flange stop, relative to
    the track line, ``trainmbs.lateral``) or "profile" (the full S1002/60E1 contact per wheel in its
    own contact plane, on the moving rail point of the deck or the approach,
    ``trainmbs.wheel_contact``).

    ``ground_motion`` (a :class:`bridges.seismic.GroundDrive`): uniform earthquake input — the
    bridge frame and the approach track (a rigid track body carrying every approach and guidance
    marker) follow the ground (Yang–Yau–Wu ch. 11). ``support_drives``: one drive per bearing line of
    a Craig–Bampton basis (multi-support input, e.g. wave passage); the approach track then follows
    ``ground_motion``."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    fixed = mbs.AddObject(eii.ObjectGround(referencePosition=[0, 0, 0]))
    ground = fixed
    if ground_motion is not None:
        from bridges.seismic import drive_joint
        from exudyn.rigidBodyUtilities import RigidBodyInertia
        track = mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=1.0, inertiaTensor=np.eye(3)),
                                    referencePosition=[0.0, 0.0, 0.0], returnDict=True, show=False)
        ground = track["bodyNumber"]
        mg = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=fixed, localPosition=[0.0, 0.0, 0.0]))
        mt = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
        joint = mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[mg, mt], constrainedAxes=[1] * 6,
                                                     visualization=eii.VObjectJointGeneric(show=False)))
        drive_joint(mbs, joint, ground_motion)
    bridge = add_bridge(mbs, basis, ground=fixed) if basis is not None else None
    if bridge is not None and basis.n_constraint:
        # Craig–Bampton basis: every support prescribed (its own record for wave passage, the
        # uniform motion, or at rest); the frame follows the first support
        from bridges.seismic import hold_supports
        hold_supports(mbs, bridge, basis, support_drives, ground_motion)
    elif bridge is not None and ground_motion is not None:
        from bridges.seismic import drive_frame
        drive_frame(mbs, bridge, ground_motion)
    laws = CompiledLaws(mbs)
    builder = CarBuilder(mbs, ground, spin=spin)
    model = Model(sc, mbs, basis, bridge, ground, trains, [], [], [], irregularity, laws)
    model.ground_motion = ground_motion
    for ti, train in enumerate(trains):
        lines = model.rail_lines(train.track)
        y_track = 0.5 * (lines[0].y + lines[1].y)
        z_rail = lines[0].z
        v0 = float(train.profile.velocity(0.0))
        guidance = laws.guidance(train.profile, train.direction)
        centres = [float(c) for c in train.car_centres()]
        if train.articulated:
            built = builder.build_articulated(train.name, list(train.cars), centres, y_track, z_rail, v0,
                                              train.direction, tread)
        else:
            built = []
            for ci, (vt, xc) in enumerate(zip(train.cars, centres)):
                car = builder.build(f"{train.name}/car{ci}", vt, xc, y_track, z_rail, v0, train.direction, tread)
                if built:
                    builder.couple(built[-1], car)
                built.append(car)
        cars = []
        for ci, (car, xc) in enumerate(zip(built, centres)):
            cars.append(car)
            creep = lateral in ("creep", "profile") and car.vehicle.kind in ("car_2d", "car_3d")
            params = creep_parameters_from_profiles(car.vehicle.total_mass * GRAVITY / 8) if creep else None
            wheel_laws = _wheel_laws(model, car, train) if lateral == "profile" and creep else None
            for k, cp in enumerate(car.contacts):
                s0 = float(xc + cp.offset)
                line = lines[cp.rail]
                # creep model: no lateral guidance, Hertz constant of the S1002/60E1 pair (local curvatures)
                law = (dataclasses.replace(cp.law, ky=0.0, cy=0.0, stiffness=params.hertz_G ** -1.5)
                       if creep else cp.law)
                wl = wheel_laws[k] if wheel_laws else None
                # the guidance holds the marker at its rest position beside the rail (no preload);
                # the profile contact takes the wheel's actual position relative to its rail
                rest = float(cp.y - line.y) if wl is None else 0.0
                rc = RailContact(mbs, bridge if isinstance(line, Line) else None, ground, line, cp.marker,
                                 law, laws, s0, guidance, guide=not creep, wheel_law=wl, lateral_rest=rest)
                if wl is not None:
                    model.profile.attach(wl, rc)
                model.contacts.append(ContactInfo(rc, cp, ti, ci, s0, train.track))
            if creep:
                _add_creep(model, car, train, guidance, y_track, z_rail, params)
            for fp in car.forces:
                s0 = float(xc + fp.offset)
                line = lines[fp.rail]
                if isinstance(line, Line) and bridge is not None:
                    pt = MovingRailPoint(mbs, bridge, line, s0)
                    load = mbs.AddLoad(eii.LoadForceVector(markerNumber=pt.bridge_marker, loadVector=[0.0, 0.0, 0.0]))
                    model.loads.append(LoadInfo(pt, load, fp, ti, ci, s0, train.track))
                else:
                    model.loads.append(LoadInfo(None, None, fp, ti, ci, s0, train.track))
        model.cars.append(cars)
    # group contacts by rail line for vectorised location
    groups: dict[tuple[int, int], list[int]] = {}
    for i, c in enumerate(model.contacts):
        groups.setdefault((c.track, c.point.rail), []).append(i)
    model._groups = [(model.rail_lines(track)[rail], np.array(idx), [model.contacts[i].contact for i in idx])
                     for (track, rail), idx in groups.items()]

    def pre_step(mbs: exu.MainSystem, t: float) -> bool:
        try:
            model.move(t)
            if model.step_hook is not None and not model.static:
                model.step_hook(t)
        except BaseException as exc:
            # stop the solver cleanly at this step; simulate() decides: a derailment verdict, a
            # solver failure, an interruption — or a programming error, raised again there
            model.step_error = exc
            return False
        return True

    mbs.SetPreStepUserFunction(pre_step)
    model.move(0.0)
    mbs.Assemble()
    if bridge is not None:
        model._modal_index = mbs.GetNodeODE2Index(bridge.modal_node)
        model._shape_y, model._shape_z = basis.shapes[1::3], basis.shapes[2::3]
    model.positions(0.0)
    return model


def _wheel_laws(model: Model, car: CarModel, train: Train) -> list:
    """Per-wheel profile contact laws of a car (S1002 on 60E1 at 1:40), in the order of its
    contacts (ws0 L, ws0 R, ws1 L, ...)."""
    from .wheel_contact import ProfileContacts
    from .wheel_rail.wheel_table import wheel_table
    if model.profile is None:
        model.profile = ProfileContacts(wheel_table())
        model.flange_clearance = model.profile.table.y_flange
    first = len(model.contacts)
    wheelsets = [b for b in car.bodies if "/ws" in b.name]
    out = []
    for k, b in enumerate(wheelsets):
        markers = (car.contacts[2 * k].marker, car.contacts[2 * k + 1].marker)
        out.extend(model.profile.add_wheelset(model.mbs, b.node, markers, train.profile, train.direction,
                                              model.laws.clock))
        model.wheel_pairs.append((first + 2 * k, first + 2 * k + 1))
    return out


def _add_creep(model: Model, car: CarModel, train: Train, guidance, y_track: float, z_rail: float, params) -> None:
    """Centre guidance of every wheelset of a car and, for the linear creep model, its lateral creep
    element (the profile contact is in the wheels' contact connectors)."""
    from .contact import add_guidance
    from .lateral import add_wheelset_creep
    mbs, v = model.mbs, car.vehicle
    r = v.wheel_radius
    if model.profile is None:
        model.flange_clearance = params.flange_clearance
    first = len(model.contacts) - len(car.contacts)        # the car's contacts: ws0 L, ws0 R, ws1 L, ...
    wheelsets = [b for b in car.bodies if "/ws" in b.name]
    for k, b in enumerate(wheelsets):
        mc = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=b.body, localPosition=[0.0, 0.0, 0.0]))
        mg = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=model.ground, localPosition=[0.0, y_track, z_rail + r]))
        add_guidance(mbs, mg, mc, b.position[0], 1e8, 4e5, guidance)
        if model.profile is not None:
            continue
        conn, fn = add_wheelset_creep(mbs, b.body, model.ground, y_track, z_rail + r, params, train.profile,
                                      train.direction, model.laws.clock)
        model.keep.append(fn)
        model.creep_elements.append((conn, first + 2 * k, first + 2 * k + 1))


def static_equilibrium(model: Model, settings: exu.SimulationSettings | None = None) -> None:
    """Solve the static equilibrium under gravity with the spins held, make it the initial state
    (velocities kept) and release the spin locks."""
    mbs = model.mbs
    ss = settings or exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.staticSolver.numberOfLoadSteps = 4
    ss.staticSolver.newton.relativeTolerance = 1e-10
    ss.staticSolver.verboseMode = 0
    model.static = True
    model.laws.clock.SetValue(0.0)
    if model.ground_motion is not None:
        model.ground_motion.enabled = False       # the static solution stands on ground at rest
    v0 = mbs.systemData.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial)
    _prepenetrate(model)
    # the profile contact's table segments and evaluated contact points follow the wheels between
    # static solutions (the static solver calls no PreStep): solve again from the last solution
    # until no wheel changes them
    for _ in range(8):
        segments = _static_segments(model)
        try:
            ok = exu.SolveStatic(mbs, ss, showHints=False, showCausingItems=False)
        except SOLVER_FAILURES as exc:
            raise SolverError(0.0, f"static equilibrium failed: {str(exc).splitlines()[0]}"
                                   f" — {unsettled(model)}") from exc
        if not ok:
            raise SolverError(0.0, f"static equilibrium did not converge — {unsettled(model)}")
        if model.profile is None:
            break
        q = np.array(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Current))
        _store_initial(mbs, q, np.array(v0))
        mbs.Assemble()
        if _static_segments(model) == segments:
            break
    q = np.array(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Current))
    for car in (c for cars in model.cars for c in cars):
        for j in car.spin_locks:
            mbs.SetObjectParameter(j, "activeConnector", False)
    _store_initial(mbs, q, np.array(v0))
    mbs.Assemble()
    model.laws.clock.SetValue(1.0)
    if model.ground_motion is not None:
        model.ground_motion.enabled = True
    model.static = False


def unsettled(model: Model) -> str:
    """The likely cause of a failed static solution, from the solver's last iterate: the wheels
    that do not touch their rails (a Hertz contact has no stiffness at zero penetration, so such a
    wheelset is unsupported) or else the body that moved farthest from the start."""
    mbs = model.mbs
    try:
        q = np.array(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Current))
        q0 = np.array(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial))
        free = []
        for c in model.contacts:
            rc = c.contact
            conn = rc.bridge_connector if rc.on_bridge else rc.ground_connector
            lift = float(mbs.GetObjectOutput(conn, exu.OutputVariableType.Displacement,
                                             configuration=exu.ConfigurationType.Current)[2])
            if lift > 0 or not np.isfinite(lift):
                free.append(f"{c.point.label} ({1e3 * lift:.1f} mm above the rail)")
    except (RuntimeError, ValueError) as exc:       # no consistent state to look at
        return f"likely cause unknown ({exc})"
    if free:
        more = f" and {len(free) - 3} more" if len(free) > 3 else ""
        return (f"likely cause: wheel(s) not touching the rail, no contact stiffness: {', '.join(free[:3])}{more}"
                " — check the vehicle's static wheel loads and start position")
    moved = [(float(np.linalg.norm((q - q0)[mbs.GetNodeODE2Index(b.node):][:3])), b.name) for b in model.bodies]
    if not moved:
        return "likely cause: the bridge (no train body moved)"
    d, name = max(moved)
    return (f"likely cause: {name} did not settle (moved {d:.3g} m from its start)"
            " — check its suspension stiffnesses")


def _static_segments(model: Model) -> list:
    """Place the profile contact's wheels at their current positions; their table segments and
    the contact points the law evaluates."""
    if model.profile is None:
        return []
    model.profile.update(model.mbs, 0.0)
    return model.profile.segments.tolist() + model.profile.active.ravel().tolist()


def _store_initial(mbs: exu.MainSystem, q: np.ndarray, v: np.ndarray) -> None:
    """Write coordinates and velocities into the nodes' initial values, so that any later
    Assemble() (e.g. after adding sensors) starts from them."""
    for n in range(mbs.systemData.NumberOfNodes()):
        node = mbs.GetNode(n)
        if "initialCoordinates" not in node:
            continue
        i = mbs.GetNodeODE2Index(n)
        k = len(node["referenceCoordinates"])
        mbs.SetNodeParameter(n, "initialCoordinates", [float(x) for x in q[i:i + k]])
        key = "initialVelocities" if "initialVelocities" in node else "initialCoordinates_t"
        if key in node:
            mbs.SetNodeParameter(n, key, [float(x) for x in v[i:i + k]])


def _prepenetrate(model: Model) -> None:
    """Start the static solution near equilibrium: lower every body by the Hertz penetration of a
    weight-share wheel load plus the suspension deflections (Hertz stiffness is zero at zero
    penetration, which would make the first Newton step singular)."""
    from .vehicle_types import hertz_constant
    mbs = model.mbs
    q = np.array(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial))
    qdot = np.array(mbs.systemData.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial))
    for cars in model.cars:
        for car in cars:
            v = car.vehicle
            if not car.contacts:
                continue
            law = car.contacts[0].law
            n_contacts = len(car.contacts)
            wheel_load = v.total_mass * GRAVITY / n_contacts
            if law.kind == "hertz":
                delta = hertz_constant(v.wheel_radius) * wheel_load ** (2 / 3)
            else:
                delta = wheel_load / law.stiffness
            for b in car.bodies:
                dz = delta
                if v.kind in ("car_2d", "car_3d") and "ws" not in b.name:
                    n_boxes = 8
                    dz += (v.total_mass - 4 * v.wheelset.mass) * GRAVITY / n_boxes / v.primary.kz
                    if b.name.endswith("/body"):
                        dz += v.car_body.mass * GRAVITY / 4 / v.secondary.kz
                elif v.kind in ("sprung_mass", "rigid_bar") and v.unsprung_mass > 0 and "wheel" not in b.name:
                    dz += v.car_body.mass * GRAVITY / (2 if v.kind == "rigid_bar" else 1) / v.secondary.kz
                i = mbs.GetNodeODE2Index(b.node)
                q[i + 2] -= dz
    for ws, (left, right) in zip(model.profile.wheelsets if model.profile else [], model.wheel_pairs):
        # profile contact: each wheelset starts over its rails (mean lateral rail irregularity)
        ry = 0.5 * (model.contacts[left].contact.ry + model.contacts[right].contact.ry)
        q[mbs.GetNodeODE2Index(ws["node"]) + 1] += ry
    _store_initial(mbs, q, qdot)
    mbs.Assemble()
