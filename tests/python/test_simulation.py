"""fmpy.simulate_fmu in Co-Simulation (the FMU's internal integrator) and in Model Exchange
(FMPy's CVode) reproduces the independent SciPy reference (reference.py) for both systems:
the default run and the limit-cycle run (k_p = 6.5e5, k_i = 1e6, k_d = 20), 0 .. 2 s."""

import numpy as np
import pytest
from fmpy import simulate_fmu

import reference as ref
from conftest import SYSTEMS, fmu_file, start_values, variables
from runs import CASES, DT, T_END, reference_run, scaled_error

# Tolerance handed to the FMU's integrator (rel_tol and setupExperiment) and to CVode, whose
# absolute tolerance is rel_tol x nominal of each state.
RTOL = 1e-9

OUTPUTS = ["e", "e_dot", "F_friction", "F_control"]


def run_fmu(system, fmi_type, params, rtol=RTOL, **kwargs):
    names = ref.STATE_NAMES[system] + OUTPUTS + (["e_b", "F_FI"] if system == "beta" else [])
    sv = dict(params)
    if fmi_type == "CoSimulation" and "rel_tol" in variables(system):
        sv["rel_tol"] = rtol
    return simulate_fmu(
        str(fmu_file(system)), fmi_type=fmi_type, start_time=0.0, stop_time=T_END,
        output_interval=DT, relative_tolerance=rtol, start_values=start_values(system, **sv),
        output=names, **kwargs,
    )


def aligned(res, reference):
    t = res["time"]
    # ME may record extra rows at events; there are none here, so the grids must coincide.
    assert len(t) == len(reference["time"]), (len(t), len(reference["time"]))
    assert np.allclose(t, reference["time"], rtol=0, atol=1e-9)
    return {n: res[n] for n in res.dtype.names}


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_default_run_matches_reference(system, fmi_type):
    reference = reference_run(system, "default")
    res = aligned(run_fmu(system, fmi_type, CASES["default"]), reference)
    err = scaled_error(system, res, reference)
    # Both sides integrate with tolerances <= 1e-9 relative and 1e-9 x nominal absolute
    # (nominals: 1 mm, 10 mm/s, f_C/sigma_0 = 2.3 um, 1 mm s). Two SciPy runs at rtol 1e-9 and
    # 1e-11 differ by up to 7e-6 nominal (beta's bristle z in the start-up stick phase), and
    # the FMUs measured 2e-6 at most (ME, beta), so 5e-5 nominal leaves a margin for another
    # integrator while staying 4000 times below the tracking error (0.2 mm) that any wrong
    # term of the equations would change.
    assert max(err.values()) < 5e-5, err
    # Outputs are functions of the states; compare them on the same scaled footing:
    # e and e_dot against 1 mm and 10 mm/s, forces against f_C = 5.1 N (k_p = 2e4 turns a
    # 1e-8 m state difference into 2e-4 N, i.e. 4e-5 f_C).
    for name, scale, tol in [("e", 1e-3, 5e-5), ("e_dot", 1e-2, 5e-5),
                             ("F_friction", 5.1, 1e-4), ("F_control", 5.1, 1e-4)]:
        d = np.max(np.abs(res[name] - reference[name])) / scale
        assert d < tol, (name, d)
    if system == "beta":
        assert np.max(np.abs(res["e_b"] - reference["e_b"])) / 1e-3 < 5e-5
        assert np.max(np.abs(res["F_FI"] - reference["F_FI"])) / 5.1 < 1e-4
    # The run is the paper's stable default case: the tracking error settles (sanity check on
    # the reference itself, independent of the FMU).
    assert abs(reference["e"][-1]) < 1e-6


