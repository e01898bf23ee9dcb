"""The numba profile-contact kernel (``trainmbs.profile_kernel``) against the law it mirrors.

(a) Values: the compiled symbolic law of ``ProfileWheelLaw`` itself (``exudyn.symbolic.UserFunction
.Evaluate`` at the same displacement and velocity, its named variables set as ``ProfileContacts``
sets them) on random physical states of the S1002/60E1 table: no contact, tread, two-point and
flange contact, the cubic evaluated outside its segment (clamped curvature), gated points in
penetration, damping ramp and its clip at zero, saturated and unsaturated creep, clock 0 and 1, both
wheels, both directions; the inputs read back by ``law_inputs`` and evaluated by the n-wheel driver
(its residual-only call and the one-wheel function give the same force bit for bit).
Tolerance 1e-12 of the case's largest force component (+1e-9 N): the kernel does the same IEEE
operations in the same order, so only libm's pow and sqrt may differ (≤ 1 ulp each, a few ulp of f);
measured: bit-identical at all 600 states.
The connector's convention: in an Exudyn system (CartesianSpringDamper from a ground marker to a
wheel node, the law as its springForceUserFunction) the wheel's ODE2 right-hand side is −f exactly.
(b) Jacobians: central finite differences of the kernel's own force (steps 1e-10 m, 1e-7 m/s), to
1e-5 of the entry (truncation (h/δz)² < 1e-6 for δz > 1e-7 m) plus the differences' round-off
50·ε·|f|/h (0.1 N/m, 1e-4 N·s/m per 1 kN of force, against entries of 1e6–1e9 N/m, 1e2–1e5 N·s/m).
Where the force has a kink within ±h (a point touching, the clamp's ends, the switches of the
saturation's min and max) the law's derivative is that of one side: there the analytic one must match
the forward or the backward difference to 1e-2 (their O(h) truncation), on at most 5 % of the
entries (measured: none of the 10 800 at these random states). Dropping or flipping a term (spin
sign, damping ramp, clock, gate, ∂h′, ∂ρ/∂y in ξx, ∂|w|, ∂ramp, the clamp) fails (a) or (b)."""
import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np
import pytest

from reference_laws import ProfileWheelLaw, WheelLawInputs, law_inputs
from trainmbs.profile_kernel import wheel_law, wheel_laws
from trainmbs.wheel_contact import WheelContactSettings
from trainmbs.wheel_rail.wheel_table import MAX_SLOPE, wheel_table

esym = exu.symbolic
N_CASES = 600
KINDS = ("free", "tread", "two-point", "flange", "any")


def _make_laws():
    """Both wheels × both directions × without/with contact damping, each wheelset with its own
    shared variables and clock; plus one law without a clock (always 1)."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    tab = wheel_table()
    out = []
    for n, (side, direction, damping) in enumerate([(s, d, c) for s in (0, 1) for d in (1, -1) for c in (0.0, 1e5)]
                                                   + [(0, 1, 0.0)]):
        shared = {k: esym.Real(f"{k}_pk{n}", 0.0) for k in ("psi", "rho_mean", "vs", "inv_v")}
        clock = esym.Real(f"clock_pk{n}", 1.0) if n < 8 else None
        law = ProfileWheelLaw(mbs, tab, side, shared, direction, clock, WheelContactSettings(0.3, damping))
        out.append(law)
    return sc, mbs, tab, out


def _random_state(rng, law, tab, kind):
    """Set a physical random state of ``kind`` on ``law``'s named variables; return d, v."""
    sg = law.sigma
    top = tab.height.max(axis=1)
    second = np.sort(tab.height, axis=1)[:, -2]
    pick = {"free": tab.y, "tread": tab.y[np.abs(tab.y) < 4e-3],
            "two-point": tab.y[top - second < 5e-5], "flange": tab.y[tab.y > tab.y_flange],
            "any": tab.y[tab.y < tab.y_derail]}[kind]
    u = float(rng.choice(pick)) + rng.uniform(-1e-4, 1e-4)
    seg = int(np.clip(tab.segments(np.array([u]))[0] + rng.choice([-1, 0, 0, 0, 1]), 0, len(tab.y) - 2))
    law.set_coefficients(tab.coefficients[seg], range(tab.n_branches))
    bv = {k: x[0] for k, x in tab.branch_values(np.array([u]), np.array([seg])).items()}
    V = rng.uniform(0.1, 100.0)
    vs = float(rng.choice([-1.0, 1.0])) * V
    psi, rho_mean = rng.normal(0, 2e-3), rng.normal(0, 1e-3)
    for k, x in zip(("psi", "rho_mean", "vs", "inv_v"), (psi, rho_mean, vs, 1.0 / V)):
        law.shared[k].SetValue(x)
    conv = rng.normal(0, 0.01, 2)
    law.conv_y.SetValue(conv[0])
    law.conv_z.SetValue(conv[1])
    if law.clock is not None:
        law.clock.SetValue(float(rng.choice([0.0, 1.0, 1.0])))
    for b in range(tab.n_branches):
        # explicit state from a step start a little off the present state
        delta = float(np.clip(bv["delta"][b] + rng.normal(0, 0.01), -np.arctan(MAX_SLOPE), np.arctan(MAX_SLOPE)))
        st = law.state[b]
        st["active"].SetValue(float(rng.random() < 0.85))
        st["cos"].SetValue(np.cos(delta))
        st["sin"].SetValue(np.sin(delta))
        st["kv"].SetValue(max(bv["C"][b], 0.0) * np.cos(delta) ** 2.5 * rng.uniform(0.9, 1.1))
        st["creep"].SetValue(0.0 if rng.random() < 0.3 else 10 ** rng.uniform(-2, 3))
        st["spin"].SetValue(rng.normal(0, 3.0))
    h = bv["height"].max()
    pen = rng.uniform(-1e-4, -1e-6) if kind == "free" else rng.uniform(-2e-5, 1.5e-4)
    xi = np.sign(rng.normal(size=2)) * 10 ** rng.uniform(-6, -1, 2)
    d = np.array([rng.normal(0, 0.1), sg * u, h - pen])
    rho = bv["rho"][int(np.argmax(bv["height"]))]
    v = np.array([vs * (1 + rho - rho_mean) + V * xi[0], conv[0] + vs * psi + V * xi[1], conv[1] + rng.normal(0, 0.05)])
    return d, v


