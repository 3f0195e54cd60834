"""Runs of the MotionStage FMUs through FMPy's Co-Simulation interface, for the figures, the
Dask sweep and their tests.

One `FmuRunner` loads an FMU once and runs it many times (fmi2Reset between runs). A run starts
from the paper's initial state (stage at rest at the origin, r = v_r t), steps with a fixed
communication step, records the tracking errors, and stops early (``ok = False``) when the FMU
reports an error or the error leaves ``divergence_limit`` - the way an unbounded oscillation
ends.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field

import numpy as np

DEFAULT_OUTPUTS = ("e", "e_dot", "e_b", "v_b", "v_t")


@dataclass
class Run:
    """Samples of one run; ``ok`` is False when it stopped before ``t_end``."""

    t: np.ndarray
    values: dict[str, np.ndarray]
    ok: bool
    lambda_max: float
    message: str = ""
    params: dict[str, float] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]


class FmuRunner:
    """An FMU extracted once, instantiated once, reset between runs."""

    def __init__(self, fmu_path: str, instance_name: str = "run"):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.path = fmu_path
        self.md = read_model_description(fmu_path)
        self.unzipdir = extract(fmu_path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.system = "beta" if "k_FI" in self.vr else "alpha"
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.fmu.instantiate()
        self.fresh = True

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        try:
            self.fmu.freeInstance()
        except Exception:
            pass
        shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def decide(self, params: dict[str, float], s: dict) -> dict:
        """Runs window by window until the verdict is certain (Judge); returns verdict, certain,
        t_decided, start_amplitude, amplitude, lambda_max."""
        fmu = self.fmu
        if not self.fresh:
            fmu.reset()
        self.fresh = False
        settings = dict(params)
        for k, v in (("rel_tol", s["rtol"]), ("max_step", s["max_step"])):
            if k in self.vr:
                settings.setdefault(k, v)
        fmu.setReal([self.vr[k] for k in settings], [float(v) for v in settings.values()])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        lam = fmu.getReal([self.vr["lambda_max"]])[0] if "lambda_max" in self.vr else float("nan")
        ref = [self.vr["e"]]
        per_window = round(s["window"] / s["sample_dt"])
        dt = s["window"] / per_window
        judge = Judge(s)
        e = last = fmu.getReal(ref)[0]
        lo = hi = e
        before = float("nan")
        step = 0
        while True:
            for _ in range(per_window):
                try:
                    fmu.doStep(currentCommunicationPoint=step * dt, communicationStepSize=dt)
                    e = fmu.getReal(ref)[0]
                except Exception:  # fmi2Error/Discard: the run ends here, as a divergence
                    e = float("nan")
                step += 1
                if not abs(e) <= s["divergence_limit"]:
                    return dict(verdict="grows", certain=True, t_decided=step * dt,
                                start_amplitude=judge.amps[0] if judge.amps else float("nan"),
                                amplitude=float("inf"), lambda_max=lam)
                peak = vertex(before, last, e)
                lo, hi = min(lo, e, peak), max(hi, e, peak)
                before, last = last, e
            got = judge.window_done(step * dt, hi - lo)
            if got is not None:
                return dict(verdict=got[0], certain=got[1], t_decided=step * dt, start_amplitude=judge.amps[0],
                            amplitude=judge.amps[-1], lambda_max=lam)
            lo = hi = e

    def run(
        self,
        params: dict[str, float],
        t_end: float,
        dt: float,
        outputs=DEFAULT_OUTPUTS,
        divergence_limit: float = 1.0,
        rel_tol: float | None = 1e-6,
        t_record: float = 0.0,
    ) -> Run:
        """Simulates ``t_end`` seconds; records samples with ``t >= t_record``."""
        fmu = self.fmu
        if not self.fresh:
            fmu.reset()
        self.fresh = False
        outputs = [o for o in outputs if o in self.vr]
        settings = dict(params)
        if rel_tol is not None and "rel_tol" in self.vr:
            settings.setdefault("rel_tol", rel_tol)
        names = [k for k in settings]
        unknown = [k for k in names if k not in self.vr]
        if unknown:
            raise KeyError(f"{os.path.basename(self.path)} has no variable(s) {unknown}")
        fmu.setReal([self.vr[k] for k in names], [float(settings[k]) for k in names])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        lam = float("nan")
        if "lambda_max" in self.vr:
            lam = fmu.getReal([self.vr["lambda_max"]])[0]
        refs = [self.vr[o] for o in outputs]
        n = int(round(t_end / dt))
        k0 = int(np.ceil(t_record / dt - 1e-9))
        t = np.arange(k0, n + 1) * dt
        data = np.full((len(t), len(refs)), np.nan)
        ok, message = True, ""
        row = 0
        if k0 == 0:
            data[0] = fmu.getReal(refs)
            row = 1
        e_index = outputs.index("e") if "e" in outputs else None
        for k in range(n):
            try:
                fmu.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            except Exception as exc:  # fmi2Error/Discard: the run ends here
                ok, message = False, f"stopped at t = {k * dt:.6g} s: {exc}"
                break
            if k + 1 >= k0:
                vals = fmu.getReal(refs)
                data[row] = vals
                row += 1
                if e_index is not None and not abs(vals[e_index]) <= divergence_limit:
                    ok, message = False, f"|e| > {divergence_limit} m at t = {(k + 1) * dt:.6g} s"
                    break
        values = {o: data[:row, i] for i, o in enumerate(outputs)}
        return Run(t=t[:row], values=values, ok=ok, lambda_max=lam, message=message, params=dict(params))


# The rule of the native verdict sweep (study/src/sweep.rs, `VerdictSettings::default()` and `Judge`);
# tests/python/test_sweep_dask.py checks that both give the same verdicts.
VERDICT_DEFAULTS = dict(window=0.25, sample_dt=5e-4, rtol=1e-6, max_step=1e-2, settle_ratio=1e-3, t_ref=0.5,
                        span=0.25, sustain_rate=0.05, t_sustain=0.5, divergence_limit=1.0)


def vertex(e0: float, e1: float, e2: float) -> float:
    """Extremum of the parabola through three equally spaced samples when the middle one is a
    local extremum, else the middle sample (src/sweep.rs, `vertex`)."""
    if (e1 - e0) * (e2 - e1) < 0.0:
        return e1 - (e2 - e0) * (e2 - e0) / (8.0 * (e0 - 2.0 * e1 + e2))
    return e1


def verdict_horizon(s: dict) -> float:
    """Cap of the simulated time: a decay at exactly sustain_rate settles by then."""
    return s["t_ref"] + s["span"] + np.log(1.0 / s["settle_ratio"]) / s["sustain_rate"]


class Judge:
    """Window-by-window verdict: settled below settle_ratio of the first window's peak-to-peak
    (decays), an envelope (largest window peak-to-peak over `span`) decaying at less than
    sustain_rate over the last t_sustain (persists; grows when it rose tenfold since t_ref), or
    the cap reached (persists, not certain)."""

    def __init__(self, s: dict):
        self.s = s
        self.per_span = max(1, round(s["span"] / s["window"]))
        self.per_sustain = max(1, round(s["t_sustain"] / s["window"]))
        self.t_max = s.get("t_max") or verdict_horizon(s)
        self.amps: list[float] = []
        self.env_ref = float("nan")
        self.decay_rate = float("nan")

    def envelope(self, end: int) -> float:
        return max([0.0] + self.amps[max(0, end - self.per_span):end])

    def window_done(self, t: float, amplitude: float):
        """None while undecided, else (verdict, certain)."""
        s = self.s
        self.amps.append(amplitude)
        if amplitude <= s["settle_ratio"] * self.amps[0]:
            return "decays", True
        k = len(self.amps)
        eps = 1e-9 * s["window"]
        if np.isnan(self.env_ref):
            if t + eps >= s["t_ref"]:
                self.env_ref = self.envelope(k)
        elif t + eps >= s["t_ref"] + s["t_sustain"]:
            env = self.envelope(k)
            self.decay_rate = float(np.log(self.envelope(k - self.per_sustain) / env) / s["t_sustain"])
            if self.decay_rate < s["sustain_rate"]:
                return ("grows" if env > 10.0 * self.env_ref else "persists"), True
        if t + eps >= self.t_max:
            return "persists", False
        return None


def peak_to_peak(x: np.ndarray) -> float:
    return float(np.max(x) - np.min(x)) if len(x) else float("nan")


def measure(run: Run, t_end: float, window: float) -> tuple[float, float]:
    """Peak-to-peak of e over [t_end - window, t_end] and over the window before, as the native
    sweep (study/src/sweep.rs) defines them; infinite when the run did not finish."""
    if not run.ok:
        return float("inf"), float("nan")
    t, e = run.t, run["e"]
    last = e[t >= t_end - window - 1e-12]
    prev = e[(t >= t_end - 2 * window - 1e-12) & (t < t_end - window - 1e-12)]
    return peak_to_peak(last), peak_to_peak(prev)


def fmu_from_bytes(data: bytes, name: str) -> str:
    """Writes FMU bytes to a private temporary file (for workers that do not share a disk)."""
    d = tempfile.mkdtemp(prefix="motion-stage-fmu-")
    path = os.path.join(d, name)
    with open(path, "wb") as f:
        f.write(data)
    return path
