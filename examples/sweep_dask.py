#!/usr/bin/env python3
"""Numerical-validation sweep through the FMU on a Dask cluster, for grids that outgrow one machine.

Runs one FMU simulation per grid cell with FMPy on a ``dask.distributed`` cluster: a LocalCluster
by default, or the cluster whose scheduler address is given with ``--scheduler``. Writes the same
CSV as the native sweep (``cargo run --release -p study --example sweep``): ``<a>,<b>,amplitude,lambda_max``,
``b`` varying fastest, amplitude = peak-to-peak of the tracking error e [m] over the final window
(``inf`` when the run diverged), lambda_max [1/s] from the FMU's calculated parameter.

    python examples/sweep_dask.py --system beta \\
        --map k_i:1e4:1e7:40:log --map k_p:1e3:1e6:40:log --set k_d=200 \\
        --t-end 4 --window 0.5 --out map.csv
    python examples/sweep_dask.py ... --scheduler tcp://10.0.0.5:8786
    python examples/sweep_dask.py --system beta --until-certain \\
        --map k_i:1e4:1e7:200:log --map k_p:1e3:1e6:200:log --set k_d=200 --out verdicts.csv

``--until-certain`` runs each cell until its verdict is certain, with the rule of the native
``sweep --until-certain`` (fmu_runs.Judge), and writes the native verdict CSV's columns
``<a>,<b>,verdict,certain,t_decided,start_amplitude,amplitude,lambda_max``.

The FMU file is sent to the workers with the tasks, so remote workers need only Python with
fmpy and numpy, not this repository.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "figures"))
import fmu_runs  # noqa: E402

DEFAULTS = dict(t_end=4.0, window=0.5, sample_dt=1e-4, rtol=1e-6, max_step=1e-3, divergence_limit=1.0)
KNOWN = ["m_t", "m_b", "f_S", "f_C", "v_s", "sigma_0", "sigma_1", "sigma_2", "k_FI", "c_FI",
         "k_p", "k_i", "k_d", "v_r"]


def parse_axis(spec: str):
    """`name:lo:hi:n:lin|log`, the grammar of the native sweep's --map."""
    f = spec.split(":")
    if len(f) != 5 or f[0] not in KNOWN:
        raise argparse.ArgumentTypeError(f"'{spec}' is not name:lo:hi:n:lin|log")
    name, lo, hi, n, kind = f[0], float(f[1]), float(f[2]), int(f[3]), f[4]
    if n < 1:
        raise argparse.ArgumentTypeError(f"'{spec}': n must be >= 1")

    def lin(a, b):
        return [a if n == 1 else a + (b - a) * k / (n - 1) for k in range(n)]

    if kind in ("lin", "linear"):
        return name, lin(lo, hi)
    if kind == "log" and lo > 0 and hi > 0:
        return name, [10.0 ** v for v in lin(math.log10(lo), math.log10(hi))]
    raise argparse.ArgumentTypeError(f"'{spec}': kind must be lin or log (log needs lo, hi > 0)")


def _runner(fmu_bytes: bytes, fmu_name: str):
    """The worker's FmuRunner for this FMU: extracted and instantiated once per worker process
    (kept on the dask Worker object, which outlives the tasks)."""
    key = hashlib.sha256(fmu_bytes).hexdigest()
    try:
        from distributed import get_worker

        holder = get_worker()
    except (ImportError, ValueError):
        holder = sys.modules[__name__]
    cache = getattr(holder, "_motion_stage_runners", None)
    if cache is None:
        cache = {}
        setattr(holder, "_motion_stage_runners", cache)
    if key not in cache:
        path = fmu_runs.fmu_from_bytes(fmu_bytes, fmu_name)
        cache[key] = fmu_runs.FmuRunner(path, instance_name=f"sweep-{os.getpid()}")
    return cache[key]


def simulate_cell(fmu_bytes: bytes, fmu_name: str, params: dict, settings: dict) -> tuple[float, float]:
    """Runs one cell on a worker: (amplitude [m], lambda_max [1/s])."""
    runner = _runner(fmu_bytes, fmu_name)
    p = dict(params)
    if "max_step" in runner.vr:
        p.setdefault("max_step", settings["max_step"])
    t_end, window = settings["t_end"], settings["window"]
    run = runner.run(p, t_end, settings["sample_dt"], outputs=("e",),
                     divergence_limit=settings["divergence_limit"], rel_tol=settings["rtol"],
                     t_record=t_end - 2 * window)
    amplitude, _ = fmu_runs.measure(run, t_end, window)
    return amplitude, run.lambda_max


def decide_cell(fmu_bytes: bytes, fmu_name: str, params: dict, settings: dict) -> dict:
    """Runs one cell on a worker until its verdict is certain."""
    return _runner(fmu_bytes, fmu_name).decide(params, settings)


