"""(c) our FMU in Co-Simulation through FMPy, and (d) its Model Exchange interface through FMPy's
CVode (BDF, dense direct solver, atol = rtol * nominal as FMPy sets it).

Both use fmpy.simulate_fmu on the FMU extracted once to target/bench/fmu/<id> (unzipping is not
timed; the model description is read once). Each timed run instantiates, initializes, simulates
and frees. For (d) one extra untimed run counts fmi2GetDerivatives calls (rhs evaluations).
"""

import os
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu

import common
import stage_equations as eq

IDS = {"alpha": "MotionStageAlpha", "beta": "MotionStageBeta"}


def fmu_dir(system):
    return os.environ.get("BENCH_FMU_DIR", str(common.OUT / "fmu")) + "/" + IDS[system]


def simulate(sc, md, fmi_type, rtol, h, logger=None):
    start = dict(sc["params"])
    kw = {}
    if fmi_type == "CoSimulation":
        start["rel_tol"] = rtol
    else:
        kw["solver"] = "CVode"
    if logger is not None:
        kw["fmi_call_logger"] = logger
    return simulate_fmu(
        fmu_dir(sc["system"]),
        validate=False,
        start_time=0.0,
        stop_time=sc["t_end"],
        relative_tolerance=rtol,
        output_interval=h,
        fmi_type=fmi_type,
        start_values=start,
        output=eq.STATE_NAMES[sc["system"]],
        model_description=md,
        timeout=common.limit_s(),
        **kw,
    )


def states(res, system, t_end, h):
    y = np.column_stack([res[name] for name in eq.STATE_NAMES[system]])
    t = res["time"]
    g = common.grid(t_end, h)
    if len(t) != len(g) or not np.allclose(t, g, rtol=0, atol=1e-9):
        # ME results may hold extra rows (events); keep the grid rows.
        idx = np.searchsorted(t, g - 1e-9)
        y = y[np.clip(idx, 0, len(t) - 1)]
    return y, t


def main():
    cfg = common.load_config()
    n = common.reps()
    which = set(sys.argv[1:]) or {"c", "d"}
    mds = {}
    records = []
    for sc in cfg["scenarios"]:
        system = sc["system"]
        if system not in mds:
            mds[system] = read_model_description(fmu_dir(system))
        md = mds[system]
        for rtol in cfg["rtols"]:
            runs = []
            if "c" in which:
                h0 = cfg["output_step"]
                runs += [("c", "FMPy CS", "CoSimulation", h0)]
                # 0.1 ms steps cost seconds per run in FMPy: the first tolerance only by default.
                if common.full() or rtol == cfg["rtols"][0]:
                    runs += [("c", "FMPy CS", "CoSimulation", h0 / 10)]
            if "d" in which:
                runs += [("d", "FMPy ME CVode", "ModelExchange", cfg["output_step"])]
            for group, runner, fmi_type, h in runs:
                label = f"  {group} {sc['name']:18s} rtol {rtol:g} h {h:g}"
                out = {}

                def run():
                    out["res"] = simulate(sc, md, fmi_type, rtol, h)

                try:
                    times, _ = common.time_runs(run, n)
                except Exception as e:  # FMPy raises on timeout or an FMU error
                    records.append(
                        common.record(group, runner, sc["name"], rtol, h, [], None, 0, 0,
                                      note=f"failed: {e}")
                    )
                    print(f"{label}: failed: {e}", flush=True)
                    continue
                y, t = states(out["res"], system, sc["t_end"], h)
                extra = {}
                if group == "d":
                    calls = {"der": 0, "step": 0}

                    def log(msg):
                        if msg.startswith("fmi2GetDerivatives"):
                            calls["der"] += 1
                        elif msg.startswith("fmi2CompletedIntegratorStep"):
                            calls["step"] += 1

                    simulate(sc, md, fmi_type, rtol, h, logger=log)
                    extra = {"rhs_evals": calls["der"]}
                slow = len(times) == 1 and n > 1
                rec = common.record(
                    group, runner, sc["name"], rtol, h, times,
                    common.save_traj(common.slug(group, sc["name"], rtol, h), y),
                    y.shape[0], y.shape[1],
                    note=("simulate_fmu" + ("; 1 run (slow)" if slow else "")),
                    **extra,
                )
                records.append(rec)
                print(f"{label}: {rec['median_s']*1e3:9.1f} ms", flush=True)
    common.write_results("cd_fmpy" if which == {"c", "d"} else "_".join(sorted(which)) + "_fmpy", records)


if __name__ == "__main__":
    main()
