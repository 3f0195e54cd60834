"""What importers that take more for granted than FMPy rely on.

- FMI++ (and mosaik-fmi) build the state vector's value references from ModelStructure/
  Derivatives and the `derivative` attributes, in that order, and use them for
  fmi2GetDirectionalDerivative in their Rosenbrock integrator: the map must be the order of
  fmi2GetContinuousStates.
- libcosim, OMSimulator and Simulink set every connected input (and may set the tunable
  parameters) before every step, mostly to the value it already has: that must change nothing.
"""

from ctypes import c_double

import numpy as np
import pytest
from fmpy import read_model_description

import reference as ref
from conftest import SYSTEMS, fmu_file

INPUTS = ["r", "r_dot", "r_ddot", "F_ext"]
TUNABLE = ["k_p", "k_i", "k_d"]


def get_x(fmu, n):
    a = (c_double * n)()
    assert fmu.getContinuousStates(a, n) == 0
    return np.array(a[:])


def get_dx(fmu, n):
    a = (c_double * n)()
    assert fmu.getDerivatives(a, n) == 0
    return np.array(a[:])


def set_x(fmu, x):
    assert fmu.setContinuousStates((c_double * len(x))(*x), len(x)) == 0


def fmipp_map(system):
    """(state vrs, derivative vrs) as FMI++ builds them: the k-th Unknown of Derivatives is
    the derivative of the k-th state, the variable its `derivative` attribute points to."""
    md = read_model_description(str(fmu_file(system)))
    ders = [u.variable for u in md.derivatives]
    return [d.derivative.valueReference for d in ders], [d.valueReference for d in ders]


@pytest.mark.parametrize("system", SYSTEMS)
def test_fmipp_state_map_matches_the_state_vector(system, instance_factory):
    states, ders = fmipp_map(system)
    n = len(ref.STATE_NAMES[system])
    assert len(states) == n
    inst = instance_factory(system, kind="ME")
    inv = {vr: name for name, vr in inst.vr.items()}
    # The map names the states in the order of the paper's state vector.
    assert [inv[vr] for vr in states] == ref.STATE_NAMES[system]

    # Distinct start values through the map's value references come back from
    # fmi2GetContinuousStates in map order, and fmi2GetDerivatives equals the map's derivatives.
    nominal = np.array(ref.nominals(system, ref.Stage(system).params))
    x0 = nominal * (0.1 + 0.07 * np.arange(n))
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.setReal(states, list(x0))
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    inst.fmu.newDiscreteStates()
    inst.fmu.enterContinuousTimeMode()
    assert np.array_equal(get_x(inst.fmu, n), x0)
    dx = get_dx(inst.fmu, n)
    assert np.array_equal(dx, inst.fmu.getReal(ders))

    # The Jacobian FMI++'s Rosenbrock integrator builds from the map, column by column, equals
    # central differences of fmi2GetDerivatives over fmi2SetContinuousStates.
    def jac_map():
        return np.array([inst.fmu.getDirectionalDerivative(ders, [states[j]], [1.0])
                         for j in range(n)]).T

    def jac_fd(x):
        cols = []
        for j in range(n):
            d = 1e-7 * nominal[j]
            xp, xm = x.copy(), x.copy()
            xp[j] += d
            xm[j] -= d
            set_x(inst.fmu, xp)
            fp = get_dx(inst.fmu, n)
            set_x(inst.fmu, xm)
            fm = get_dx(inst.fmu, n)
            cols.append((fp - fm) / (2 * d))
        set_x(inst.fmu, x)
        return np.array(cols).T

    jm, jf = jac_map(), jac_fd(x0)
    scale = np.abs(jf).max(axis=1, keepdims=True) + 1e-300
    # Central differences at 1e-7 nominal: truncation and rounding near 1e-6 of a row's scale.
    assert np.max(np.abs(jm - jf) / scale) < 1e-5, (jm, jf)

    # A linearly implicit Euler run (the first-order Rosenbrock method) with that Jacobian,
    # states read back through the map after every step, from rest for 0.2 s.
    h, steps = 1e-4, 2000
    x = np.zeros(n)
    set_x(inst.fmu, x)
    for k in range(steps):
        inst.fmu.setTime(k * h)
        f = get_dx(inst.fmu, n)
        j = jac_map()
        x = x + np.linalg.solve(np.eye(n) - h * j, h * f)
        inst.fmu.setTime((k + 1) * h)
        set_x(inst.fmu, x)
        assert np.array_equal(inst.fmu.getReal(states), x)
    # Against an accurate CS run of the same FMU: a first-order method at h = 0.1 ms tracks
    # the table to a small fraction of its travel (2 mm at 0.2 s).
    cs = instance_factory(system, name="cs")
    cs.setup(rel_tol=1e-10)
    for k in range(20):
        cs.fmu.doStep(k * 0.01, 0.01)
    q_cs = cs.get("q_t")[0]
    assert abs(q_cs - 2e-3) < 1e-4
    assert abs(x[0] - q_cs) < 2e-3 * 1e-2, (x[0], q_cs)


