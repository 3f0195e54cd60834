"""(e) SciPy solve_ivp (RK45, LSODA, Radau) on the NumPy equations, and the tight reference.

The reference is SciPy's Radau at rtol 1e-12 (atol = 1e-12 * nominal) with the analytic Jacobian
of stage_equations.py, sampled on the 1 ms output grid; computed once per scenario and cached
under target/bench/reference (the cache key holds the scenario and this file's REF_VERSION).
"""

import json
import sys
import warnings

import numpy as np
from scipy.integrate import LSODA, RK45, Radau, solve_ivp

import common
import stage_equations as eq

REF_VERSION = "radau-1e-12-v1"
REF_RTOL = 1e-12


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


def solve(sc, method, rtol, t_eval):
    p = eq.params(sc["params"])
    rhs, jac = eq.make(sc["system"], p)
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


def reference(sc, h_out):
    """The 1 ms reference trajectory (n_out, n_states), cached."""
    d = common.OUT / "reference"
    d.mkdir(parents=True, exist_ok=True)
    key = json.dumps({"v": REF_VERSION, "sc": sc, "h": h_out}, sort_keys=True)
    meta, data = d / f"{sc['name']}.json", d / f"{sc['name']}.npy"
    if meta.exists() and data.exists() and meta.read_text() == key:
        return np.load(data)
    t_eval = common.grid(sc["t_end"], h_out)
    sol, steps = solve(sc, "Radau", REF_RTOL, t_eval)
    y = sol.y.T.copy()
    np.save(data, y)
    meta.write_text(key)
    print(f"  reference {sc['name']}: Radau rtol {REF_RTOL:g}, {steps} steps", flush=True)
    return y


def main():
    cfg = common.load_config()
    h = cfg["output_step"]
    n = common.reps()
    only = set(sys.argv[1:]) or set(METHODS)
    records = []
    for sc in cfg["scenarios"]:
        reference(sc, h)
        t_eval = common.grid(sc["t_end"], h)
        for method in METHODS:
            if method not in only:
                continue
            for rtol in cfg["rtols"]:
                out = {}

                def run():
                    out["sol"], out["steps"] = solve(sc, method, rtol, t_eval)

                times, _ = common.time_runs(run, n)
                sol = out["sol"]
                name = common.slug("e", sc["name"], method, rtol)
                rec = common.record(
                    "e",
                    f"SciPy {method}",
                    sc["name"],
                    rtol,
                    h,
                    times,
                    common.save_traj(name, sol.y.T),
                    sol.y.shape[1],
                    sol.y.shape[0],
                    steps=out["steps"],
                    rhs_evals=int(sol.nfev),
                    jac_evals=int(sol.njev),
                    note="t_eval at 1 kHz",
                )
                records.append(rec)
                print(
                    f"  e {sc['name']:18s} {method:6s} rtol {rtol:g}: "
                    f"{rec['median_s']*1e3:9.1f} ms, {rec['steps']} steps, {rec['rhs_evals']} rhs",
                    flush=True,
                )
    common.write_results("e_scipy", records)


if __name__ == "__main__":
    main()
