"""Results of a train run: deck responses and impact factors, car-body accelerations, wheel loads,
wheel unloading ΔQ/Q and wheel-lift events; the documented time-series dataset.

Deck section forces use the mode-acceleration method with the actual contact forces (exact static
part from the influence lines, dynamic increment from the modes); the impact factor of each response
is max|R| over the run divided by max|R_static| of the same train crawling with its static wheel
loads (Yang–Yau–Wu §2.3–2.5). ΔQ/Q = (Q_static − Q_min)/Q_static per wheel (EN 14363 / TB 10621
wheel unloading).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from bridges.modal_basis import Line, ModalBasis
from bridges.results import deck_accel_indices

from .assembly import Model
from .simulation import RawHistories


def _on_bridge_weights(line: Line, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    idx, w, _ = line.locate(s)
    return idx, w


def contact_modal_forces(basis: ModalBasis, model: Model, s: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Modal forces (nt × n) of the contact forces Q [N] (downward on the rails) at positions s [m]."""
    shz = basis.shape_z()
    f = np.zeros((len(s), basis.n_modes))
    for i, c in enumerate(model.contacts):
        if not hasattr(c.contact.line, "locate"):
            continue
        idx, w = _on_bridge_weights(c.contact.line, s[:, i])
        f -= Q[:, i:i + 1] * np.einsum("tk,tkn->tn", w, shz[idx])
    return f


def contact_static(basis: ModalBasis, model: Model, s: np.ndarray, Q: np.ndarray, names: list[str]) -> np.ndarray:
    """Exact static responses (nt × r) to the contact forces Q [N] at positions s [m]."""
    table = np.stack([basis.responses[n].static for n in names], axis=1)
    out = np.zeros((len(s), len(names)))
    for i, c in enumerate(model.contacts):
        if not hasattr(c.contact.line, "locate"):
            continue
        idx, w = _on_bridge_weights(c.contact.line, s[:, i])
        out += Q[:, i:i + 1] * np.einsum("tk,tkr->tr", w, table[idx])
    return out


@dataclass
class LiftEvent:
    """A wheel off the rail: contact label, start time [s], duration [s], largest height [m] and
    position along x at the start [m]."""

    contact: str
    start: float
    duration: float
    height: float
    position: float


def lift_events(raw: RawHistories, labels: list[str]) -> list[LiftEvent]:
    """Contiguous intervals with zero normal force (positive gap) per contact."""
    events = []
    dt = float(raw.t[1] - raw.t[0]) if len(raw.t) > 1 else 0.0
    for i, label in enumerate(labels):
        off = raw.Q[:, i] <= 0.0
        if not np.any(off):
            continue
        edges = np.diff(np.r_[0, off.astype(int), 0])
        for a, b in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]):
            events.append(LiftEvent(label, float(raw.t[a]), float((b - a) * dt), float(np.max(raw.gap[a:b, i])),
                                    float(raw.s[a, i])))
    return events


def _safety(model: Model, raw: RawHistories, q_static: np.ndarray) -> dict[str, Any]:
    """EN 14363 / TB 10621 running-safety checks (trainmbs.safety) on the wheel forces."""
    from .safety import evaluate
    labels = [c.point.label for c in model.contacts]
    pairs, index = [], {lab: i for i, lab in enumerate(labels)}
    for lab in labels:
        if lab.endswith(".L") and lab[:-2] + ".R" in index:
            pairs.append((index[lab], index[lab[:-2] + ".R"]))
    Y = raw.Y if raw.Y is not None else np.zeros_like(raw.Q)
    travelled = np.abs(raw.s - raw.s[:1])               # distance run, whatever the direction
    return evaluate(raw.t, Y, raw.Q, np.where(q_static > 0, q_static, np.nan), s=travelled, labels=labels, axles=pairs,
                    carbody_vertical=raw.car_acc[:, :, 2] if raw.car_acc.size else None,
                    carbody_lateral=raw.car_acc[:, :, 1] if raw.car_acc.size else None)


