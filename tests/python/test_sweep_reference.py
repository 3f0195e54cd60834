"""The native sweep's measurement (study/src/sweep.rs through `cargo run -p study --example sweep -- --measure`)
against the independent SciPy implementation of the paper's equations (reference.py): the same
peak-to-peak tracking error over the final window, for settling, limit-cycle and stick-slip cases."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

import reference as ref

REPO = Path(__file__).resolve().parents[2]
T_END, WINDOW, DT = 1.0, 0.2, 1e-4

CASES = [
    ("alpha", dict(ref.LIMIT_CYCLE_GAINS)),
    ("alpha", {"k_i": 1e5, "k_d": 20.0}),
    ("beta", {}),
    ("beta", dict(ref.LIMIT_CYCLE_GAINS)),
]


def native(system, params):
    sets = [x for k, v in params.items() for x in ("--set", f"{k}={v}")]
    out = subprocess.run(["cargo", "run", "--quiet", "--release", "-p", "study", "--example", "sweep", "--",
                          "--system", system, *sets, "--t-end", str(T_END), "--window", str(WINDOW),
                          "--sample-dt", str(DT), "--rtol", "1e-8", "--measure"],
                         cwd=REPO, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def scipy_amplitudes(system, params):
    stage = ref.Stage(system=system, params=params)
    n0 = int(round((T_END - 2 * WINDOW) / DT))
    t = np.arange(n0, int(round(T_END / DT)) + 1) * DT
    sol = stage.integrate(0.0, T_END, stage.x0(), t_eval=t, rtol=1e-8, method="Radau")
    e = sol.y[0] - params.get("v_r", ref.DEFAULTS["v_r"]) * sol.t
    last = e[sol.t >= T_END - WINDOW - 1e-12]
    prev = e[sol.t < T_END - WINDOW - 1e-12]
    return np.ptp(last), np.ptp(prev)


@pytest.mark.parametrize("system,params", CASES, ids=[f"{s}-{'-'.join(f'{k}={v:g}' for k, v in p.items()) or 'default'}"
                                                      for s, p in CASES])
def test_measured_amplitude_matches_scipy(system, params):
    m = native(system, params)
    last, prev = scipy_amplitudes(system, params)
    # Deterministic (non-chaotic) cases: both integrations of the same equations from the same
    # start give the same final-window amplitudes, settling or oscillating.
    assert math.isclose(m["amplitude"], last, rel_tol=0.01, abs_tol=1e-10), (m, last)
    assert math.isclose(m["previous_amplitude"], prev, rel_tol=0.01, abs_tol=1e-10), (m, prev)
    # The same verdict rule (study/src/sweep.rs, SimSettings::default) applied to SciPy's amplitudes.
    want = "decays" if last <= 1e-9 or last < 0.5 * prev else ("grows" if last > 1.5 * prev else "persists")
    assert m["verdict"] == want, (m, last, prev)
