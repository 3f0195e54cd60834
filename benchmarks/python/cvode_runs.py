"""(i) Our FMU's Model Exchange interface integrated by SUNDIALS CVODE in a native C master
(benchmarks/cvode/cvode_me.c, built by scripts/bench.sh): BDF, Newton, dense direct solver, the
Jacobian from fmi2GetDirectionalDerivative or from CVODE's difference quotients; rtol on the
ladder `cvode_rtols` of scenarios.json, atol_i = rtol * the FMU's nominal of state i.

This script only reads the model description (GUID, value references, the checks below) and
the scenario, and starts the C program once per configuration: the C program loads the shipped
library once, times its own runs (CLOCK_MONOTONIC, each from fmi2Instantiate to
fmi2FreeInstance as in group b) and writes the trajectory. Parameters are set exactly as
group b sets them (the scenario's `params` through fmi2SetReal before initialization); ME has
no `rel_tol` (that is the Co-Simulation integrator's), the tolerance goes to
fmi2SetupExperiment and to CVODE.

Grids: the 1 ms and 0.1 ms output grids (CVode to each point, CV_NORMAL), and t_end only (one
CVode call; its error from an untimed run with the same steps sampled on the 1 ms grid).

Right after each configuration, ours runs on the same grid at each of its tolerances (b, the
FMU's Co-Simulation loop, through `fmu_cs_native --serve`; to t_end only a, the Rust API auto,
through `rust_api --serve`), recorded with the configuration as `ours_interleaved` (rtol ->
median): the ratio CVODE / ours then compares runs made within seconds of each other, on a
machine whose speed drifts by up to 2x within minutes.
"""

import json
import os
import statistics
import subprocess
import sys

from fmpy import read_model_description

import common
import stage_equations as eq

IDS = {"alpha": "MotionStageAlpha", "beta": "MotionStageBeta"}
JACOBIANS = {"fmu": "CVODE ME native, FMU Jacobian", "dq": "CVODE ME native, DQ Jacobian"}


def fmu_dir(system):
    return os.environ.get("BENCH_FMU_DIR", str(common.OUT / "fmu")) + "/" + IDS[system]


def interface(system):
    """The command-line arguments of cvode_me that depend only on the FMU."""
    d = fmu_dir(system)
    md = read_model_description(d)
    if md.numberOfEventIndicators:
        sys.exit(f"{IDS[system]}: {md.numberOfEventIndicators} event indicators; cvode_me handles none")
    if not md.modelExchange or not md.modelExchange.providesDirectionalDerivative:
        sys.exit(f"{IDS[system]}: no Model Exchange with directional derivatives")
    states = [u.variable.derivative for u in md.derivatives]
    # The trajectory holds the continuous-state vector; the error measure expects this order.
    if [s.name for s in states] != eq.STATE_NAMES[system]:
        sys.exit(f"{IDS[system]}: state order {[s.name for s in states]} is not {eq.STATE_NAMES[system]}")
    variables = {v.name: v for v in md.modelVariables}
    args = [
        "--lib", f"{d}/binaries/linux64/{md.modelExchange.modelIdentifier}.so",
        "--guid", md.guid,
        "--resources", f"file://{d}/resources",
        "--states", ",".join(str(s.valueReference) for s in states),
        "--derivatives", ",".join(str(u.variable.valueReference) for u in md.derivatives),
    ]
    return args, variables


# Runs of ours timed right after each CVODE configuration.
OURS_RUNS = 5


def ours_interleaved(servers, sc, h, rtols):
    """rtol -> median wall time of ours on the grid `h` (0: to t_end only), timed now."""
    b, a = servers
    out = {}
    for rtol in rtols:
        if h > 0:
            times = b.times(f"{sc['name']} {rtol!r} {h!r} {OURS_RUNS}")
        else:
            times = a.times(f"{sc['name']} {OURS_RUNS} {rtol!r}")
        if times:
            out[repr(rtol)] = statistics.median(times)
    return out


def main():
    cfg = common.load_config()
    servers = (common.Server("fmu_cs_native"), common.Server("rust_api"))
    exe = os.environ.get("BENCH_CVODE_ME", str(common.OUT / "cvode_me"))
    rtols = cfg.get("cvode_rtols") or cfg["rtols"]
    h_ref = cfg["output_step"]
    fmus = {}
    records = []
    for sc in cfg["scenarios"]:
        system = sc["system"]
        if system not in fmus:
            fmus[system] = interface(system)
        base, variables = fmus[system]
        sets = []
        for name, value in sc["params"].items():
            v = variables[name]
            if v.type != "Real":
                sys.exit(f"{name} is {v.type}; cvode_me sets Reals only")
            sets += ["--set", f"{v.valueReference}={value!r}"]
        for jac, runner in JACOBIANS.items():
            for rtol in rtols:
                for h in (h_ref, h_ref / 10, 0.0):
                    label = f"  i {sc['name']:18s} {jac:3s} rtol {rtol:g} h {h:g}"
                    traj = common.OUT / "traj" / (common.slug("i", sc["name"], jac, rtol, h) + ".f64")
                    traj.parent.mkdir(parents=True, exist_ok=True)
                    args = [exe, *base, *sets, "--t-end", repr(sc["t_end"]), "--rtol", repr(rtol),
                            "--h-out", repr(h), "--jac", jac, "--reps", str(common.reps()),
                            "--traj", str(traj)]
                    if h == 0:
                        args += ["--sample", repr(h_ref)]
                    try:
                        p = subprocess.run(args, capture_output=True, text=True,
                                           timeout=common.limit_s() * (common.reps() + 2))
                        out = json.loads(p.stdout)
                    except subprocess.TimeoutExpired:
                        out = {"error": f"not finished within {common.limit_s():g} s per run"}
                    except json.JSONDecodeError:
                        out = {"error": f"exit status {p.returncode}: {p.stderr.strip()[-200:]}"}
                    if "error" in out:
                        records.append(common.record("i", runner, sc["name"], rtol, h, [], None, 0, 0,
                                                     note=f"failed: {out['error']}"))
                        print(f"{label}: failed: {out['error']}", flush=True)
                        continue
                    times = out.pop("times")
                    rec = common.record(
                        "i", runner, sc["name"], rtol, h, times, str(traj), out.pop("n_out"),
                        out.pop("n_states"),
                        steps=out.pop("steps"),
                        # fmi2GetDerivatives calls: CVODE's rhs evaluations and, with the DQ
                        # Jacobian, those of its difference quotients.
                        rhs_evals=out.pop("rhs_calls"),
                        jac_evals=out.pop("jac_evals"),
                        best_s=min(times),
                        note="dlopen of the shipped .so; CVODE BDF + dense LU, " + runner.split(", ")[1],
                        sundials_build=os.environ.get("BENCH_SUNDIALS_BUILD", "n/a"),
                        **out,
                    )
                    if h == 0:
                        rec["traj_h"] = h_ref
                    rec["ours_interleaved"] = ours_interleaved(servers, sc, h, cfg["rtols"])
                    records.append(rec)
                    print(f"{label}: {rec['median_s']*1e3:9.3f} ms ({rec['steps']} steps, "
                          f"{rec['rhs_evals']} rhs, {rec['jac_evals']} jac)", flush=True)
    for server in servers:
        server.close()
    common.write_results("i_cvode_me", records)


if __name__ == "__main__":
    main()
