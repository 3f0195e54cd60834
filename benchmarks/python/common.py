"""Shared pieces of the benchmark runners: scenarios, output grid, timing, result records."""

import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS_FILE = ROOT / "benchmarks" / "scenarios.json"
OUT = Path(os.environ.get("BENCH_OUT", ROOT / "target" / "bench"))


def load_config():
    cfg = json.loads(SCENARIOS_FILE.read_text())
    only = os.environ.get("BENCH_SCENARIOS")
    if only:
        keep = set(only.split(","))
        cfg["scenarios"] = [s for s in cfg["scenarios"] if s["name"] in keep]
    elif not full():
        cfg["scenarios"] = [s for s in cfg["scenarios"] if s.get("default", True)]
    return cfg


def full():
    """BENCH_FULL=1: every scenario, every tolerance for every SciPy method."""
    return os.environ.get("BENCH_FULL", "0") == "1"


def reps():
    """Timed repetitions per configuration (the median is reported)."""
    return max(1, int(os.environ.get("BENCH_REPS", "5")))


def grid(t_end, h):
    """Output times k h, k = 0..n, with n = round(t_end / h)."""
    n = int(round(t_end / h))
    return np.arange(n + 1) * h


def slow_s():
    """A configuration whose first run takes longer than this is timed once (noted)."""
    return float(os.environ.get("BENCH_SLOW_S", "5"))


def limit_s():
    """Runs are abandoned after this many seconds and reported as not finished."""
    return float(os.environ.get("BENCH_LIMIT_S", "30"))


class TimeLimit(Exception):
    pass


def time_runs(fn, n):
    """Calls fn() n times (once if the first call is slower than slow_s());
    returns (wall times in s, last result)."""
    times, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        if times[0] > slow_s():
            break
    return times, out


def save_traj(name, y):
    """Stores an (n_out, n_states) trajectory as raw little-endian f64; returns its path."""
    d = OUT / "traj"
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{name}.f64"
    np.ascontiguousarray(y, dtype="<f8").tofile(path)
    return str(path)


def record(group, runner, scenario, rtol, h_out, times, traj_path, n_out, n_states, **extra):
    rec = {
        "group": group,
        "runner": runner,
        "scenario": scenario,
        "rtol": rtol,
        "h_out": h_out,
        "times": times,
        "median_s": statistics.median(times) if times else None,
        "traj": traj_path,
        "n_out": n_out,
        "n_states": n_states,
        "steps": None,
        "rhs_evals": None,
        "jac_evals": None,
        "note": "",
    }
    rec.update(extra)
    return rec


def write_results(name, records):
    d = OUT / "results"
    d.mkdir(parents=True, exist_ok=True)
    (d / f"{name}.json").write_text(json.dumps(records, indent=1))


def slug(*parts):
    return "_".join(str(p).replace(" ", "").replace(".", "p").replace("-", "m") for p in parts)


class Server:
    """A Rust runner in `--serve` mode (target/release/EXE): `times(request)` sends one line and
    returns the wall times it answers with, so that a Python runner can time ours right after
    each of its own runs and compare runs made at the same moments of a machine whose speed
    drifts. No times when the runner is not built."""

    def __init__(self, exe):
        path = ROOT / "target" / "release" / exe
        self.proc = None
        if path.exists():
            self.proc = subprocess.Popen(
                [str(path), "--serve"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
            )

    def times(self, request):
        if self.proc is None:
            return []
        self.proc.stdin.write(request + "\n")
        self.proc.stdin.flush()
        return [float(v) for v in self.proc.stdout.readline().split()]

    def close(self):
        if self.proc is not None:
            self.proc.stdin.close()
            self.proc.wait()
