"""Inputs driven step by step from Python through FMPy's FMU2Slave: an external S-curve
reference, plant-only mode with a PID in the test loop, gains retuned between steps, and
first-order input interpolation (fmi2SetRealInputDerivatives)."""

import numpy as np
import pytest

import reference as ref
from conftest import SYSTEMS
from runs import scaled_error

D, T_MOVE, T0_MOVE = 5e-3, 0.3, 0.05  # a 5 mm move in 0.3 s starting at 50 ms
S_CURVE = ref.s_curve(D, T_MOVE, T0_MOVE)
JERK = ref.s_curve_jerk(D, T_MOVE, T0_MOVE)
# The FMU's internal tolerance in the comparisons, as in test_simulation.
RTOL = 1e-9


def states(inst, system):
    return inst.get(*ref.STATE_NAMES[system])


def as_result(system, t, xs):
    xs = np.asarray(xs)
    out = {"time": np.asarray(t)}
    for i, n in enumerate(ref.STATE_NAMES[system]):
        out[n] = xs[:, i]
    return out


def cs_loop(inst, system, h, n, before_step):
    """doStep n times of size h; before_step(k, t_k) sets inputs. States at every grid point."""
    xs = [states(inst, system)]
    for k in range(n):
        t = k * h
        before_step(k, t)
        inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        xs.append(states(inst, system))
    return np.arange(n + 1) * h, np.array(xs)


def set_reference_inputs(inst, t, interpolate=False):
    r, rd, rdd = S_CURVE(t)
    inst.fmu.setReal([inst.vr["r"], inst.vr["r_dot"], inst.vr["r_ddot"]], [r, rd, rdd])
    if interpolate:
        inst.fmu.setRealInputDerivatives(
            [inst.vr["r"], inst.vr["r_dot"], inst.vr["r_ddot"]], [1, 1, 1], [rd, rdd, JERK(t)])


def held_reference_run(system, grid, params=None):
    """Reference with the S-curve sampled at the grid points and held over each interval."""
    stage = ref.Stage(system, params or {})

    def before(k, t, x, st):
        val = S_CURVE(t)
        st.reference = lambda _t, v=val: v

    return ref.integrate_pieces(stage, grid, before)


@pytest.mark.parametrize("system", SYSTEMS)
def test_external_s_curve_matches_reference(system, instance_factory):
    h, n = 1e-3, 600
    inst = instance_factory(system)
    inst.setup(reference_source="external", rel_tol=RTOL)
    t, xs = cs_loop(inst, system, h, n, lambda k, t: set_reference_inputs(inst, t))
    xs_ref = held_reference_run(system, t)
    err = scaled_error(system, as_result(system, t, xs), as_result(system, t, xs_ref))
    # Same inputs on both sides (held over each step), the FMU at rel_tol 1e-9: within 5e-5
    # nominal of a rtol 1e-11 solution, the bound of the default run (test_simulation
    # explains it).
    assert max(err.values()) < 5e-5, err
    # The move itself happened: the table ends within 1 % of the 5 mm target, and r_ref shows
    # the external reference, not the internal ramp.
    assert xs[-1][0] == pytest.approx(D, rel=0.01)
    assert inst.get("r_ref")[0] == pytest.approx(S_CURVE(t[-1])[0], rel=1e-12)


@pytest.mark.parametrize("system", SYSTEMS)
def test_input_interpolation_reduces_error(system, instance_factory):
    # A coarse communication step makes the zero-order hold error obvious.
    h, n = 5e-3, 100
    grid = np.arange(n + 1) * h
    exact = ref.Stage(system, reference=S_CURVE)
    sol = exact.integrate(0.0, grid[-1], exact.x0(), t_eval=grid)
    exact_res = as_result(system, grid, sol.y.T)
    errs, runs = {}, {}
    for interpolate in (False, True):
        inst = instance_factory(system, name=f"{system}-interp-{interpolate}")
        inst.setup(reference_source="external", rel_tol=RTOL)
        _, xs = cs_loop(inst, system, h, n, lambda k, t: set_reference_inputs(inst, t, interpolate))
        runs[interpolate] = as_result(system, grid, xs)
        e = scaled_error(system, runs[interpolate], exact_res, names=["q_t", "v_t", "e_int"])
        errs[interpolate] = max(e.values())
    # Holding r over 5 ms lags it by up to h r_dot / 2 = 0.08 mm; linear interpolation leaves
    # an O(h^2 r_ddot) error. In the reference the error drops 20-fold (0.42 -> 0.021 nominal
    # for v_t); the FMU must show at least a 5-fold drop.
    assert errs[True] < 0.2 * errs[False], errs

    # And the interpolated run is exactly what FMI specifies, u(t) = u_k + u'_k (t - t_k):
    # compare with the reference driven by the same piecewise-linear inputs.
    def before(k, t, x, st):
        r, rd, rdd = S_CURVE(t)
        j = JERK(t)
        st.reference = lambda tt, t=t, r=r, rd=rd, rdd=rdd, j=j: (
            r + rd * (tt - t), rd + rdd * (tt - t), rdd + j * (tt - t))

    xs_lin = ref.integrate_pieces(ref.Stage(system), grid, before)
    err = scaled_error(system, runs[True], as_result(system, grid, xs_lin))
    assert max(err.values()) < 5e-5, err


def pid_force(gains, t, q_t, v_t, integral, v_r):
    """The sampled-data PID of the test loop: u = -k_i I - k_p e - k_d e' at the sample."""
    e = q_t - v_r * t
    e_dot = v_t - v_r
    return -gains["k_i"] * integral - gains["k_p"] * e - gains["k_d"] * e_dot, e


