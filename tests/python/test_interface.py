"""The variables of the interface contract (ARCHITECTURE.md), and the model equations seen
through Model Exchange: derivatives, directional derivatives and lambda_max against the
independent SciPy/NumPy reference in reference.py."""

import math

import numpy as np
import pytest

import reference as ref
from conftest import SYSTEMS, enum_value, extracted, variables

# (name, causality, variability, SI dimension (kg, m, s) or type, start or None, beta only)
N, NM, NSM = (1, 1, -2), (1, 0, -2), (1, 0, -1)
CONTRACT = [
    ("m_t", "parameter", "fixed", (1, 0, 0), 1.0, False),
    ("m_b", "parameter", "fixed", (1, 0, 0), 0.5, False),
    ("f_S", "parameter", "fixed", N, 6.5, False),
    ("f_C", "parameter", "fixed", N, 5.1, False),
    ("v_s", "parameter", "fixed", (0, 1, -1), 0.0167, False),
    ("sigma_0", "parameter", "fixed", NM, 2.2e6, False),
    ("sigma_1", "parameter", "fixed", NSM, 237.0, False),
    ("sigma_2", "parameter", "fixed", NSM, 14.2, False),
    ("k_FI", "parameter", "fixed", NM, 4e4, True),
    ("c_FI", "parameter", "fixed", NSM, 2.0, True),
    ("k_p", "parameter", "tunable", NM, 2e4, False),
    ("k_i", "parameter", "tunable", (1, 0, -3), 1e6, False),
    ("k_d", "parameter", "tunable", NSM, 200.0, False),
    ("v_r", "parameter", "fixed", (0, 1, -1), 0.01, False),
    ("reference_source", "parameter", "fixed", "Enumeration", "internal_ramp", False),
    ("use_internal_controller", "parameter", "fixed", "Boolean", True, False),
    ("use_feedforward", "parameter", "fixed", "Boolean", True, False),
    ("solver", "parameter", "fixed", "Enumeration", None, False),
    ("rel_tol", "parameter", "fixed", "Real", None, False),
    ("max_step", "parameter", "fixed", "Real", None, False),
    ("r", "input", "continuous", (0, 1, 0), 0.0, False),
    ("r_dot", "input", "continuous", (0, 1, -1), 0.0, False),
    ("r_ddot", "input", "continuous", (0, 1, -2), 0.0, False),
    ("F_ext", "input", "continuous", N, 0.0, False),
    ("q_t", "output", "continuous", (0, 1, 0), 0.0, False),
    ("v_t", "output", "continuous", (0, 1, -1), 0.0, False),
    ("q_b", "output", "continuous", (0, 1, 0), 0.0, True),
    ("v_b", "output", "continuous", (0, 1, -1), 0.0, True),
    ("z", "output", "continuous", (0, 1, 0), 0.0, False),
    ("e_int", "output", "continuous", (0, 1, 1), 0.0, False),
    ("r_ref", "output", "continuous", (0, 1, 0), None, False),
    ("e", "output", "continuous", (0, 1, 0), None, False),
    ("e_dot", "output", "continuous", (0, 1, -1), None, False),
    ("e_b", "output", "continuous", (0, 1, 0), None, True),
    ("F_friction", "output", "continuous", N, None, False),
    ("F_FI", "output", "continuous", N, None, True),
    ("F_control", "output", "continuous", N, None, False),
    ("lambda_max", "calculatedParameter", "tunable", (0, 0, -1), None, False),
    ("linearly_stable", "calculatedParameter", "tunable", "Boolean", None, False),
]


def base_unit(md, unit_name):
    for u in md.unitDefinitions:
        if u.name == unit_name:
            return u.baseUnit
    raise AssertionError(f"unit {unit_name!r} is not in UnitDefinitions")