def fmt(x: float) -> str:
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(float(x))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--system", choices=["alpha", "beta"], default="beta")
    ap.add_argument("--map", dest="maps", action="append", type=parse_axis, required=True,
                    help="name:lo:hi:n:lin|log (give two)")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="name=value")
    ap.add_argument("--t-end", type=float, default=DEFAULTS["t_end"])
    ap.add_argument("--window", type=float, default=DEFAULTS["window"])
    ap.add_argument("--sample-dt", type=float, default=None, help=f"default: the mode's ({DEFAULTS['sample_dt']:g} "
                    f"with a fixed horizon, {fmu_runs.VERDICT_DEFAULTS['sample_dt']:g} until certain)")
    ap.add_argument("--rtol", type=float, default=None, help=f"default: the mode's ({DEFAULTS['rtol']:g} "
                    f"with a fixed horizon, {fmu_runs.VERDICT_DEFAULTS['rtol']:g} until certain)")
    ap.add_argument("--max-step", type=float, default=None, help=f"default: the mode's ({DEFAULTS['max_step']:g} "
                    f"with a fixed horizon, {fmu_runs.VERDICT_DEFAULTS['max_step']:g} until certain)")
    ap.add_argument("--fmu", help="FMU file (default target/fmu/MotionStage<System>.fmu)")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster worker processes (default: cores)")
    ap.add_argument("--out", help="CSV file (default: stdout)")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--until-certain", action="store_true",
                    help="run each cell until its verdict is certain (no fixed horizon)")
    ap.add_argument("--verdict-window", type=float, default=fmu_runs.VERDICT_DEFAULTS["window"])
    args = ap.parse_args(argv)
    mode_defaults = fmu_runs.VERDICT_DEFAULTS if args.until_certain else DEFAULTS
    for key in ("sample_dt", "rtol", "max_step"):
        if getattr(args, key) is None:
            setattr(args, key, mode_defaults[key])
    if len(args.maps) != 2:
        ap.error("give exactly two --map axes")
    if not (0 < args.sample_dt <= args.window and 2 * args.window <= args.t_end):
        ap.error("need 0 < sample-dt <= window and 2 window <= t-end")
    base = {}
    for kv in args.sets:
        k, sep, v = kv.partition("=")
        if not sep or k not in KNOWN:
            ap.error(f"--set '{kv}': unknown parameter or not name=value")
        base[k] = float(v)
    fmu_path = args.fmu or os.path.join(
        HERE, "..", "target", "fmu", "MotionStageAlpha.fmu" if args.system == "alpha" else "MotionStageBeta.fmu")
    with open(fmu_path, "rb") as f:
        fmu_bytes = f.read()
    settings = dict(t_end=args.t_end, window=args.window, sample_dt=args.sample_dt, rtol=args.rtol,
                    max_step=args.max_step, divergence_limit=DEFAULTS["divergence_limit"])
    task = simulate_cell
    if args.until_certain:
        settings = dict(fmu_runs.VERDICT_DEFAULTS, window=args.verdict_window, sample_dt=args.sample_dt,
                        rtol=args.rtol, max_step=args.max_step)
        task = decide_cell
    (an, av), (bn, bv) = args.maps
    cells = [(a, b) for a in av for b in bv]

    import cloudpickle
    from dask.distributed import Client, LocalCluster, as_completed

    # Ship this script's code and the helper module by value: workers need not have either.
    cloudpickle.register_pickle_by_value(fmu_runs)
    if __name__ != "__main__":
        cloudpickle.register_pickle_by_value(sys.modules[__name__])

    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    t0 = time.time()
    try:
        fmu_future = client.scatter(fmu_bytes, broadcast=True)
        name = os.path.basename(fmu_path)
        futures = [client.submit(task, fmu_future, name, {**base, an: a, bn: b}, settings, pure=False)
                   for a, b in cells]
        index = {f.key: i for i, f in enumerate(futures)}
        results = [None] * len(futures)
        done = as_completed(futures)
        if not args.no_progress:
            from tqdm import tqdm
            done = tqdm(done, total=len(futures), desc=f"{args.system} {an}-{bn}", unit="cell", file=sys.stderr)
        for fut in done:
            results[index[fut.key]] = fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    dt = time.time() - t0
    workers = args.workers or os.cpu_count()
    print(f"sweep_dask: {len(cells)} cells in {dt:.1f} s ({dt / len(cells) * 1e3:.1f} ms wall per cell, "
          f"{dt * workers / len(cells) * 1e3:.1f} ms per cell and worker, {workers} workers)", file=sys.stderr)
    if args.until_certain:
        lines = [f"{an},{bn},verdict,certain,t_decided,start_amplitude,amplitude,lambda_max"]
        lines += [f"{fmt(a)},{fmt(b)},{r['verdict']},{int(r['certain'])},{fmt(r['t_decided'])},"
                  f"{fmt(r['start_amplitude'])},{fmt(r['amplitude'])},{fmt(r['lambda_max'])}"
                  for (a, b), r in zip(cells, results)]
        results = [(r["amplitude"], r["lambda_max"]) for r in results]
    else:
        lines = [f"{an},{bn},amplitude,lambda_max"]
        lines += [f"{fmt(a)},{fmt(b)},{fmt(r[0])},{fmt(r[1])}" for (a, b), r in zip(cells, results)]
    text = "\n".join(lines) + "\n"
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return np.array([r[0] for r in results])


if __name__ == "__main__":
    main()