@pytest.mark.parametrize("system", SYSTEMS)
def test_plant_only_with_external_pid(system, instance_factory):
    h, n = 1e-3, 1000
    gains = dict(k_p=2e4, k_i=1e6, k_d=200.0)
    v_r = ref.DEFAULTS["v_r"]
    iv = 2 if system == "beta" else 1  # index of v_t in the state vector
    inst = instance_factory(system)
    inst.setup(use_internal_controller=False, rel_tol=RTOL)
    ctl = {"I": 0.0}

    def before_fmu(k, t):
        q_t, v_t = inst.get("q_t", "v_t")
        u, e = pid_force(gains, t, q_t, v_t, ctl["I"], v_r)
        ctl["I"] += h * e
        inst.fmu.setReal([inst.vr["F_ext"]], [u])

    t, xs = cs_loop(inst, system, h, n, before_fmu)
    # F_control reports the internal controller, which is off.
    assert inst.get("F_control")[0] == 0.0

    ref_ctl = {"I": 0.0}

    def before_ref(k, t, x, st):
        u, e = pid_force(gains, t, x[0], x[iv], ref_ctl["I"], v_r)
        ref_ctl["I"] += h * e
        st.f_ext = lambda _t, u=u: u

    stage = ref.Stage(system, use_internal_controller=False)
    xs_ref = ref.integrate_pieces(stage, t, before_ref)
    err = scaled_error(system, as_result(system, t, xs), as_result(system, t, xs_ref))
    # Same sampled controller on both sides; the only difference is the integrators.
    assert max(err.values()) < 5e-5, err
    # And the external loop tracks the ramp: error below 1 um over the last 0.3 s (the
    # reference reaches 2e-8 m).
    e = xs[:, 0] - v_r * t
    assert np.max(np.abs(e[t >= 0.7])) < 1e-6


@pytest.mark.parametrize("system", SYSTEMS)
def test_gains_retuned_between_steps(system, instance_factory):
    from test_interface import slipping_lambda_max

    h = 1e-3
    new = dict(k_p=4e4, k_i=2e6, k_d=300.0)
    inst = instance_factory(system)
    inst.setup(rel_tol=RTOL)
    lam0 = inst.get("lambda_max")[0]

    def before(k, t):
        if k == 1000:
            inst.set(**new)

    t, xs = cs_loop(inst, system, h, 2000, before)
    stage = ref.Stage(system)
    x0 = stage.x0()
    s1 = stage.integrate(0.0, 1.0, x0, t_eval=t[t <= 1.0 + 1e-12])
    stage2 = ref.Stage(system, new)
    s2 = stage2.integrate(1.0, 2.0, s1.y[:, -1], t_eval=t[t >= 1.0 - 1e-12])
    xs_ref = np.vstack([s1.y.T, s2.y.T[1:]])
    err = scaled_error(system, as_result(system, t, xs), as_result(system, t, xs_ref))
    # The new gains act from t = 1 s on with the state kept (e_int, so the integral force steps
    # with k_i, as in the reference continued from the same state): same bound as
    # the default run. With the old gains kept, the error would be of the order of the
    # tracking error itself (> 1e-2 nominal).
    assert max(err.values()) < 5e-5, err
    # lambda_max follows the retuned gains.
    lam_ref, lam_abs = slipping_lambda_max(system, new)
    lam = inst.get("lambda_max")[0]
    assert abs(lam - lam_ref) <= 1e-6 * lam_abs + 1e-9, (lam, lam_ref)
    assert lam != lam0


def test_retuning_k_d_destabilises_beta(instance_factory):
    # NOTES.md: beta with k_d = 1e3 is linearly unstable; the flag follows a retune mid-run.
    inst = instance_factory("beta")
    inst.setup()
    assert inst.fmu.getBoolean([inst.vr["linearly_stable"]])[0]
    inst.fmu.doStep(0.0, 1e-3)
    inst.set(k_d=1e3)
    inst.fmu.doStep(1e-3, 1e-3)
    assert not inst.fmu.getBoolean([inst.vr["linearly_stable"]])[0]
    assert inst.get("lambda_max")[0] > 0


@pytest.mark.parametrize("system", SYSTEMS)
def test_variable_communication_step_sizes(system, instance_factory):
    # canHandleVariableCommunicationStepSize: steps between 0.1 ms and 7 ms in random order
    # land exactly on the requested points and match the reference sampled there.
    rng = np.random.default_rng(3)
    hs = rng.uniform(1e-4, 7e-3, size=300)
    grid = np.concatenate([[0.0], np.cumsum(hs)])
    inst = instance_factory(system)
    inst.setup(rel_tol=RTOL, **ref.LIMIT_CYCLE_GAINS)
    xs = [states(inst, system)]
    for t, h in zip(grid[:-1], hs):
        inst.fmu.doStep(t, h)
        xs.append(states(inst, system))
    stage = ref.Stage(system, ref.LIMIT_CYCLE_GAINS)
    sol = stage.integrate(0.0, grid[-1], stage.x0(), t_eval=grid)
    err = scaled_error(system, as_result(system, grid, xs), as_result(system, grid, sol.y.T),
                       window=(0.0, 0.5))
    # Limit-cycle gains (the hard case) on the well-determined window [0, 0.5] s: the bound
    # of test_simulation's limit-cycle test, 2e-4 nominal.
    assert max(err.values()) < 2e-4, err
    assert inst.fmu.getRealStatus(2) == pytest.approx(grid[-1], rel=1e-15)