@pytest.mark.parametrize("system", SYSTEMS)
def test_variables_follow_the_interface_contract(system):
    md = extracted(system)[1]
    vs = variables(system)
    for name, caus, var, dim, start, beta_only in CONTRACT:
        if beta_only and system == "alpha":
            assert name not in vs, f"alpha should not have the beta-only variable {name}"
            continue
        assert name in vs, f"{system} lacks {name}"
        v = vs[name]
        assert (v.causality, v.variability) == (caus, var), name
        if isinstance(dim, tuple):
            assert v.type == "Real", name
            unit = v.unit or (v.declaredType.unit if v.declaredType else None)
            assert unit, f"{name} has no unit"
            bu = base_unit(md, unit)
            assert (bu.kg, bu.m, bu.s, bu.factor, bu.offset) == (*dim, 1.0, 0.0), name
        else:
            assert v.type == dim, name
        if start is not None:
            assert v.start is not None, name
            if v.type == "Enumeration":
                assert int(v.start) == enum_value(system, name, start), name
            elif v.type == "Boolean":
                assert v.start in ("true", "1", True), name
            else:
                assert float(v.start) == pytest.approx(start, rel=1e-15), name
        if caus == "calculatedParameter":
            assert v.start is None, f"{name}: calculated variables have no start"
    # Enumerations carry the documented items.
    rs_items = [i.name for i in vs["reference_source"].declaredType.items]
    assert rs_items[:2] == ["internal_ramp", "external"] or set(rs_items) == {"internal_ramp", "external"}
    solver_items = [i.name for i in vs["solver"].declaredType.items]
    assert "auto" in solver_items and "dopri5" in solver_items and len(solver_items) >= 3
    # Display units mm, mm/s, um exist.
    display = {d.name for u in md.unitDefinitions for d in u.displayUnits}
    assert {"mm", "mm/s", "um"} <= display


def state_order(inst):
    """State names in the order of ModelStructure/Derivatives, and the derivative VRs."""
    names, der_vrs = [], []
    for d in inst.md.derivatives:
        names.append(d.variable.derivative.name)
        der_vrs.append(d.variable.valueReference)
    return names, der_vrs


def me_instance(system, inst_factory, **params):
    inst = inst_factory(system, kind="ME")
    inst.setup(**params)
    inst.fmu.newDiscreteStates()
    inst.fmu.enterContinuousTimeMode()
    return inst


def set_states(inst, values):
    from ctypes import c_double

    buf = (c_double * len(values))(*values)
    status = inst.call("fmi2SetContinuousStates", buf, len(values))
    assert status == 0, inst.errors()


def random_states(system, rng, n, v_min=1e-4):
    """States spread over the operating range; |v| >= v_min keeps away from the |v| kink."""
    p = ref.Stage(system).params
    g = p["f_C"] / p["sigma_0"]
    xs = []
    for _ in range(n):
        v = rng.uniform(v_min, 0.03) * rng.choice([-1, 1])
        d = dict(
            q_t=rng.uniform(-2e-3, 2e-3), q_b=rng.uniform(-2e-3, 2e-3),
            v_t=v + rng.uniform(-5e-3, 5e-3), v_b=v,
            z=rng.uniform(-1.3, 1.3) * g, e_int=rng.uniform(-1e-4, 1e-4),
        )
        if system == "alpha":
            d["v_t"] = v
        xs.append(d)
    return xs


