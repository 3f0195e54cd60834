//! Numerical validation of the linear analysis by simulation (Results section, Fig.
//! NumericalValidation): run the nonlinear system from the paper's initial state until the
//! transients have died out, then measure what is left of the tracking error.
//!
//! Two ways to judge a run: [`measure`] looks at fixed windows before a fixed `t_end`;
//! [`decide`] runs until the verdict is certain (settled, sustained or growing) and stops there,
//! so that slow decays get the time they need and oscillating cells stop early.
//!
//! Each cell of a 2-D parameter grid is one independent simulation, so a map is computed in
//! parallel with rayon in the current thread pool (wrap the call in `ThreadPool::install` to pick
//! the number of threads).

use nalgebra::SVector;
use std::fmt;
use std::io::{self, Write};

pub use crate::axis::{grid, Axis, AxisError};
use crate::maps::lambda_max_or_nan;
use motion_stage::model::{Alpha, Beta, Options, Params, StageModel, System};
use motion_stage::solver::{Integrator, Method, Settings, SolverError};

/// How long to simulate and how to judge what is left.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSettings {
    /// Simulated time [s]; the default initial state is at rest at the origin with `r = v_r t`.
    pub t_end: f64,
    /// Length of the final measurement window [s]; the window before it serves as comparison.
    pub window: f64,
    /// Sampling interval inside the two windows [s].
    pub sample_dt: f64,
    pub method: Method,
    pub rtol: f64,
    /// Largest internal step of the integrator [s].
    pub max_step: f64,
    /// Peak-to-peak error below which the state counts as settled at the fixed point [m].
    pub settled_amplitude: f64,
    /// The oscillation decays when the last window's amplitude is below this fraction of the
    /// previous window's.
    pub decay_ratio: f64,
    /// It grows when the last window's amplitude exceeds this multiple of the previous one's.
    pub growth_ratio: f64,
    /// A tracking error beyond this magnitude counts as unbounded [m]; stops the run early.
    pub divergence_limit: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            t_end: 4.0,
            window: 0.5,
            sample_dt: 1e-4,
            method: Method::Auto,
            rtol: 1e-6,
            max_step: 1e-3,
            settled_amplitude: 1e-9,
            decay_ratio: 0.5,
            growth_ratio: 1.5,
            divergence_limit: 1.0,
        }
    }
}

/// What the simulation says about the fixed point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The oscillation dies out: the trajectory converges to the fixed point.
    Decays,
    /// A sustained oscillation of roughly constant amplitude (limit cycle, stick-slip, chaos).
    Persists,
    /// The error grows, without bound or past `divergence_limit`.
    Grows,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Decays => "decays",
            Verdict::Persists => "persists",
            Verdict::Grows => "grows",
        }
    }
}

/// The steady-state oscillation of the tracking error `e = q_t - r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Peak-to-peak of `e` over the last window [m]; infinite when the run diverged.
    pub amplitude: f64,
    /// Peak-to-peak of `e` over the window before [m].
    pub previous_amplitude: f64,
    /// Peak-to-peak of the velocity error `e'` over the last window [m/s].
    pub velocity_amplitude: f64,
    /// Smallest `|v|` of the sliding body over the last window [m/s]: near 0 means stick-slip.
    pub min_sliding_speed: f64,
    pub verdict: Verdict,
}

/// One simulated time history: samples of `t`, `e`, `e'`, `e_b` (beta's bearing error) and the
/// sliding body's velocity `v` (alpha: `v_t`, beta: `v_b`; where the friction acts).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct History {
    pub t: Vec<f64>,
    pub e: Vec<f64>,
    pub e_dot: Vec<f64>,
    pub e_b: Vec<f64>,
    pub v: Vec<f64>,
}

/// Why a simulation could not run at all (an invalid parameter set).
#[derive(Clone, Debug, PartialEq)]
pub enum SweepError {
    Params(motion_stage::model::ParamError),
    Axis(AxisError),
    Settings(String),
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepError::Params(e) => write!(f, "{e}"),
            SweepError::Axis(e) => write!(f, "{e}"),
            SweepError::Settings(s) => write!(f, "bad sweep settings: {s}"),
        }
    }
}

impl std::error::Error for SweepError {}

