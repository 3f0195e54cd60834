"""Reads target/bench/results/*.json, measures every trajectory against the reference, checks the
targets of the benchmark issue, prints the tables and writes BENCHMARKS.md.

Error: on the 1 ms output grid, for each signal of {e = q_t - r, e_b = q_b - r (beta), v_t,
v_b (beta), z, e_int}, max |x - x_ref| divided by the range (max - min) of that signal in the
reference; the reported error is the largest over signals and times. Runs on the 0.1 ms grid are
compared at every 10th point. Runs to t_end only (no output) take the error of the same
configuration's 1 ms run (same steps: dense output does not cut steps), except CVODE's (i), whose
first step depends on the first output time: its runs to t_end only are measured on an untimed
run with the same steps, sampled on the 1 ms grid.
"""

import json
import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import common
import stage_equations as eq

NS = 1e-9
INTERLEAVED = "Rust API auto (interleaved with b)"
# The cost of one right-hand side evaluation (rust_api), not a run: evaluations independent of
# each other (their throughput), and each at a state that depends on the one before (latency).
RHS_ALONE = "Rust API rhs alone"
RHS_CHAINED = "Rust API rhs chained"


MASTERS_TEXT = (
    "Group g, `fmu_cs_native --masters`: the shipped beta library (dlopen), 10 s at 1 kHz, "
    "fmi2DoStep + one fmi2GetReal per point, each master's runs alternating with runs of the "
    "loop without sets. Targets: unchanged sets within 1.1x of no sets; plant only with the "
    "PID in the master within 2x of the internal controller, at the accuracy of the same loop "
    "against rel_tol 1e-12 (largest over e, e_b, v_t, v_b, z, e_int of max |x - x_ref| / "
    "range of x_ref)."
)


def load_records():
    recs = []
    for f in sorted((common.OUT / "results").glob("*.json")):
        if f.stem in ("crosscheck", "reference"):
            continue
        recs += json.loads(f.read_text())
    return recs


def signals(y, sc, h):
    """States -> error signals (positions relative to the ramp r = v_r t)."""
    p = eq.params(sc["params"])
    t = np.arange(y.shape[0]) * h
    s = y.copy()
    s[:, 0] -= p["v_r"] * t
    if sc["system"] == "beta":
        s[:, 1] -= p["v_r"] * t
    return s


def read(path, ns):
    return np.fromfile(path, dtype="<f8").reshape(-1, ns)


def error(y, ref, sc, h_out, h_ref):
    if h_out != h_ref:
        k = int(round(h_ref / h_out))
        y = y[::k]
    if y.shape != ref.shape:
        return float("nan")
    r = signals(ref, sc, h_ref)
    s = signals(y, sc, h_ref)
    rng = r.max(axis=0) - r.min(axis=0)
    rng[rng == 0] = 1.0
    return float(np.max(np.abs(s - r) / rng))


