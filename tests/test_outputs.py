"""Result files a reader can use without the code: units in every summary key, exact zeros, signed
deck peaks, mode labels, the netCDF layout, and plots that show what their legends promise."""
import math

import numpy as np
import pytest

from bridges import BridgeDefinition, Damping, Material, ModeSelection, Section, Track
from bridges.beam_model import build_beam_basis
from bridges.modal_basis import mode_labels
from test_beam_frequencies import timoshenko_ss

BOX = Section(shape="box", width=4.0, height=2.4, web_thickness=0.4, flange_thickness=0.4)
CONCRETE = Material(E=34e9, nu=0.2, rho=2500.0)


def test_mode_labels_follow_the_closed_form_families():
    """30 m simply supported box girder: the modes at the closed-form Timoshenko vertical (n = 1, 2)
    and lateral bending frequencies and the Saint-Venant torsion frequency (test_beam_frequencies'
    references; the FE modes lie within 0.2 % of them) carry those labels."""
    d = BridgeDefinition(spans=(30.0,), section=BOX, material=CONCRETE, modes=ModeSelection(count=10),
                         damping=Damping(kind="modal", ratio=0.0), tracks=(Track(rail_height=0.0),))
    b = build_beam_basis(d)
    labels = mode_labels(b)
    assert len(labels) == b.n_modes
    E, G, rho, L, A = CONCRETE.E, CONCRETE.G, CONCRETE.rho, 30.0, BOX.area
    ay, az = BOX.shear_areas
    bending = [timoshenko_ss(E, G, rho, A, BOX.inertia_y, az, L), timoshenko_ss(E, G, rho, A, BOX.inertia_y, az, L, n=2),
               timoshenko_ss(E, G, rho, A, BOX.inertia_z, ay, L)]
    ft = math.sqrt(G * BOX.torsion_constant / (rho * (BOX.inertia_y + BOX.inertia_z))) / (2 * L)
    for target, label in zip(bending + [ft], ["vertical bending 1", "vertical bending 2", "lateral bending 1", "torsion 1"]):
        k = int(np.argmin(np.abs(b.frequencies - target)))
        assert abs(b.frequencies[k] / target - 1) < 2e-3 and labels[k] == label, (target, b.frequencies, labels)