impl SimSettings {
    fn check(&self) -> Result<(), SweepError> {
        let ok = self.t_end.is_finite()
            && self.window > 0.0
            && 2.0 * self.window <= self.t_end
            && self.sample_dt > 0.0
            && self.sample_dt <= self.window
            && self.rtol > 0.0
            && self.max_step > 0.0;
        if ok {
            Ok(())
        } else {
            Err(SweepError::Settings(format!(
                "need 0 < sample_dt <= window, 2 window <= t_end, rtol > 0, max_step > 0 \
                 (got {self:?})"
            )))
        }
    }
}

/// `[e, e', e_b, v]` of a stage at `(t, x)`.
fn errors<const N: usize, S: StageModel<N>>(s: &S, t: f64, x: &SVector<f64, N>) -> [f64; 4] {
    let o = s.outputs(t, x);
    [o.e, o.e_dot, o.e_b, x[S::V_INDEX]]
}

/// Runs `stage` from rest at the origin (the paper's `x*`) and calls `sample(t, [e, e', e_b, v])`
/// at `t_from, t_from + dt, ..., t_end`. Returns `false` when the run stopped early (solver
/// failure or `|e| > limit`).
fn run<const N: usize, S: StageModel<N>>(
    stage: &S,
    s: &SimSettings,
    t_from: f64,
    mut sample: impl FnMut(f64, [f64; 4]),
) -> bool {
    let mut settings = Settings::with_nominals(s.method, s.rtol, &stage.state_nominals());
    settings.max_step = s.max_step;
    settings.max_steps = u64::MAX;
    let mut integ = Integrator::new(settings, 0.0, SVector::<f64, N>::zeros());
    let n = ((s.t_end - t_from) / s.sample_dt).round() as usize;
    let step = |integ: &mut Integrator<N>, t: f64| -> Result<(), SolverError> {
        integ.integrate_to(stage, t)
    };
    if t_from > 0.0 && step(&mut integ, t_from).is_err() {
        return false;
    }
    for k in 0..=n {
        let t = if k == n {
            s.t_end
        } else {
            t_from + k as f64 * s.sample_dt
        };
        if t > integ.t() && step(&mut integ, t).is_err() {
            return false;
        }
        let e = errors(stage, t, &integ.state());
        if !e.iter().all(|v| v.is_finite()) || e[0].abs() > s.divergence_limit {
            return false;
        }
        sample(t, e);
    }
    true
}

/// [`run`] for the system named by `system`, after validating `p`.
fn run_system(
    system: System,
    p: &Params,
    s: &SimSettings,
    t_from: f64,
    sample: &mut dyn FnMut(f64, [f64; 4]),
) -> Result<bool, SweepError> {
    p.validate().map_err(SweepError::Params)?;
    Ok(match system {
        System::Alpha => run(&Alpha::new(*p, Options::default()), s, t_from, sample),
        System::Beta => run(&Beta::new(*p, Options::default()), s, t_from, sample),
    })
}

/// Min and max of `e` and `e'` over a window.
#[derive(Clone, Copy)]
struct Range {
    lo: [f64; 2],
    hi: [f64; 2],
}

impl Range {
    const EMPTY: Range = Range {
        lo: [f64::INFINITY; 2],
        hi: [f64::NEG_INFINITY; 2],
    };
    fn add(&mut self, v: [f64; 2]) {
        for ((lo, hi), x) in self.lo.iter_mut().zip(self.hi.iter_mut()).zip(v) {
            *lo = lo.min(x);
            *hi = hi.max(x);
        }
    }
    /// `max - min`; NaN for an empty window.
    fn span(&self, i: usize) -> f64 {
        if self.lo[i] > self.hi[i] {
            f64::NAN
        } else {
            self.hi[i] - self.lo[i]
        }
    }
}

/// Simulates `system` with parameters `p` and measures the steady-state oscillation of `e`.
pub fn measure(system: System, p: &Params, s: &SimSettings) -> Result<Measurement, SweepError> {
    s.check()?;
    let t_mid = s.t_end - s.window;
    let t_from = s.t_end - 2.0 * s.window;
    let mut prev = Range::EMPTY;
    let mut last = Range::EMPTY;
    let mut min_speed = f64::INFINITY;
    let mut collect = |t: f64, e: [f64; 4]| {
        if t < t_mid {
            prev.add([e[0], e[1]]);
        } else {
            last.add([e[0], e[1]]);
            min_speed = min_speed.min(e[3].abs());
        }
    };
    let finished = run_system(system, p, s, t_from, &mut collect)?;
    if !finished {
        return Ok(Measurement {
            amplitude: f64::INFINITY,
            previous_amplitude: prev.span(0),
            velocity_amplitude: f64::INFINITY,
            min_sliding_speed: 0.0,
            verdict: Verdict::Grows,
        });
    }
    let (a1, a2) = (prev.span(0), last.span(0));
    let verdict = if a2 <= s.settled_amplitude || a2 < s.decay_ratio * a1 {
        Verdict::Decays
    } else if a2 > s.growth_ratio * a1 {
        Verdict::Grows
    } else {
        Verdict::Persists
    };
    Ok(Measurement {
        amplitude: a2,
        previous_amplitude: a1,
        velocity_amplitude: last.span(1),
        min_sliding_speed: min_speed,
        verdict,
    })
}

