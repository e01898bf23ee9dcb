"""Time integration of the coupled model and collection of its raw histories.

Generalized-α (ρ∞ = 0.8 by default), modified Newton, sparse solver, fixed step. Sensors store the
bridge's modal coordinates and accelerations, the normal force and gap of every contact connector
and the car-body accelerations at the output rate; body poses are sampled for the recording. A
Newton failure, a non-finite state or a numerical blow-up (wheels thrown off by a step that does not
resolve the contact) stops the run with the simulated time and a likely cause, and SIGINT/SIGTERM
interrupt it; the histories up to then are returned (and written by the runner) all the same. Any
other exception from the step code is a bug and propagates.
"""
from __future__ import annotations

import math
import signal
import time
from contextlib import nullcontext
from dataclasses import dataclass, field
from typing import Callable

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from bridges.moving_contact import allocation_warning_off
from bridges.base.errors import SolverError
from bridges.ffrf import SOLVER_FAILURES
from bridges.interrupt import Interrupted, SignalStop

from .assembly import Model
from .solver_settings import SolverSettings
from .vehicle_types import GRAVITY


def exudyn_settings(settings: SolverSettings, end_time: float) -> exu.SimulationSettings:
    """Exudyn settings of ``settings`` for a run to ``end_time`` [s]."""
    s = exu.SimulationSettings()
    n = max(1, int(round(end_time / settings.step)))
    s.timeIntegration.numberOfSteps = n
    s.timeIntegration.endTime = n * settings.step
    s.timeIntegration.generalizedAlpha.spectralRadius = settings.spectral_radius
    s.timeIntegration.newton.useModifiedNewton = True
    s.timeIntegration.newton.relativeTolerance = settings.relative_tolerance
    s.timeIntegration.newton.absoluteTolerance = 1e-2
    s.timeIntegration.verboseMode = 0
    # a step whose Newton iterations fail is retried with smaller steps (violent contact events,
    # e.g. wheels thrown about by an earthquake); the output stays on the fixed grid
    s.timeIntegration.adaptiveStep = True
    s.timeIntegration.minimumStepSize = settings.step / 64
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    s.solution.file.write = False
    s.solution.sensors.writePeriod = max(settings.step, 1.0 / settings.output_rate)
    s.show.computationTime = False
    return s


#: wall time between two flushes ≥ this × the last flush's own cost (flushing ≤ ~3 % of a run: on the
#: default scenario 1 s flushes at the 10 % bound cost 11 % of the RTF, 0.41 against 0.46)
FLUSH_SPACING = 32.0
#: no flush in the first seconds of wall time [s]: a run killed then loses only those seconds, and
#: short runs (tests, examples) do not pay a flush (~0.6 s each on the default scenario)
FIRST_FLUSH_WALL = 5.0


@dataclass
class RawHistories:
    """Histories of one run at the output times ``t`` [s]: modal coordinates ``q`` and
    accelerations ``qdd`` (nt × n), contact normal forces ``Q`` [N] (nt × n_contacts, compression
    positive) and gaps [m] (positive = wheel above the rail), contact positions ``s`` [m], car-body
    accelerations [m/s²] (nt × n_cars × 3), lateral wheel–rail forces ``Y`` [N] (rail
    on the wheel towards +y positive: the guidance spring, half the wheelset's creep force, or the
    wheel's own contact force). ``status`` is "completed" or "stopped" with ``cause``
    and ``stop_time`` [s]."""

    t: np.ndarray
    q: np.ndarray | None
    qdd: np.ndarray | None
    Q: np.ndarray
    gap: np.ndarray
    s: np.ndarray
    car_acc: np.ndarray
    Y: np.ndarray | None = None
    status: str = "completed"
    cause: str = ""
    stop_time: float = 0.0
    wall_seconds: float = 0.0
    steps: int = 0
    extra: dict = field(default_factory=dict)


