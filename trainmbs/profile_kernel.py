"""One wheel's profile contact law as a numba kernel, with its exact Jacobians.

Mirrors the law of ``trainmbs.wheel_contact`` in its former compiled-expression form
(``ProfileWheelLaw``, its ``uf`` and ``contact_point``, kept in tests/reference_laws.py as the reference) operation by operation and in the same order, so the values agree with it to
round-off: all contact branches, the gate, the cubic's curvature held to [0, Δ], the ramped contact
damping, the creepages with the spin term and the Shen–Hedrick–Elkins / friction-circle scale.
Why: one compiled element evaluating every wheel in one call per residual (issue 14) instead of a
symbolic expression tree per wheel, and a Jacobian from the law itself instead of Exudyn's numerical
differencing of each connector.

Inputs (SI): the connector's displacement d = p_wheel − p_rail − offset [m] and velocity v [m/s]
(global x, y, z); returned, as the symbolic law does, the spring-convention vector f [N] (the
connector applies −f to the wheel), ∂f/∂d [N/m] and ∂f/∂v [N·s/m] (row i = component of f). The
named variables of the law (segment coefficients, each point's explicit state, the wheelset's
ψ, ρ̄, V·sgn, 1/|V|, the convective rail rates, y_k, the clock) are constants of the residual:
the Jacobians are with respect to d and v only; at a kink (a point touching, the clamp ends, the
switch of the saturation's min/max) the derivative is the one of the side the value is taken from.
"""
from __future__ import annotations

import math

import numba

from .wheel_contact import EXPLICIT, LAW_COEFFICIENTS

# the kernel's columns (numba caches compiled constants: a change of the law's tuples must not go unnoticed)
_COEF = ("h0", "h1", "h2", "h3", "p0", "p1", "k11", "k22")
_STATE = ("active", "cos", "sin", "kv", "creep", "spin")
if tuple(LAW_COEFFICIENTS) != _COEF or tuple(EXPLICIT) != _STATE:
    raise ImportError("trainmbs.profile_kernel: wheel_contact.LAW_COEFFICIENTS or EXPLICIT changed; "
                      "update the kernel's columns")