/// Samples `e`, `e'`, `e_b` every `dt` from 0 to `t_end` (stops early on divergence).
pub fn simulate(
    system: System,
    p: &Params,
    t_end: f64,
    dt: f64,
    method: Method,
    rtol: f64,
) -> Result<History, SweepError> {
    let s = SimSettings {
        t_end,
        window: t_end / 2.0,
        sample_dt: dt,
        method,
        rtol,
        divergence_limit: f64::INFINITY,
        ..SimSettings::default()
    };
    s.check()?;
    let mut h = History::default();
    let mut collect = |t: f64, e: [f64; 4]| {
        h.t.push(t);
        h.e.push(e[0]);
        h.e_dot.push(e[1]);
        h.e_b.push(e[2]);
        h.v.push(e[3]);
    };
    run_system(system, p, &s, 0.0, &mut collect)?;
    Ok(h)
}

/// When a run's verdict counts as certain, for [`decide`] and [`sweep_verdicts`]: no fixed
/// horizon; each run goes on until it has settled, or until its envelope has stopped decaying.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerdictSettings {
    /// Length of one measurement window [s]; the peak-to-peak of `e` is taken per window.
    pub window: f64,
    /// Sampling interval inside the windows [s]; the peak between samples is interpolated
    /// (`vertex`), so 12 samples per period suffice.
    pub sample_dt: f64,
    pub method: Method,
    pub rtol: f64,
    /// Largest internal step of the integrator [s]: samples come from the dense output, so this
    /// only keeps single steps short against the fastest oscillations' periods.
    pub max_step: f64,
    /// Settled: a window's peak-to-peak is below this fraction of the first window's.
    pub settle_ratio: f64,
    /// The envelope (largest window peak-to-peak over `span`) is first taken at this time [s],
    /// after the start transient.
    pub t_ref: f64,
    /// Span of the envelope [s].
    pub span: f64,
    /// Sustained: the envelope decays at less than this rate [1/s] over the last `t_sustain`.
    pub sustain_rate: f64,
    /// Time over which the envelope's decay rate is measured [s]; the first verdict of a
    /// sustained oscillation comes at `t_ref + t_sustain`.
    pub t_sustain: f64,
    /// A tracking error beyond this magnitude counts as unbounded [m].
    pub divergence_limit: f64,
    /// Hard cap of the simulated time [s]; a run decaying at `sustain_rate` or faster has
    /// settled well before it (see [`VerdictSettings::horizon`]).
    pub t_max: f64,
}

impl Default for VerdictSettings {
    fn default() -> Self {
        let mut s = Self {
            window: 0.25,
            sample_dt: 5e-4,
            method: Method::Auto,
            rtol: 1e-6,
            max_step: 1e-2,
            settle_ratio: 1e-3,
            t_ref: 0.5,
            span: 0.25,
            sustain_rate: 0.05,
            t_sustain: 0.5,
            divergence_limit: 1.0,
            t_max: 0.0,
        };
        s.t_max = s.horizon();
        s
    }
}

impl VerdictSettings {
    /// The time a run needs to settle when its envelope decays at exactly `sustain_rate` from the
    /// first window on, plus the observation spans: the slowest decay the rule calls settled.
    pub fn horizon(&self) -> f64 {
        self.t_ref + self.span + (1.0 / self.settle_ratio).ln() / self.sustain_rate
    }

