"""The bridge as an Exudyn ObjectFFRFreducedOrder body (C++ path, no Python mass/force functions).

The floating frame is a rigid-body node at the bridge origin held to ground by an
ObjectJointGeneric on all six axes; the earthquake features drive that joint's offset. Reduced
mass, stiffness, damping and every FFRF inertia term come from the :class:`ModalBasis`, i.e. from
the FE model's consistent mass — not from Exudyn's lumped-point formulas.
"""
from __future__ import annotations

from dataclasses import dataclass

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
from exudyn.rigidBodyUtilities import GetRigidBodyNode

from .modal_basis import ModalBasis

#: what Exudyn raises when the integration itself fails (Newton divergence, step size below the
#: minimum, singular system matrix, arithmetic trouble); anything else raised by a solve (e.g. its
#: ModelError around an exception in a user function) is a model or code error and propagates
SOLVER_FAILURES = (exu.SolverError, exu.ExudynArithmeticError)


@dataclass(frozen=True)
class BridgeBody:
    """Item numbers of the bridge in an Exudyn system: FFRF object, frame node, modal node, ground
    object, frame marker and the frame joint."""

    basis: ModalBasis
    object: int
    frame_node: int
    modal_node: int
    ground: int
    frame_marker: int
    joint: int


def _matrix(a: np.ndarray) -> exu.MatrixContainer:
    mc = exu.MatrixContainer()
    mc.SetWithDenseMatrix(np.asarray(a, float), useDenseMatrix=False)
    return mc


def add_bridge(mbs: exu.MainSystem, basis: ModalBasis, ground: int | None = None,
               name: str = "bridge") -> BridgeBody:
    """Add the FFRF bridge body of ``basis`` to ``mbs`` with its frame fixed to ground."""
    if ground is None:
        ground = mbs.AddObject(eii.ObjectGround(referencePosition=[0, 0, 0]))
    node = GetRigidBodyNode(nodeType=exu.NodeType.RotationEulerParameters, position=[0, 0, 0],
                            velocity=[0, 0, 0], rotationMatrix=np.eye(3), angularVelocity=[0, 0, 0])
    node.name = f"{name}.frame"
    n_frame = mbs.AddNode(node)
    n = basis.n_modes
    n_modal = mbs.AddNode(eii.NodeGenericODE2(name=f"{name}.modes", numberOfODE2Coordinates=n,
                                              referenceCoordinates=[0.0] * n, initialCoordinates=[0.0] * n,
                                              initialCoordinates_t=[0.0] * n))
    ff = basis.ffrf
    obj = mbs.AddObject(eii.ObjectFFRFreducedOrder(
        name=name, nodeNumbers=[n_frame, n_modal],
        massMatrixReduced=_matrix(basis.m_red), stiffnessMatrixReduced=_matrix(basis.k_red),
        dampingMatrixReduced=_matrix(basis.damping_reduced),
        modeBasis=np.asarray(basis.shapes, float), referencePositions=np.asarray(basis.points, float).ravel(),
        mass=ff.mass, inertia=ff.inertia, centerOfMass=ff.center_of_mass,
        mPsiTildePsi=ff.mPsiTildePsi, mPsiTildePsiTilde=ff.mPsiTildePsiTilde, mPhitTPsi=ff.mPhitTPsi,
        mPhitTPsiTilde=ff.mPhitTPsiTilde, mXRefTildePsi=ff.mXRefTildePsi,
        mXRefTildePsiTilde=ff.mXRefTildePsiTilde, computeFFRFterms=True,
        visualization=eii.VObjectFFRFreducedOrder(show=False)))
    m_ground = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[0, 0, 0]))
    m_frame = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=n_frame))
    joint = mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[m_ground, m_frame], constrainedAxes=[1] * 6,
                                                 visualization=eii.VObjectJointGeneric(show=False)))
    return BridgeBody(basis, obj, n_frame, n_modal, ground, m_frame, joint)