@pytest.mark.parametrize("system", SYSTEMS)
@pytest.mark.parametrize("mode", ["internal_ramp", "external", "plant_only"])
def test_me_derivatives_equal_reference_rhs(system, mode, instance_factory):
    rng = np.random.default_rng(1)
    options = {}
    stage_kw = {}
    if mode == "external":
        options = dict(reference_source="external")
    if mode == "plant_only":
        options = dict(use_internal_controller=False)
        stage_kw = dict(use_internal_controller=False)
    gains = dict(k_p=3e4, k_i=2e6, k_d=150.0)
    inst = me_instance(system, instance_factory, **gains, **options)
    names, der_vrs = state_order(inst)
    assert sorted(names) == sorted(ref.STATE_NAMES[system])
    worst = 0.0
    for k, x in enumerate(random_states(system, rng, 25)):
        t = rng.uniform(0.0, 2.0)
        inputs = dict(r=rng.uniform(-1e-3, 1e-3), r_dot=rng.uniform(-0.02, 0.02),
                      r_ddot=rng.uniform(-1.0, 1.0), F_ext=rng.uniform(-3.0, 3.0))
        if mode == "external":
            stage = ref.Stage(system, gains, reference=lambda _t, i=inputs: (i["r"], i["r_dot"], i["r_ddot"]),
                              f_ext=lambda _t, i=inputs: i["F_ext"], **stage_kw)
        else:
            stage = ref.Stage(system, gains, f_ext=lambda _t, i=inputs: i["F_ext"], **stage_kw)
        inst.fmu.setTime(t)
        inst.fmu.setReal([inst.vr[n] for n in inputs], list(inputs.values()))
        set_states(inst, [x[n] for n in names])
        d_fmu = np.array(_get_derivatives(inst, len(names)))
        x_ref = [x[n] for n in ref.STATE_NAMES[system]]
        d_ref_by_name = dict(zip(ref.STATE_NAMES[system], stage.rhs(t, x_ref)))
        d_ref = np.array([d_ref_by_name[n] for n in names])
        # Same formulas in double precision: differences are rounding of force sums of a few
        # tens of N divided by the mass, i.e. ~1e-14 relative to the largest term; 1e-10 of
        # each component's scale (the largest |value| of the terms that make it) is generous
        # yet fails for any wrong coefficient or sign.
        scale = np.maximum(np.abs(d_ref), _term_scale(system, stage, x, names))
        err = np.max(np.abs(d_fmu - d_ref) / scale)
        worst = max(worst, err)
        assert err < 1e-10, (k, names, d_fmu, d_ref)
    # Outputs at the last state agree with the reference outputs too.
    outs = stage.outputs(t, x_ref)
    for name in ref.OUTPUT_NAMES:
        if name not in inst.vr:
            continue
        got = inst.get(name)[0]
        assert got == pytest.approx(outs[name], rel=1e-10, abs=1e-12 * max(1.0, abs(outs[name]))), name


def _get_derivatives(inst, n):
    from ctypes import c_double

    buf = (c_double * n)()
    status = inst.call("fmi2GetDerivatives", buf, n)
    assert status == 0, inst.errors()
    return list(buf)


def _term_scale(system, stage, x, names):
    """Largest magnitude among the terms that are summed in each derivative."""
    p = stage.params
    m = p["m_t"] + p["m_b"] if system == "alpha" else p["m_t"]
    force = p["sigma_0"] * abs(x["z"]) + p["k_p"] * 5e-3 + p["k_d"] * 0.05 + p["k_i"] * 1e-4 + 10.0
    by = dict(q_t=0.03, q_b=0.03, v_t=force / m, v_b=force / p["m_b"], z=0.03, e_int=5e-3)
    return np.array([by[n] for n in names])


def reference_jacobian(stage, x, nominal):
    """Central finite differences of the reference right-hand side, step 1e-6 x nominal."""
    n = len(x)
    jac = np.zeros((n, n))
    for j in range(n):
        h = 1e-6 * nominal[j]
        xp, xm = np.array(x, float), np.array(x, float)
        xp[j] += h
        xm[j] -= h
        jac[:, j] = (np.array(stage.rhs(0.0, xp)) - np.array(stage.rhs(0.0, xm))) / (2 * h)
    return jac


@pytest.mark.parametrize("system", SYSTEMS)
def test_directional_derivative_matches_finite_differences(system, instance_factory):
    rng = np.random.default_rng(2)
    inst = me_instance(system, instance_factory)
    names, der_vrs = state_order(inst)
    stage = ref.Stage(system)
    order = ref.STATE_NAMES[system]
    perm = [order.index(n) for n in names]
    nom = ref.nominals(system, stage.params)
    state_vrs = [inst.vr[n] for n in names]
    for x in random_states(system, rng, 5, v_min=2e-3):
        xr = np.array([x[n] for n in order])
        inst.fmu.setTime(0.0)
        set_states(inst, [x[n] for n in names])
        jac_fd = reference_jacobian(stage, xr, nom)[np.ix_(perm, perm)]
        n = len(names)
        for j in range(n):
            col = inst.fmu.getDirectionalDerivative(der_vrs, [state_vrs[j]], [1.0])
            # Central differences with step 1e-6 nominal: truncation ~1e-12 relative,
            # rounding ~1e-10 of the column's largest entry; 1e-6 leaves a wide margin and
            # still catches any wrong partial derivative.
            tol = 1e-6 * np.max(np.abs(jac_fd[:, j])) + 1e-12
            assert np.max(np.abs(np.array(col) - jac_fd[:, j])) <= tol, (names[j], col, jac_fd[:, j])