def _regimes(inp, d, v, tab):
    """Per case (the inputs' own numbers, for the coverage asserts): loaded points (active and
    penetrating), loaded points not evaluated (gate closed, in penetration), points evaluated
    outside their segment, saturated (μN/|w| below the Shen–Hedrick–Elkins factor), damping clipped
    to zero."""
    sg = inp.sigma[:, None]
    tt = sg * d[:, 1:2] - inp.yk[:, None]
    tc = np.clip(tt, 0.0, inp.step[:, None])
    h0, h1, h2, h3, p0, p1, k11, k22 = np.moveaxis(inp.coef, -1, 0)
    active, c, sn, kv, creep, spin = np.moveaxis(inp.state, -1, 0)
    pen = h0 + tt * h1 + tc * tc * (h2 + tc * h3) - d[:, 2:3]
    fv0 = kv * np.maximum(pen, 0) ** 1.5
    hp = h1 + tc * (2 * h2 + 3 * tc * h3)
    rate = sg * hp * (v[:, 1:2] - inp.conv[:, 0:1]) - (v[:, 2:3] - inp.conv[:, 1:2])
    fv = np.where(inp.damping[:, None] > 0, fv0 + inp.damping[:, None] * np.minimum(pen * 1e5, 1) * rate, fv0)
    on = (active > 0.5) & (pen > 0)
    n = np.maximum(fv, 0) / c
    psi, rm, vs, iv = inp.shared.T[:, :, None]
    w = np.hypot(k11 * (v[:, 0:1] - vs * (1 + p0 + p1 * tt - rm)) * iv,
                 k22 * (v[:, 1:2] - inp.conv[:, 0:1] - vs * psi) * iv / c + spin)
    mu = inp.friction[:, None]
    sat_a = (np.cbrt(n) - creep / (6 * mu)) ** 2 + creep ** 2 / (108 * mu ** 2)
    sat_b = mu * n / (np.maximum(w, creep) + 1e-12)
    outside = (tt < 0) | (tt > inp.step[:, None])
    return {"loaded": on.sum(axis=1), "gated": ((active < 0.5) & (pen > 0)).any(axis=1),
            "outside": (on & outside).any(axis=1), "saturated": (on & (sat_b < sat_a) & (fv > 0)).any(axis=1),
            "clipped": (on & (fv < 0)).any(axis=1), "flange": (on & (np.abs(sn) > 0.5)).any(axis=1)}


def _stack(inputs):
    return tuple(np.concatenate(x) for x in zip(*(i.arrays() for i in inputs)))


def _evaluate(d, v, arrays):
    n = len(d)
    f, jd, jv = np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    wheel_laws(d, v, *arrays, f, jd, jv)
    return f, jd, jv


