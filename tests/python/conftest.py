"""Shared fixtures for the FMU tests: where the FMUs are, how to load them, and a logger that
captures every message the FMU sends to the importer.

The FMUs are built by `cargo run --release -p fmu-build` into target/fmu/ (scripts/test.sh does
that first). Set MOTION_STAGE_FMU_DIR to test FMUs from somewhere else.
"""

from __future__ import annotations

import atexit
import itertools
import os
import re
import shutil
import sys
import tempfile
from ctypes import POINTER, byref, c_double, c_int, c_size_t, c_void_p
from dataclasses import dataclass
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy import calloc, free  # noqa: E402

SYSTEMS = ("alpha", "beta")
MODEL_IDS = {"alpha": "MotionStageAlpha", "beta": "MotionStageBeta"}

fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending = range(6)


def fmu_dir() -> Path:
    return Path(os.environ.get("MOTION_STAGE_FMU_DIR", REPO / "target" / "fmu"))


def fmu_file(system: str, fmi: int = 2) -> Path:
    """The FMI 2.0 FMU of `system`, or with fmi=3 its FMI 3.0 form."""
    folder = fmu_dir() if fmi == 2 else fmu_dir() / "fmi3"
    path = folder / f"{MODEL_IDS[system]}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with `cargo run --release -p fmu-build`")
    return path


def fmu3_file(system: str) -> Path:
    return fmu_file(system, 3)


def fmi_function_names(fmi: int) -> list[str]:
    """The standard's function list, from FMPy's copy of fmi2Functions.h or fmi3Functions.h."""
    import fmpy
    header = Path(fmpy.__file__).parent / "c-code" / f"fmi{fmi}Functions.h"
    names = re.findall(rf"^#define (fmi{fmi}\w+)\s+fmi{fmi}FullName\(", header.read_text(), re.M)
    assert len(names) == {2: 44, 3: 75}[fmi], names
    return sorted(names)


# ---------------------------------------------------------------------------------------------
# Logging. FMPy's native logger proxy (it formats the printf-style message) keeps ONE Python
# logger for the whole process, so a single dispatcher routes messages to the instance whose
# componentEnvironment they carry. That also checks that the FMU hands the environment back.


@dataclass
class LogRecord:
    env: int
    instance: str
    status: int
    category: str
    message: str


LOGS: dict[int, list[LogRecord]] = {}


def _dispatch(env, instance_name, status, category, message):
    env = env or 0
    dec = lambda b: b.decode("utf-8", "replace") if b else ""  # noqa: E731
    LOGS.setdefault(env, []).append(
        LogRecord(env, dec(instance_name), status, dec(category), dec(message))
    )


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)
_ALLOC = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)
_ENV_IDS = itertools.count(1000)


def make_callbacks(env_id: int) -> fmi2CallbackFunctions:
    from fmpy.logging import addLoggerProxy

    cb = fmi2CallbackFunctions()
    cb.logger = _LOGGER
    cb.allocateMemory = _ALLOC
    cb.freeMemory = _FREE
    cb.componentEnvironment = env_id
    addLoggerProxy(byref(cb))
    return cb


# ---------------------------------------------------------------------------------------------
# Extracted FMUs and model descriptions, once per session.

_EXTRACTED: dict[str, tuple] = {}
_TMP = tempfile.mkdtemp(prefix="motion-stage-fmus-")


def extracted(system: str):
    """(unzip directory, model description) of one FMU, extracted once per session."""
    if system not in _EXTRACTED:
        path = fmu_file(system)
        unzipdir = extract(str(path), os.path.join(_TMP, system))
        _EXTRACTED[system] = (unzipdir, read_model_description(str(path)))
    return _EXTRACTED[system]


atexit.register(shutil.rmtree, _TMP, ignore_errors=True)


def variables(system: str) -> dict:
    return {v.name: v for v in extracted(system)[1].modelVariables}


def enum_value(system: str, name: str, item: str) -> int:
    """The integer of enumeration item `item` of variable `name`."""
    var = variables(system)[name]
    for i, it in enumerate(var.declaredType.items, start=1):
        if it.name == item:
            # FMI 2.0: items are numbered 1, 2, ... unless a value attribute says otherwise.
            return int(it.value) if getattr(it, "value", None) not in (None, "") else i
    raise KeyError(f"{name} has no item {item}: {[i.name for i in var.declaredType.items]}")


