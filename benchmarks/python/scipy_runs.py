"""(e) SciPy solve_ivp (RK45, LSODA, Radau) on the NumPy equations of stage_equations.py.

Each configuration is timed with t_eval on the 1 ms grid (its trajectory gives the error) and
then without t_eval (the time for target a; the steps are the same, solve_ivp only interpolates
for t_eval); a run slower than BENCH_SLOW_S is timed once. atol = rtol * nominal, as ours.
Radau and LSODA get the analytic Jacobian. Where a scenario is marked `crosscheck`, SciPy's
Radau at rtol 1e-12 is computed once (cached under target/bench/crosscheck) to check the
reference independently.
"""

import json
import statistics
import sys
import time
import warnings

import numpy as np
from scipy.integrate import LSODA, RK45, Radau, solve_ivp

import common
import stage_equations as eq

CROSSCHECK_VERSION = "radau-1e-12-v1"
CROSSCHECK_RTOL = 1e-12


def counting(cls):
    """The method with a counter of accepted steps (one `_step_impl` call per step)."""

    class Counted(cls):
        steps = 0

        def _step_impl(self):
            Counted.steps += 1
            return super()._step_impl()

    Counted.__name__ = cls.__name__
    return Counted


METHODS = {"RK45": RK45, "LSODA": LSODA, "Radau": Radau}


def solve(sc, method, rtol, t_eval, limit=None):
    p = eq.params(sc["params"])
    rhs0, jac = eq.make(sc["system"], p)
    rhs = rhs0
    if limit is not None:
        deadline = time.perf_counter() + limit

        def rhs(t, x):
            if time.perf_counter() > deadline:
                raise common.TimeLimit()
            return rhs0(t, x)

    cls = counting(METHODS[method])
    kw = {} if method == "RK45" else {"jac": jac}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = solve_ivp(
            rhs,
            (0.0, sc["t_end"]),
            eq.x0(sc["system"]),
            method=cls,
            t_eval=t_eval,
            rtol=rtol,
            atol=rtol * eq.nominals(sc["system"], p),
            **kw,
        )
    if not sol.success:
        raise RuntimeError(f"{method} failed on {sc['name']}: {sol.message}")
    return sol, cls.steps


class RustA(common.Server):
    """Our integrator (a) at the default settings (`rust_api --serve`), timed right after each
    SciPy run to t_end: the ratio of the two then compares runs made at the same moments, on a
    machine whose speed drifts by tens of percent within minutes."""

    RUNS = 5

    def __init__(self):
        super().__init__("rust_api")

    def times(self, name):
        return super().times(f"{name} {self.RUNS}")


# Runs to t_end only (the time of the target against SciPy): more than reps() up to this long.
END_MORE_S = 1.0
END_MAX_RUNS = 25


def crosscheck(sc, h_out):
    """Radau at rtol 1e-12 on the 1 ms grid, cached; path of the stored trajectory."""
    d = common.OUT / "crosscheck"
    d.mkdir(parents=True, exist_ok=True)
    key = json.dumps({"v": CROSSCHECK_VERSION, "sc": sc, "h": h_out}, sort_keys=True)
    meta, data = d / f"{sc['name']}.json", d / f"{sc['name']}.f64"
    if not (meta.exists() and data.exists() and meta.read_text() == key):
        t0 = time.perf_counter()
        sol, steps = solve(sc, "Radau", CROSSCHECK_RTOL, common.grid(sc["t_end"], h_out))
        np.ascontiguousarray(sol.y.T, dtype="<f8").tofile(data)
        meta.write_text(key)
        print(
            f"  crosscheck {sc['name']}: SciPy Radau rtol {CROSSCHECK_RTOL:g}, {steps} steps, "
            f"{time.perf_counter() - t0:.1f} s",
            flush=True,
        )
    return str(data)