def _make_cases(laws):
    """N_CASES random states: the symbolic law's force, the inputs read back, d, v."""
    _, mbs, tab, law_list = laws
    rng = np.random.default_rng(14)
    zero = [0.0, 0.0, 0.0]
    symbolic, inputs, ds, vs, kinds = [], [], [], [], []
    for i in range(N_CASES):
        law, kind = law_list[i % len(law_list)], KINDS[(i // len(law_list)) % len(KINDS)]
        d, v = _random_state(rng, law, tab, kind)
        symbolic.append(np.array(law.user_function[0].Evaluate(mbs, 0.0, 0, d, v, zero, zero, zero)))
        inputs.append(law_inputs([law]))
        ds.append(d)
        vs.append(v)
        kinds.append(kind)
    return np.array(symbolic), _stack(inputs), np.array(ds), np.array(vs), inputs


@pytest.fixture(scope="module")
def laws():
    return _make_laws()


@pytest.fixture(scope="module")
def cases(laws):
    return _make_cases(laws)


def test_kernel_reproduces_symbolic_law(cases, laws):
    symbolic, arrays, d, v, inputs = cases
    f, _, _ = _evaluate(d, v, arrays)
    scale = np.abs(symbolic).max(axis=1)
    err = np.abs(f - symbolic).max(axis=1)
    assert np.all(err <= 1e-12 * scale + 1e-9), f"worst {err.max():.3g} N at case {int(np.argmax(err))}"
    # the residual-only call and the one-wheel function give the same force, bit for bit
    f_only, untouched = np.zeros_like(f), np.full((len(d), 3, 3), 7.0)
    wheel_laws(d, v, *arrays, f_only, untouched, untouched, False)
    assert np.array_equal(f_only, f) and np.all(untouched == 7.0)
    one, jd1, jv1 = np.zeros(3), np.zeros((3, 3)), np.zeros((3, 3))
    for i in range(0, len(d), 37):
        wheel_law(d[i], v[i], *(x[i] for x in arrays), one, jd1, jv1)
        assert np.array_equal(one, f[i])
    # the states cover every part of the law
    r = _regimes(WheelLawInputs(*arrays), d, v, laws[2])
    clock = arrays[5]
    loaded = r["loaded"] > 0
    counts = {"free": int(np.sum(~loaded)), "two-point": int(np.sum(r["loaded"] >= 2)),
              "flange": int(np.sum(r["flange"])), "gated": int(np.sum(r["gated"])),
              "outside": int(np.sum(r["outside"])), "saturated": int(np.sum(r["saturated"] & (clock > 0))),
              "unsaturated": int(np.sum(loaded & ~r["saturated"] & (clock > 0))), "clipped": int(np.sum(r["clipped"])),
              "clock 0": int(np.sum(loaded & (clock == 0))), "right": int(np.sum(loaded & (arrays[6] < 0))),
              "backwards": int(np.sum(loaded & (arrays[2][:, 2] < 0)))}
    assert min(counts.values()) >= 10, counts
    print(counts, f"worst {np.max(err / (scale + 1e-300)):.3g} of the largest component")


def test_jacobians_match_finite_differences(cases):
    _, arrays, d, v, _ = cases
    f, jd, jv = _evaluate(d, v, arrays)
    kinks = 0
    for x, jac, h in ((d, jd, 1e-10), (v, jv, 1e-7)):
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            plus = _evaluate(d + e if x is d else d, v + e if x is v else v, arrays)[0]
            minus = _evaluate(d - e if x is d else d, v - e if x is v else v, arrays)[0]
            forward, backward, central = (plus - f) / h, (f - minus) / h, (plus - minus) / (2 * h)
            analytic = jac[:, :, j]
            # round-off of the differences: 50 ulp of the case's largest force over h
            atol = 50 * np.finfo(float).eps * (np.abs(f).max(axis=1)[:, None] + 1.0) / h
            good = np.abs(analytic - central) <= 1e-5 * np.abs(central) + atol
            side = np.minimum(np.abs(analytic - forward), np.abs(analytic - backward)) <= 1e-2 * np.abs(analytic) + atol
            ok = good | side
            kinks += int(np.sum(~good))
            bad = np.argwhere(~ok)
            assert not bad.size, (f"d{'' if x is d else 'v'}[{j}] case {bad[0][0]} row {bad[0][1]}: "
                                  f"{analytic[tuple(bad[0])]:.6g} vs {central[tuple(bad[0])]:.6g}")
    print(f"{kinks} of {6 * 3 * N_CASES} derivatives at a kink")
    assert kinks < 0.05 * 6 * 3 * N_CASES
    assert np.abs(jd).max() > 0 and np.abs(jv).max() > 0


def test_connector_applies_minus_f_to_the_wheel():
    """What a compiled element must apply: the law's connector puts −f on the wheel (marker 1)."""
    sc, mbs, tab, law_list = _make_laws()
    rng = np.random.default_rng(3)
    ground = mbs.AddObject(eii.ObjectGround())
    rail = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground))
    ds, vs = [], []
    for i, law in enumerate(law_list):
        d, v = _random_state(rng, law, tab, ("two-point", "flange", "tread")[i % 3])
        node = mbs.AddNode(eii.NodePoint(referenceCoordinates=list(d), initialVelocities=list(v)))
        mbs.AddObject(eii.MassPoint(nodeNumber=node, mass=1.0))
        wheel = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=node))
        mbs.AddObject(eii.ObjectConnectorCartesianSpringDamper(markerNumbers=[rail, wheel], stiffness=[0.0] * 3,
                                                               damping=[0.0] * 3,
                                                               springForceUserFunction=law.user_function[0]))
        ds.append(d)
        vs.append(v)
    mbs.Assemble()
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, exu.SimulationSettings())
    solver.ComputeODE2RHS(mbs)
    rhs = np.asarray(solver.GetSystemResidual())[:3 * len(law_list)].reshape(-1, 3)
    f, _, _ = _evaluate(np.array(ds), np.array(vs), _stack([law_inputs([w]) for w in law_list]))
    assert np.count_nonzero(np.abs(f).max(axis=1) > 0) >= 6        # most in contact
    np.testing.assert_allclose(rhs, -f, rtol=1e-12, atol=1e-9)
