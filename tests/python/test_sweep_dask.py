"""The Dask sweep (examples/sweep_dask.py: FMU + FMPy on a dask.distributed LocalCluster) and the
native sweep (study/examples/sweep.rs: Rust API + rayon) write the same CSV for the same grid, with a
fixed horizon and until the verdict is certain (the same rule on both sides)."""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FMU_DIR = Path(os.environ.get("MOTION_STAGE_FMU_DIR", REPO / "target" / "fmu"))

# A 3 x 3 beta grid across the stability boundary (stable, limit-cycle and stick-slip cells),
# with short runs.
GRID = ["--map", "k_i:1e5:4e6:3:log", "--map", "k_p:5e3:2e5:3:log", "--set", "k_d=200"]
RUN = ["--t-end", "1.0", "--window", "0.25", "--sample-dt", "1e-4"]


def read(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        return head, [[float(x) for x in row] for row in r]


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    fmu = FMU_DIR / "MotionStageBeta.fmu"
    if not fmu.is_file():
        pytest.fail(f"{fmu} is missing: build it with `cargo run --release -p fmu-build`")
    d = tmp_path_factory.mktemp("sweeps")
    native, dask = d / "native.csv", d / "dask.csv"
    subprocess.run(["cargo", "run", "--quiet", "--release", "-p", "study", "--example", "sweep", "--",
                    "--system", "beta", *GRID, *RUN, "--out", str(native)], cwd=REPO, check=True)
    subprocess.run([sys.executable, str(REPO / "examples" / "sweep_dask.py"), "--system", "beta",
                    *GRID, *RUN, "--fmu", str(fmu), "--workers", "2", "--out", str(dask)],
                   cwd=REPO, check=True)
    return read(native), read(dask)


def test_same_header_and_grid(both):
    (hn, rn), (hd, rd) = both
    assert hn == hd == ["k_i", "k_p", "amplitude", "lambda_max"]
    assert len(rn) == len(rd) == 9
    for a, b in zip(rn, rd):
        assert math.isclose(a[0], b[0], rel_tol=1e-12) and math.isclose(a[1], b[1], rel_tol=1e-12)


def test_lambda_max_agrees(both):
    # Native: linear_stability through the Rust API; Dask: the FMU's calculatedParameter.
    (_, rn), (_, rd) = both
    for a, b in zip(rn, rd):
        assert math.isclose(a[3], b[3], rel_tol=1e-9, abs_tol=1e-9), (a, b)
    assert any(r[3] < 0 for r in rn) and any(r[3] > 0 for r in rn), "grid must cross the boundary"


def test_amplitudes_agree(both):
    # The same integrator runs inside the FMU, landing on the same sample times (1e-4 s
    # communication steps there, one integrate_to per sample natively): amplitudes agree to
    # rounding; cells still decaying are compared against the size of the oscillating ones.
    (_, rn), (_, rd) = both
    big = max(r[2] for r in rn if math.isfinite(r[2]))
    assert big > 1e-6
    for a, b in zip(rn, rd):
        if not math.isfinite(a[2]):
            assert not math.isfinite(b[2]), (a, b)
            continue
        assert math.isclose(a[2], b[2], rel_tol=1e-4, abs_tol=1e-6 * big), (a, b)


@pytest.fixture(scope="module")
def both_until_certain(tmp_path_factory):
    fmu = FMU_DIR / "MotionStageBeta.fmu"
    if not fmu.is_file():
        pytest.fail(f"{fmu} is missing: build it with `cargo run --release -p fmu-build`")
    d = tmp_path_factory.mktemp("verdicts")
    native, dask = d / "native.csv", d / "dask.csv"
    subprocess.run(["cargo", "run", "--quiet", "--release", "-p", "study", "--example", "sweep", "--",
                    "--system", "beta", "--until-certain", *GRID, "--out", str(native)], cwd=REPO, check=True)
    subprocess.run([sys.executable, str(REPO / "examples" / "sweep_dask.py"), "--system", "beta",
                    "--until-certain", *GRID, "--fmu", str(fmu), "--workers", "2", "--no-progress",
                    "--out", str(dask)], cwd=REPO, check=True)
    with open(native) as f:
        rn = list(csv.DictReader(f))
    with open(dask) as f:
        rd = list(csv.DictReader(f))
    return rn, rd


def test_until_certain_same_verdicts_and_times(both_until_certain):
    rn, rd = both_until_certain
    assert list(rn[0]) == list(rd[0]) == ["k_i", "k_p", "verdict", "certain", "t_decided", "start_amplitude",
                                          "amplitude", "lambda_max"]
    assert len(rn) == len(rd) == 9
    assert {r["verdict"] for r in rn} >= {"decays", "persists"}
    for a, b in zip(rn, rd):
        assert a["verdict"] == b["verdict"] and a["certain"] == b["certain"] == "1", (a, b)
        assert math.isclose(float(a["t_decided"]), float(b["t_decided"]), abs_tol=1e-9), (a, b)
        assert math.isclose(float(a["start_amplitude"]), float(b["start_amplitude"]), rel_tol=1e-4), (a, b)
        # A persisting oscillation is sampled at the same points on both sides; a settled one is
        # below the floor on both.
        if a["verdict"] == "persists":
            assert math.isclose(float(a["amplitude"]), float(b["amplitude"]), rel_tol=0.1), (a, b)
        # Decided verdicts agree with the sign of lambda_max away from the boundary.
        if abs(float(a["lambda_max"])) > 2.0:
            assert (a["verdict"] == "decays") == (float(a["lambda_max"]) < 0), a
