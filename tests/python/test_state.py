"""FMU state: get/set, serialize in one process and restore in another, reset, and several
instances side by side (also from two threads). Every comparison here is bit for bit."""

import json
import subprocess
import sys
import threading

import numpy as np
import pytest

import reference as ref
from conftest import HERE, SYSTEMS

H = 1e-3
LIMIT = dict(ref.LIMIT_CYCLE_GAINS)  # stick-slip: the hardest case for exact reproduction


def names(system):
    return ref.STATE_NAMES[system] + ["e", "F_friction", "F_control"]


def run_steps(inst, system, t0, n, h=H):
    rows = []
    for k in range(n):
        inst.fmu.doStep(t0 + k * h, h)
        rows.append(inst.get(*names(system)))
    return np.array(rows)


def bits(a):
    return np.asarray(a, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("system", SYSTEMS)
def test_save_continue_restore_continue_is_bit_identical(system, instance_factory):
    inst = instance_factory(system)
    inst.setup(**LIMIT)
    run_steps(inst, system, 0.0, 300)
    state = inst.fmu.getFMUState()
    first = run_steps(inst, system, 0.3, 300)
    inst.fmu.setFMUState(state)
    assert inst.get("q_t") != [first[-1][0]]  # restored, not still at the end
    second = run_steps(inst, system, 0.3, 300)
    np.testing.assert_array_equal(bits(first), bits(second))
    # A second restore from the same state object still works (it is not consumed).
    inst.fmu.setFMUState(state)
    third = run_steps(inst, system, 0.3, 300)
    np.testing.assert_array_equal(bits(first), bits(third))
    inst.fmu.freeFMUState(state)


CHILD = r"""
import json, sys
sys.path.insert(0, {here!r})
from conftest import Instance
from test_state import run_steps, bits
system, n, blob, params = sys.argv[1], int(sys.argv[2]), bytes.fromhex(sys.argv[3]), json.loads(sys.argv[4])
inst = Instance(system)
inst.setup(**params)
state = inst.fmu.deSerializeFMUstate(blob)
inst.fmu.setFMUState(state)
rows = run_steps(inst, system, 0.3, n)
print(json.dumps([int(b) for b in bits(rows).ravel()]))
inst.fmu.freeFMUState(state)
inst.free()
"""


@pytest.mark.parametrize("system", SYSTEMS)
def test_serialized_state_continues_identically_in_a_fresh_process(system, instance_factory):
    inst = instance_factory(system)
    inst.setup(**LIMIT)
    run_steps(inst, system, 0.0, 300)
    state = inst.fmu.getFMUState()
    blob = inst.fmu.serializeFMUState(state)
    assert len(blob) > 0
    here_rows = run_steps(inst, system, 0.3, 200)
    # The child process sets the same parameters (they are part of the state as well, but an
    # importer would normally re-create the instance the same way).
    proc = subprocess.run(
        [sys.executable, "-c", CHILD.format(here=str(HERE)), system, "200", blob.hex(), json.dumps(LIMIT)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    child_bits = np.array(json.loads(proc.stdout.strip().splitlines()[-1]), dtype=np.uint64)
    np.testing.assert_array_equal(bits(here_rows).ravel(), child_bits)
    inst.fmu.freeFMUState(state)


@pytest.mark.parametrize("system", SYSTEMS)
def test_deserialized_state_restores_parameters(system, instance_factory):
    # The state holds the tuned gains too: a fresh instance with default parameters restored
    # from the serialized state continues like the original.
    inst = instance_factory(system)
    inst.setup(**LIMIT)
    run_steps(inst, system, 0.0, 100)
    blob = inst.fmu.serializeFMUState(inst.fmu.getFMUState())
    a = run_steps(inst, system, 0.1, 100)
    other = instance_factory(system, name="other")
    other.setup()
    st = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUState(st)
    assert other.get("k_p") == [LIMIT["k_p"]]
    b = run_steps(other, system, 0.1, 100)
    np.testing.assert_array_equal(bits(a), bits(b))
    other.fmu.freeFMUState(st)


@pytest.mark.parametrize("system", SYSTEMS)
def test_reset_equals_fresh_instance(system, instance_factory):
    fresh = instance_factory(system, name="fresh")
    fresh.setup()
    expected = run_steps(fresh, system, 0.0, 300)

    inst = instance_factory(system, name="reused")
    inst.setup(m_t=2.0, k_p=6.5e5, v_r=0.02, use_feedforward=False)
    run_steps(inst, system, 0.0, 150)
    inst.fmu.terminate()
    inst.fmu.reset()
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    # Default parameters are back after the reset ...
    for n in ["m_t", "k_p", "v_r"]:
        assert inst.get(n) == [ref.DEFAULTS[n]], n
    assert inst.fmu.getBoolean([inst.vr["use_feedforward"]]) == [1]
    inst.fmu.exitInitializationMode()
    got = run_steps(inst, system, 0.0, 300)
    # ... and the run is bit-identical to a fresh instance's.
    np.testing.assert_array_equal(bits(expected), bits(got))


def test_alpha_and_beta_side_by_side(instance_factory):
    solo = {}
    for system in SYSTEMS:
        inst = instance_factory(system, name=f"solo-{system}")
        inst.setup(**LIMIT)
        solo[system] = run_steps(inst, system, 0.0, 400)
        inst.free()
    # Two of each, interleaved step by step, one pair with other gains: each must equal its
    # solo run exactly (no shared mutable state between instances or models).
    insts = {}
    for system in SYSTEMS:
        insts[system] = instance_factory(system, name=f"pair-{system}")
        insts[system].setup(**LIMIT)
        insts[system + "-default"] = instance_factory(system, name=f"pair-{system}-default")
        insts[system + "-default"].setup()
    rows = {k: [] for k in insts}
    for k in range(400):
        for key, inst in insts.items():
            inst.fmu.doStep(k * H, H)
            rows[key].append(inst.get(*names(inst.system)))
    for system in SYSTEMS:
        np.testing.assert_array_equal(bits(solo[system]), bits(rows[system]))
    assert not np.array_equal(rows["alpha"], rows["alpha-default"])


def test_instances_in_two_threads(instance_factory):
    # ctypes releases the GIL during each call, so the two instances really run concurrently.
    expected = {}
    for system in SYSTEMS:
        inst = instance_factory(system, name=f"ref-{system}")
        inst.setup(**LIMIT)
        expected[system] = run_steps(inst, system, 0.0, 500)
    insts = {s: instance_factory(s, name=f"thread-{s}") for s in SYSTEMS}
    for inst in insts.values():
        inst.setup(**LIMIT)
    results, failures = {}, []

    def work(system):
        try:
            results[system] = run_steps(insts[system], system, 0.0, 500)
        except Exception as exc:  # pragma: no cover - reported below
            failures.append(repr(exc))

    threads = [threading.Thread(target=work, args=(s,)) for s in SYSTEMS]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not failures, failures
    for system in SYSTEMS:
        np.testing.assert_array_equal(bits(expected[system]), bits(results[system]))