def _sensors(model: Model) -> dict:
    mbs = model.mbs
    out: dict = {"force": [], "disp": [], "car": []}
    if model.bridge is not None:
        out["q"] = mbs.AddSensor(eii.SensorNode(nodeNumber=model.bridge.modal_node,
                                                outputVariableType=exu.OutputVariableType.Coordinates, storeInternal=True))
        out["qdd"] = mbs.AddSensor(eii.SensorNode(nodeNumber=model.bridge.modal_node,
                                                  outputVariableType=exu.OutputVariableType.Coordinates_tt, storeInternal=True))
    for c in model.contacts:
        # undamped Hertz contacts: the force follows from the gap (same law as the compiled one),
        # so only displacements are stored; damped or linear laws also store the forces
        need_force = c.contact.law.kind != "hertz" or c.contact.law.cz > 0 or c.contact.wheel_law is not None
        out["force"].append([mbs.AddSensor(eii.SensorObject(objectNumber=k, outputVariableType=exu.OutputVariableType.Force,
                                                            storeInternal=True)) for k in c.contact.connectors]
                            if need_force else None)
        out["disp"].append([mbs.AddSensor(eii.SensorObject(objectNumber=k, outputVariableType=exu.OutputVariableType.Displacement,
                                                           storeInternal=True)) for k in c.contact.connectors])
    out["creep"] = [(mbs.AddSensor(eii.SensorObject(objectNumber=conn, outputVariableType=exu.OutputVariableType.ForceLocal,
                                                    storeInternal=True)), left, right,
                     mbs.AddSensor(eii.SensorObject(objectNumber=conn, outputVariableType=exu.OutputVariableType.DisplacementLocal,
                                                    storeInternal=True)))
                    for conn, left, right in model.creep_elements]
    for cars in model.cars:
        for car in cars:
            if car.car_body is None:
                out["car"].append(None)
                continue
            kind = exu.OutputVariableType.Acceleration
            if car.vehicle.kind in ("sprung_mass", "moving_mass"):
                out["car"].append(mbs.AddSensor(eii.SensorNode(nodeNumber=car.car_body_node, outputVariableType=kind,
                                                               storeInternal=True)))
            else:
                out["car"].append(mbs.AddSensor(eii.SensorBody(bodyNumber=car.car_body, outputVariableType=kind,
                                                               storeInternal=True)))
    return out


def _collect(model: Model, sensors: dict) -> RawHistories:
    mbs = model.mbs

    def data(k):
        d = np.asarray(mbs.GetSensorStoredData(k))
        return d.reshape(-1, d.shape[-1]) if d.size else np.zeros((0, 2))

    # time grid from the first contact/bridge sensor; rows written twice at t = 0 are dropped
    ref = data(sensors["q"]) if "q" in sensors else (data(sensors["disp"][0][0]) if sensors["disp"] else data(sensors["car"][0]))
    t, keep = np.unique(ref[:, 0], return_index=True)

    def rows(k):
        d = data(k)
        _, kk = np.unique(d[:, 0], return_index=True)
        d = d[kk]
        n = min(len(d), len(t))
        out = np.full((len(t), d.shape[1] - 1), np.nan)
        out[:n] = d[:n, 1:]
        return out

    q = rows(sensors["q"]) if "q" in sensors else None
    qdd = rows(sensors["qdd"]) if "qdd" in sensors else None
    Q = np.zeros((len(t), len(model.contacts)))
    gap = np.zeros((len(t), len(model.contacts)))
    Y = np.zeros((len(t), len(model.contacts)))
    s = np.stack(model.positions_array(t), axis=1) if model.contacts else np.zeros((len(t), 0))
    lat_wheel: dict[int, np.ndarray] = {}
    for i, (fs, ds, c) in enumerate(zip(sensors["force"], sensors["disp"], model.contacts)):
        # which connector was active: the bridge one while the point is on the bridge
        line = c.contact.line
        active = ((s[:, i] >= line.start) & (s[:, i] <= line.end)).astype(int) if len(ds) == 2 else np.zeros(len(t), int)
        disp = [rows(k) for k in ds]
        dz = np.stack([d[:, 2] for d in disp], axis=1)[np.arange(len(t)), active]
        dy = np.stack([d[:, 1] for d in disp], axis=1)[np.arange(len(t)), active]
        gap[:, i] = model.wheel_lift(i, dy, dz)
        if c.contact.wheel_law is not None:
            Y[:, i] = -sum(rows(k)[:, 1] for k in fs)
            lat_wheel[i] = dy
        else:
            Y[:, i] = -c.contact.law.ky * dy
        if fs is None:
            delta = np.clip(-dz, 0.0, None)
            Q[:, i] = c.contact.law.stiffness * delta**1.5
        else:
            Q[:, i] = -sum(rows(k)[:, 2] for k in fs)
    lateral = []
    for k, left, right, kd in sensors.get("creep", []):
        # lateral force of the rails on the wheelset, shared equally by its two wheels
        fy = -rows(k)[:, 1]
        Y[:, left] = Y[:, right] = 0.5 * fy
        lateral.append(rows(kd)[:, 1])
    for left, right in model.wheel_pairs:
        # profile contact: the wheels' lateral positions relative to their (irregular, moving) rails
        lateral.append(0.5 * (lat_wheel[left] + lat_wheel[right]))
    car_acc = np.stack([rows(k) if k is not None else np.zeros((len(t), 3)) for k in sensors["car"]], axis=1) \
        if sensors["car"] else np.zeros((len(t), 0, 3))
    raw = RawHistories(t, q, qdd, Q, gap, s, car_acc, Y)
    if lateral:
        raw.extra["wheelset_lateral"] = np.stack(lateral, axis=1)
    return raw