def slipping_lambda_max(system, params):
    """Largest real part of the eigenvalues at the slipping equilibrium v = v_r, z = h(v_r),
    from a finite-difference Jacobian of the reference (k_i > 0: full 4x4 / 6x6, NOTES.md)."""
    stage = ref.Stage(system, params)
    p = stage.params
    v_r = p["v_r"]
    g = (p["f_C"] + (p["f_S"] - p["f_C"]) * math.exp(-((v_r / p["v_s"]) ** 2))) / p["sigma_0"]
    by = dict(q_t=0.0, q_b=0.0, v_t=v_r, v_b=v_r, z=math.copysign(g, v_r), e_int=0.0)
    x = np.array([by[n] for n in ref.STATE_NAMES[system]])
    jac = reference_jacobian(stage, x, ref.nominals(system, p))
    eig = np.linalg.eigvals(jac)
    return float(np.max(eig.real)), float(np.max(np.abs(eig)))


# Verdicts of NOTES.md (v_r = 10 mm/s): True = linearly stable.
STABILITY_CASES = [
    ("alpha", {}, True),
    ("beta", {}, True),
    ("alpha", dict(k_i=4.5e6), False),
    ("beta", dict(k_i=4.5e6), False),
    ("alpha", dict(k_i=1e5, k_d=20.0), False),
    ("alpha", dict(k_d=1e3), True),
    ("beta", dict(k_d=1e3), False),
    ("alpha", ref.LIMIT_CYCLE_GAINS, False),
    ("beta", ref.LIMIT_CYCLE_GAINS, False),
    ("beta", dict(m_t=0.5), True),
    ("beta", dict(m_b=1.0), False),
    ("beta", dict(m_t=2.0), False),
    ("beta", dict(m_b=0.25), False),
]


@pytest.mark.parametrize("system,params,stable", STABILITY_CASES)
def test_lambda_max_matches_independent_eigenvalues(system, params, stable, instance_factory):
    lam_ref, lam_abs = slipping_lambda_max(system, params)
    assert (lam_ref < 0) == stable  # the reference itself reproduces the paper's verdict
    inst = instance_factory(system)
    inst.setup(**params)
    lam = inst.get("lambda_max")[0]
    stable_fmu = inst.fmu.getBoolean([inst.vr["linearly_stable"]])[0]
    # The FD Jacobian is accurate to ~1e-9 relative; eigenvalues move by at most that times
    # the largest |lambda| (a few thousand 1/s): 1e-6 x max|lambda| is a safe bound.
    assert abs(lam - lam_ref) <= 1e-6 * lam_abs + 1e-9, (lam, lam_ref)
    assert bool(stable_fmu) == stable


@pytest.mark.parametrize("system", SYSTEMS)
def test_state_nominals_are_realistic_and_match_the_xml(system, instance_factory):
    from ctypes import c_double

    inst = me_instance(system, instance_factory)
    names, _ = state_order(inst)
    n = len(names)
    buf = (c_double * n)()
    assert inst.call("fmi2GetNominalsOfContinuousStates", buf, n) == 0, inst.errors()
    got = dict(zip(names, buf))
    p = ref.Stage(system).params
    expected = dict(zip(ref.STATE_NAMES[system], ref.nominals(system, p)))
    for name in names:
        xml = inst.vars[name].nominal
        assert xml is not None, f"{name} has no nominal in the XML"
        assert float(xml) == got[name], name
        # FMPy's CVode uses abstol = rtol x nominal: within a factor 10 of the typical size
        # (1 mm, 10 mm/s, f_C / sigma_0 = 2.3 um for z, 1 mm s) is realistic; the bristle z
        # with nominal 1 would make CVode's absolute tolerance useless.
        assert 0.1 * expected[name] <= got[name] <= 10 * expected[name], (name, got[name])