@numba.njit(cache=True, inline="always")
def _law(i, d, v, coef, state, shared, conv, yk, clock, sigma, mu, cz, step, f, jd, jv, jacobian):
    """Wheel i of the wheel-axis arrays (see :func:`wheel_laws`; the scalars are wheel i's); the
    Jacobians only if ``jacobian`` (inlined: no per-wheel array views)."""
    psi, rho_mean, vs, inv_v = shared[i, 0], shared[i, 1], shared[i, 2], shared[i, 3]
    conv_y, conv_z = conv[i, 0], conv[i, 1]
    sg = sigma
    for r in range(3):
        f[i, r] = 0.0
        if jacobian:
            for j in range(3):
                jd[i, r, j] = 0.0
                jv[i, r, j] = 0.0
    tt = sg * d[i, 1] - yk
    tc = min(max(tt, 0.0), step)
    inside = tt > 0.0 and tt < step          # the clamp passes tt (its derivative)
    for b in range(coef.shape[1]):
        if not state[i, b, 0] > 0.5:          # gated: exactly zero force
            continue
        h0, h1, h2, h3 = coef[i, b, 0], coef[i, b, 1], coef[i, b, 2], coef[i, b, 3]
        p0, p1, k11, k22 = coef[i, b, 4], coef[i, b, 5], coef[i, b, 6], coef[i, b, 7]
        c, sn, kv, creep0 = state[i, b, 1], state[i, b, 2], state[i, b, 3], state[i, b, 4]
        spin = state[i, b, 5]
        # --- values, as the symbolic law
        dz = h0 + tt * h1 + tc * tc * (h2 + tc * h3) - d[i, 2]
        hp = h1 + tc * (2.0 * h2 + 3.0 * tc * h3)
        pen = max(dz, 0.0)
        fv = kv * pen ** 1.5
        rate = ramp = 0.0
        ramp_on = fv_on = True
        if cz > 0:
            rate = sg * hp * (v[i, 1] - conv_y) - (v[i, 2] - conv_z)
            ramp_on = pen * 1e5 < 1.0
            ramp = min(pen * 1e5, 1.0)
            fvr = fv + cz * ramp * rate
            fv_on = fvr > 0.0
            fv = max(fvr, 0.0)
        normal = fv / c
        xi_x = (v[i, 0] - vs * (1.0 + p0 + p1 * tt - rho_mean)) * inv_v
        xi_y = (v[i, 1] - conv_y - vs * psi) * inv_v / c
        w0 = k11 * xi_x
        w1 = k22 * xi_y + spin
        m = normal ** (1.0 / 3.0)
        sat_a = (m - creep0 / (6.0 * mu)) ** 2.0 + creep0 * creep0 / (108.0 * mu * mu)
        nw = math.sqrt(w0 * w0 + w1 * w1)
        den = max(nw, creep0) + 1e-12
        sat_b = mu * normal / den
        use_a = sat_a < sat_b
        scale = clock * min(sat_a, sat_b)
        pw1 = c * w1
        pw2 = sg * sn * w1
        f[i, 0] -= fv * 0.0 - scale * w0
        f[i, 1] -= fv * (-sg * hp) - scale * pw1
        f[i, 2] -= fv * 1.0 - scale * pw2
        if not jacobian:
            continue
        # --- derivatives: one direction at a time (d1, d2, v0, v1, v2; f does not depend on d0)
        dsat_a = 2.0 * (m - creep0 / (6.0 * mu)) * m / (3.0 * normal) if normal > 0.0 else 0.0
        dpen = 1.5 * kv * math.sqrt(pen) if dz > 0.0 else 0.0        # d(kv pen^1.5)/d dz
        for k in range(1, 6):
            dtt = sg if k == 1 else 0.0
            ddz = dtt * h1 - (1.0 if k == 2 else 0.0)
            dhp = 0.0
            if inside:
                ddz += dtt * (2.0 * tc * h2 + 3.0 * tc * tc * h3)
                dhp = dtt * (2.0 * h2 + 6.0 * tc * h3)
            dfv = dpen * ddz
            if cz > 0:
                dv1 = 1.0 if k == 4 else 0.0
                drate = sg * (dhp * (v[i, 1] - conv_y) + hp * dv1) - (1.0 if k == 5 else 0.0)
                dramp = 1e5 * ddz if (ramp_on and dz > 0.0) else 0.0
                dfv = dfv + cz * (dramp * rate + ramp * drate) if fv_on else 0.0
            dnormal = dfv / c
            dw0 = k11 * ((1.0 if k == 3 else 0.0) - vs * p1 * dtt) * inv_v
            dw1 = k22 * (1.0 if k == 4 else 0.0) * inv_v / c
            if use_a:
                dscale = clock * dsat_a * dnormal
            else:
                dden = (w0 * dw0 + w1 * dw1) / nw if (nw > creep0 and nw > 0.0) else 0.0
                dscale = clock * mu * (dnormal - normal * dden / den) / den
            g0 = -(dscale * w0 + scale * dw0)
            g1 = -sg * (dfv * hp + fv * dhp) - c * (dscale * w1 + scale * dw1)
            g2 = dfv - sg * sn * (dscale * w1 + scale * dw1)
            if k < 3:
                jd[i, 0, k] -= g0
                jd[i, 1, k] -= g1
                jd[i, 2, k] -= g2
            else:
                jv[i, 0, k - 3] -= g0
                jv[i, 1, k - 3] -= g1
                jv[i, 2, k - 3] -= g2


@numba.njit(cache=True)
def wheel_law(d, v, coef, state, shared, conv, yk, clock, sigma, mu, cz, step, f, jd, jv, jacobian=True):
    """One wheel: d, v (3,) [m, m/s]; ``coef`` (n_branches, 8) of LAW_COEFFICIENTS, ``state``
    (n_branches, 6) of EXPLICIT, ``shared`` (4,) = ψ [rad], ρ̄ [-], V·sgn [m/s], 1/|V| [s/m], ``conv``
    (2,) the convective rail rates [m/s], y_k [m], clock [-], σ = ±1, μ [-], cz [N·s/m], Δ [m].
    Writes f (3,) [N] and, if ``jacobian``, jd = ∂f/∂d (3, 3) [N/m], jv = ∂f/∂v (3, 3) [N·s/m]."""
    nb = coef.shape[0]
    _law(0, d.reshape((1, 3)), v.reshape((1, 3)), coef.reshape((1, nb, 8)), state.reshape((1, nb, 6)),
         shared.reshape((1, 4)), conv.reshape((1, 2)), yk, clock, sigma, mu, cz, step, f.reshape((1, 3)),
         jd.reshape((1, 3, 3)), jv.reshape((1, 3, 3)), jacobian)


@numba.njit(cache=True)
def wheel_laws(d, v, coef, state, shared, conv, yk, clock, sigma, mu, cz, step, f, jd, jv, jacobian=True):
    """:func:`wheel_law` over n wheels: every argument with a leading wheel axis (d, v (n, 3),
    coef (n, nb, 8), state (n, nb, 6), shared (n, 4), conv (n, 2), the scalars (n,)); writes
    f (n, 3) [N] and, if ``jacobian``, jd, jv (n, 3, 3) [N/m, N·s/m]. Arrays C-contiguous."""
    for i in range(d.shape[0]):
        _law(i, d, v, coef, state, shared, conv, yk[i], clock[i], sigma[i], mu[i], cz[i], step[i], f, jd, jv,
             jacobian)
