"""libcosim, the OSP co-simulation engine (through libcosimpy), runs both FMUs as FMPy does.

libcosim ignores FMI 2.0 Enumeration variables, so it reaches the options through their Integer
forms `reference_source_int` and `solver_int`; FMPy sets the Enumerations. Equal results show
that both forms select the same thing, and that libcosim's master (which sets every connected
input before every step) sees no difference.
"""

import shutil

import numpy as np
import pytest

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

import reference as ref
from conftest import HERE, SYSTEMS, enum_value, fmu_file

H = 1e-3
STEP_NS = 1_000_000  # H in libcosim's time unit, the nanosecond
log_output_level(CosimLogLevel.ERROR)


def names(system):
    return ref.STATE_NAMES[system] + ["e", "F_friction", "F_control"]


def slave_vrs(execution, slave):
    return {v.name.decode(): v.reference for v in execution.slave_variables(slave)}


def cosim_steps(execution, observer, slaves, n):
    """Rows of the observed Real values after each of n steps; slaves: [(index, [vr])]."""
    rows = []
    for _ in range(n):
        assert execution.step(1)
        row = []
        for index, vrs in slaves:
            row += observer.last_real_values(index, vrs)
        rows.append(row)
    return np.array(rows)


def range_error(a, b):
    """Per column: max |a - b| over time / range of b (the signal range)."""
    span = np.ptp(b, axis=0)
    return np.max(np.abs(a - b), axis=0) / np.where(span > 0, span, 1.0)


def fmpy_steps(instances, n, transfer=lambda: None):
    """Jacobi steps of the instances: all step, the outputs are recorded, then they go to the
    inputs (libcosim's fixed-step algorithm records what each slave returned from its step)."""
    rows = []
    for k in range(n):
        for inst, _ in instances:
            inst.fmu.doStep(k * H, H)
        rows.append(sum((inst.get(*sig) for inst, sig in instances), []))
        transfer()
    return np.array(rows)


@pytest.mark.parametrize("solver", ["auto", "dopri5", "rodas5p"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_libcosim_alone_equals_fmpy(system, solver, instance_factory):
    n = 2000
    ex = CosimExecution.from_step_size(STEP_NS)
    s = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_file(system)), instance_name=system))
    vr = slave_vrs(ex, s)
    # libcosim lists no Enumeration: without the Integer forms the option would be out of reach.
    assert "solver" not in vr and "reference_source" not in vr, sorted(vr)
    assert ex.integer_initial_value(s, vr["solver_int"], enum_value(system, "solver", solver))
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    rows_cosim = cosim_steps(ex, observer, [(s, [vr[k] for k in names(system)])], n)
    assert ex.status().current_time == n * STEP_NS

    inst = instance_factory(system)
    inst.setup(solver=solver)
    rows_fmpy = fmpy_steps([(inst, names(system))], n)
    err = range_error(rows_cosim, rows_fmpy)
    # The same FMU, settings and communication points in both masters: 1e-12 of each signal's
    # range leaves room for rounding only.
    assert np.max(err) < 1e-12, dict(zip(names(system), err))
    assert abs(rows_fmpy[-1, 0]) > 0.019  # it moved (r = 20 mm at 2 s)


def test_libcosim_ssp_alpha_drives_beta(tmp_path, instance_factory):
    """The system of tests/python/data/ssp_alpha_drives_beta/SystemStructure.ssd: alpha's table
    is beta's external reference. libcosim loads it from SSP and sets the Integer forms; an FMPy
    loop over the same FMUs sets the Enumerations and transfers the same signals."""
    n = 1000
    shutil.copy(HERE / "data" / "ssp_alpha_drives_beta" / "SystemStructure.ssd", tmp_path)
    for system in SYSTEMS:
        shutil.copy(fmu_file(system), tmp_path)
    ex = CosimExecution.from_ssp_file(str(tmp_path), STEP_NS)
    a = ex.slave_index_from_instance_name("alpha")
    b = ex.slave_index_from_instance_name("beta")
    assert a is not None and b is not None
    va, vb = slave_vrs(ex, a), slave_vrs(ex, b)
    sig_a = ["q_t", "v_t", "e"]
    sig_b = ["q_t", "v_t", "r_ref", "e", "F_FI"]
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    rows_cosim = cosim_steps(ex, observer,
                             [(a, [va[k] for k in sig_a]), (b, [vb[k] for k in sig_b])], n)

    ia = instance_factory("alpha", name="alpha")
    ib = instance_factory("beta", name="beta")
    ia.setup(v_r=0.02, rel_tol=1e-8, solver="rodas5p")
    ib.setup(rel_tol=1e-8, reference_source="external")

    def transfer():
        q, v = ia.get("q_t", "v_t")
        ib.set(r=q, r_dot=v)

    rows_fmpy = fmpy_steps([(ia, sig_a), (ib, sig_b)], n, transfer)
    err = range_error(rows_cosim, rows_fmpy)
    # Same FMUs, same Jacobi exchange at the same points: rounding only.
    assert np.max(err) < 1e-12, dict(zip(sig_a + sig_b, err))
    # Beta followed alpha (20 mm/s, so 20 mm at 1 s), not its own ramp (10 mm/s): its r_ref is
    # alpha's q_t of one step before, and the settings reached both FMUs.
    assert abs(rows_fmpy[-1, 0] - 0.02) < 1e-4
    assert np.array_equal(rows_cosim[1:, 5], rows_cosim[:-1, 0])
    assert abs(rows_cosim[-1, 3] - 0.02) < 1e-4