@pytest.mark.parametrize("system", SYSTEMS)
def test_output_derivatives_after_a_step(system, instance_factory):
    # maxOutputDerivativeOrder = 1: d/dt of the state outputs at the communication point equal
    # the reference right-hand side at the FMU's state.
    inst = instance_factory(system)
    inst.setup(**ref.LIMIT_CYCLE_GAINS)
    for k in range(37):
        inst.fmu.doStep(k * 1e-3, 1e-3)
    t = 37e-3
    names = ref.STATE_NAMES[system]
    x = inst.get(*names)
    ders = inst.fmu.getRealOutputDerivatives([inst.vr[n] for n in names], [1] * len(names))
    d_ref = ref.Stage(system, ref.LIMIT_CYCLE_GAINS).rhs(t, x)
    for name, a, b in zip(names, ders, d_ref):
        # Same state, same formulas: rounding only (see test_me_derivatives_equal_reference_rhs).
        assert a == pytest.approx(b, rel=1e-9, abs=1e-9 * (abs(b) + 1e-3)), name


@pytest.mark.parametrize("system", SYSTEMS)
def test_directional_derivative_with_respect_to_inputs(system, instance_factory):
    # External reference mode: the right-hand side is linear in r, r_dot, r_ddot and F_ext,
    # so central differences of the reference are exact up to rounding.
    inst = me_instance(system, instance_factory, reference_source="external")
    names, der_vrs = state_order(inst)
    order = ref.STATE_NAMES[system]
    perm = [order.index(n) for n in names]
    x = np.array([dict(q_t=1e-4, q_b=1.2e-4, v_t=0.01, v_b=0.011, z=1e-6, e_int=1e-6)[n]
                  for n in order])
    set_states(inst, [x[order.index(n)] for n in names])
    u0 = dict(r=2e-4, r_dot=0.01, r_ddot=0.3, F_ext=0.5)
    inst.fmu.setReal([inst.vr[n] for n in u0], list(u0.values()))
    for name, step in [("r", 1e-6), ("r_dot", 1e-4), ("r_ddot", 1e-2), ("F_ext", 1e-2)]:
        def rhs(delta):
            u = dict(u0)
            u[name] += delta
            st = ref.Stage(system, reference=lambda _t: (u["r"], u["r_dot"], u["r_ddot"]),
                           f_ext=lambda _t: u["F_ext"])
            return np.array(st.rhs(0.0, x))[perm]

        fd = (rhs(step) - rhs(-step)) / (2 * step)
        col = np.array(inst.fmu.getDirectionalDerivative(der_vrs, [inst.vr[name]], [1.0]))
        assert np.allclose(col, fd, rtol=1e-7, atol=1e-7 * np.max(np.abs(fd))), (name, col, fd)
        assert np.max(np.abs(fd)) > 0  # every input acts on some derivative


@pytest.mark.parametrize("system", SYSTEMS)
def test_me_gains_tunable_in_event_mode_only(system, instance_factory):
    from ctypes import c_double, c_uint

    inst = me_instance(system, instance_factory)
    vr = (c_uint * 1)(inst.vr["k_d"])
    # Continuous-time mode: a tunable parameter may not change (FMI 2.0, ME state machine).
    assert inst.call("fmi2SetReal", vr, 1, (c_double * 1)(1e3)) == 3
    assert any("k_d" in m for m in inst.errors())
    inst.clear_logs()
    inst.fmu.enterEventMode()
    assert inst.call("fmi2SetReal", vr, 1, (c_double * 1)(1e3)) == 0, inst.errors()
    # lambda_max follows the retune (beta with k_d = 1e3 is unstable, NOTES.md).
    lam_ref, lam_abs = slipping_lambda_max(system, dict(k_d=1e3))
    lam = inst.get("lambda_max")[0]
    assert abs(lam - lam_ref) <= 1e-6 * lam_abs + 1e-9, (lam, lam_ref)
    inst.fmu.newDiscreteStates()
    inst.fmu.enterContinuousTimeMode()
    assert inst.get("k_d") == [1e3]
