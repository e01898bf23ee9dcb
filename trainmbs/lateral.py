"""Lateral wheelset–track dynamics with linear creep (Kalker) and a flange stop: the parameters.

One element per wheelset between the wheelset centre and the track frame at axle height,
evaluated in the contact element by ``trainmbs.creep_kernel``. With the wheelset's lateral displacement y and
yaw ψ relative to the track, their rates, forward speed V(t), equivalent conicity λ, nominal rolling
radius r0, contact half spacing b, wheel load W and the creep coefficients f11, f22 of one wheel
(Kalker, from the Hertz ellipse; ``trainmbs.creep``), the forces on the wheelset are (Wickens;
Garg & Dukkipati, *Dynamics of Railway Vehicle Systems*, ch. 4):

    F_y = −ε·2 f22 (ẏ/V − ψ) − (W λ / b) y − F_flange(y)
    M_z = −ε·2 f11 b (b ψ̇ / V + λ y / r0)

F_flange is a stiff spring beyond the flange clearance; ε is the Shen–Hedrick–Elkins factor of the
resultant creep force per wheel, β = |F|/(μW): ε = 1 − β/3 + β²/27 for β ≤ 3, 1/β beyond (so
small creepages stay linear and large ones saturate at μW per wheel). This linear model is the small-signal
counterpart of the profile-based contact (``trainmbs.wheel_rail``) used for kinematic oscillation and
hunting; it replaces the no-lateral-slip guidance of the vertical model when selected.

The nonlinear profile contact (per wheel, in its own contact plane, with the deck's motion) is
``trainmbs.wheel_contact``.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CreepParameters:
    """Linear creep model of one wheelset: equivalent conicity λ [-], nominal rolling radius r0 [m],
    contact half spacing b [m], static wheel load W [N] (per wheel), Kalker coefficients f11, f22 [N]
    per wheel, flange clearance [m] and flange stiffness [N/m] (0 = no flange), friction coefficient
    μ [-] of the Shen–Hedrick–Elkins saturation, Hertz constant G [m/N^(2/3)] of the profile pair at
    the centred position (0 = none)."""

    conicity: float
    r0: float
    b: float
    wheel_load: float
    f11: float
    f22: float
    flange_clearance: float = 0.008
    flange_stiffness: float = 0.0
    friction: float = 0.3
    hertz_G: float = 0.0

    def gravitational_stiffness(self) -> float:
        """Lateral gravitational stiffness of the wheelset 2·W·λ/b·½ = W·λ/b [N/m] (two wheels)."""
        return self.wheel_load * 2 * self.conicity / (2 * self.b)


def creep_parameters_from_profiles(wheel_load: float, amplitude: float = 3e-3, shear_modulus: float = 8.0e10,
                                   poisson: float = 0.28, flange_stiffness: float = 5e7) -> CreepParameters:
    """Linear creep parameters of new S1002 wheels on 60E1 rails at 1:40 (gauge 1435 mm,
    flange-back 1360 mm, r0 = 0.46 m; ``trainmbs.wheel_rail``): EN 15302 equivalent conicity at
    ``amplitude`` [m] (Annex B wavelength method, valid across Δr jumps), Kalker f11, f22 from the Hertz ellipse at the centred position under
    ``wheel_load`` [N], flange clearance where two-point (flange) contact starts. The flange
    stiffness [N/m] stands for the rail's lateral support (fastening + rail bending) [M]. The Hertz
    constant of the pair (local curvatures, data.md §3.1 general Hertz) is returned for the normal
    contact."""
    from .creep import creep_coefficients
    from .wheel_rail import equivalent_conicity, manchester_table

    table = manchester_table()
    lam = equivalent_conicity(table.y, table.delta_r, amplitude, "integration")
    a, b = table.semi_axes(wheel_load)
    i0 = int(abs(table.y).argmin())
    f11, f22, _, _ = creep_coefficients(float(a[i0, 0]), float(b[i0, 0]), shear_modulus, poisson)
    gap = flange_start(table)
    return CreepParameters(conicity=float(lam), r0=float(table.radius), b=0.75, wheel_load=wheel_load,
                           f11=float(f11), f22=float(f22), flange_clearance=gap, flange_stiffness=flange_stiffness,
                           hertz_G=float(table.hertz_G[i0, 0]))


def flange_start(table) -> float:
    """Lateral displacement [m] where two-point (flange) contact starts on the left wheel."""
    starts = [lo for lo, hi in table.two_point_ranges(0) if lo > 1e-3]
    return float(starts[0]) if starts else 0.008