def simulate(model: Model, end_time: float, settings: SolverSettings,
             progress: Callable[[float, float], None] | None = None,
             on_frame: Callable[[float], None] | None = None, stop: SignalStop | None = None,
             on_flush: Callable[[RawHistories], None] | None = None, flush_interval: float = 1.0) -> RawHistories:
    """Integrate from the (static-equilibrium) initial state to ``end_time`` [s].

    ``stop``: SIGINT/SIGTERM end the run at the next step with status "interrupted" (the caller
    raises :class:`bridges.interrupt.Interrupted` after writing the results). ``on_flush`` receives
    the histories so far (status "running") every ``flush_interval`` simulated seconds — or less
    often, so that flushing takes at most 1/(1 + FLUSH_SPACING) of the wall time, and not in the
    first FIRST_FLUSH_WALL seconds of wall time — so a killed process leaves results up to its last
    flush. An exception of the model code itself (a bug, not
    solver trouble) propagates with its traceback."""
    mbs = model.mbs
    sensors = _sensors(model)
    mbs.Assemble()
    es = exudyn_settings(settings, end_time)
    steps = [0]
    every = max(1, int(end_time / settings.step / 200))
    next_flush, flush_wall = [flush_interval], [time.perf_counter() + FIRST_FLUSH_WALL]

    derailed: dict = {}

    def hook(t: float) -> None:
        steps[0] += 1
        if stop is not None:
            stop.check()
        if progress is not None and steps[0] % every == 0:
            progress(t, end_time)
        if on_frame is not None:
            on_frame(t)
        if on_flush is not None and t >= next_flush[0] and time.perf_counter() >= flush_wall[0]:
            w0 = time.perf_counter()
            next_flush[0] = t + flush_interval
            part = _collect(model, sensors)
            part.status, part.stop_time = "running", float(part.t[-1]) if len(part.t) else 0.0
            on_flush(part)
            w1 = time.perf_counter()
            flush_wall[0] = w1 + FLUSH_SPACING * (w1 - w0)
        if model.profile is not None:
            # profile contact: every wheel's position relative to its rail from the last update
            prof = model.profile
            k = prof.derailed()
            i = int(np.argmax(prof.gap)) if k is None else k
            if k is not None or prof.gap[i] > settings.derailment_lift:
                rc = prof.wheels[i][2]
                label = next(c.point.label for c in model.contacts if c.contact is rc)
                derailed.update(time=float(t), contact=label, lift=float(prof.gap[i]), lateral=float(prof.y[i]))
                how = (f"climbed over the rail (flange tip past the rail crown, lateral {1e3 * prof.y[i]:.1f} mm)"
                       if k is not None else f"lifted {1e3 * prof.gap[i]:.1f} mm")
                raise Derailment(f"{label} {how} at t = {t:.3f} s")
        elif steps[0] % 10 == 0 and model.contacts:
            for c in model.contacts:
                rc = c.contact
                conn = rc.bridge_connector if rc.on_bridge else rc.ground_connector
                lift = mbs.GetObjectOutput(conn, exu.OutputVariableType.Displacement)[2]
                if lift > settings.derailment_lift:
                    derailed.update(time=float(t), contact=c.point.label, lift=float(lift))
                    raise Derailment(f"{c.point.label} lifted {1e3 * lift:.1f} mm at t = {t:.3f} s")

    model.step_hook = hook
    t0 = time.perf_counter()
    status, cause, stop_time = "completed", "", float(es.timeIntegration.endTime)
    try:
        with stop.deferred() if stop is not None else nullcontext(), allocation_warning_off():
            ok = exu.SolveDynamic(mbs, es, showHints=False, showCausingItems=False)   # moving contacts allocate by design
        if not ok:
            status, cause = "stopped", "Newton iterations did not converge"
    except SOLVER_FAILURES as exc:          # Newton failure, step below the minimum, singular matrix
        status, cause = "stopped", f"{type(exc).__name__}: {exc}".splitlines()[0]
    finally:
        model.step_hook = None
    wall = time.perf_counter() - t0
    err, model.step_error = model.step_error, None
    if isinstance(err, Derailment):
        status, cause = "derailed", str(err)
    elif isinstance(err, SolverError):
        status, cause = "stopped", err.cause
    elif isinstance(err, SOLVER_FAILURES):      # solver trouble raised from the step code
        status, cause = "stopped", f"{type(err).__name__}: {err}".splitlines()[0]
    elif isinstance(err, Interrupted):
        status, cause = "interrupted", f"interrupted by {signal.Signals(err.signum).name}"
    elif err is not None:
        raise err                           # a programming error in the step code: its traceback
    raw = _collect(model, sensors)
    if status == "derailed":
        stop_time = derailed["time"]
        raw.cause = cause
        raw.extra["derailment"] = derailed
    elif status in ("stopped", "interrupted"):
        stop_time = float(mbs.systemData.GetTime())
        raw.cause = cause if err is not None else _likely_cause(raw, cause)
    bad = ~np.isfinite(raw.Q).all(axis=1)
    if raw.q is not None:
        bad |= ~np.isfinite(raw.q).all(axis=1)
    if np.any(bad):
        k = int(np.argmax(bad))
        status, stop_time = "stopped", float(raw.t[k])
        raw.cause = raw.cause or "non-finite state (NaN)"
        raw = _truncate(raw, k)
    if status == "derailed":
        # the histories end before the state in which the wheel was found off the rail: a wheel
        # thrown off within one step leaves forces there that belong to no physical state
        # (the step hook sees at time t the state reached at t − h)
        raw = _truncate(raw, int(np.searchsorted(raw.t, stop_time - settings.step * (1 + 1e-6), side="left")))
    blowup = _numerical_blowup(model, raw, settings, status)
    if blowup:
        status, raw.cause = "stopped", blowup
        stop_time = float(raw.t[-1]) if len(raw.t) else 0.0
        raw.extra.pop("derailment", None)
    raw.status, raw.stop_time, raw.wall_seconds = status, stop_time, wall
    raw.steps = steps[0]
    return raw


