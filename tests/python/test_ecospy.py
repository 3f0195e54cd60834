"""The same FMUs co-simulated by an independent engine, ecospy (libecos, fixed-step master),
give the same trajectories as FMPy driving FMU2Slave with the same communication steps."""

import ecospy  # noqa: F401  (import fails loudly when libtbb12 is missing)
import numpy as np
import pytest

import reference as ref
from conftest import SYSTEMS, fmu_file, enum_value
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


def test_ecospy_connected_alpha_drives_beta(instance_factory):
    # Co-simulation proper: alpha follows its internal ramp, beta follows alpha's table
    # (external reference r = alpha.q_t, r_dot = alpha.v_t, r_ddot = 0, no feedforward).
    # The same coupling done by hand with FMPy, transferring the outputs after every step
    # (ecos's fixed-step master is a Jacobi scheme: step all, then transfer), must agree.
    models = {"alpha": fmu_file("alpha"), "beta": fmu_file("beta")}
    conns = [("alpha::q_t", "beta::r"), ("alpha::v_t", "beta::r_dot")]
    params = {"beta::reference_source": enum_value("beta", "reference_source", "external"),
              "beta::use_feedforward": False, "alpha::rel_tol": 1e-8, "beta::rel_tol": 1e-8}
    record = ["alpha::q_t", "alpha::v_t", "beta::q_t", "beta::v_t", "beta::z", "beta::e_int"]
    rows_ecos = ecos_run(models, params, record, conns, n=1000)

    a = instance_factory("alpha", name="alpha")
    b = instance_factory("beta", name="beta")
    a.setup(rel_tol=1e-8)
    b.setup(reference_source="external", use_feedforward=False, rel_tol=1e-8)

    def transfer():
        q, v = a.get("q_t", "v_t")
        b.fmu.setReal([b.vr["r"], b.vr["r_dot"]], [q, v])

    transfer()
    rows = [a.get("q_t", "v_t") + b.get("q_t", "v_t", "z", "e_int")]
    for k in range(1000):
        a.fmu.doStep(k * H, H)
        b.fmu.doStep(k * H, H)
        transfer()
        rows.append(a.get("q_t", "v_t") + b.get("q_t", "v_t", "z", "e_int"))
    rows = np.array(rows)
    nom = np.array([1e-3, 1e-2, 1e-3, 1e-2, 5.1 / 2.2e6, 1e-3])
    err = np.max(np.abs(rows_ecos - rows) / nom, axis=0)
    # Same FMUs, same coupling scheme: rounding-level agreement expected.
    assert np.max(err) < 1e-9, dict(zip(record, err))
    # Beta followed alpha: its table ends within 0.1 mm of alpha's.
    assert abs(rows[-1, 2] - rows[-1, 0]) < 1e-4
