"""Bad input through the C interface: each case returns fmi2Error, logs an error through the
importer's logger (with loggingOn = false, and with the importer's componentEnvironment) that
names the variable, value or function, and leaves the instance usable or resettable.

Cases that could crash the process (NULL pointers, printf directives in names) run in a child
process, so a crash shows up as a failed test instead of ending the session."""

import math
import re
import subprocess
import sys
import textwrap
from ctypes import byref, c_double, c_int, c_uint

import pytest
from fmpy.fmi1 import FMICallException

import reference as ref
from conftest import HERE, LOGS, SYSTEMS, fmi2Error, fmi2OK

H = 1e-3
UNKNOWN_VR = 987654


def vrs(*v):
    return (c_uint * len(v))(*v)


def reals(*v):
    return (c_double * len(v))(*v)


def numbers_in(msg):
    out = []
    for tok in re.findall(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf|nan", msg, re.I):
        try:
            out.append(float(tok))
        except ValueError:
            pass
    return out


def mentions(msg, needle):
    """`needle` is a string (case-insensitive substring) or a number (any number in the
    message equal to it within 1e-9 relative)."""
    if isinstance(needle, str):
        return needle.lower() in msg.lower()
    return any(math.isclose(x, needle, rel_tol=1e-9, abs_tol=0.0) for x in numbers_in(msg))


def assert_error(inst, status, *alternatives):
    """status is fmi2Error and some logged error message mentions one of `alternatives`
    (each alternative a needle or a tuple of needles that must all appear)."""
    assert status == fmi2Error, f"status {status}, expected fmi2Error ({fmi2Error})"
    errs = inst.errors()
    others = {env: [r.message for r in recs] for env, recs in LOGS.items() if env != inst.env and recs}
    assert errs, f"no error logged for componentEnvironment {inst.env}; other environments got {others}"
    for alt in alternatives:
        needles = alt if isinstance(alt, tuple) else (alt,)
        if any(all(mentions(m, n) for n in needles) for m in errs):
            return
    raise AssertionError(f"no logged error mentions {alternatives}: {errs}")


def status_of(fn, *args):
    """Call an FMPy wrapper that raises on error; return the status."""
    try:
        fn(*args)
        return fmi2OK
    except FMICallException as exc:
        return exc.status


def assert_resettable(inst):
    """Reset, initialize with defaults and take a step that gives finite values."""
    inst.clear_logs()
    assert inst.call("fmi2Reset") == fmi2OK, inst.errors()
    inst.setup()
    inst.fmu.doStep(0.0, H)
    vals = inst.get(*ref.STATE_NAMES[inst.system])
    assert all(math.isfinite(v) for v in vals)
    assert inst.get("q_t")[0] != 0.0 or inst.get("e_int")[0] != 0.0


def initialized(factory, system, **kw):
    inst = factory(system)
    inst.setup(**kw)
    inst.clear_logs()
    return inst


# --- unknown value references --------------------------------------------------------------

@pytest.mark.parametrize("system", SYSTEMS)
def test_unknown_value_reference(system, instance_factory):
    inst = initialized(instance_factory, system)
    out = reals(0.0)
    assert_error(inst, inst.call("fmi2GetReal", vrs(UNKNOWN_VR), 1, out), UNKNOWN_VR)
    inst.clear_logs()
    assert_error(inst, inst.call("fmi2SetReal", vrs(UNKNOWN_VR), 1, reals(1.0)), UNKNOWN_VR)
    inst.clear_logs()
    b = (c_int * 1)()
    assert_error(inst, inst.call("fmi2GetBoolean", vrs(UNKNOWN_VR), 1, b), UNKNOWN_VR)
    # A Real variable read as Boolean is just as unknown to that function.
    inst.clear_logs()
    st = inst.call("fmi2GetBoolean", vrs(inst.vr["k_p"]), 1, b)
    assert_error(inst, st, inst.vr["k_p"], "k_p")
    # Still usable: a good read works and the state was not touched.
    assert inst.get("q_t") == [0.0]
    inst.fmu.doStep(0.0, H)
    assert_resettable(inst)


# --- non-finite values ---------------------------------------------------------------------

@pytest.mark.parametrize("system", SYSTEMS)
@pytest.mark.parametrize("name,value", [("k_p", float("nan")), ("k_d", float("inf")),
                                        ("F_ext", float("inf")), ("r", float("nan")),
                                        ("F_ext", float("-inf"))])
def test_non_finite_value_is_rejected(system, name, value, instance_factory):
    inst = initialized(instance_factory, system, reference_source="external")
    before = inst.get(name)[0]
    st = inst.call("fmi2SetReal", vrs(inst.vr[name]), 1, reals(value))
    assert_error(inst, st, name)
    assert inst.get(name)[0] == before, "a rejected value must not be stored"
    assert_resettable(inst)


@pytest.mark.parametrize("system", SYSTEMS)
def test_non_finite_parameter_before_initialization(system, instance_factory):
    inst = instance_factory(system)
    inst.fmu.setupExperiment(startTime=0.0)
    st = inst.call("fmi2SetReal", vrs(inst.vr["m_t"]), 1, reals(float("nan")))
    assert_error(inst, st, "m_t")
    assert_resettable(inst)


# --- parameters out of range ---------------------------------------------------------------

def set_then_initialize(inst, name, value):
    """Set a parameter before initialization; the check may come at the set or when the
    parameters are used at exitInitializationMode. Returns the first non-OK status."""
    inst.fmu.setupExperiment(startTime=0.0)
    st = inst.call("fmi2SetReal", vrs(inst.vr[name]), 1, reals(value))
    if st != fmi2OK:
        return st, "set"
    st = inst.call("fmi2EnterInitializationMode")
    if st != fmi2OK:
        return st, "enter"
    return inst.call("fmi2ExitInitializationMode"), "exit"


@pytest.mark.parametrize("system", SYSTEMS)
@pytest.mark.parametrize("name,value,needles", [
    ("m_t", -1.0, [("m_t", -1.0), "m_t"]),
    ("m_b", 0.0, ["m_b"]),
    ("sigma_0", -2.0, ["sigma_0"]),
    ("k_p", -5.0, ["k_p"]),
    # f_S < f_C (5.1): static friction below Coulomb friction.
    ("f_S", 4.0, [("f_S", 4.0), "f_S"]),
])
def test_parameter_out_of_range(system, name, value, needles, instance_factory):
    inst = instance_factory(system)
    st, where = set_then_initialize(inst, name, value)
    assert_error(inst, st, *needles)
    assert_resettable(inst)


@pytest.mark.parametrize("system", SYSTEMS)
def test_f_c_above_f_s_is_rejected(system, instance_factory):
    inst = instance_factory(system)
    st, where = set_then_initialize(inst, "f_C", 7.0)
    assert_error(inst, st, "f_C", "f_S")
    assert_resettable(inst)


# --- fixed parameters after initialization -------------------------------------------------

@pytest.mark.parametrize("system", SYSTEMS)
def test_fixed_parameter_after_initialization(system, instance_factory):
    inst = initialized(instance_factory, system)
    st = inst.call("fmi2SetReal", vrs(inst.vr["m_t"]), 1, reals(2.0))
    assert_error(inst, st, "m_t")
    assert inst.get("m_t") == [1.0]
    inst.clear_logs()
    st = inst.call("fmi2SetBoolean", vrs(inst.vr["use_feedforward"]), 1, (c_int * 1)(0))
    assert_error(inst, st, "use_feedforward")
    inst.clear_logs()
    st = inst.call("fmi2SetInteger", vrs(inst.vr["reference_source"]), 1, (c_int * 1)(2))
    assert_error(inst, st, "reference_source")
    assert_resettable(inst)


@pytest.mark.parametrize("system", SYSTEMS)
def test_tunable_gain_after_initialization_is_accepted(system, instance_factory):
    # The positive counterpart: tunable gains may change between steps.
    inst = initialized(instance_factory, system)
    inst.fmu.doStep(0.0, H)
    assert inst.call("fmi2SetReal", vrs(inst.vr["k_p"]), 1, reals(3e4)) == fmi2OK, inst.errors()
    assert inst.get("k_p") == [3e4]
    inst.fmu.doStep(H, H)
    assert not inst.errors()


# --- doStep arguments ----------------------------------------------------------------------

def do_step(inst, t, h):
    return inst.call("fmi2DoStep", c_double(t), c_double(h), c_int(1))


def last_successful_time(inst):
    out = c_double(-1.0)
    st = inst.call("fmi2GetRealStatus", c_int(2), byref(out))  # fmi2LastSuccessfulTime
    assert st == fmi2OK, inst.errors()
    return out.value


@pytest.mark.parametrize("system", SYSTEMS)
@pytest.mark.parametrize("t,h,needles", [
    (0.5, H, [0.5, "communication point", "currentCommunicationPoint"]),  # internal time is 1 ms
    (H, 0.0, ["step size", "communicationStepSize", "<= 0"]),
    (H, -1e-3, [-1e-3, "communicationStepSize"]),
    (H, 2.0, ["stop", 2.001]),  # stopTime is 1 s
], ids=["wrong-point", "h-zero", "h-negative", "past-stop"])
def test_bad_do_step(system, t, h, needles, instance_factory):
    inst = instance_factory(system)
    inst.setup(stop=1.0)
    inst.fmu.doStep(0.0, H)  # a good step first
    inst.clear_logs()
    q = inst.get("q_t")[0]
    assert_error(inst, do_step(inst, t, h), *needles)
    assert last_successful_time(inst) == pytest.approx(H, abs=1e-15)
    assert inst.get("q_t")[0] == q, "a rejected step must not move the state"
    assert_resettable(inst)


@pytest.mark.parametrize("system", SYSTEMS)
def test_accumulated_communication_points_reach_stop_time(system, instance_factory):
    # 1000 steps with t += h accumulate rounding (t ends at 1.0000000000000007); the FMU must
    # accept those communication points and the last step ending a hair past stopTime.
    inst = instance_factory(system)
    inst.setup(stop=1.0)
    t = 0.0
    for _ in range(1000):
        assert do_step(inst, t, 1e-3) == fmi2OK, inst.errors()
        t += 1e-3
    assert t != 1.0
    assert last_successful_time(inst) == pytest.approx(1.0, abs=1e-12)


# --- calls in the wrong state --------------------------------------------------------------

@pytest.mark.parametrize("system", SYSTEMS)
def test_calls_in_the_wrong_state(system, instance_factory):
    inst = instance_factory(system)
    # Instantiated: no getting values, no stepping, no exit without enter.
    assert_error(inst, inst.call("fmi2GetReal", vrs(inst.vr["q_t"]), 1, reals(0.0)), "GetReal")
    inst.clear_logs()
    assert_error(inst, do_step(inst, 0.0, H), "DoStep")
    inst.clear_logs()
    assert_error(inst, inst.call("fmi2ExitInitializationMode"), "ExitInitializationMode")
    assert_resettable(inst)
    # Step mode: no second initialization, no setupExperiment, no ME functions on a CS instance.
    inst.clear_logs()
    assert_error(inst, inst.call("fmi2EnterInitializationMode"), "EnterInitializationMode")
    inst.clear_logs()
    st = inst.call("fmi2SetupExperiment", c_int(0), c_double(0.0), c_double(0.0), c_int(0), c_double(0.0))
    assert_error(inst, st, "SetupExperiment")
    inst.clear_logs()
    n = len(ref.STATE_NAMES[system])
    assert_error(inst, inst.call("fmi2GetDerivatives", reals(*[0.0] * n), n), "GetDerivatives")
    # Terminated: no more steps.
    assert_resettable(inst)
    assert inst.call("fmi2Terminate") == fmi2OK
    inst.clear_logs()
    assert_error(inst, do_step(inst, H, H), "DoStep")
    assert_resettable(inst)


@pytest.mark.parametrize("system", SYSTEMS)
def test_cs_functions_on_a_model_exchange_instance(system, instance_factory):
    inst = instance_factory(system, kind="ME")
    inst.setup()
    inst.clear_logs()
    assert_error(inst, do_step(inst, 0.0, H), "DoStep")


# --- instantiation -------------------------------------------------------------------------

@pytest.mark.parametrize("system", SYSTEMS)
def test_wrong_guid_gives_null(system, instance_factory):
    bad = "{00000000-1111-2222-3333-444444444444}"
    inst = instance_factory(system, guid=bad, instantiate=False)
    with pytest.raises(Exception, match="Failed to instantiate"):
        inst.fmu.instantiate(callbacks=inst.callbacks, loggingOn=False)
    assert inst.fmu.component is None
    inst.freed = True  # nothing to free; the library is unloaded below
    assert inst.errors(), "the wrong GUID must be logged"
    assert any(mentions(m, bad) or mentions(m, "guid") for m in inst.errors()), inst.errors()
    inst.fmu.freeLibrary()


@pytest.mark.parametrize("system", SYSTEMS)
def test_undeclared_fmu_type_gives_null(system, instance_factory):
    inst = instance_factory(system, instantiate=False)
    f = inst.c("fmi2Instantiate")
    comp = f(b"x", 7, inst.md.guid.encode(), b"file:///tmp", byref(inst.callbacks), 0, 0)
    assert comp is None
    assert inst.errors()
    inst.freed = True
    inst.fmu.freeLibrary()


# --- corrupted serialized state ------------------------------------------------------------

@pytest.mark.parametrize("system", SYSTEMS)
def test_corrupted_serialized_state(system, instance_factory):
    inst = initialized(instance_factory, system)
    for k in range(50):
        inst.fmu.doStep(k * H, H)
    good = inst.fmu.serializeFMUState(inst.fmu.getFMUState())
    twin = initialized(instance_factory, system)
    for k in range(50):
        twin.fmu.doStep(k * H, H)
    mid = len(good) // 2
    corrupted = {
        "flipped byte": good[:mid] + bytes([good[mid] ^ 0x5A]) + good[mid + 1:],
        "truncated": good[: len(good) - 8],
        "extended": good + b"\0" * 8,
        "garbage": bytes(range(256)) * (len(good) // 256 + 1),
        "version": bytes([good[0] ^ 0xFF]) + good[1:],
    }
    for what, blob in corrupted.items():
        inst.clear_logs()
        st = status_of(inst.fmu.deSerializeFMUstate, blob)
        assert st == fmi2Error, (what, st)
        assert inst.errors(), what
        assert any(mentions(m, w) for m in inst.errors()
                   for w in ("state", "serial", "checksum", "corrupt", "version", "size")), inst.errors()
    # The other system's state is rejected too.
    other = initialized(instance_factory, "beta" if system == "alpha" else "alpha")
    foreign = other.fmu.serializeFMUState(other.fmu.getFMUState())
    inst.clear_logs()
    assert status_of(inst.fmu.deSerializeFMUstate, foreign) == fmi2Error
    assert inst.errors()
    # The instance was not disturbed: it continues exactly like its twin.
    inst.clear_logs()
    for k in range(50, 100):
        inst.fmu.doStep(k * H, H)
        twin.fmu.doStep(k * H, H)
    assert inst.get(*ref.STATE_NAMES[system]) == twin.get(*ref.STATE_NAMES[system])


# --- cases run in a child process ----------------------------------------------------------

def run_child(body: str):
    code = textwrap.dedent("""
        import sys
        sys.path.insert(0, {here!r})
        from ctypes import *
        from conftest import Instance, fmi2OK, fmi2Error
        from test_bad_input import vrs, reals, assert_error
    """).format(here=str(HERE)) + textwrap.dedent(body)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"child exited with {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    assert "CHILD-OK" in proc.stdout, proc.stdout + proc.stderr


@pytest.mark.parametrize("system", SYSTEMS)
def test_free_instance_null(system):
    run_child(f"""
        inst = Instance({system!r})
        inst.c("fmi2FreeInstance")(None)
        inst.c("fmi2FreeInstance")(None)
        inst.setup()
        inst.fmu.doStep(0.0, 1e-3)
        inst.free()
        print("CHILD-OK")
    """)


@pytest.mark.parametrize("system", SYSTEMS)
def test_null_arrays_with_n_values(system):
    run_child(f"""
        inst = Instance({system!r})
        inst.setup()
        vr = inst.vr["q_t"]
        cases = [
            ("fmi2GetReal", (None, 1, reals(0.0))),
            ("fmi2GetReal", (vrs(vr), 1, None)),
            ("fmi2SetReal", (None, 1, reals(0.0))),
            ("fmi2SetReal", (vrs(inst.vr["F_ext"]), 1, None)),
            ("fmi2GetBoolean", (vrs(inst.vr["linearly_stable"]), 1, None)),
            ("fmi2GetInteger", (None, 1, (c_int * 1)())),
            ("fmi2SetRealInputDerivatives", (vrs(inst.vr["F_ext"]), 1, None, reals(1.0))),
            ("fmi2GetRealOutputDerivatives", (vrs(vr), 1, (c_int * 1)(1), None)),
            ("fmi2GetFMUstate", (None,)),
            ("fmi2SerializedFMUstateSize", (None, None)),
        ]
        for fname, args in cases:
            inst.clear_logs()
            st = inst.call(fname, *args)
            assert_error(inst, st, "null", "NULL")
        # nValues = 0 with NULL arrays is a legal no-op.
        assert inst.call("fmi2GetReal", None, 0, None) == fmi2OK, inst.errors()
        inst.clear_logs()
        inst.fmu.reset()
        inst.setup()
        inst.fmu.doStep(0.0, 1e-3)
        inst.free()
        print("CHILD-OK")
    """)


@pytest.mark.parametrize("system", SYSTEMS)
def test_null_component(system):
    run_child(f"""
        inst = Instance({system!r})
        c = lambda name: inst.c(name)
        assert c("fmi2DoStep")(None, c_double(0.0), c_double(1e-3), 1) >= fmi2Error
        assert c("fmi2GetReal")(None, vrs(0), 1, reals(0.0)) >= fmi2Error
        assert c("fmi2SetReal")(None, vrs(0), 1, reals(0.0)) >= fmi2Error
        assert c("fmi2Reset")(None) >= fmi2Error
        assert c("fmi2Terminate")(None) >= fmi2Error
        assert c("fmi2EnterInitializationMode")(None) >= fmi2Error
        assert c("fmi2GetDerivatives")(None, reals(0.0), 1) >= fmi2Error
        inst.setup()
        inst.fmu.doStep(0.0, 1e-3)
        inst.free()
        print("CHILD-OK")
    """)


@pytest.mark.parametrize("system", SYSTEMS)
def test_printf_directives_in_instance_name_are_harmless(system):
    # The logger is variadic with a printf format: '%' in any text the FMU puts into the
    # message must arrive escaped.
    run_child(f"""
        name = "stage%s%n%d%%x"
        inst = Instance({system!r}, name=name)
        inst.setup()
        st = inst.call("fmi2GetReal", vrs(987654), 1, reals(0.0))
        assert_error(inst, st, 987654)
        recs = [r for r in inst.logs if r.status >= fmi2Error]
        assert recs[-1].instance == name, recs[-1].instance
        for r in recs:
            if "stage" in r.message:
                assert name in r.message, r.message
        print("CHILD-OK")
    """)


# --- more misuse, each with the variable or value it must name -----------------------------

MISUSE_AFTER_INIT = [
    ("set an output (state) in step mode", "fmi2SetReal", lambda i: (vrs(i.vr["q_t"]), 1, reals(1.0)), ["q_t"]),
    ("set a calculated parameter", "fmi2SetReal", lambda i: (vrs(i.vr["lambda_max"]), 1, reals(1.0)), ["lambda_max"]),
    ("Integer access to a Real", "fmi2SetInteger", lambda i: (vrs(i.vr["k_p"]), 1, (c_int * 1)(5)), ["k_p"]),
    ("input derivative of order 2", "fmi2SetRealInputDerivatives",
     lambda i: (vrs(i.vr["F_ext"]), 1, (c_int * 1)(2), reals(1.0)), [("F_ext", 2.0), "order"]),
    ("input derivative of a parameter", "fmi2SetRealInputDerivatives",
     lambda i: (vrs(i.vr["k_p"]), 1, (c_int * 1)(1), reals(1.0)), ["k_p"]),
    ("output derivative of order 2", "fmi2GetRealOutputDerivatives",
     lambda i: (vrs(i.vr["q_t"]), 1, (c_int * 1)(2), reals(0.0)), [("q_t", 2.0), "order"]),
    ("cancelStep without asynchronous steps", "fmi2CancelStep", lambda i: (), ["CancelStep"]),
]


@pytest.mark.parametrize("system", SYSTEMS)
@pytest.mark.parametrize("what,fname,args,needles", MISUSE_AFTER_INIT,
                         ids=[m[0] for m in MISUSE_AFTER_INIT])
def test_more_misuse_after_initialization(system, what, fname, args, needles, instance_factory):
    inst = initialized(instance_factory, system)
    inst.fmu.doStep(0.0, H)
    inst.clear_logs()
    assert_error(inst, inst.call(fname, *args(inst)), *needles)
    assert_resettable(inst)


MISUSE_BEFORE_INIT = [
    ("reference_source", "fmi2SetInteger", (c_int * 1)(9), 9.0),
    ("solver", "fmi2SetInteger", (c_int * 1)(0), 0.0),
    ("rel_tol", "fmi2SetReal", reals(0.0), 0.0),
    ("max_step", "fmi2SetReal", reals(-1.0), -1.0),
]


@pytest.mark.parametrize("system", SYSTEMS)
@pytest.mark.parametrize("name,fname,value,number", MISUSE_BEFORE_INIT,
                         ids=[m[0] for m in MISUSE_BEFORE_INIT])
def test_option_out_of_range(system, name, fname, value, number, instance_factory):
    inst = instance_factory(system)
    inst.fmu.setupExperiment(startTime=0.0)
    assert_error(inst, inst.call(fname, vrs(inst.vr[name]), 1, value), (name, number))
    assert_resettable(inst)
