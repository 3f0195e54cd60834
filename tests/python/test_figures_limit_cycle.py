"""The limit-cycle comparison of the Results section through the FMUs (FMPy): at k_p = 6.5e5,
k_i = 1e6, k_d = 20 both systems oscillate, and beta's tracking-error amplitude is clearly smaller
than alpha's. The amplitudes agree with the native simulation (study/examples/sweep.rs --measure), and
the default gains settle in both (the figures' reference case)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "examples" / "figures"))
from fmu_runs import FmuRunner, measure  # noqa: E402

FMU_DIR = Path(os.environ.get("MOTION_STAGE_FMU_DIR", REPO / "target" / "fmu"))
LC = {"k_p": 6.5e5, "k_i": 1e6, "k_d": 20.0}
T_END, WINDOW = 4.0, 0.5


def runner(system):
    name = "MotionStageAlpha.fmu" if system == "alpha" else "MotionStageBeta.fmu"
    path = FMU_DIR / name
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with `cargo run --release -p fmu-build`")
    return FmuRunner(str(path), instance_name=f"lc-{system}")


@pytest.fixture(scope="module")
def runs():
    out = {}
    for system in ("alpha", "beta"):
        r = runner(system)
        try:
            lc = r.run(LC, T_END, 1e-4)
            default = r.run({}, T_END, 1e-4)
        finally:
            r.close()
        out[system] = (lc, default)
    return out


def native(system, params):
    sets = [x for k, v in params.items() for x in ("--set", f"{k}={v}")]
    res = subprocess.run(["cargo", "run", "--quiet", "--release", "-p", "study", "--example", "sweep", "--",
                          "--system", system, *sets, "--t-end", str(T_END), "--window", str(WINDOW),
                          "--measure"], cwd=REPO, check=True, capture_output=True, text=True)
    return json.loads(res.stdout)


def test_beta_limit_cycle_clearly_smaller(runs):
    amp = {}
    for system in ("alpha", "beta"):
        lc, _ = runs[system]
        assert lc.ok, lc.message
        last, prev = measure(lc, T_END, WINDOW)
        # A limit cycle: the amplitude neither decays nor grows between the last two windows.
        assert last > 1e-7 and math.isclose(last, prev, rel_tol=0.05), (system, last, prev)
        assert lc.lambda_max > 0
        amp[system] = last
    assert amp["beta"] < 0.5 * amp["alpha"], amp


def test_limit_cycle_amplitude_matches_native_simulation(runs):
    for system in ("alpha", "beta"):
        lc, _ = runs[system]
        last, _ = measure(lc, T_END, WINDOW)
        ref = native(system, LC)
        assert ref["verdict"] == "persists"
        assert math.isclose(last, ref["amplitude"], rel_tol=0.01), (system, last, ref)
        assert math.isclose(lc.lambda_max, ref["lambda_max"], rel_tol=1e-9)


def test_default_gains_settle(runs):
    for system in ("alpha", "beta"):
        _, d = runs[system]
        assert d.ok and d.lambda_max < 0
        last, prev = measure(d, T_END, WINDOW)
        assert last < 1e-9, (system, last)
        # The transient was real: the stage lagged the ramp by tens of um at the start.
        assert np.min(d["e"]) < -1e-5