def cmd(args):
    try:
        return subprocess.run(args, capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return "n/a"


def machine():
    lscpu = cmd(["lscpu"])
    model = re.search(r"Model name:\s*(.+)", lscpu)
    import fmpy
    import scipy

    lock = (common.ROOT / "Cargo.lock").read_text()
    m = re.search(r'name = "diffsol"\nversion = "([^"]+)"', lock)
    return {
        "cpu": model.group(1).strip() if model else platform.processor(),
        "cores": os.cpu_count(),
        "load": " ".join(f"{x:.2f}" for x in os.getloadavg()),
        "os": platform.platform(),
        "rustc": cmd(["rustc", "--version"]),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "fmpy": fmpy.__version__,
        "diffsol": m.group(1) if m else "n/a",
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "commit": cmd(["git", "-C", str(common.ROOT), "rev-parse", "--short", "HEAD"]),
    }


def fmt_t(s):
    if s is None or s != s:
        return "-"
    if s < 1e-3:
        return f"{s*1e6:.1f} us"
    if s < 1:
        return f"{s*1e3:.3g} ms"
    return f"{s:.3g} s"


def fmt_e(e):
    return "-" if e is None or e != e else f"{e:.1e}"


def fmt_i(v):
    return "-" if v is None else f"{v:,}"


def fmt_out(h):
    return "t_end only" if h == 0 else f"{h*1e3:g} ms"


def ok(b):
    return "**holds**" if b else "**does not hold**"


CHAINED_PER_TRIAL = 6


def floors(w, scen, rt, h_ref, pick, timed, cvode_rows, scipy_best, dense_per_point, fmi_per_point):
    """The least time the chain of right-hand sides leaves a run of a, set beside what three
    targets allow: >= 300x SciPy, solver work per evaluation <= 3x one evaluation, >= 10x CVODE
    on the 1 ms grid (with the per-point costs the verdicts measured, by (scenario, grid))."""
    cvode = {name: t for name, h, rtol, _, _, t in cvode_rows if rtol == rt and h == h_ref}
    rows = []
    for name in scen:
        a = pick(group="a", runner="Rust API auto", sc=name, rtol=rt, h=0.0)
        one = pick(group="a", runner=RHS_ALONE, sc=name)
        chained = pick(group="a", runner=RHS_CHAINED, sc=name)
        if not (a and one and chained and all(timed(r[0]) for r in (a, one, chained))):
            continue
        a, t1, tc = a[0], one[0]["median_s"], chained[0]["median_s"]
        rejected = re.search(r"rejected (\d+)", a["note"] or "")
        if not (a["steps"] and a["rhs_evals"] and rejected):
            continue
        trials = a["steps"] + int(rejected.group(1))
        floor = CHAINED_PER_TRIAL * trials * tc
        work = floor / a["rhs_evals"] - t1
        scipy = scipy_best.get(name)
        comm = b_floor = None
        key = (name, h_ref)
        if key in dense_per_point and key in fmi_per_point:
            comm = dense_per_point[key] + fmi_per_point[key]
            b_floor = floor + round(scen[name]["t_end"] / h_ref) * comm
        rows.append((name, trials, tc, floor, a["median_s"], work / t1, scipy, comm, b_floor, cvode.get(name)))
    if not rows:
        return
    w("### Floors: the chain of right-hand sides under three targets")
    w("")
    w(f"A trial step of DOPRI5 or Rodas5P evaluates at least {CHAINED_PER_TRIAL} right-hand sides, each at "
      "a state built from the result of the one before, and the next trial's states are built from its "
      "last slope and its step size. So a run of a, auto, to t_end takes at least "
      f"{CHAINED_PER_TRIAL} x (steps + rejected steps) chained evaluations, before any solve, error "
      "estimate or controller. The target on the solver's work per evaluation, set against that floor, "
      "is then missed before the solver does any work of its own where the column says more than 3x. A "
      "floor above SciPy / 300 puts the 300x target out of reach at this number of steps. On the 1 ms "
      "grid, b needs the floor plus its communication points, each the measured cost of a point served "
      "from dense output (a on the grid minus a to t_end) and of the FMI calls (b - a); a floor above "
      "CVODE / 10 puts the 10x target out of reach at this cost of a point.")
    w("")
    w("| scenario | trials | one evaluation chained | floor of a | a | work per evaluation at the floor | "
      "SciPy / 300 | one point's communication | floor of b, 1 ms | CVODE / 10, 1 ms |")
    w("|---|---|---|---|---|---|---|---|---|---|")
    for name, trials, tc, floor, t_a, work, scipy, comm, b_floor, cv in rows:
        w(f"| {name} | {fmt_i(trials)} | {tc/NS:.1f} ns | {fmt_t(floor)} | {fmt_t(t_a)} | {work:.2f}x | "
          f"{fmt_t(scipy / 300) if scipy else '-'} | {f'{comm/NS:.0f} ns' if comm else '-'} | "
          f"{fmt_t(b_floor) if b_floor else '-'} | {fmt_t(cv / 10) if cv else '-'} |")
    w("")


def cvode_table(w, scen, cfg, pick, timed, fastest_at_error):
    """Ours (b on a grid, a to t_end only) against native CVODE (i) at equal or smaller error."""
    if not pick(group="i"):
        return []
    h_ref = cfg["output_step"]
    w("## Ours against native CVODE (i) at equal or smaller error")
    w("")
    w("Ours: b, the FMU in Co-Simulation through the native loop, at each of its tolerances, on the 1 ms and "
      "0.1 ms grids; to t_end only (b has no such run) a, the Rust API auto, the integrator inside b's "
      "fmi2DoStep. CVODE: the fastest of its runs on the same grid, either Jacobian and any rtol of its "
      "ladder, whose error is <= ours (the rule of the targets below: the same error measure against the "
      "same reference, with a margin of 1e-7 relative); when none is that accurate, the fastest run, flagged "
      "'less accurate' (the ratio is then a lower bound). Ratio = CVODE's median / ours, where ours is "
      "the median of the runs of ours timed right after that CVODE configuration (5 runs, same grid and "
      f"rtol, after {cfg['serve_warm_up_s']:g} s of untimed runs; 'ours, same moments'), so that both are "
      "measured within seconds of each other; ours' median over its own group is given beside it.")
    w("")
    w("| scenario | output | ours | rtol | median | ours, same moments | error | CVODE at equal or smaller "
      "error | rtol | median | error | CVODE / ours |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|")
    picked = []
    rows = []
    for name in scen:
        for h in (h_ref, h_ref / 10, 0.0):
            for rtol in cfg["rtols"]:
                ours = (pick(group="a", runner="Rust API auto", sc=name, rtol=rtol, h=h) if h == 0
                        else pick(group="b", sc=name, rtol=rtol, h=h))
                if not ours or not timed(ours[0]):
                    continue
                o = ours[0]
                c, eq_err = fastest_at_error(pick(group="i", sc=name, h=h), o["error"])
                if c is None:
                    w(f"| {name} | {fmt_out(h)} | {o['group']} | {rtol:g} | {fmt_t(o['median_s'])} | | "
                      f"{fmt_e(o['error'])} | no CVODE run | | | | |")
                    continue
                picked.append(c)
                jac = c["runner"].split(", ")[-1]
                same = (c.get("ours_interleaved") or {}).get(repr(rtol))
                ratio = c["median_s"] / (same or o["median_s"])
                rows.append((name, h, rtol, ratio, eq_err, c["median_s"]))
                w(f"| {name} | {fmt_out(h)} | {o['group']} | {rtol:g} | {fmt_t(o['median_s'])} | {fmt_t(same)} | "
                  f"{fmt_e(o['error'])} | {jac}{'' if eq_err else ' (less accurate)'} | {c['rtol']:g} | "
                  f"{fmt_t(c['median_s'])} | {fmt_e(c['error'])} | {ratio:.3g} |")
    w("")
    if not picked:
        return rows
    w("Where CVODE's time goes, for the runs picked above: steps, fmi2GetDerivatives calls, Jacobians (with "
      "the FMU Jacobian one fmi2GetDirectionalDerivative call per state each), LU factorizations (CVODE's "
      "linear solver setups), Newton iterations and convergence failures, error test failures, and the "
      "median time per step (output and instantiation included).")
    w("")
    w("| scenario | output | CVODE run | rtol | steps | rhs evals | Jacobians | LU | Newton iters | conv fails | "
      "err test fails | per step |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|")
    seen = set()
    for c in picked:
        key = (c["scenario"], c["h_out"], c["runner"], c["rtol"])
        if key in seen:
            continue
        seen.add(key)
        w(f"| {c['scenario']} | {fmt_out(c['h_out'])} | {c['runner'].split(', ')[-1]} | {c['rtol']:g} | "
          f"{fmt_i(c['steps'])} | {fmt_i(c['rhs_evals'])} | {fmt_i(c['jac_evals'])} | {fmt_i(c.get('lin_setups'))} | "
          f"{fmt_i(c.get('nonlin_iters'))} | {fmt_i(c.get('nonlin_conv_fails'))} | {fmt_i(c.get('err_test_fails'))} | "
          f"{fmt_t(c['median_s'] / c['steps']) if c['steps'] else '-'} |")
    w("")
    return rows


def main():
    cfg = common.load_config()
    h_ref = cfg["output_step"]
    recs = load_records()
    scen = {s["name"]: s for s in cfg["scenarios"]}
    refs, ref_info = {}, {}
    ref_meta = common.OUT / "results" / "reference.json"
    if ref_meta.exists():
        for r in json.loads(ref_meta.read_text()):
            ref_info[r["scenario"]] = r
    for name, sc in scen.items():
        p = common.OUT / "reference" / f"{name}.f64"
        if p.exists():
            refs[name] = read(p, len(eq.STATE_NAMES[sc["system"]]))

    # errors
    for r in recs:
        r["error"] = float("nan")
        sc = scen.get(r["scenario"])
        # A run to t_end only is measured on its own trajectory when it has one on a grid
        # (`traj_h`); otherwise below, on its 1 ms twin.
        h = r.get("traj_h") or r["h_out"]
        if sc is None or r["scenario"] not in refs or not r.get("traj") or h == 0:
            continue
        try:
            r["error"] = error(read(r["traj"], r["n_states"]), refs[r["scenario"]], sc, h, h_ref)
        except (OSError, ValueError):
            pass
    for r in recs:
        if r["h_out"] == 0 and not r.get("traj_h"):
            twin = [q for q in recs if q["group"] == r["group"] and q["runner"] == r["runner"]
                    and q["scenario"] == r["scenario"] and q["rtol"] == r["rtol"] and q["h_out"] == h_ref]
            if twin:
                r["error"] = twin[0]["error"]
    recs = [r for r in recs if r["scenario"] in scen]

    def timed(r):
        return r["median_s"] is not None and r["median_s"] == r["median_s"]

    def pick(group=None, runner=None, sc=None, rtol=None, h=None, prefix=None):
        out = []
        for r in recs:
            if group and r["group"] != group:
                continue
            if runner and r["runner"] != runner:
                continue
            if prefix and not r["runner"].startswith(prefix):
                continue
            if sc and r["scenario"] != sc:
                continue
            if rtol is not None and r["rtol"] != rtol:
                continue
            if h is not None and r["h_out"] != h:
                continue
            out.append(r)
        return out

    def at_error(cands, err):
        """The timed candidates with error <= err and True; if there are none, all timed ones
        and False (a comparison with them is a lower bound)."""
        cands = [c for c in cands if timed(c)]
        good = [c for c in cands if c["error"] == c["error"] and c["error"] <= err * 1.0000001]
        return (good, True) if good else (cands, False)

    def fastest_at_error(cands, err):
        """Fastest timed candidate with error <= err; else fastest overall, flagged."""
        pool, eq_err = at_error(cands, err)
        return (min(pool, key=lambda c: c["median_s"]) if pool else None), eq_err

    lines = []
    w = lines.append
    info = machine()
    w("# Benchmarks")
    w("")
    w("Written by `bash scripts/bench.sh` (do not edit by hand). Ratios are between runs of the same")
    w("invocation on the same machine.")
    w("")
    w(f"- Machine: {info['cpu']}, {info['cores']} cores; load average at report time {info['load']}; {info['os']}")
    sundials = next((f"; SUNDIALS {r['sundials']} ({r.get('sundials_build', 'n/a')})" for r in recs
                     if r.get("sundials")), "")
    w(f"- Versions: {info['rustc']}; Python {info['python']}; NumPy {info['numpy']}; SciPy {info['scipy']}; "
      f"FMPy {info['fmpy']}; diffsol {info['diffsol']}{sundials}")
    w(f"- Date: {info['date']}; commit {info['commit']}")
    w(f"- Timing: median wall time over >= {common.reps()} runs (Rust runners: one warm-up, then at least "
      f"{common.reps()} runs and more up to 0.3 s; Python runners: SciPy's runs to t_end only continue up to "
      "1 s (at most 25 runs); a configuration whose first run exceeds "
      f"{common.slow_s():g} s is timed once and says so; runs beyond {common.limit_s():g} s are stopped and "
      "reported as not finished).")
    w("")
    w("## Method")
    w("")
    w("- a: `Integrator::integrate_to` through the Rust API on `Stage<N>` (every `Method`: auto, the explicit dopri5, the implicit method), "
      "either one call to t_end or one call per output point (1 ms, 0.1 ms), copying the state out (the grid runs "
      "alternate with runs to t_end, whose median is the base of the cost per output point). For the "
      "target against SciPy, a (auto, rtol 1e-6, to t_end) also runs 5 times right after each SciPy run to "
      f"t_end, in a helper process (`rust_api --serve`, after {cfg['serve_warm_up_s']:g} s of untimed runs): "
      "that ratio compares runs made at the same moments. "
      "'Rust API rhs alone' (not in the tables): one `Stage::rhs` call timed alone, in sweeps over the states of "
      "the auto run on the 1 ms grid, the unit of the target on the solver's work per evaluation; "
      "'Rust API rhs chained' the same calls, each at a state that depends on the result of the one before.")
    w("- b: the shipped `binaries/linux64/<id>.so` of the built FMU, loaded with dlopen; per run "
      "fmi2Instantiate, SetReal (parameters, rel_tol), SetupExperiment, Enter/ExitInitializationMode, then "
      "per communication point fmi2DoStep + one fmi2GetReal of all states, then Terminate/FreeInstance. "
      f"Its runs alternate with runs of a (auto) on the same grid, listed as '{INTERLEAVED}'; the target "
      "'b within 1.2x of a' compares those two, which a drift of the machine's speed slows alike. "
      "b - a, the FMI cost per point, is the median over the pairs of adjacent runs (b, then a) of their "
      "difference, divided by the number of points: a drift cancels within each pair.")
    w("- c: `fmpy.simulate_fmu` in Co-Simulation (FMU extracted once; output_interval = communication step).")
    w("- d: `fmpy.simulate_fmu` in Model Exchange with FMPy's CVode (BDF, dense finite-difference Jacobian), "
      "output every 1 ms; rhs evaluations counted as fmi2GetDerivatives calls in an extra untimed run.")
    w("- e: SciPy `solve_ivp` on a NumPy implementation written from the paper "
      "(`benchmarks/python/stage_equations.py`); Radau and LSODA get its analytic Jacobian; timed with "
      "`t_eval` on the 1 ms grid and without t_eval (t_end only). RK45 and Radau run at rtol 1e-6; LSODA, the "
      "fastest SciPy method on every scenario, on a ladder of rtol 1e-6 to 1e-10, so that the comparison at "
      "equal or smaller error has a run close to ours.")
    w("- f: diffsol (nalgebra dense LU) with the model's rhs and analytic Jacobian through `OdeBuilder::rhs_implicit` "
      "(the Jacobian-vector product J(x) v); BDF, ESDIRK34, TR-BDF2, Tsit45; `solve_dense` on the 1 ms grid or "
      "stepping to t_end; each on a ladder of rtol 1e-6 to 1e-10, as LSODA.")
    w("- i: the shipped `binaries/linux64/<id>.so` of the built FMU, loaded with dlopen by a native C "
      "Model Exchange master (`benchmarks/cvode/cvode_me.c`, driven by `benchmarks/python/cvode_runs.py`) on "
      "SUNDIALS CVODE: BDF, Newton, dense direct linear solver (SUNDenseMatrix + SUNLinSol_Dense), the Jacobian "
      "from fmi2GetDirectionalDerivative (one call per column; 'FMU Jacobian') or CVODE's difference quotients "
      "('DQ Jacobian'), atol_i = rtol * fmi2GetNominalsOfContinuousStates, stop time t_end; the models have no "
      "event indicators and no time events. Per run, timed inside the C program (CLOCK_MONOTONIC, one warm-up, "
      "then as the Rust runners): fmi2Instantiate, SetReal (the scenario's parameters, as b), SetupExperiment, "
      "Enter/ExitInitializationMode, NewDiscreteStates, EnterContinuousTimeMode, CVODE's setup, CVode to each "
      "output point (CV_NORMAL) or once to t_end, Terminate/FreeInstance. rhs evals = fmi2GetDerivatives "
      "calls (the difference quotients' included), jac/LU = Jacobian evaluations. On the ladder `cvode_rtols` "
      "of scenarios.json. A run to t_end only starts with a larger step than a run on a grid (CVODE's first "
      "step depends on the first output time), so its error comes from an untimed run with the same steps "
      "sampled on the 1 ms grid. Debian 12's libsundials-dev 6.4.1 is built without optimization (-O0 code); "
      "`BENCH_SUNDIALS=DIR` compiles the master against another SUNDIALS installation (the Versions line "
      "names the one used).")
    w("- Tolerances: every adaptive method gets the same rtol and atol_i = rtol * nominal_i "
      "(1 mm, 10 mm/s, f_C/sigma_0 for z, 1 mm s).")
    rname = next(iter(ref_info.values()))["runner"] if ref_info else "n/a"
    w(f"- Reference: {rname} (`benchmarks/src/bin/reference.rs`), on the 1 ms grid, computed once per run "
      "of the command.")
    w("- Error: " + " ".join(__doc__.split("Error:")[1].split("\n\n")[0].split()))
    w("")
    checks = {}
    cpath = common.OUT / "results" / "crosscheck.json"
    if cpath.exists():
        checks = json.loads(cpath.read_text())
    if checks:
        w("Independent check of the reference: SciPy Radau at rtol 1e-12 on the NumPy equations "
          "(cached in target/bench/crosscheck):")
        w("")
        for name, path in checks.items():
            if name in refs:
                e = error(read(path, refs[name].shape[1]), refs[name], scen[name], h_ref, h_ref)
                w(f"- {name}: max normalized difference {e:.1e}")
        w("")

    # tables
    w("## Results")
    w("")
    w("Speed-up = time of the fastest SciPy run with t_eval at 1 kHz (any tolerance) / time of the row.")
    w("")
    order = {"a": 0, "b": 1, "c": 2, "d": 3, "e": 4, "f": 5, "i": 6}
    for name, sc in scen.items():
        rows = [r for r in pick(sc=name) if r["runner"] not in (RHS_ALONE, RHS_CHAINED)]
        if not rows:
            continue
        w(f"### {name}: System {sc['system']}, {sc['t_end']:g} s"
          + (", " + ", ".join(f"{k} = {v:g}" for k, v in sc["params"].items()) if sc["params"] else ", defaults"))
        w("")
        if name in ref_info:
            ri = ref_info[name]
            w(f"Reference: {fmt_i(ri['steps'])} steps, {fmt_i(ri['rhs_evals'])} rhs evaluations, {fmt_t(ri['median_s'])}.")
            w("")
        sp = [r for r in pick(group="e", sc=name, h=h_ref) if timed(r)]
        best_sp = min((r["median_s"] for r in sp), default=None)
        w("| | runner | rtol | output | median | runs | steps | rhs evals | jac/LU | error | speed-up |")
        w("|---|---|---|---|---|---|---|---|---|---|---|")
        rows.sort(key=lambda r: (order.get(r["group"], 9), r["runner"], r["rtol"], r["h_out"] == 0, r["h_out"]))
        for r in rows:
            sp_ratio = f"{best_sp / r['median_s']:.3g}" if best_sp and timed(r) else "-"
            t = fmt_t(r["median_s"]) if timed(r) else (r["note"] or "-")
            w(f"| {r['group']} | {r['runner']} | {r['rtol']:g} | {fmt_out(r['h_out'])} | {t} | {len(r['times'])} | "
              f"{fmt_i(r['steps'])} | {fmt_i(r['rhs_evals'])} | {fmt_i(r['jac_evals'])} | {fmt_e(r['error'])} | {sp_ratio} |")
        w("")

    cvode_rows = cvode_table(w, scen, cfg, pick, timed, fastest_at_error)

    # targets
    w("## Targets")
    w("")
    rt = cfg["rtols"][0]
    w(f"Our runs at the default settings (auto, rtol {rt:g}) against the alternatives; "
      "'at equal or smaller error' picks the fastest alternative run whose error is <= ours, and when no run "
      "is that accurate, the fastest run (flagged 'less accurate': the ratio is then a lower bound).")
    w("")
    summary = []

    def verdict(label, results):
        held = all(h for h, _ in results) and results
        summary.append((label, bool(held)))
        w(f"**{label}: {'holds' if held else 'does not hold'}**")
        w("")
        for _, text in results:
            w(f"- {text}")
        w("")

    res = [(ratio >= 10, f"{name}, {fmt_out(h)}: CVODE / ours {ratio:.3g}"
            f"{'' if eq_err else ' (CVODE less accurate)'} (target >= 10x)")
           for name, h, rtol, ratio, eq_err, _ in cvode_rows if rtol == rt and h in (h_ref, 0.0)]
    if res:
        verdict("ours >= 10x native CVODE at equal or smaller error, 1 ms grid and t_end only (ratios of "
                "runs timed right after each other)", res)

    res = []
    scipy_best = {}
    for name in scen:
        a = pick(group="a", runner="Rust API auto", sc=name, rtol=rt, h=0.0)
        if not a or not timed(a[0]):
            res.append((False, f"{name}: no run of a"))
            continue
        a = a[0]
        # Each SciPy run to t_end was followed by runs of a (`a_interleaved_s`); the ratio of
        # those is the measure, and the comparator the SciPy run at equal or smaller error with
        # the smallest ratio (the fastest one, relative to a at the same moments).
        pool, eq_err = at_error(pick(group="e", sc=name, h=0.0), a["error"])
        for c in pool:
            c["a_same_time"] = c.get("a_interleaved_s") or a["median_s"]
            c["ratio"] = c["median_s"] / c["a_same_time"]
        if not pool:
            res.append((False, f"{name}: no SciPy run"))
            continue
        s = min(pool, key=lambda c: c["ratio"])
        scipy_best[name] = s["median_s"]
        ratio = s["ratio"]
        when = "timed after each run of the SciPy one" if s.get("a_interleaved_s") else "its own runs"
        res.append((ratio >= 100, f"{name}: a {fmt_t(s['a_same_time'])} (error {fmt_e(a['error'])}; {when}) vs {s['runner']} rtol {s['rtol']:g} {fmt_t(s['median_s'])} (error "
                    f"{fmt_e(s['error'])}{'' if eq_err else ', less accurate'}): {ratio:.3g}x (target >= 100x)"))
    verdict("a >= 100x faster than the fastest SciPy method at equal or smaller error (t_end only), every scenario", res)

    res = []
    for name, sc in scen.items():
        need = 50 if sc["system"] == "beta" else 10
        b = pick(group="b", sc=name, rtol=rt, h=h_ref)
        if not b or not timed(b[0]):
            res.append((False, f"{name}: no run of b"))
            continue
        b = b[0]
        s, eq_err = fastest_at_error(pick(group="e", sc=name, h=h_ref), b["error"])
        if s is None:
            res.append((False, f"{name}: no SciPy run"))
            continue
        ratio = s["median_s"] / b["median_s"]
        res.append((ratio >= need, f"{name}: b {fmt_t(b['median_s'])} (error {fmt_e(b['error'])}) vs {s['runner']} rtol "
                    f"{s['rtol']:g} with t_eval {fmt_t(s['median_s'])} (error {fmt_e(s['error'])}"
                    f"{'' if eq_err else ', less accurate'}): {ratio:.3g}x (target >= {need}x)"))
    verdict("b at 1 kHz >= 50x (beta) / >= 10x (alpha) faster than the fastest SciPy method with t_eval at 1 kHz", res)

    res = []
    dense_per_point = {}
    for name, sc in scen.items():
        end = pick(group="a", runner="Rust API auto", sc=name, rtol=rt, h=0.0)
        for h in (h_ref, h_ref / 10):
            g = pick(group="a", runner="Rust API auto", sc=name, rtol=rt, h=h)
            if not end or not g or not timed(end[0]) or not timed(g[0]):
                continue
            n = g[0]["n_out"] - 1
            # The runs to t_end only that alternated with the grid's, when recorded.
            t_end_s = g[0].get("end_interleaved_s") or end[0]["median_s"]
            per = (g[0]["median_s"] - t_end_s) / n
            dense_per_point[name, h] = per
            res.append((per <= 150 * NS, f"{name}, {h*1e3:g} ms: ({fmt_t(g[0]['median_s'])} - {fmt_t(t_end_s)}) / "
                        f"{n:,} points = {per/NS:.0f} ns per communication point (target <= 150 ns)"))
    verdict("a communication step served from dense output costs <= 150 ns (a on a grid minus a to t_end, runs "
            "alternating, per point)", res)

    res = []
    for name in scen:
        a = pick(group="a", runner="Rust API auto", sc=name, rtol=rt, h=0.0)
        if not a or not timed(a[0]):
            continue
        a = a[0]
        f, eq_err = fastest_at_error(pick(group="f", sc=name, h=0.0), a["error"])
        if f is None:
            res.append((False, f"{name}: no diffsol run"))
            continue
        ratio = f["median_s"] / a["median_s"]
        res.append((ratio >= 1.0, f"{name}: a {fmt_t(a['median_s'])} (error {fmt_e(a['error'])}) vs {f['runner']} rtol "
                    f"{f['rtol']:g} {fmt_t(f['median_s'])} (error {fmt_e(f['error'])}{'' if eq_err else ', less accurate'}): "
                    f"{ratio:.3g}x (target >= 1x)"))
    verdict("a no slower than the fastest diffsol solver at equal or smaller error (t_end only)", res)

    def b_and_a():
        """(scenario, grid, b, a) for each grid of b: the Rust API runs that alternated with b's
        in the same process (a drifting machine speed slows both alike), the separate a runs if
        those are missing."""
        for name in scen:
            for h in (h_ref, h_ref / 10):
                a = (pick(group="a", runner=INTERLEAVED, sc=name, rtol=rt, h=h)
                     or pick(group="a", runner="Rust API auto", sc=name, rtol=rt, h=h))
                b = pick(group="b", sc=name, rtol=rt, h=h)
                if a and b and timed(a[0]) and timed(b[0]):
                    yield name, h, b[0], a[0]

    def paired_difference(b, a):
        """The median of `b_i - a_i` over the runs of b and a that `time_pairs` made one right
        after the other: a drift of the machine's speed cancels in each pair, where the
        difference of the two medians keeps it (the medians of runs of 17 ms differ by more
        than the 0.25 ms of 25 ns x 10,000 points when the speed drifts by 2 %). The difference
        of the medians when the runs are not paired."""
        tb, ta = b.get("times") or [], a.get("times") or []
        if len(tb) == len(ta) and tb:
            return float(np.median(np.subtract(tb, ta)))
        return b["median_s"] - a["median_s"]

    res = []
    for name, h, b, a in b_and_a():
        n = b["n_out"] - 1
        bound = 1.2 * a["median_s"] + 150 * NS * n
        over = paired_difference(b, a) / n
        res.append((b["median_s"] <= bound, f"{name}, {h*1e3:g} ms: b {fmt_t(b['median_s'])} vs a {fmt_t(a['median_s'])} on "
                    f"the same grid: bound 1.2 a + 150 ns x {n:,} = {fmt_t(bound)}; b - a = {over/NS:.0f} ns per doStep"))
    verdict("b within 1.2x of a plus <= 150 ns per communication point (a on the same output grid, "
            "runs alternating)", res)

    res = []
    fmi_per_point = {}
    for name, h, b, a in b_and_a():
        n = b["n_out"] - 1
        over = paired_difference(b, a) / n
        fmi_per_point[name, h] = over
        res.append((over <= 25 * NS, f"{name}, {h*1e3:g} ms: median of b - a over "
                    f"{len(b['times'])} adjacent pairs of runs (b median {fmt_t(b['median_s'])}, a median "
                    f"{fmt_t(a['median_s'])}) / {n:,} points = {over/NS:.0f} ns"))
    verdict("the FMI cost of a communication point (fmi2DoStep + fmi2GetReal of the states, b - a "
            "over pairs of adjacent runs on the same grid) <= 25 ns", res)

    res = []
    for name in scen:
        one = pick(group="a", runner=RHS_ALONE, sc=name)
        if not one or not timed(one[0]):
            continue
        t1 = one[0]["median_s"]
        chained = pick(group="a", runner=RHS_CHAINED, sc=name)
        t_chain = chained[0]["median_s"] if chained and timed(chained[0]) else None
        for r in sorted(pick(group="a", runner="Rust API auto", sc=name, h=0.0), key=lambda r: -r["rtol"]):
            if not timed(r) or not r["rhs_evals"]:
                continue
            per_eval = r["median_s"] / r["rhs_evals"]
            work = per_eval - t1
            text = (f"{name}, rtol {r['rtol']:g}: ({fmt_t(r['median_s'])} - "
                    f"{fmt_i(r['rhs_evals'])} x {t1/NS:.1f} ns) / {fmt_i(r['rhs_evals'])} = "
                    f"{work/NS:.1f} ns per evaluation, {work/t1:.2f}x one evaluation")
            if t_chain:
                text += (f"; one evaluation chained {t_chain/NS:.1f} ns, and the run's {per_eval/NS:.1f} ns "
                         f"per evaluation is {per_eval/t_chain:.2f}x that")
            res.append((work <= 3 * t1, text))
    verdict("solver work per right-hand side evaluation <= 3x one evaluation (a, auto, t_end only; one "
            "evaluation timed alone at the states of the 1 ms run)", res)
    if any(pick(group="a", runner=RHS_CHAINED)):
        w("One evaluation alone is timed with the evaluations independent of each other, so that the "
          "processor overlaps them: that is their throughput. Chained, each evaluation's state depends "
          "on the result of the one before (`x_k + 0 f_(k-1)`, the zero hidden from the compiler), as "
          "each stage of a step depends on the slope before it: that is an evaluation's latency, the "
          "exponential and the division on its critical path, and an integrator pays it at every stage.")
        w("")

    floors(w, scen, rt, h_ref, pick, timed, cvode_rows, scipy_best, dense_per_point, fmi_per_point)

    w("## Summary")
    w("")
    for label, held in summary:
        w(f"- {label}: {ok(held)}")
    w("")
    masters = common.OUT / "masters.md"
    if masters.exists():
        w("## Masters that set values before every step")
        w("")
        w(MASTERS_TEXT)
        w("")
        w(masters.read_text().strip())
        w("")
    prof = common.OUT / "profile" / "summary.md"
    if prof.exists():
        stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(prof.stat().st_mtime))
        w("## Profile of b (callgrind)")
        w("")
        w(f"Made by `bash scripts/bench.sh --profile` (scripts/profile_cs.sh) at {stamp}.")
        w("")
        w(prof.read_text().strip())
        w("")
    text = "\n".join(lines) + "\n"
    (common.ROOT / "BENCHMARKS.md").write_text(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
