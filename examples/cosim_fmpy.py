"""Co-simulate the motion-stage FMUs with FMPy.

    cargo run --release -p fmu-build          # builds target/fmu/*.fmu
    .venv/bin/python examples/cosim_fmpy.py   # (the venv that scripts/test.sh creates)
    .venv/bin/python examples/cosim_fmpy.py --plot out.png   # needs matplotlib

Part 1 runs the paper's default scenario (r = v_r t, v_r = 10 mm/s, 2 s) for both systems with
fmpy.simulate_fmu in Co-Simulation. Part 2 drives System beta step by step with FMU2Slave:
an external point-to-point reference given as inputs r, r_dot, r_ddot, and a gain retuned
between two communication steps.
"""

import argparse
import sys
from pathlib import Path

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

FMU_DIR = Path(__file__).resolve().parents[1] / "target" / "fmu"


def default_runs():
    results = {}
    for system in ("Alpha", "Beta"):
        fmu = FMU_DIR / f"MotionStage{system}.fmu"
        res = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=2.0, output_interval=1e-3,
                           output=["q_t", "v_t", "e", "F_friction", "F_control"])
        results[system] = res
        print(f"System {system.lower()}: default run, 0 .. 2 s")
        print("   t [s]    q_t [mm]   e [um]   F_friction [N]  F_control [N]")
        for t in (0.01, 0.05, 0.1, 0.5, 1.0, 2.0):
            i = int(round(t / 1e-3))
            row = res[i]
            print(f"  {row['time']:5.2f}  {row['q_t'] * 1e3:9.4f}  {row['e'] * 1e6:8.3f}"
                  f"  {row['F_friction']:12.4f}  {row['F_control']:12.4f}")
    return results


def point_to_point_beta():
    fmu = FMU_DIR / "MotionStageBeta.fmu"
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    items = next(v for v in md.modelVariables if v.name == "reference_source").declaredType.items
    external = int(next(i.value for i in items if i.name == "external"))
    unzipdir = extract(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="beta")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.setInteger([vr["reference_source"]], [external])
    slave.enterInitializationMode()
    slave.exitInitializationMode()

    distance, duration = 5e-3, 0.3  # 5 mm in 0.3 s, quintic S-curve
    h, t = 1e-3, 0.0
    print("\nSystem beta: 5 mm point-to-point move from Python inputs")
    for k in range(600):
        tau = min(max(t / duration, 0.0), 1.0)
        r = distance * tau**3 * (10 - 15 * tau + 6 * tau**2)
        r_dot = distance * 30 * tau**2 * (1 - tau) ** 2 / duration if tau < 1 else 0.0
        r_ddot = distance * 60 * tau * (1 - tau) * (1 - 2 * tau) / duration**2 if tau < 1 else 0.0
        slave.setReal([vr["r"], vr["r_dot"], vr["r_ddot"]], [r, r_dot, r_ddot])
        if k == 400:  # a tunable gain, retuned between two steps
            slave.setReal([vr["k_d"], vr["k_p"]], [300.0, 3e4])
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t = (k + 1) * h
        if (k + 1) % 100 == 0:
            q_t, e, lam = slave.getReal([vr["q_t"], vr["e"], vr["lambda_max"]])
            print(f"  t = {t:4.2f} s  q_t = {q_t * 1e3:7.4f} mm  e = {e * 1e6:8.3f} um"
                  f"  lambda_max = {lam:8.3f} 1/s")
    slave.terminate()
    slave.freeInstance()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plot", metavar="PNG", help="save a plot of the default runs")
    args = ap.parse_args()
    if not (FMU_DIR / "MotionStageAlpha.fmu").is_file():
        sys.exit(f"no FMUs in {FMU_DIR}: run `cargo run --release -p fmu-build` first")
    results = default_runs()
    point_to_point_beta()
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        for system, res in results.items():
            ax[0].plot(res["time"], res["e"] * 1e6, label=f"System {system.lower()}")
            ax[1].plot(res["time"], res["F_friction"], label=f"System {system.lower()}")
        ax[0].set_ylabel("tracking error e [um]")
        ax[1].set_ylabel("friction force [N]")
        ax[1].set_xlabel("time [s]")
        ax[0].legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"\nplot written to {args.plot}")


if __name__ == "__main__":
    main()