class Derailment(RuntimeError):
    """A wheel lifted above the derailment limit: the run ends with that verdict."""


#: largest contact-frequency × step product a wheel lift-off or derailment is trusted at: a contact
#: oscillation must span at least two steps (Nyquist), i.e. ω_c·h ≤ π
CONTACT_RESOLUTION = math.pi
#: a wheel this far above its rail [m] is no physical state of a railway vehicle (numerical blow-up)
ABSURD_LIFT = 1.0


def contact_resolution(model: Model, step: float) -> tuple[float, str]:
    """Largest ω_c·h [-] over the cars and the car it belongs to: ω_c = √(k/m) of the unsprung mass
    per wheel m on the Hertz contact linearised at the static wheel load Q, k = dQ/dδ = 1.5 C^(2/3)
    Q^(1/3) for Q = C δ^1.5 (Yang–Yau–Wu §8.2 contact spring), h the time step [s]."""
    worst, name = 0.0, ""
    for car in (c for cars in model.cars for c in cars):
        v = car.vehicle
        if not car.contacts or car.contacts[0].law.kind != "hertz":
            continue
        m = 0.5 * v.wheelset.mass if v.kind in ("car_2d", "car_3d") else v.unsprung_mass
        if m <= 0:
            continue
        q = v.total_mass * GRAVITY / len(car.contacts)
        c = car.contacts[0].law.stiffness
        wh = math.sqrt(1.5 * c ** (2 / 3) * q ** (1 / 3) / m) * step
        if wh > worst:
            worst, name = wh, car.name
    return worst, name


