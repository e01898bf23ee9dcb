"""Exudyn models of one car at each fidelity level, all through the same interface.

:func:`build_car` adds a car's bodies, suspensions and dampers to an Exudyn system and returns a
:class:`CarModel` listing its bodies and its contact points (a body marker, the axle offset along the
car, the rail, the contact law) or force points (moving-force cars). Coordinates: x along the track,
y left, z up; heights are measured from the rail top. A car runs in ``direction`` +1 (towards +x)
or −1 (mirrored about its centre, running towards −x).

Levels (Yang–Yau–Wu §1.2): moving force, moving mass (rigid contact), sprung mass (Biggs; spring
unit on the rail), rigid bar with pitching on two spring units (ch. 7), 2D car (car body, bogies and
wheelsets restrained to the vertical plane) and 3D car (6 DOF per body, 3D primary and secondary
suspensions, secondary lateral damper, yaw dampers with series stiffness, anti-roll bar, lateral
bump stops).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
from exudyn.advancedUtilities import CreateSymbolicUserFunction
from exudyn.rigidBodyUtilities import RigidBodyInertia

from .contact import ContactLaw
from .vehicle_types import GRAVITY, VehicleType, hertz_constant

esym = exu.symbolic

#: penalty stiffness of the "rigid" contact of a moving mass [N/m per rail]
MOVING_MASS_STIFFNESS = 5e9
#: free height of spring units standing on the rail (sprung mass, rigid bar) [m]
UNIT_HEIGHT = 1.0
#: coupler between car bodies: longitudinal stiffness [N/m] and damping [N·s/m]; pin-jointed coupler
#: bars carry no vertical or lateral force between the car ends (small-angle approximation)
COUPLER_K = (1e7, 0.0, 0.0)
COUPLER_C = (1e5, 0.0, 0.0)
#: mass of the node between a yaw damper and its series spring [kg] (negligible, keeps it ODE2)
MAXWELL_NODE_MASS = 1.0


@dataclass
class BodyInfo:
    """A body of the train: Exudyn node and object, drawing ``kind`` and ``size`` [m], ``rigid``
    (6 DOF node with Euler parameters) or point mass."""

    name: str
    node: int
    body: int
    kind: str
    size: tuple[float, float, float]
    rigid: bool
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class ContactPoint:
    """A point of the car that rolls or stands on a rail: body marker at the axle centre (or the
    spring unit's top), axle offset from the car centre along the car [m] (+ = front), rail 0 left
    / 1 right, and its normal law. ``axle`` numbers the car's axles front to rear; ``y`` [m] is the
    marker's lateral position in the undisturbed car (the rail's for a wheel, the track centre's
    for the one marker of a sprung or moving mass on both rails)."""

    marker: int
    offset: float
    rail: int
    law: ContactLaw
    axle: int
    label: str
    y: float


@dataclass
class ForcePoint:
    """A moving vertical force [N] at an axle offset [m] on a rail (moving-force cars)."""

    offset: float
    rail: int
    load: float
    axle: int
    label: str


@dataclass
class CarModel:
    """What :func:`build_car` added: bodies, contact and force points, the car-body body (for
    accelerations), the spin-lock joints to release after the static solution, planar joints, and
    the car's end markers for couplers (front, rear)."""

    name: str
    vehicle: VehicleType
    bodies: list[BodyInfo] = field(default_factory=list)
    contacts: list[ContactPoint] = field(default_factory=list)
    forces: list[ForcePoint] = field(default_factory=list)
    car_body: int | None = None
    car_body_node: int | None = None
    spin_locks: list[int] = field(default_factory=list)
    ends: tuple[int, int] | None = None
    centre: float = 0.0