def analyse(model: Model, raw: RawHistories, simulated: float) -> tuple[dict[str, Any], xr.Dataset]:
    """Summary numbers and the time-series dataset of a run."""
    basis = model.basis
    labels = [c.point.label for c in model.contacts]
    summary: dict[str, Any] = {"status": raw.status, "simulated_seconds": float(raw.t[-1]) if len(raw.t) else 0.0,
                               "wall_seconds": raw.wall_seconds, "steps": raw.steps}
    summary["real_time_factor"] = summary["simulated_seconds"] / raw.wall_seconds if raw.wall_seconds > 0 else None
    if raw.status != "completed":
        summary["stop_time_s"] = raw.stop_time
        summary["stop_cause"] = raw.cause
    if raw.status == "derailed":
        summary["derailment"] = {"verdict": "derailed", **raw.extra.get("derailment", {})}
    coords = {"time": raw.t, "contact": labels}
    data: dict[str, Any] = {
        "Q": (("time", "contact"), raw.Q, {"units": "N", "long_name": "wheel–rail normal force, compression positive"}),
        "gap": (("time", "contact"), raw.gap, {"units": "m", "long_name": "wheel–rail gap, positive = wheel lifted"}),
        "s": (("time", "contact"), raw.s, {"units": "m", "long_name": "contact position along x"}),
    }
    cars = [car for cars in model.cars for car in cars]
    car_names = [car.name for car in cars]
    if raw.car_acc.size:
        coords["car"] = car_names
        coords["axis"] = ["x", "y", "z"]
        data["car_body_acceleration"] = (("time", "car", "axis"), raw.car_acc,
                                         {"units": "m/s²", "long_name": "car-body acceleration at the CoG"})
        summary["car_body_acceleration_max_m_s2"] = {
            "vertical": float(np.max(np.abs(raw.car_acc[:, :, 2]))),
            "lateral": float(np.max(np.abs(raw.car_acc[:, :, 1]))),
            "per_car_vertical": {n: float(v) for n, v in zip(car_names, np.max(np.abs(raw.car_acc[:, :, 2]), axis=0))}}
    # wheel loads
    if len(model.contacts):
        q_static = raw.Q[0].copy()
        qs = np.where(q_static > 0, q_static, np.nan)
        unloading = (qs - raw.Q.min(axis=0)) / qs
        k = int(np.nanargmax(unloading)) if np.any(np.isfinite(unloading)) else 0
        summary["wheel_load_kN"] = {"static_min": float(np.nanmin(qs) / 1e3), "static_max": float(np.nanmax(qs) / 1e3),
                                    "min": float(raw.Q.min() / 1e3), "max": float(raw.Q.max() / 1e3)}
        summary["wheel_unloading_max"] = {"dQ_over_Q": float(unloading[k]), "contact": labels[k],
                                          "time_s": float(raw.t[int(np.argmin(raw.Q[:, k]))])}
        events = lift_events(raw, labels)
        summary["wheel_lift_events"] = [e.__dict__ for e in events]
        summary["wheel_lift_count"] = len(events)
        summary["running_safety"] = _safety(model, raw, q_static)
        if "wheelset_lateral" in raw.extra:
            lat = raw.extra["wheelset_lateral"].copy()
            if model.irregularity is not None:        # relative to the actual (irregular) rails
                for k, (_, left, right) in enumerate(model.creep_elements):
                    for idx in (left, right):
                        c = model.contacts[idx]
                        lat[:, k] -= 0.5 * model.irregularity(c.track, c.point.rail, raw.s[:, idx])[2]
            gap = model.flange_clearance
            summary["wheel_rail_lateral_displacement"] = {
                "max_m": float(np.max(np.abs(lat))) if lat.size else 0.0,
                "flange_clearance_m": gap,
                "flange_contact": bool(gap is not None and lat.size and np.max(np.abs(lat)) > gap)}
            data["wheelset_lateral"] = (("time", "wheelset"), lat,
                                        {"units": "m", "long_name": "wheelset lateral displacement relative to the track"})
        if raw.Y is not None:
            data["Y"] = (("time", "contact"), raw.Y, {"units": "N", "long_name": "lateral wheel–rail force, rail on the wheel towards +y positive"})
    if raw.car_acc.size and len(raw.t) > 1 and raw.t[-1] - raw.t[0] >= 0.05:    # Sperling's 30 Hz line: ≥ 1/30 s
        fs = 1.0 / float(raw.t[1] - raw.t[0])
        from .comfort import evaluate_comfort
        long_enough = raw.t[-1] - raw.t[0] >= 5.0          # EN 12299 N_MV needs 5 s blocks
        summary["ride_comfort"] = {n: evaluate_comfort(fs, vertical=raw.car_acc[:, k, 2], lateral=raw.car_acc[:, k, 1],
                                                       longitudinal=raw.car_acc[:, k, 0] if long_enough else None)
                                   for k, n in enumerate(car_names)}
    if basis is not None and raw.q is not None:
        names = list(basis.responses)
        forces = contact_modal_forces(basis, model, raw.s, raw.Q)
        quasi_static = contact_static(basis, model, raw.s, raw.Q, names)
        modal = np.stack([basis.responses[n].modal for n in names], axis=1)
        n = len(basis.frequencies)            # eigenmodes; Craig–Bampton constraint modes follow the supports
        dyn = quasi_static + (raw.q[:, :n] - forces[:, :n] / basis.omega**2) @ modal[:n] + raw.q[:, n:] @ modal[n:]
        crawl = contact_static(basis, model, raw.s, np.broadcast_to(raw.Q[0], raw.Q.shape), names)
        coords["response"] = names
        data["deck_response"] = (("time", "response"), dyn,
                                 {"units": "m | N·m | N per response (see response_units)",
                                  "long_name": "deck responses (mode acceleration with the contact forces)"})
        data["deck_response_static"] = (("time", "response"), crawl,
                                        {"long_name": "static responses of the train crawling with its static wheel loads"})
        acc = raw.qdd @ basis.shape_z()[deck_accel_indices(basis)].T
        data["deck_acceleration_max"] = (("time",), np.max(np.abs(acc), axis=1),
                                         {"units": "m/s²", "long_name": "largest |vertical deck acceleration| over the deck"})
        data["modal_coordinates"] = (("time", "mode"), raw.q, {"units": "m·√kg", "long_name": "bridge modal coordinates"})
        peak_dyn, peak_stat = np.max(np.abs(dyn), axis=0), np.max(np.abs(crawl), axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            daf = peak_dyn / peak_stat
        uz = [n for n in names if n.endswith(".uz")]
        summary["deck"] = {
            "peak_displacement_m": float(max(np.max(np.abs(dyn[:, names.index(n)])) for n in uz)),
            "peak_acceleration_m_s2": float(np.max(np.abs(acc))) if acc.size else 0.0,
            "daf": {n: float(d) for n, d in zip(names, daf)},
            "peak": {n: float(d) for n, d in zip(names, peak_dyn)},
            "peak_static": {n: float(d) for n, d in zip(names, peak_stat)},
            "response_units": {n: basis.responses[n].unit for n in names},
        }
    ds = xr.Dataset({k: (v[0], v[1], v[2]) for k, v in data.items()}, coords=coords)
    ds["time"].attrs["units"] = "s"
    ds.attrs["description"] = "trainmbs train run time series; SI units, x along the track, z up"
    return summary, ds