    fn check(&self) -> Result<(), SweepError> {
        let per_window = (self.window / self.sample_dt).round();
        let ok = self.window > 0.0
            && self.sample_dt > 0.0
            && per_window >= 1.0
            && self.rtol > 0.0
            && self.max_step > 0.0
            && self.settle_ratio > 0.0
            && self.settle_ratio < 1.0
            && self.span >= self.window
            && self.t_ref >= self.span
            && self.sustain_rate > 0.0
            && self.t_sustain >= self.span
            && self.divergence_limit > 0.0
            && self.t_max.is_finite()
            && self.t_max >= self.t_ref + self.t_sustain;
        if ok {
            Ok(())
        } else {
            Err(SweepError::Settings(format!(
                "need 0 < sample_dt <= window <= span <= t_ref, span <= t_sustain, \
                 0 < settle_ratio < 1, sustain_rate > 0, rtol > 0, max_step > 0, \
                 divergence_limit > 0, t_ref + t_sustain <= t_max < inf (got {self:?})"
            )))
        }
    }
}

/// What [`decide`] found, and when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    pub verdict: Verdict,
    /// `false` only when the run hit `t_max` still decaying but not settled.
    pub certain: bool,
    /// Simulated time when the verdict was reached [s].
    pub t_decided: f64,
    /// Peak-to-peak of `e` over the first window [m].
    pub start_amplitude: f64,
    /// Peak-to-peak of `e` over the last window [m] (infinite when the run diverged).
    pub amplitude: f64,
    /// Decay rate of the envelope over the last `t_sustain` [1/s] (negative: growing; NaN
    /// before it was first measured).
    pub decay_rate: f64,
}

/// Window-by-window state of [`decide`]'s rule.
struct Judge {
    s: VerdictSettings,
    per_span: usize,
    per_sustain: usize,
    /// Peak-to-peak of `e` per window.
    amps: Vec<f64>,
    env_ref: f64,
    decision: Option<Decision>,
    decay_rate: f64,
}

impl Judge {
    fn new(s: VerdictSettings) -> Self {
        Self {
            per_span: (s.span / s.window).round().max(1.0) as usize,
            per_sustain: (s.t_sustain / s.window).round().max(1.0) as usize,
            s,
            amps: Vec::new(),
            env_ref: f64::NAN,
            decision: None,
            decay_rate: f64::NAN,
        }
    }

    /// Largest window peak-to-peak over the span that ends with window `end` (exclusive).
    fn envelope(&self, end: usize) -> f64 {
        let from = end.saturating_sub(self.per_span);
        self.amps[from..end].iter().fold(0.0, |m, &a| m.max(a))
    }

    fn decide(&mut self, t: f64, verdict: Verdict, certain: bool) {
        self.decision = Some(Decision {
            verdict,
            certain,
            t_decided: t,
            start_amplitude: self.amps.first().copied().unwrap_or(f64::NAN),
            amplitude: self.amps.last().copied().unwrap_or(f64::NAN),
            decay_rate: self.decay_rate,
        });
    }

    /// Takes the peak-to-peak of the window ending at `t`; returns `true` once decided.
    fn window_done(&mut self, t: f64, amplitude: f64) -> bool {
        self.amps.push(amplitude);
        let s = self.s;
        if amplitude <= s.settle_ratio * self.amps[0] {
            self.decide(t, Verdict::Decays, true);
            return true;
        }
        let k = self.amps.len();
        let eps = 1e-9 * s.window;
        if self.env_ref.is_nan() {
            if t + eps >= s.t_ref {
                self.env_ref = self.envelope(k);
            }
        } else if t + eps >= s.t_ref + s.t_sustain {
            // Decay rate of the envelope over the last t_sustain.
            let env = self.envelope(k);
            self.decay_rate = (self.envelope(k - self.per_sustain) / env).ln() / s.t_sustain;
            if self.decay_rate < s.sustain_rate {
                let v = if env > 10.0 * self.env_ref {
                    Verdict::Grows
                } else {
                    Verdict::Persists
                };
                self.decide(t, v, true);
                return true;
            }
        }
        if t + eps >= s.t_max {
            self.decide(t, Verdict::Persists, false);
            return true;
        }
        false
    }
}

/// Simulates `system` from the paper's start until its verdict is certain: settled below
/// `settle_ratio` of the start's peak-to-peak (decays), an oscillation whose envelope has
/// stopped decaying (persists; grows when it rose tenfold), or `|e|` past `divergence_limit`
/// (grows).
pub fn decide(system: System, p: &Params, s: &VerdictSettings) -> Result<Decision, SweepError> {
    s.check()?;
    p.validate().map_err(SweepError::Params)?;
    match system {
        System::Alpha => Ok(decide_stage(&Alpha::new(*p, Options::default()), s)),
        System::Beta => Ok(decide_stage(&Beta::new(*p, Options::default()), s)),
    }
}