def _cs_run(inst, touch, plant_only, n=1000, h=1e-3):
    names = ref.STATE_NAMES[inst.system] + ["e", "e_dot", "F_friction", "F_control"]
    vr = [inst.vr[k] for k in names]
    set_vr = [inst.vr[k] for k in INPUTS + TUNABLE]
    inst.setup(use_internal_controller=not plant_only)
    rows = []
    for k in range(n):
        if plant_only and k % 50 == 0:
            inst.set(F_ext=6.0 + 0.01 * k)
        if touch:
            inst.fmu.setReal(set_vr, inst.fmu.getReal(set_vr))
        inst.fmu.doStep(k * h, h)
        rows.append(inst.fmu.getReal(vr))
    return np.array(rows)


@pytest.mark.parametrize("plant_only", [False, True])
@pytest.mark.parametrize("system", SYSTEMS)
def test_unchanged_sets_every_step_are_bit_identical_cs(system, plant_only, instance_factory):
    plain = _cs_run(instance_factory(system, name="plain"), False, plant_only)
    touched = _cs_run(instance_factory(system, name="touched"), True, plant_only)
    # Bit for bit: a set to the value a variable has must not restart the integrator.
    assert np.array_equal(plain.view(np.uint64), touched.view(np.uint64))
    assert np.ptp(plain[:, 0]) > 1e-3  # it moved


def _me_run(inst, touch, n=3000, h=2e-5):
    """Explicit Euler in Model Exchange with an event iteration every 100 steps; with `touch`,
    the tunable parameters are set to their values in Event Mode and the inputs before every
    right-hand side."""
    names = ref.STATE_NAMES[inst.system] + ["e", "F_friction", "F_control"]
    vr = [inst.vr[k] for k in names]
    in_vr = [inst.vr[k] for k in INPUTS]
    tun_vr = [inst.vr[k] for k in TUNABLE]
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    rows = []
    x = None
    for k in range(n):
        if k % 100 == 0:
            if k > 0:
                inst.fmu.enterEventMode()
            if touch:
                inst.fmu.setReal(tun_vr, inst.fmu.getReal(tun_vr))
            inst.fmu.newDiscreteStates()
            inst.fmu.enterContinuousTimeMode()
            x = get_x(inst.fmu, len(ref.STATE_NAMES[inst.system]))
        inst.fmu.setTime(k * h)
        if touch:
            inst.fmu.setReal(in_vr, inst.fmu.getReal(in_vr))
        dx = get_dx(inst.fmu, len(x))
        rows.append(list(dx) + inst.fmu.getReal(vr))
        x = x + h * dx
        set_x(inst.fmu, x)
    return np.array(rows)


@pytest.mark.parametrize("system", SYSTEMS)
def test_unchanged_sets_every_step_are_bit_identical_me(system, instance_factory):
    plain = _me_run(instance_factory(system, kind="ME", name="plain"), False)
    touched = _me_run(instance_factory(system, kind="ME", name="touched"), True)
    assert np.array_equal(plain.view(np.uint64), touched.view(np.uint64))
    assert np.ptp(plain[:, -3]) > 0  # the error moved