def amplitude(x, t, window):
    sel = (t >= window[0]) & (t <= window[1])
    return float(np.ptp(x[sel]))


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_limit_cycle_run_matches_reference(system, fmi_type):
    reference = reference_run(system, "limit_cycle")
    res = aligned(run_fmu(system, fmi_type, CASES["limit_cycle"]), reference)
    t = reference["time"]
    # Stick-slip amplifies small differences at each transition from sticking to slipping
    # (the state error jumps there, mostly in z), so the trajectories are compared on
    # [0, 0.5] s, the first cycles, where two SciPy runs at rtol 1e-9 and 1e-11 agree to 2e-6
    # nominal and the FMUs measured <= 7.2e-6 nominal (beta, ME): bound 2e-4 nominal ...
    err = scaled_error(system, res, reference, window=(0.0, 0.5))
    assert max(err.values()) < 2e-4, err
    # ... and over the last second by the limit cycle's amplitude, which does not depend on the
    # phase: peak-to-peak e_dot within 1 % (it is constant to 0.1 % from cycle to cycle in the
    # reference; the FMUs measured 1e-6 relative) and peak-to-peak e within 2 % (it also holds
    # a slow drift of the mean).
    for name, rel in [("e_dot", 0.01), ("e", 0.02)]:
        a_ref = amplitude(reference[name], t, (1.0, 2.0))
        a_fmu = amplitude(res[name], t, (1.0, 2.0))
        assert a_fmu == pytest.approx(a_ref, rel=rel), (name, a_fmu, a_ref)
    # The reference shows the sustained oscillation the paper reports (not decaying): the
    # e_dot amplitude on [1.5, 2] s is at least 90 % of that on [1, 1.5] s.
    assert amplitude(reference["e_dot"], t, (1.5, 2.0)) > 0.9 * amplitude(reference["e_dot"], t, (1.0, 1.5))


def test_beta_limit_cycle_is_much_smaller_than_alpha():
    # NOTES.md: with k_p = 6.5e5, k_i = 1e6, k_d = 20 beta's limit cycle has a much smaller
    # amplitude than alpha's. Checked on the FMUs (CS), not only on the reference.
    amp = {}
    for system in SYSTEMS:
        res = run_fmu(system, "CoSimulation", CASES["limit_cycle"])
        amp[system] = amplitude(res["e_dot"], res["time"], (1.0, 2.0))
    assert amp["beta"] < 0.3 * amp["alpha"], amp


@pytest.mark.parametrize("system", SYSTEMS)
def test_every_internal_solver_reproduces_the_default_run(system):
    # Each item of the `solver` enumeration (auto, dopri5, the implicit method) must meet the
    # same 5e-5 nominal bound as the default-run test (same justification).
    reference = reference_run(system, "default")
    items = [i.name for i in variables(system)["solver"].declaredType.items]
    assert len(items) >= 3
    for item in items:
        res = aligned(run_fmu(system, "CoSimulation", dict(solver=item)), reference)
        err = scaled_error(system, res, reference)
        assert max(err.values()) < 5e-5, (item, err)


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_out_of_the_box_settings(system, fmi_type):
    # What a user gets with no options at all: DefaultExperiment (0 .. 2 s, step 1 ms,
    # tolerance 1e-6, which FMPy hands to the FMU in CS and to CVode in ME).
    reference = reference_run(system, "default")
    res = simulate_fmu(str(fmu_file(system)), fmi_type=fmi_type, output=ref.STATE_NAMES[system])
    # FMPy records at most 1000 intervals, i.e. every 2 ms here: pick those reference samples.
    idx = np.rint(res["time"] / DT).astype(int)
    assert np.allclose(res["time"], reference["time"][idx], rtol=0, atol=1e-9)
    assert res["time"][-1] == pytest.approx(T_END)
    err = scaled_error(system, {n: res[n] for n in res.dtype.names},
                       {n: v[idx] for n, v in reference.items()})
    # At a relative tolerance of 1e-6 the global error in the stick phase at the start can
    # reach several 1e-4 nominal (CVode measured 6.5e-4 on beta's z, i.e. 1.5 nm); 5e-3
    # nominal (5 um, 50 um/s, 12 nm of bristle) is what such a run is good for.
    assert max(err.values()) < 5e-3, err