def _numerical_blowup(model: Model, raw: RawHistories, settings: SolverSettings, status: str) -> str:
    """Why a run's wheel lift-off or derailment is no physical result ('' when it is one): a wheel
    absurdly far off its rail, or wheels lifting off while the step does not resolve the wheel–rail
    contact oscillation (ω_c·h > π). Derailment is a verdict only when the states before it are
    physical; otherwise the run is a solver blow-up."""
    if not len(raw.t) or raw.gap.size == 0:
        return ""
    off = np.any(raw.Q <= 0.0, axis=1)
    lift = np.nan_to_num(np.max(raw.gap, axis=1), nan=np.inf)
    if np.any(lift > ABSURD_LIFT):
        k = int(np.argmax(lift > ABSURD_LIFT))
        return (f"numerical blow-up at t = {raw.t[k]:.3f} s: a wheel {lift[k]:.3g} m above its rail is no "
                f"physical state — likely cause: step too large for the contact stiffness (try a smaller "
                f"[solver].step)")
    if status != "derailed" and not np.any(off):
        return ""
    wh, car = contact_resolution(model, settings.step)
    if wh <= CONTACT_RESOLUTION:
        return ""
    t_off = float(raw.t[int(np.argmax(off))]) if np.any(off) else raw.stop_time
    h_max = settings.step * CONTACT_RESOLUTION / wh
    then = ", then a derailment" if status == "derailed" else ""
    return (f"numerical blow-up from t = {t_off:.3f} s (wheels lifting off{then}): likely cause: "
            f"step {settings.step:g} s too large for the wheel–rail contact stiffness — the contact "
            f"period of {car} is {2e3 * math.pi * settings.step / wh:.2f} ms, ω·h = {wh:.1f} > π; "
            f"use [solver].step ≤ {h_max:.2g} s")


def _likely_cause(raw: RawHistories, message: str) -> str:
    """Name the likely reason of a Newton failure: a wheel that lifted just before, or the step."""
    tail = raw.gap[-20:] if len(raw.gap) else raw.gap
    if tail.size and np.any(tail > 0):
        i = int(np.argmax(np.any(raw.gap > 0, axis=0)))
        return f"{message} — likely cause: wheel lift-off (contact {i} off the rail just before)"
    return f"{message} — likely cause: step too large for the model's stiffness (try a smaller [solver].step)"


def _truncate(raw: RawHistories, n: int) -> RawHistories:
    cut = lambda a: None if a is None else a[:n]  # noqa: E731
    extra = {k: v[:n] if isinstance(v, np.ndarray) and v.ndim and len(v) == len(raw.t) else v
             for k, v in raw.extra.items()}
    return RawHistories(raw.t[:n], cut(raw.q), cut(raw.qdd), raw.Q[:n], raw.gap[:n], raw.s[:n], raw.car_acc[:n],
                        cut(raw.Y), raw.status, raw.cause, raw.stop_time, raw.wall_seconds, raw.steps, extra)