fn decide_stage<const N: usize, S: StageModel<N>>(stage: &S, s: &VerdictSettings) -> Decision {
    let mut settings = Settings::with_nominals(s.method, s.rtol, &stage.state_nominals());
    settings.max_step = s.max_step;
    settings.max_steps = u64::MAX;
    let mut integ = Integrator::new(settings, 0.0, SVector::<f64, N>::zeros());
    let per_window = (s.window / s.sample_dt).round() as usize;
    let mut judge = Judge::new(*s);
    let e0 = stage.outputs(0.0, &integ.state()).e;
    let (mut lo, mut hi) = (e0, e0);
    // The two samples before the newest one, for the extremum between them.
    let (mut before, mut last) = (f64::NAN, e0);
    for window in 0usize.. {
        let t0 = window as f64 * s.window;
        for k in 1..=per_window {
            let t = t0 + k as f64 * s.window / per_window as f64;
            let e = match integ.integrate_to(stage, t) {
                Ok(()) => stage.outputs(t, &integ.state()).e,
                Err(_) => f64::NAN,
            };
            if e.is_nan() || e.abs() > s.divergence_limit {
                judge.amps.push(f64::INFINITY);
                judge.decide(t, Verdict::Grows, true);
                break;
            }
            let peak = vertex(before, last, e);
            lo = lo.min(e).min(peak);
            hi = hi.max(e).max(peak);
            (before, last) = (last, e);
        }
        if judge.decision.is_some() || judge.window_done(t0 + s.window, hi - lo) {
            break;
        }
        // The next window starts at this one's last sample.
        (lo, hi) = (last, last);
    }
    judge.decision.unwrap_or_else(|| unreachable!())
}

/// The extremum of the parabola through three equally spaced samples when the middle one is a
/// local extremum, else the middle sample: the peak between samples, so that a window's
/// peak-to-peak is nearly exact at a few samples per period (a sine sampled 12 times per period
/// loses 3.4 % of its amplitude at worst, the vertex 0.17 %). Where the samples are not from a
/// smooth curve the vertex moves at most a quarter of the larger sample-to-sample change.
fn vertex(e0: f64, e1: f64, e2: f64) -> f64 {
    if (e1 - e0) * (e2 - e1) < 0.0 {
        e1 - (e2 - e0) * (e2 - e0) / (8.0 * (e0 - 2.0 * e1 + e2))
    } else {
        e1
    }
}

/// One cell of a verdict map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerdictCell {
    pub a: f64,
    pub b: f64,
    /// `None` for an invalid parameter set.
    pub decision: Option<Decision>,
    /// Largest real part at the slipping equilibrium [1/s] (NaN where the analysis has none).
    pub lambda_max: f64,
}

/// [`decide`] for every `(a, b)` of the grid (`b` fastest) in parallel in the current rayon pool.
pub fn sweep_verdicts(
    system: System,
    base: &Params,
    a: &Axis,
    b: &Axis,
    s: &VerdictSettings,
) -> Result<Vec<VerdictCell>, SweepError> {
    s.check()?;
    Ok(grid(base, a, b, |x, y, p| VerdictCell {
        a: x,
        b: y,
        decision: decide(system, p, s).ok(),
        lambda_max: lambda_max_or_nan(system, p),
    }))
}

/// Writes `<a>,<b>,verdict,certain,t_decided,start_amplitude,amplitude,lambda_max` with a header
/// line (verdict `invalid` and NaNs for an invalid cell).
pub fn write_verdict_csv(
    mut w: impl Write,
    a: &Axis,
    b: &Axis,
    cells: &[VerdictCell],
) -> io::Result<()> {
    writeln!(
        w,
        "{},{},verdict,certain,t_decided,start_amplitude,amplitude,lambda_max",
        a.name, b.name
    )?;
    for c in cells {
        let (v, certain, t, a0, amp) =
            c.decision
                .map_or(("invalid", 0, f64::NAN, f64::NAN, f64::NAN), |d| {
                    (
                        d.verdict.name(),
                        d.certain as u8,
                        d.t_decided,
                        d.start_amplitude,
                        d.amplitude,
                    )
                });
        writeln!(
            w,
            "{:e},{:e},{v},{certain},{t:e},{a0:e},{amp:e},{:e}",
            c.a, c.b, c.lambda_max
        )?;
    }
    Ok(())
}