def _bump_uf(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
    """Lateral bump stop: k·(|d| − gap)·sign(d) beyond the clearance gap = stiffness[0] (compiled)."""
    d = displacement[1]
    gap = stiffness[0]
    k = stiffness[1]
    fy = esym.IfThenElse(d > gap, k * (d - gap), esym.IfThenElse(d < -gap, k * (d + gap), esym.Real(0.0)))
    return [esym.Real(0.0) * d, fy, esym.Real(0.0) * d]


class CarBuilder:
    """Adds cars to one Exudyn system (holds the system's shared compiled functions).

    Wheelset spin: "kinematic" (default) keeps each wheelset's rotation about its axle locked, so
    rolling enters only through the contact kinematics (ω = v/R) and gyroscopic moments are
    neglected — exact for vertical dynamics, and it keeps modified Newton at about one iteration
    per step; "dynamic" integrates the spinning wheelset (initial ω = v/R; gyroscopic coupling of
    yaw and roll included), about 4× slower because the velocity-dependent gyroscopic Jacobian
    forces frequent Jacobian updates (measured: 7.6 vs 1.0 Newton iterations per step). Contact
    markers sit at the axle centre in both cases (exudyn notes §5, pitfall 1).
    """

    def __init__(self, mbs: exu.MainSystem, ground: int, gravity: float = GRAVITY, spin: str = "kinematic") -> None:
        self.mbs = mbs
        self.ground = ground
        self.spin = spin
        self.g = [0.0, 0.0, -gravity]
        self._bump = None

    # --- primitives ----------------------------------------------------------------------------
    def rigid(self, car: CarModel, name: str, b, pos, vel, omega, kind: str = "box") -> BodyInfo:
        inertia = RigidBodyInertia(mass=b.mass, inertiaTensor=np.diag([b.Ixx, b.Iyy, b.Izz]))
        d = self.mbs.CreateRigidBody(name=f"{car.name}.{name}", inertia=inertia, referencePosition=list(map(float, pos)),
                                     initialVelocity=list(map(float, vel)), initialAngularVelocity=list(map(float, omega)),
                                     gravity=self.g, returnDict=True, show=False)
        info = BodyInfo(f"{car.name}/{name}", int(d["nodeNumber"]), int(d["bodyNumber"]), kind, tuple(b.size), True,
                        tuple(map(float, pos)), tuple(map(float, vel)))
        car.bodies.append(info)
        return info

    def point_mass(self, car: CarModel, name: str, mass: float, pos, vel, size=(1.0, 1.0, 1.0)) -> BodyInfo:
        n = self.mbs.AddNode(eii.NodePoint(referenceCoordinates=list(map(float, pos)), initialVelocities=list(map(float, vel))))
        o = self.mbs.AddObject(eii.MassPoint(mass=mass, nodeNumber=n, visualization=eii.VMassPoint(show=False)))
        m = self.mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=n))
        self.mbs.AddLoad(eii.LoadForceVector(markerNumber=m, loadVector=[0.0, 0.0, mass * self.g[2]]))
        info = BodyInfo(f"{car.name}/{name}", int(n), int(o), "box", tuple(size), False,
                        tuple(map(float, pos)), tuple(map(float, vel)))
        car.bodies.append(info)
        return info

    def marker(self, body: BodyInfo, local) -> int:
        if body.rigid:
            return self.mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body.body, localPosition=list(map(float, local))))
        return self.mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=body.node))

    def spring(self, m0: int, m1: int, k, c) -> int:
        return self.mbs.AddObject(eii.ObjectConnectorCartesianSpringDamper(
            markerNumbers=[m0, m1], stiffness=list(map(float, k)), damping=list(map(float, c)),
            visualization=eii.VCartesianSpringDamper(show=False)))

    def planar(self, body: BodyInfo) -> None:
        """Restrain y, roll and yaw of a body (vertical-plane models)."""
        mg = self.mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=self.ground, localPosition=[0.0, 0.0, 0.0]))
        mb = self.mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body.body, localPosition=[0.0, 0.0, 0.0]))
        self.mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[mg, mb], constrainedAxes=[0, 1, 0, 1, 0, 1],
                                                  visualization=eii.VObjectJointGeneric(show=False)))

    def spin_lock(self, car: CarModel, wheelset: BodyInfo) -> None:
        """A joint that holds the wheelset spin: during the static solution always, during the run
        only with kinematic spin (dynamic spin releases it after the static solution)."""
        mg = self.mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=self.ground, localPosition=[0.0, 0.0, 0.0]))
        mb = self.mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=wheelset.body, localPosition=[0.0, 0.0, 0.0]))
        joint = self.mbs.AddObject(eii.ObjectJointGeneric(
            markerNumbers=[mg, mb], constrainedAxes=[0, 0, 0, 0, 1, 0], visualization=eii.VObjectJointGeneric(show=False)))
        if self.spin == "dynamic":
            car.spin_locks.append(joint)

    # --- cars ----------------------------------------------------------------------------------
    def build(self, name: str, v: VehicleType, x_centre: float, y_track: float, z_rail: float,
              speed: float, direction: int = 1, tread: str = "worn") -> CarModel:
        """Add car ``v`` with its centre at x_centre [m] on a track at y_track [m] with rail top at
        z_rail [m], moving at ``speed`` [m/s] in ``direction`` (+1/−1)."""
        car = CarModel(name, v, centre=float(x_centre))
        d = 1 if direction >= 0 else -1
        vel = np.array([d * speed, 0.0, 0.0])
        kind = v.kind
        if kind == "moving_force":
            loads = v.static_axle_loads()
            for i, (off, p) in enumerate(zip(v.axle_offsets(), loads)):
                for rail in (0, 1):
                    car.forces.append(ForcePoint(d * off, rail, 0.5 * p, i, f"{name}.ax{i}.{'LR'[rail]}"))
            return car
        if kind in ("moving_mass", "sprung_mass"):
            self._point_car(car, v, x_centre, y_track, z_rail, vel, tread)
            return car
        if kind == "rigid_bar":
            self._rigid_bar(car, v, x_centre, y_track, z_rail, vel, d, tread)
            return car
        self._bogie_car(car, v, x_centre, y_track, z_rail, vel, d, tread)
        return car

    def _wheel_law(self, v: VehicleType, tread: str, wheel_load: float) -> ContactLaw:
        g = hertz_constant(v.wheel_radius, tread)
        return ContactLaw("hertz", g ** -1.5, 0.0, v.wheel_radius)

    def _point_car(self, car, v, xc, yt, zr, vel, tread) -> None:
        if v.kind == "moving_mass":
            body = self.point_mass(car, "mass", v.car_body.mass, (xc, yt, zr + 0.5), vel, (1.0, 1.0, 1.0))
            law = ContactLaw("linear", MOVING_MASS_STIFFNESS, 0.0, 0.5)
            m = self.marker(body, (0, 0, 0))
            for rail in (0, 1):
                car.contacts.append(ContactPoint(m, 0.0, rail, law, 0, f"{car.name}.ax0.{'LR'[rail]}", yt))
            return
        s = v.secondary
        if v.unsprung_mass > 0:
            wheel_load = (v.car_body.mass + v.unsprung_mass) * GRAVITY / 2
            wheel = self.point_mass(car, "wheel", v.unsprung_mass, (xc, yt, zr + v.wheel_radius), vel, (0.9, 1.5, 0.9))
            mass = self.point_mass(car, "mass", v.car_body.mass, (xc, yt, zr + v.wheel_radius + UNIT_HEIGHT), vel, (2.0, 2.0, 1.0))
            self.spring(self.marker(wheel, (0, 0, 0)), self.marker(mass, (0, 0, 0)), (1e7, 1e7, s.kz), (1e4, 1e4, s.cz))
            law = self._wheel_law(v, tread, wheel_load)
            m = self.marker(wheel, (0, 0, 0))
        else:
            mass = self.point_mass(car, "mass", v.car_body.mass, (xc, yt, zr + UNIT_HEIGHT), vel, (2.0, 2.0, 1.0))
            law = ContactLaw("linear", s.kz / 2, s.cz / 2, UNIT_HEIGHT)
            m = self.marker(mass, (0, 0, 0))
        car.car_body, car.car_body_node = mass.body, mass.node
        for rail in (0, 1):
            car.contacts.append(ContactPoint(m, 0.0, rail, law, 0, f"{car.name}.ax0.{'LR'[rail]}", yt))

    def _rigid_bar(self, car, v, xc, yt, zr, vel, d, tread) -> None:
        s, lc, b = v.secondary, v.bogie_centre_distance / 2, v.contact_half_spacing
        h = UNIT_HEIGHT + (v.wheel_radius if v.unsprung_mass > 0 else 0.0)
        bar = self.rigid(car, "body", v.car_body, (xc, yt, zr + h), vel, (0, 0, 0))
        self.planar(bar)
        car.car_body, car.car_body_node = bar.body, bar.node
        for axle, off in enumerate((lc, -lc)):
            x = d * off
            if v.unsprung_mass > 0:
                wheel = self.point_mass(car, f"wheel{axle}", v.unsprung_mass, (xc + x, yt, zr + v.wheel_radius), vel, (0.9, 1.5, 0.9))
                self.spring(self.marker(wheel, (0, 0, 0)), self.marker(bar, (x, 0, -UNIT_HEIGHT)), (1e7, 1e7, s.kz), (1e4, 1e4, s.cz))
                law = self._wheel_law(v, tread, 0.0)
                m = self.marker(wheel, (0, 0, 0))
                for rail in (0, 1):
                    car.contacts.append(ContactPoint(m, x, rail, law, axle, f"{car.name}.ax{axle}.{'LR'[rail]}", yt))
            else:
                law = ContactLaw("linear", s.kz / 2, s.cz / 2, UNIT_HEIGHT)
                for rail, y in ((0, b), (1, -b)):
                    m = self.marker(bar, (x, y, 0.0))
                    car.contacts.append(ContactPoint(m, x, rail, law, axle, f"{car.name}.ax{axle}.{'LR'[rail]}", yt + y))

    def _bogie_car(self, car, v, xc, yt, zr, vel, d, tread) -> None:
        lc = v.bogie_centre_distance / 2
        body = self._car_body(car, v, xc, yt, zr, vel)
        axle = 0
        for j, xb in enumerate((d * lc, -d * lc)):
            bogie = self._bogie(car, v, j, xc + xb, yt, zr, vel, d, tread, axle)
            self._secondary(bogie, body, xb, v, d)
            axle += 2
        if v.kind == "car_2d":
            self.planar(body)
        self._ends(car, body, v, d)

    def _car_body(self, car, v, xc, yt, zr, vel) -> BodyInfo:
        body = self.rigid(car, "body", v.car_body, (xc, yt, zr + v.car_body.cog_height), vel, (0, 0, 0))
        car.car_body, car.car_body_node = body.body, body.node
        return body

    def _ends(self, car, body, v, d) -> None:
        h_c = 1.0 - v.car_body.cog_height   # coupler height 1.0 m above the rail
        car.ends = (self.marker(body, (d * v.length / 2, 0, h_c)), self.marker(body, (-d * v.length / 2, 0, h_c)))

    def _bogie(self, car, v, j, x, yt, zr, vel, d, tread, axle) -> BodyInfo:
        """Bogie frame ``j`` of ``car`` at x [m] with its two wheelsets, primary suspension and contacts
        (axles numbered from ``axle``)."""
        planar = v.kind == "car_2d"
        lt, r, p, hb = v.wheelbase / 2, v.wheel_radius, v.primary, v.bogie.cog_height
        law = self._wheel_law(v, tread, v.static_axle_loads()[0] / 2)
        spin = np.array([0.0, d * float(np.linalg.norm(vel)) / r, 0.0]) if self.spin == "dynamic" else np.zeros(3)
        bogie = self.rigid(car, f"bogie{j}", v.bogie, (x, yt, zr + hb), vel, (0, 0, 0))
        xc = car.centre
        for xw in (d * lt, -d * lt):
            ws = self.rigid(car, f"ws{axle}", v.wheelset, (x + xw, yt, zr + r), vel, spin, kind="cylinder")
            self.spin_lock(car, ws)
            for y in (p.half_spacing, -p.half_spacing):
                self.spring(self.marker(ws, (0, y, 0)), self.marker(bogie, (xw, y, r - hb)),
                            (p.kx, p.ky, p.kz), (p.cx, p.cy, p.cz))
            for rail, y in ((0, v.contact_half_spacing), (1, -v.contact_half_spacing)):
                car.contacts.append(ContactPoint(self.marker(ws, (0, y, 0)), x + xw - xc, rail, law, axle,
                                                 f"{car.name}.ax{axle}.{'LR'[rail]}", yt + y))
            if planar:
                self.planar(ws)
            axle += 1
        if planar:
            self.planar(bogie)
        return bogie

    def _secondary(self, bogie, body, xb, v, d) -> None:
        """Secondary suspension per side (with its vertical dampers), lateral damper, yaw dampers,
        anti-roll bar and bump stop between a bogie and the body end at xb from the body centre [m]."""
        planar = v.kind == "car_2d"
        s, dm = v.secondary, v.dampers
        hc, hb = v.car_body.cog_height, v.bogie.cog_height
        for y in (s.half_spacing, -s.half_spacing):
            self.spring(self.marker(bogie, (0, y, s.height - hb)), self.marker(body, (xb, y, s.height - hc)),
                        (s.kx, s.ky, s.kz), (s.cx, s.cy, s.cz))
        if dm.lateral > 0:
            self.spring(self.marker(bogie, (0, 0, s.height - hb)), self.marker(body, (xb, 0, s.height - hc)),
                        (0, 0, 0), (0, dm.lateral, 0))
        if dm.yaw > 0 and not planar:
            self._yaw_dampers(bogie, body, xb, s.height - hb, s.height - hc, dm, d if xb * d >= 0 else -d)
        if dm.anti_roll > 0 and not planar:
            self._anti_roll(bogie, body, xb, s.height - hb, s.height - hc, dm.anti_roll)
        if dm.bump_stop_stiffness > 0 and not planar:
            self._bump_stop(bogie, body, xb, s.height - hb, s.height - hc, dm)

    def build_articulated(self, name: str, vehicles: list[VehicleType], centres: list[float], y_track: float,
                          z_rail: float, speed: float, direction: int = 1, tread: str = "worn") -> list[CarModel]:
        """An articulated set on Jacobs bogies: N car bodies on N + 1 bogies, one at each body end;
        an inner bogie carries the ends of two bodies, each through its own secondary suspension.
        Bogie and wheelset data come from the car in front of the bogie (the last car for the rear
        bogie); body length = bogie centre distance = ``length``."""
        d = 1 if direction >= 0 else -1
        vel = np.array([d * speed, 0.0, 0.0])
        cars = [CarModel(f"{name}/car{i}", v, centre=float(xc)) for i, (v, xc) in enumerate(zip(vehicles, centres))]
        bodies = [self._car_body(car, v, xc, y_track, z_rail, vel) for car, v, xc in zip(cars, vehicles, centres)]
        ends = [centres[0] + d * vehicles[0].length / 2] + [c - d * v.length / 2 for c, v in zip(centres, vehicles)]
        axles = [0] * len(cars)
        for k, xb in enumerate(ends):
            owner = min(k, len(cars) - 1)
            bogie = self._bogie(cars[owner], vehicles[owner], axles[owner] // 2, xb, y_track, z_rail, vel, d, tread,
                                axles[owner])
            axles[owner] += 2
            for j in (k - 1, k):                     # the bodies whose ends stand on this bogie
                if 0 <= j < len(cars):
                    self._secondary(bogie, bodies[j], xb - centres[j], vehicles[j], d)
        for car, body, v in zip(cars, bodies, vehicles):
            if v.kind == "car_2d":
                self.planar(body)
        return cars

    def _yaw_dampers(self, bogie, body, xb, zb, zc, dm, d) -> None:
        """Longitudinal yaw dampers per side between bogie and car body, in series with a spring
        (Maxwell element through a 1 kg node) when a series stiffness is given."""
        length = 1.5
        for y in (dm.yaw_half_spacing, -dm.yaw_half_spacing):
            mb = self.marker(bogie, (0, y, zb))
            mc = self.marker(body, (xb + d * length, y, zc))
            if dm.yaw_series_stiffness > 0:
                pos = np.array(bogie.position) + np.array([0.0, y, zb])
                n = self.mbs.AddNode(eii.NodePoint(referenceCoordinates=list(map(float, pos)),
                                                   initialVelocities=list(bogie.velocity)))
                self.mbs.AddObject(eii.MassPoint(mass=MAXWELL_NODE_MASS, nodeNumber=n, visualization=eii.VMassPoint(show=False)))
                mn = self.mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=n))
                k = dm.yaw_series_stiffness
                self.spring(mb, mn, (k, k, k), (0, 0, 0))
                mb = mn
            self.mbs.AddObject(eii.ObjectConnectorSpringDamper(markerNumbers=[mb, mc], referenceLength=length,
                                                               stiffness=0.0, damping=dm.yaw,
                                                               visualization=eii.VSpringDamper(show=False)))

    def _anti_roll(self, bogie, body, xb, zb, zc, k_roll) -> None:
        mb = self.mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=bogie.body, localPosition=[0, 0, zb]))
        mc = self.mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body.body, localPosition=[xb, 0, zc]))
        k = np.zeros((6, 6))
        k[3, 3] = k_roll
        self.mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
            markerNumbers=[mb, mc], stiffness=k, damping=np.zeros((6, 6)),
            visualization=eii.VRigidBodySpringDamper(show=False)))

    def _bump_stop(self, bogie, body, xb, zb, zc, dm) -> None:
        if self._bump is None:
            self._bump = CreateSymbolicUserFunction(self.mbs, _bump_uf, "springForceUserFunction",
                                                    itemTypeName="ObjectConnectorCartesianSpringDamper")
        self.mbs.AddObject(eii.ObjectConnectorCartesianSpringDamper(
            markerNumbers=[self.marker(bogie, (0, 0, zb)), self.marker(body, (xb, 0, zc))],
            stiffness=[dm.bump_stop_clearance, dm.bump_stop_stiffness, 0.0], damping=[0.0, 0.0, 0.0],
            springForceUserFunction=self._bump, visualization=eii.VCartesianSpringDamper(show=False)))

    def couple(self, front: CarModel, rear: CarModel) -> None:
        """Inter-car coupler between the rear end of ``front`` and the front end of ``rear``."""
        if front.ends is None or rear.ends is None:
            return
        self.spring(front.ends[1], rear.ends[0], COUPLER_K, COUPLER_C)
