"""FMPy co-simulation workload for scripts/leakcheck.sh (run under valgrind).

Exercises both FMUs in Co-Simulation and Model Exchange through FMPy: full simulate_fmu runs,
then repeated instantiate / initialize / step / FMU-state get-set-serialize / free cycles, and a
few refused calls (error paths allocate log messages). Usage: leak_driver.py FMU_DIR [CYCLES]
"""

import os
import shutil
import sys
from ctypes import c_double

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave, FMU2Model


def cycles(path, n):
    md = read_model_description(path)
    unzipdir = extract(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    try:
        for k in range(n):
            cs = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                           modelIdentifier=md.coSimulation.modelIdentifier,
                           instanceName=f"leak{k}")
            cs.instantiate(loggingOn=bool(k % 2))
            cs.setupExperiment(startTime=0.0)
            cs.enterInitializationMode()
            cs.setReal([vr["k_p"]], [2.1e4])
            cs.exitInitializationMode()
            t = 0.0
            for _ in range(20):
                cs.doStep(currentCommunicationPoint=t, communicationStepSize=1e-3)
                t += 1e-3
            state = cs.getFMUstate()
            blob = cs.serializeFMUstate(state)
            cs.doStep(currentCommunicationPoint=t, communicationStepSize=1e-3)
            cs.setFMUstate(state)
            cs.freeFMUstate(state)
            state2 = cs.deSerializeFMUstate(blob)
            cs.setFMUstate(state2)
            cs.freeFMUstate(state2)
            # Refused calls: unknown value reference, corrupted state buffer.
            for bad in (lambda: cs.setReal([987654], [1.0]),
                        lambda: cs.deSerializeFMUstate(bytes(blob[:-3]))):
                try:
                    bad()
                except Exception:
                    pass
            cs.terminate()
            cs.freeInstance()

            me = FMU2Model(guid=md.guid, unzipDirectory=unzipdir,
                           modelIdentifier=md.modelExchange.modelIdentifier,
                           instanceName=f"leakme{k}")
            me.instantiate()
            me.setupExperiment(startTime=0.0)
            me.enterInitializationMode()
            me.exitInitializationMode()
            me.enterContinuousTimeMode()
            nx = md.numberOfContinuousStates
            dx = (c_double * nx)()
            me.getDerivatives(dx, nx)
            me.terminate()
            me.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)


def main():
    fmu_dir = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    for name in ("MotionStageAlpha", "MotionStageBeta"):
        path = os.path.join(fmu_dir, name + ".fmu")
        for fmi_type in ("CoSimulation", "ModelExchange"):
            r = simulate_fmu(path, fmi_type=fmi_type, stop_time=0.05, output_interval=1e-3)
            print(f"{name} {fmi_type}: {len(r)} rows, q_t(end) = {r['q_t'][-1]:.6e}")
        cycles(path, n)
        print(f"{name}: {n} FMPy instantiate/step/state/free cycles done")


if __name__ == "__main__":
    main()
