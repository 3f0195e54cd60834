"""The same FMUs co-simulated by an independent engine, ecospy (libecos, fixed-step master),
give the same trajectories as FMPy driving FMU2Slave with the same communication steps."""

import ecospy  # noqa: F401  (import fails loudly when libtbb12 is missing)
import numpy as np
import pytest

import reference as ref
from conftest import SYSTEMS, fmu_file
from runs import scaled_error



H = 1e-3
N_STEPS = 2000  # 2 s
NAMES = lambda system: ref.STATE_NAMES[system] + ["e", "F_friction", "F_control"]  # noqa: E731


def ecos_run(models, params, record, connections=(), n=N_STEPS, h=H):
    """models: {instance name: fmu path}; params: {'inst::var': value}; record: identifiers.
    Returns an array (n + 1, len(record)) of the recorded values after each step."""
    from ecospy import EcosSimulation, EcosSimulationStructure

    ss = EcosSimulationStructure()
    for name, path in models.items():
        ss.add_model(name, str(path))
    for src, dst in connections:
        ss.make_real_connection(src, dst)
    if params:
        ss.add_parameter_set("initial", params)
    rows = []
    with EcosSimulation(structure=ss, step_size=h) as sim:
        ok = sim.init(parameter_set="initial") if params else sim.init()
        assert ok is not False
        rows.append([sim.get_real(r) for r in record])
        for _ in range(n):
            sim.step()
            rows.append([sim.get_real(r) for r in record])
        sim.terminate()
    ss.free()
    return np.array(rows)


def fmpy_run(inst, system, n=N_STEPS, h=H):
    rows = [inst.get(*NAMES(system))]
    for k in range(n):
        inst.fmu.doStep(k * h, h)
        rows.append(inst.get(*NAMES(system)))
    return np.array(rows)


def as_result(system, rows):
    return {n: rows[:, i] for i, n in enumerate(NAMES(system))}


@pytest.mark.parametrize("case", ["default", "limit_cycle"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_ecospy_equals_fmpy(system, case, instance_factory):
    # rel_tol set explicitly wins over any tolerance a master passes to fmi2SetupExperiment,
    # so both masters run the FMU's integrator with the same settings.
    params = dict(rel_tol=1e-8, **({} if case == "default" else ref.LIMIT_CYCLE_GAINS))
    rows_ecos = ecos_run({"stage": fmu_file(system)},
                         {f"stage::{k}": float(v) for k, v in params.items()},
                         [f"stage::{n}" for n in NAMES(system)])
    inst = instance_factory(system)
    inst.setup(**params)
    rows_fmpy = fmpy_run(inst, system)
    err = scaled_error(system, as_result(system, rows_ecos), as_result(system, rows_fmpy))
    # The same FMU with the same parameters, integrator settings and communication steps: the
    # trajectories should agree to rounding; 1e-9 nominal leaves room for nothing else.
    assert max(err.values()) < 1e-9, err
    assert np.abs(rows_ecos[-1, 0]) > 0.019  # it really moved (r = 20 mm at 2 s)


def test_ecospy_coupled_alpha_and_beta(instance_factory):
    # A two-way coupling through the master: half of alpha's friction force acts on beta's
    # table as F_ext, and half of beta's isolator force acts on alpha (connections with a
    # modifier; not a physical assembly, a test of the exchange). ecos's fixed-step master is
    # a Jacobi scheme (step all, then transfer); the same done by hand with FMPy must agree.
    # (ecos does not set Enumeration variables, so reference_source cannot be switched here.)
    models = {"alpha": fmu_file("alpha"), "beta": fmu_file("beta")}
    params = {"alpha::rel_tol": 1e-8, "beta::rel_tol": 1e-8}
    record = ["alpha::q_t", "alpha::v_t", "alpha::z", "beta::q_t", "beta::v_t", "beta::z"]
    n = 1000

    def run_ecos(conns):
        from ecospy import EcosSimulation, EcosSimulationStructure

        ss = EcosSimulationStructure()
        for name, path in models.items():
            ss.add_model(name, str(path))
        for src, dst, mod in conns:
            ss.make_real_connection(src, dst, mod)
        ss.add_parameter_set("initial", params)
        rows = []
        with EcosSimulation(structure=ss, step_size=H) as sim:
            sim.init(parameter_set="initial")
            rows.append([sim.get_real(r) for r in record])
            for _ in range(n):
                sim.step()
                rows.append([sim.get_real(r) for r in record])
            sim.terminate()
        ss.free()
        return np.array(rows)

    half = lambda v: 0.5 * v  # noqa: E731
    rows_ecos = run_ecos([("alpha::F_friction", "beta::F_ext", half),
                          ("beta::F_FI", "alpha::F_ext", half)])

    a = instance_factory("alpha", name="alpha")
    b = instance_factory("beta", name="beta")
    a.setup(rel_tol=1e-8)
    b.setup(rel_tol=1e-8)

    def transfer():
        fa = a.get("F_friction")[0]
        fb = b.get("F_FI")[0]
        b.fmu.setReal([b.vr["F_ext"]], [0.5 * fa])
        a.fmu.setReal([a.vr["F_ext"]], [0.5 * fb])

    def row():
        return a.get("q_t", "v_t", "z") + b.get("q_t", "v_t", "z")

    transfer()
    rows = [row()]
    for k in range(n):
        a.fmu.doStep(k * H, H)
        b.fmu.doStep(k * H, H)
        transfer()
        rows.append(row())
    rows = np.array(rows)
    zn = 5.1 / 2.2e6
    nom = np.array([1e-3, 1e-2, zn, 1e-3, 1e-2, zn])
    err = np.max(np.abs(rows_ecos - rows) / nom, axis=0)
    # Same FMUs, same coupling scheme: rounding-level agreement expected.
    assert np.max(err) < 1e-9, dict(zip(record, err))
    # The coupling acted: alpha's table ends 16 nm away from an uncoupled run (its controller
    # rejects the disturbance); 5 nm is far above the 1e-14 m rounding level.
    solo = instance_factory("alpha", name="alpha-solo")
    solo.setup(rel_tol=1e-8)
    for k in range(n):
        solo.fmu.doStep(k * H, H)
    assert abs(solo.get("q_t")[0] - rows[-1, 0]) > 5e-9