/// Of the cells outside a one-cell band around the analytic boundary (a cell is in the band
/// when it or one of its 8 neighbours has the other sign of `lambda_max`), the share where the
/// simulated verdict (decays or not) agrees with the analytic one (`lambda_max < 0`), and how
/// many cells were compared. Cells without a decision or a `lambda_max` are left out. `nb` is
/// the length of the `b` axis (`b` varies fastest).
pub fn agreement(cells: &[VerdictCell], nb: usize) -> (f64, usize) {
    if nb == 0 || !cells.len().is_multiple_of(nb) {
        return (f64::NAN, 0);
    }
    let na = cells.len() / nb;
    let stable = |i: usize, j: usize| -> Option<bool> {
        let l = cells[i * nb + j].lambda_max;
        (!l.is_nan()).then_some(l < 0.0)
    };
    let (mut agree, mut total) = (0usize, 0usize);
    for i in 0..na {
        for j in 0..nb {
            let (Some(here), Some(d)) = (stable(i, j), cells[i * nb + j].decision) else {
                continue;
            };
            let mut in_band = false;
            for di in -1i64..=1 {
                for dj in -1i64..=1 {
                    let (ii, jj) = (i as i64 + di, j as i64 + dj);
                    if ii < 0 || jj < 0 || ii >= na as i64 || jj >= nb as i64 {
                        continue;
                    }
                    if stable(ii as usize, jj as usize).is_some_and(|s| s != here) {
                        in_band = true;
                    }
                }
            }
            if in_band {
                continue;
            }
            total += 1;
            agree += usize::from((d.verdict == Verdict::Decays) == here);
        }
    }
    (agree as f64 / total as f64, total)
}

/// One cell of a map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    pub a: f64,
    pub b: f64,
    /// Peak-to-peak of `e` over the final window [m] (infinite: diverged; NaN: invalid cell).
    pub amplitude: f64,
    /// Largest real part at the slipping equilibrium [1/s] (NaN where the analysis has none).
    pub lambda_max: f64,
    pub verdict: Option<Verdict>,
}

/// Simulates every `(a, b)` of the grid (`b` varies fastest) in parallel in the current rayon
/// pool; other parameters come from `base`. An invalid cell gives NaN, not an error, so one bad
/// corner does not sink a map.
pub fn sweep(system: System, base: &Params, a: &Axis, b: &Axis, s: &SimSettings) -> Vec<Cell> {
    grid(base, a, b, |x, y, p| {
        let m = measure(system, p, s).ok();
        Cell {
            a: x,
            b: y,
            amplitude: m.map_or(f64::NAN, |m| m.amplitude),
            lambda_max: lambda_max_or_nan(system, p),
            verdict: m.map(|m| m.verdict),
        }
    })
}

