"""The FMI 3.0 FMUs (target/fmu/fmi3/*.fmu, built by `cargo run --release -p fmu-build`) with
FMPy: validation, Co-Simulation and Model Exchange against the SciPy reference for the default
and limit-cycle runs (the bounds of test_simulation.py, for the same reasons), Co-Simulation
bit-identical with the FMI 2.0 FMU at the same settings, bad input, and FMU states serialized in
one process and continued in another."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from ctypes import c_double
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

import reference as ref
from conftest import MODEL_IDS, SYSTEMS, fmi_function_names, fmu3_file, fmu_dir, fmu_file
from runs import CASES, DT, T_END, reference_run, scaled_error
from test_simulation import OUTPUTS, RTOL, aligned, amplitude

HERE = Path(__file__).resolve().parent

fmi3Error = 3


_EXTRACTED: dict[str, tuple] = {}


def extracted3(system: str):
    if system not in _EXTRACTED:
        path = fmu3_file(system)
        _EXTRACTED[system] = (read_model_description(str(path)), extract(str(path)))
    return _EXTRACTED[system]


def names(system):
    return ref.STATE_NAMES[system] + OUTPUTS + (["e_b", "F_FI"] if system == "beta" else [])


def run(path, system, fmi_type, params, rtol=RTOL):
    sv = dict(params)
    if fmi_type == "CoSimulation":
        sv["rel_tol"] = rtol
    return simulate_fmu(
        str(path), fmi_type=fmi_type, start_time=0.0, stop_time=T_END, output_interval=DT,
        relative_tolerance=rtol, start_values=sv, output=names(system),
    )


@pytest.mark.parametrize("system", SYSTEMS)
def test_fmpy_validates_both_fmi3_fmus(system):
    path = str(fmu3_file(system))
    assert validate_fmu(path) == []
    # read_model_description validates against FMPy's copy of the FMI 3.0 schema.
    md = read_model_description(path, validate=True)
    assert md.fmiVersion == "3.0"
    assert md.modelExchange is not None and md.coSimulation is not None
    v = {x.name: x for x in md.modelVariables}
    assert v["time"].causality == "independent"
    assert v["solver"].type == "Enumeration" and v["solver_int"].type == "Int32"
    assert v["m_t"].type == "Float64" and v["use_feedforward"].type == "Boolean"
    # The same variables, value references and units as the FMI 2.0 FMU.
    md2 = read_model_description(str(fmu_file(system)))
    for x in md2.modelVariables:
        y = v[x.name]
        assert (y.valueReference, y.causality, y.variability, y.unit) == (
            x.valueReference, x.causality, x.variability, x.unit), x.name
    assert len(md.derivatives) == len(md2.derivatives)
    assert [d.variable.name for d in md.derivatives] == [d.variable.name for d in md2.derivatives]


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_fmi3_default_run_matches_reference(system, fmi_type):
    reference = reference_run(system, "default")
    res = aligned(run(fmu3_file(system), system, fmi_type, CASES["default"]), reference)
    err = scaled_error(system, res, reference)
    assert max(err.values()) < 5e-5, err
    for name, scale, tol in [("e", 1e-3, 5e-5), ("e_dot", 1e-2, 5e-5),
                             ("F_friction", 5.1, 1e-4), ("F_control", 5.1, 1e-4)]:
        d = np.max(np.abs(res[name] - reference[name])) / scale
        assert d < tol, (name, d)


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_fmi3_limit_cycle_run_matches_reference(system, fmi_type):
    reference = reference_run(system, "limit_cycle")
    res = aligned(run(fmu3_file(system), system, fmi_type, CASES["limit_cycle"]), reference)
    t = reference["time"]
    err = scaled_error(system, res, reference, window=(0.0, 0.5))
    assert max(err.values()) < 2e-4, err
    for name, rel in [("e_dot", 0.01), ("e", 0.02)]:
        a_ref = amplitude(reference[name], t, (1.0, 2.0))
        a_fmu = amplitude(res[name], t, (1.0, 2.0))
        assert a_fmu == pytest.approx(a_ref, rel=rel), (name, a_fmu, a_ref)


@pytest.mark.parametrize("case", ["default", "limit_cycle"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_fmi3_co_simulation_is_bit_identical_to_fmi2(system, case):
    a = run(fmu3_file(system), system, "CoSimulation", CASES[case])
    b = run(fmu_file(system), system, "CoSimulation", CASES[case])
    for n in ["time"] + names(system):
        assert np.array_equal(a[n], b[n]), n
    assert np.max(np.abs(a["q_t"])) > 1e-3


# ---------------------------------------------------------------------------------------------
# Direct calls through FMPy's FMU3Slave / FMU3Model, with the log captured.


class Instance3:
    def __init__(self, system, cs=True, token=None):
        md, unzip = extracted3(system)
        self.records: list[tuple[int, str, str]] = []
        cls = FMU3Slave if cs else FMU3Model
        self.fmu = cls(guid=token or md.guid, unzipDirectory=unzip,
                       modelIdentifier=md.coSimulation.modelIdentifier, instanceName="inst")
        self.vr = {v.name: v.valueReference for v in md.modelVariables}

        def log(env, status, category, message):
            dec = lambda b: b.decode("utf-8", "replace") if b else ""  # noqa: E731
            self.records.append((status, dec(category), dec(message)))

        self.fmu.instantiate(logMessage=log)

    def errors(self):
        out = [m for s, _, m in self.records if s == fmi3Error]
        self.records.clear()
        return out

    def fails(self, f, *args, needles=()):
        with pytest.raises(FMICallException):
            f(*args)
        errs = self.errors()
        assert errs, f"no error logged for {f}"
        for n in needles:
            assert n in errs[-1], (errs[-1], n)

    def init(self):
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()


@pytest.mark.parametrize("system", SYSTEMS)
def test_bad_input_is_logged_and_the_instance_stays_usable(system):
    i = Instance3(system)
    f, vr = i.fmu, i.vr
    # Wrong call order.
    i.fails(f.doStep, 0.0, 1e-3, needles=["fmi3DoStep", "Illegal call sequence"])
    # Unknown value reference, NaN, out-of-range parameter, wrong type.
    i.fails(f.setFloat64, [4242], [1.0], needles=["unknown valueReference 4242"])
    i.fails(f.setFloat64, [vr["k_p"]], [float("nan")], needles=["k_p", "finite"])
    i.fails(f.setFloat64, [vr["m_t"]], [-1.0], needles=["m_t", "-1"])
    i.fails(f.setInt64, [vr["solver"]], [99], needles=["solver", "1 = auto"])
    i.fails(f.setInt32, [vr["solver"]], [1], needles=["Enumeration", "fmi3SetInt64"])
    i.fails(f.setFloat64, [vr["rel_tol"]], [1.0], needles=["rel_tol", "0.1"])
    i.init()
    i.fails(f.setFloat64, [vr["m_t"]], [2.0], needles=["fixed parameter"])
    i.fails(f.doStep, 1.0, 1e-3, needles=["currentCommunicationPoint = 1"])
    # Still usable: a retune and steps.
    f.setFloat64([vr["k_p"]], [3e4])
    t = 0.0
    for _ in range(10):
        _, _, _, last = f.doStep(t, 1e-3)
        t += 1e-3
        assert last == pytest.approx(t, abs=0)
    assert np.isfinite(f.getFloat64([vr["q_t"]])[0])
    assert f.getFloat64([vr["time"]])[0] == pytest.approx(t, abs=0)
    # Corrupted and truncated FMU states.
    state = f.getFMUState()
    blob = bytes(f.serializeFMUState(state))
    bad = bytearray(blob)
    bad[len(bad) // 2] ^= 0x20
    i.fails(f.deserializeFMUState, bytes(bad), needles=["fmi3DeserializeFMUState", "corrupted"])
    i.fails(f.deserializeFMUState, blob[:20], needles=["too short"])
    f.doStep(t, 1e-3)
    f.freeFMUState(state)
    f.terminate()
    f.freeInstance()


@pytest.mark.parametrize("system", SYSTEMS)
def test_wrong_instantiation_token_is_refused_with_a_logged_error(system):
    other = "beta" if system == "alpha" else "alpha"
    md_other, _ = extracted3(other)
    with pytest.raises(Exception, match="Failed to instantiate"):
        Instance3(system, token="{00000000-0000-0000-0000-000000000000}")
    # The FMI 2.0 GUID of the same model is no FMI 3.0 token.
    md2 = read_model_description(str(fmu_file(system)))
    with pytest.raises(Exception, match="Failed to instantiate"):
        Instance3(system, token=md2.guid)
    assert md_other.guid != extracted3(system)[0].guid


def test_wrong_token_message_names_both_tokens():
    md_a, unzip = extracted3("alpha")
    md_b, _ = extracted3("beta")
    records = []
    fmu = FMU3Slave(guid="nope", unzipDirectory=unzip, modelIdentifier="MotionStageAlpha",
                    instanceName="x")
    with pytest.raises(Exception):
        fmu.instantiate(logMessage=lambda e, s, c, m: records.append((s, m.decode())))
    assert records and records[-1][0] == fmi3Error
    assert "unknown instantiationToken 'nope'" in records[-1][1]
    assert md_a.guid in records[-1][1] and md_b.guid in records[-1][1]


@pytest.mark.parametrize("system", SYSTEMS)
def test_model_exchange_through_fmpy_matches_the_reference_rhs(system):
    i = Instance3(system, cs=False)
    f, vr = i.fmu, i.vr
    i.init()
    f.enterContinuousTimeMode()
    n = f.getNumberOfContinuousStates()
    assert n == len(ref.STATE_NAMES[system])
    x = np.array([1.1e-3, 0.012, 1.3e-6, 2e-4] if system == "alpha"
                 else [1.1e-3, 1.2e-3, 0.012, 0.011, 1.3e-6, 2e-4])
    f.setTime(0.3)
    f.setContinuousStates((c_double * n)(*x), n)
    der = (c_double * n)()
    f.getContinuousStateDerivatives(der, n)
    stage = ref.Stage(system)
    want = stage.rhs(0.3, x)
    assert np.allclose(np.array(der[:]), want, rtol=1e-10, atol=1e-12 * np.max(np.abs(want))), (
        der[:], want)
    # Directional and adjoint derivatives agree with each other (w^T J v).
    unknowns = [vr[f"der({s})"] for s in ref.STATE_NAMES[system]]
    knowns = [vr[s] for s in ref.STATE_NAMES[system]]
    v = np.linspace(0.5, 1.5, n)
    w = np.linspace(1.0, 2.0, n)
    jv = np.array(f.getDirectionalDerivative(unknowns, knowns, list(v)))
    wj = np.array(f.getAdjointDerivative(unknowns, knowns, list(w)))
    assert w @ jv == pytest.approx(wj @ v, rel=1e-12)
    # Against the reference's finite differences of the right-hand side.
    eps = 1e-7
    step = eps * v * ref.nominals(system, stage.params)
    fd = (np.array(stage.rhs(0.3, x + step)) - np.array(stage.rhs(0.3, x - step))) / (2 * eps)
    jv_scaled = np.array(f.getDirectionalDerivative(
        unknowns, knowns, list(v * ref.nominals(system, stage.params))))
    assert np.allclose(jv_scaled, fd, rtol=1e-5, atol=1e-9 * np.max(np.abs(fd))), (jv_scaled, fd)
    f.enterEventMode()
    f.terminate()
    f.freeInstance()


_DRIVER = r"""
import json, sys
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
path, mode, blob_file, n0, n1, params = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5]), json.loads(sys.argv[6])
md = read_model_description(path)
fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(path),
                modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