def main():
    cfg = common.load_config()
    h = cfg["output_step"]
    n = common.reps()
    only = set(sys.argv[1:]) or set(METHODS)
    records, checks = [], {}
    rust_a = RustA()
    for sc in cfg["scenarios"]:
        if sc.get("crosscheck"):
            checks[sc["name"]] = crosscheck(sc, h)
        t_eval = common.grid(sc["t_end"], h)
        for method in METHODS:
            if method not in only:
                continue
            rtols = cfg["scipy_rtols"][method]
            if common.full():
                rtols = sorted(set(rtols) | set(cfg["rtols"]))
            for rtol in rtols:
                out = {}

                def run(te):
                    out["sol"], out["steps"] = solve(sc, method, rtol, te, common.limit_s())

                label = f"  e {sc['name']:18s} {method:6s} rtol {rtol:g}"
                try:
                    times, _ = common.time_runs(lambda: run(t_eval), n)
                except common.TimeLimit:
                    records.append(
                        common.record(
                            "e", f"SciPy {method}", sc["name"], rtol, h, [], None, 0, 0,
                            note=f"did not finish within {common.limit_s():g} s",
                        )
                    )
                    print(f"{label}: did not finish within {common.limit_s():g} s", flush=True)
                    continue
                sol = out["sol"]
                slow = len(times) == 1 and n > 1
                rec = common.record(
                    "e",
                    f"SciPy {method}",
                    sc["name"],
                    rtol,
                    h,
                    times,
                    common.save_traj(common.slug("e", sc["name"], method, rtol), sol.y.T),
                    sol.y.shape[1],
                    sol.y.shape[0],
                    steps=out["steps"],
                    rhs_evals=int(sol.nfev),
                    jac_evals=int(sol.njev),
                    note="t_eval at 1 kHz" + ("; 1 run (slow)" if slow else ""),
                )
                records.append(rec)
                msg = f"{label}: t_eval {rec['median_s']*1e3:9.1f} ms"
                # The run to t_end only (the time of target a) follows whenever the t_eval run
                # finished: the comparison at equal error may need a slow, tight run.
                # At least n runs and, for fast configurations, more up to END_MORE_S (at most
                # END_MAX_RUNS): one invocation showed LSODA runs of 25 to 37 ms on the same
                # configuration, and the median of five moved the ratio by a third between two
                # invocations.
                times_end, a_times = [], []
                try:
                    t_start = time.perf_counter()
                    while len(times_end) < n or (
                        time.perf_counter() - t_start < END_MORE_S and len(times_end) < END_MAX_RUNS
                    ):
                        t0 = time.perf_counter()
                        run(None)
                        times_end.append(time.perf_counter() - t0)
                        a_times += rust_a.times(sc["name"])
                        if times_end[0] > common.slow_s():
                            break
                except common.TimeLimit:
                    times_end = None
                    msg += f", end only did not finish within {common.limit_s():g} s"
                if times_end:
                    end = common.record(
                        "e", f"SciPy {method}", sc["name"], rtol, 0.0, times_end,
                        common.save_traj(
                            common.slug("e", sc["name"], method, rtol, "end"), out["sol"].y.T[-1:]
                        ),
                        1, sol.y.shape[0],
                        steps=out["steps"], rhs_evals=int(out["sol"].nfev),
                        jac_evals=int(out["sol"].njev),
                        note="no t_eval (to t_end only)" + ("; 1 run (slow)" if len(times_end) == 1 and n > 1 else ""),
                        a_interleaved_times=a_times,
                        a_interleaved_s=statistics.median(a_times) if a_times else None,
                    )
                    records.append(end)
                    msg += f", end only {end['median_s']*1e3:9.1f} ms"
                print(f"{msg}, {rec['steps']} steps, {rec['rhs_evals']} rhs", flush=True)
    rust_a.close()
    common.write_results("e_scipy", records)
    (common.OUT / "results" / "crosscheck.json").write_text(json.dumps(checks, indent=1))


if __name__ == "__main__":
    main()