/// Writes `<a>,<b>,amplitude,lambda_max` with a header line.
pub fn write_csv(mut w: impl Write, a: &Axis, b: &Axis, cells: &[Cell]) -> io::Result<()> {
    writeln!(w, "{},{},amplitude,lambda_max", a.name, b.name)?;
    for c in cells {
        writeln!(
            w,
            "{:e},{:e},{:e},{:e}",
            c.a, c.b, c.amplitude, c.lambda_max
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds `amp(t)` window by window into the rule; returns the decision.
    fn judge(amp: impl Fn(f64) -> f64) -> Decision {
        let s = VerdictSettings::default();
        let mut j = Judge::new(s);
        for k in 1.. {
            let t = k as f64 * s.window;
            if j.window_done(t, amp(t)) {
                return j.decision.unwrap();
            }
        }
        unreachable!()
    }

    #[test]
    fn rule_waits_for_a_slow_decay_to_settle() {
        let s = VerdictSettings::default();
        // Decaying at 0.1 1/s: settles after ln(1e3)/0.1 = 69 s, long after any fixed horizon.
        let d = judge(|t| 1e-5 * (-0.1 * t).exp());
        assert_eq!(d.verdict, Verdict::Decays);
        assert!(d.certain);
        let want = (1.0 / s.settle_ratio).ln() / 0.1 + s.window;
        assert!((d.t_decided - want).abs() <= s.window, "{d:?}");
        // The slowest decay the rule follows still settles before the cap.
        let d = judge(|t| 1e-5 * (-1.01 * s.sustain_rate * t).exp());
        assert_eq!(d.verdict, Verdict::Decays, "{d:?}");
        assert!(d.t_decided <= s.t_max);
    }

    #[test]
    fn rule_calls_sustained_and_growing_oscillations_early() {
        let s = VerdictSettings::default();
        let first = s.t_ref + s.t_sustain;
        // A transient that decays into a limit cycle.
        let d = judge(|t| 2e-6 + 1e-5 * (-20.0 * t).exp());
        assert_eq!((d.verdict, d.certain), (Verdict::Persists, true), "{d:?}");
        assert!(d.t_decided <= first + 2.0 * s.window, "{d:?}");
        // A decay slower than sustain_rate counts as sustained.
        let d = judge(|t| 1e-5 * (-0.5 * s.sustain_rate * t).exp());
        assert_eq!(d.verdict, Verdict::Persists, "{d:?}");
        let d = judge(|t| 1e-9 * (5.0 * t).exp());
        assert_eq!(d.verdict, Verdict::Grows, "{d:?}");
        assert!((d.t_decided - first).abs() < 1e-9, "{d:?}");
    }

    #[test]
    fn vertex_recovers_the_peak_between_samples() {
        // A unit sine sampled 12 times per period at phases that miss the peaks by up to half a
        // sample: the samples lose up to 3.4 % of the peak, the vertex at most 0.2 %. (At exactly
        // half a sample two samples tie and neither is a strict extremum: left out.)
        let th = std::f64::consts::TAU / 12.0;
        for k in 1..20 {
            let ph = (k as f64 / 20.0 - 0.5) * th;
            let [a, b, c] = [ph - th, ph, ph + th].map(f64::cos);
            let raw_err = 1.0 - b;
            let err = (1.0 - vertex(a, b, c)).abs();
            assert!(
                err <= 2e-3 && err <= raw_err.max(1e-15),
                "phase {ph}: {err} vs {raw_err}"
            );
            // Minima likewise.
            assert!((vertex(-a, -b, -c) + 1.0).abs() <= 2e-3);
        }
        // Not an extremum (monotone or flat samples): the middle sample.
        assert_eq!(vertex(0.0, 1.0, 2.0), 1.0);
        assert_eq!(vertex(0.0, 0.0, 1.0), 0.0);
        assert_eq!(vertex(f64::NAN, 1.0, 0.0), 1.0);
        // A kink (no smooth curve): the vertex moves at most a quarter of the larger change.
        let v = vertex(0.0, 1.0, 0.9);
        assert!(v > 1.0 && v - 1.0 <= 0.25 * 1.0, "{v}");
    }

    #[test]
    fn agreement_leaves_out_the_band_and_counts_disagreements() {
        let d = |v| {
            Some(Decision {
                verdict: v,
                certain: true,
                t_decided: 1.0,
                start_amplitude: 1.0,
                amplitude: 0.0,
                decay_rate: 0.0,
            })
        };
        // 1 x 6 strip: stable, stable, stable | unstable, unstable, unstable.
        let mut cells: Vec<VerdictCell> = (0..6)
            .map(|j| VerdictCell {
                a: 0.0,
                b: j as f64,
                decision: d(if j < 3 {
                    Verdict::Decays
                } else {
                    Verdict::Persists
                }),
                lambda_max: if j < 3 { -1.0 } else { 1.0 },
            })
            .collect();
        assert_eq!(agreement(&cells, 6), (1.0, 4));
        // A wrong verdict inside the band does not count, one outside does.
        cells[2].decision = d(Verdict::Grows);
        assert_eq!(agreement(&cells, 6), (1.0, 4));
        cells[0].decision = d(Verdict::Persists);
        assert_eq!(agreement(&cells, 6), (0.75, 4));
    }

    #[test]
    fn bad_settings_are_rejected() {
        let v = VerdictSettings {
            span: 2.0,
            ..VerdictSettings::default()
        };
        assert!(decide(System::Beta, &Params::default(), &v).is_err());
        let v = VerdictSettings {
            t_max: 0.1,
            ..VerdictSettings::default()
        };
        assert!(decide(System::Beta, &Params::default(), &v).is_err());
        let s = SimSettings {
            window: 3.0,
            ..SimSettings::default()
        };
        assert!(measure(System::Alpha, &Params::default(), &s).is_err());
    }
}