def start_values(system: str, **values) -> dict:
    """Start values for fmpy.simulate_fmu; enumeration items may be given by name."""
    out = {}
    for name, value in values.items():
        var = variables(system)[name]
        if isinstance(value, str) and var.type == "Enumeration":
            value = enum_value(system, name, value)
        out[name] = value
    return out


_PROTOTYPES = {
    "fmi2GetDerivatives": ([c_void_p, POINTER(c_double), c_size_t], c_int),
    "fmi2SetContinuousStates": ([c_void_p, POINTER(c_double), c_size_t], c_int),
    "fmi2SetTime": ([c_void_p, c_double], c_int),
    "fmi2DoStep": ([c_void_p, c_double, c_double, c_int], c_int),
    "fmi2CompletedIntegratorStep": ([c_void_p, c_int, POINTER(c_int), POINTER(c_int)], c_int),
}

# ---------------------------------------------------------------------------------------------
# One FMU instance with captured logging and raw (non-raising) access to the C functions.


class Instance:
    """An instantiated FMU (CS via FMU2Slave, ME via FMU2Model) with its own log list."""

    def __init__(self, system: str, kind: str = "CS", name: str | None = None,
                 logging_on: bool = False, guid: str | None = None, instantiate: bool = True):
        unzipdir, md = extracted(system)
        self.system = system
        self.md = md
        self.kind = kind
        cls = FMU2Slave if kind == "CS" else FMU2Model
        iface = md.coSimulation if kind == "CS" else md.modelExchange
        self.fmu = cls(
            guid=md.guid if guid is None else guid,
            unzipDirectory=unzipdir,
            modelIdentifier=iface.modelIdentifier,
            instanceName=name or f"{system}-{kind}",
        )
        self.env = next(_ENV_IDS)
        self.callbacks = make_callbacks(self.env)
        self.vars = {v.name: v for v in md.modelVariables}
        self.vr = {n: v.valueReference for n, v in self.vars.items()}
        self.freed = False
        if instantiate:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    # --- logging
    @property
    def logs(self) -> list[LogRecord]:
        return LOGS.setdefault(self.env, [])

    def errors(self) -> list[str]:
        return [r.message for r in self.logs if r.status >= fmi2Error]

    def clear_logs(self):
        self.logs.clear()

    # --- raw C calls: return the status instead of raising
    def c(self, fname: str):
        f = getattr(self.fmu.dll, fname)
        if f.argtypes is None and fname in _PROTOTYPES:
            # FMPy sets prototypes only for the functions of the instance's own interface; a
            # call without one would pass the 64-bit component pointer as a C int.
            f.argtypes, f.restype = _PROTOTYPES[fname]
        return f

    def call(self, fname: str, *args) -> int:
        return self.c(fname)(c_void_p(self.fmu.component), *args)

    # --- convenience by variable name
    def set(self, **values):
        for name, value in values.items():
            var = self.vars[name]
            vr = [var.valueReference]
            if var.type == "Real":
                self.fmu.setReal(vr, [float(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            elif var.type in ("Integer", "Enumeration"):
                if isinstance(value, str):
                    value = enum_value(self.system, name, value)
                self.fmu.setInteger(vr, [int(value)])
            else:
                raise TypeError(var.type)

    def get(self, *names) -> list[float]:
        return self.fmu.getReal([self.vr[n] for n in names])

    def setup(self, start=0.0, stop=None, tolerance=None, **params):
        """setupExperiment, parameters, enter and exit initialization mode."""
        self.fmu.setupExperiment(tolerance=tolerance, startTime=start, stopTime=stop)
        self.set(**params)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def free(self):
        if not self.freed:
            self.freed = True
            self.fmu.freeInstance()


@pytest.fixture
def instance_factory():
    """Creates instances and frees them after the test, whatever happens."""
    made = []

    def make(*args, **kwargs):
        inst = Instance(*args, **kwargs)
        made.append(inst)
        return inst

    yield make
    for inst in made:
        try:
            inst.free()
        except Exception:
            pass


@pytest.fixture(params=SYSTEMS)
def system(request):
    return request.param
