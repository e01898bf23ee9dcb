"""Uniform support excitation of the FFRF bridge: the floating frame follows the ground.

The frame joint (ObjectJointGeneric on all axes) gets offset functions with the ground
displacement and velocity, so the frame moves rigidly with the ground while the support-fixed modes
describe the motion relative to it; the FFRF inertia coupling then loads the modes with
−Γ·a_g (exudyn notes §4). A free-field modal reference of the same problem is
:func:`modal_seismic_response`.
"""
from __future__ import annotations

import exudyn as exu
import numpy as np

from .ffrf import BridgeBody
from .ground_drive import GroundDrive
from .ground_motion import GroundMotion
from .modal_basis import ModalBasis


def drive_frame(mbs: exu.MainSystem, body: BridgeBody, drive: GroundDrive) -> GroundDrive:
    """Make the bridge frame follow the ground motion (uniform support excitation)."""
    return drive_joint(mbs, body.joint, drive)


def drive_joint(mbs: exu.MainSystem, joint: int, drive: GroundDrive) -> GroundDrive:
    """Give a fully constrained generic joint the ground displacement and velocity as offsets."""
    def offset(mbs, t, itemNumber, lOffset):
        d = drive.displacement(t)
        return [float(d[0]), float(d[1]), float(d[2]), 0.0, 0.0, 0.0]

    def offset_t(mbs, t, itemNumber, lOffset):
        v = drive.velocity(t)
        return [float(v[0]), float(v[1]), float(v[2]), 0.0, 0.0, 0.0]

    mbs.SetObjectParameter(joint, "offsetUserFunction", offset)
    mbs.SetObjectParameter(joint, "offsetUserFunction_t", offset_t)
    return drive


def modal_seismic_response(basis: ModalBasis, motion: GroundMotion, dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Modal coordinates relative to the moving supports under uniform ground acceleration a_g:
    q̈ + 2ζω q̇ + ω² q = −Γᵀ a_g, Γ = Φᵀ M r (participation, 3 × n), integrated exactly for
    piecewise-linear a_g — the processed record, as :class:`GroundDrive` applies it. Returns
    times [s] and q (nt × n)."""
    from .modal_solver import integrate_modes
    gm = (motion if dt is None else motion.resampled(dt)).processed()
    forces = -gm.acc @ basis.ffrf.participation
    q, _ = integrate_modes(basis, forces, gm.dt)
    return gm.t, q


def interface_supports(basis: ModalBasis) -> list[tuple[int, int, int]]:
    """For a Craig–Bampton basis: (modal coordinate index, support index, direction 0/1/2 = x/y/z
    translation, 3–5 = rotation) of every constraint mode, from the basis's typed supports (the
    same for every FE family)."""
    if not basis.n_constraint:
        raise ValueError("multi-support excitation needs a Craig–Bampton basis (modes.method = 'craig_bampton')")
    return [(coord, k, comp) for k, sup in enumerate(basis.supports)
            for coord, comp in zip(sup.coordinates, sup.directions)]


def drive_supports(mbs: exu.MainSystem, body: BridgeBody, basis: ModalBasis, drives: list[GroundDrive],
                   frame: GroundDrive | None = None) -> None:
    """Multi-support excitation with a Craig–Bampton basis: each support i follows ``drives[i]``
    (its own record, or the same record delayed: wave passage; one per ``basis.supports``). The
    frame follows ``frame`` (default the first support) and every constraint-mode coordinate is
    prescribed as the support's translation relative to the frame (rotation coordinates held at
    zero)."""
    if len(drives) != len(basis.supports):
        raise ValueError(f"{len(drives)} support drives for {len(basis.supports)} bearing lines")
    frame = frame or drives[0]
    drive_frame(mbs, body, frame)
    _prescribe_interfaces(mbs, body, basis, drives, frame)


def _prescribe_interfaces(mbs: exu.MainSystem, body: BridgeBody, basis: ModalBasis,
                          drives: list[GroundDrive] | None, frame: GroundDrive | None) -> None:
    """One coordinate constraint per constraint mode: the support's motion relative to the frame.
    Coordinates of supports that move with the frame (``drives`` None: all) are held at zero
    without user functions (no Python call per step)."""
    import exudyn.itemInterface as eii

    n_ground = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_ground = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_ground, coordinate=0))
    hidden = eii.VObjectConnectorCoordinate(show=False)
    for coord, support, comp in interface_supports(basis):
        m_q = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=body.modal_node, coordinate=coord))
        drive = frame if drives is None else drives[support]
        if comp > 2 or drive is frame:
            mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[m_ground, m_q], visualization=hidden))
            continue

        def offset(mbs, t, itemNumber, lOffset, drive=drive, comp=comp):
            return float(drive.displacement(t)[comp] - frame.displacement(t)[comp])

        def offset_t(mbs, t, itemNumber, lOffset, drive=drive, comp=comp):
            return float(drive.velocity(t)[comp] - frame.velocity(t)[comp])

        mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[m_ground, m_q], offsetUserFunction=offset,
                                                    offsetUserFunction_t=offset_t, visualization=hidden))


def hold_supports(mbs: exu.MainSystem, body: BridgeBody, basis: ModalBasis,
                  drives: list[GroundDrive] | None = None, frame: GroundDrive | None = None) -> None:
    """Prescribe the Craig–Bampton constraint coordinates (supports at rest, or following
    ``drives``, or all following ``frame``): without this the interface modes of a CB basis would
    leave the deck unsupported. At rest the frame joint stays fixed and no user function is added."""
    if drives is None and frame is None:
        _prescribe_interfaces(mbs, body, basis, None, None)
        return
    drive_supports(mbs, body, basis, drives or [frame] * len(basis.supports), frame)