fmu.instantiate(logMessage=lambda *a: None)
vr = {v.name: v.valueReference for v in md.modelVariables}
outs = [vr[n] for n in json.loads(sys.argv[7])]
h = 1e-3
if mode == "save":
    for k, v in params.items():
        fmu.setFloat64([vr[k]], [v])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    for k in range(n0):
        fmu.doStep(k * h, h)
    state = fmu.getFMUState()
    open(blob_file, "wb").write(bytes(fmu.serializeFMUState(state)))
else:
    state = fmu.deserializeFMUState(open(blob_file, "rb").read())
    fmu.setFMUState(state)
rows = []
for k in range(n0, n1):
    fmu.doStep(k * h, h)
    rows.append([float(x).hex() for x in fmu.getFloat64(outs)])
print(json.dumps(rows))
"""


@pytest.mark.parametrize("system", SYSTEMS)
def test_serialized_state_continues_bit_identically_in_another_process(system, tmp_path):
    path = str(fmu3_file(system))
    blob = tmp_path / "state.bin"
    outs = json.dumps(names(system))
    params = json.dumps(dict(ref.LIMIT_CYCLE_GAINS))

    def proc(mode):
        r = subprocess.run(
            [sys.executable, "-c", _DRIVER, path, mode, str(blob), "200", "400", params, outs],
            capture_output=True, text=True, check=True, cwd=HERE,
        )
        return json.loads(r.stdout)

    first = proc("save")
    assert blob.stat().st_size > 100
    second = proc("load")
    assert second == first
    assert len(first) == 200


@pytest.mark.parametrize("system", SYSTEMS)
def test_fmi3_binary_exports_exactly_the_fmi3_functions_and_fmi2_none(system):
    md, unzip = extracted3(system)
    so = Path(unzip) / "binaries" / "x86_64-linux" / f"{MODEL_IDS[system]}.so"
    out = subprocess.run(["objdump", "-T", str(so)], capture_output=True, text=True,
                         check=True).stdout
    exported = sorted(
        line.split()[-1] for line in out.splitlines()
        if re.match(r"^[0-9a-f]{16} ", line) and "*UND*" not in line
        and (" g " in line or " w " in line)
    )
    assert exported == fmi_function_names(3)
    # The FMU holds that binary only, and documentation/index.html names FMI 3.0's functions.
    import zipfile
    with zipfile.ZipFile(fmu3_file(system)) as z:
        entries = sorted(z.namelist())
        html = z.read("documentation/index.html").decode()
    # Only FMI 3.0 platform folders (all five after fmu-build --all-platforms).
    binaries = [e for e in entries if e.startswith("binaries/")]
    assert "binaries/x86_64-linux/" + so.name in binaries
    assert {e.split("/")[1] for e in binaries} <= {
        "x86_64-linux", "x86_64-windows", "x86_64-darwin", "aarch64-darwin", "aarch64-linux",
    }, binaries
    assert [e for e in entries if not e.startswith("binaries/")] == [
        "documentation/index.html", "modelDescription.xml"]
    assert "FMI 3.0" in html and "binaries/x86_64-linux" in html
    assert "fmi2" not in html and "binaries/linux64" not in html


@pytest.mark.parametrize("case", ["default", "limit_cycle"])
@pytest.mark.parametrize("system", SYSTEMS)
def test_ecospy_runs_the_fmi3_fmus_as_fmpy_does(system, case):
    """A second, independent FMI 3.0 importer: ecospy (libecos, which loads FMUs with fmi4c)."""
    from test_ecospy import NAMES, as_result, ecos_run

    params = dict(CASES[case], rel_tol=1e-8)
    start = {f"stage::{k}": float(v) for k, v in params.items()}
    record = [f"stage::{n}" for n in NAMES(system)]
    rows3 = ecos_run({"stage": fmu3_file(system)}, start, record)
    rows2 = ecos_run({"stage": fmu_file(system)}, start, record)
    # One core behind both interfaces, the same master: the same numbers.
    np.testing.assert_array_equal(rows3, rows2)
    fmpy = run(fmu3_file(system), system, "CoSimulation", CASES[case], rtol=1e-8)
    assert len(fmpy) == len(rows3)
    err = scaled_error(system, as_result(system, rows3), {n: fmpy[n] for n in NAMES(system)})
    assert max(err.values()) < 1e-9, err
    assert abs(rows3[-1, 0]) > 0.019  # it moved (r = 20 mm at 2 s)
