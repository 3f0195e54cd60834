//! Integrators for any [`OdeSystem`] with a fixed-size state. Nothing here knows of friction.
//!
//! - [`Method::Explicit`]: Dormand-Prince 5(4) with FSAL, PI step size control and its 4th-order
//!   dense output, whose mid-step defect also checks each step (robust at kinks of `f`).
//! - [`Method::Implicit`]: Rodas5P, an L-stable, stiffly accurate Rosenbrock method of order
//!   5(4) with the analytic Jacobian (one inverse of the iteration matrix per step; Jacobian and
//!   `df/dt` reused after a rejected step) and a 4th-order dense output, checked by its filtered
//!   mid-step defect.
//! - [`Method::Auto`]: DOPRI5 while the problem is not stiff, Rodas5P while it is (the rule is
//!   documented on [`Integrator`]).
//!
//! `rtol`/`atol` aim at the global error (see [`Settings`]). Everything lives on the stack: no
//! allocation per step (tests/solver_alloc.rs counts them).

mod dopri5;
mod rodas5p;

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::fmt;

use crate::ode::OdeSystem;

/// Which integration method `integrate_to` uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Method {
    /// Starts explicit, switches to the implicit method when stiffness is detected and back
    /// (the rule is documented on [`Integrator`]).
    #[default]
    Auto,
    /// Dormand-Prince 5(4).
    Explicit,
    /// Rodas5P: L-stable Rosenbrock method of order 5 with the analytic Jacobian.
    Implicit,
}

impl Method {
    /// All methods, in the order of the FMU's `solver` enumeration (1-based there).
    pub const ALL: [Method; 3] = [Method::Auto, Method::Explicit, Method::Implicit];

    /// The name used by the FMU's enumeration item and on command lines.
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Explicit => "dopri5",
            Method::Implicit => "rodas5p",
        }
    }

    /// One-line description for documentation and the modelDescription.
    pub fn description(self) -> &'static str {
        match self {
            Method::Auto => "explicit, switching to implicit while the problem is stiff",
            Method::Explicit => "Dormand-Prince 5(4), adaptive, explicit",
            Method::Implicit => {
                "Rodas5P, L-stable Rosenbrock method of order 5 using the analytic Jacobian"
            }
        }
    }
}

/// Integrator settings. `atol` is per component (from the state nominals times `rtol`, usually).
///
/// `rtol` and `atol` are targets for the global error, not the local error per step: each method
/// keeps its local error estimate below a fraction of them (see `LOCAL_TOL_FRACTION` in the
/// method modules), chosen so that the paper's runs, lightly damped oscillations over hundreds of
/// periods among them, stay within 10 `rtol` of their signal ranges.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings<const N: usize> {
    pub method: Method,
    pub rtol: f64,
    pub atol: SVector<f64, N>,
    /// Largest internal step; `f64::INFINITY` for no limit.
    #[serde(with = "serde_f64")]
    pub max_step: f64,
    /// Most internal steps one `integrate_to` call may take.
    pub max_steps: u64,
}

impl<const N: usize> Settings<N> {
    /// `rtol` with `atol_i = rtol * nominal_i`.
    pub fn with_nominals(method: Method, rtol: f64, nominals: &SVector<f64, N>) -> Self {
        Self {
            method,
            rtol,
            atol: nominals * rtol,
            max_step: f64::INFINITY,
            max_steps: 1_000_000,
        }
    }
}

/// Counters since the integrator was created or reset.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stats {
    pub steps: u64,
    pub rejected_steps: u64,
    pub rhs_evals: u64,
    pub jacobian_evals: u64,
    pub lu_decompositions: u64,
    pub method_switches: u64,
    /// `integrate_to` calls answered from the dense output of an already accepted step.
    pub served_from_dense_output: u64,
    /// Accepted steps taken by the implicit method (the rest of `steps` are explicit).
    pub implicit_steps: u64,
}

/// Why `integrate_to` stopped. The last accepted state is kept in every case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolverError {
    /// The right-hand side or the state became NaN or infinite.
    NonFinite { t: f64 },
    /// The step size fell below the time resolution at `t`.
    StepTooSmall { t: f64, h: f64 },
    /// More than `max_steps` steps in one call.
    TooManySteps { t: f64, max_steps: u64 },
    /// `t_end` lies before the current time or is not finite.
    InvalidTarget { t: f64, t_end: f64 },
}

impl fmt::Display for SolverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SolverError::NonFinite { t } => write!(f, "non-finite state or derivative at t = {t}"),
            SolverError::StepTooSmall { t, h } => {
                write!(f, "step size {h} below the time resolution at t = {t}")
            }
            SolverError::TooManySteps { t, max_steps } => {
                write!(
                    f,
                    "more than {max_steps} steps in one call, stopped at t = {t}"
                )
            }
            SolverError::InvalidTarget { t, t_end } => {
                write!(f, "cannot integrate from t = {t} to t_end = {t_end}")
            }
        }
    }
}

impl std::error::Error for SolverError {}

/// Which of the two methods takes the next step (in [`Method::Auto`], the one chosen by the
/// stiffness rule).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Active {
    Explicit,
    Implicit,
}

impl Active {
    fn method(self) -> Method {
        match self {
            Active::Explicit => Method::Explicit,
            Active::Implicit => Method::Implicit,
        }
    }
}

/// Continuous extension of the last accepted step `[t0, t0 + h]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Dense<const N: usize> {
    kind: Active,
    t0: f64,
    h: f64,
    c: [SVector<f64, N>; 5],
}

impl<const N: usize> Dense<N> {
    #[inline]
    fn eval(&self, t: f64) -> SVector<f64, N> {
        let s = (t - self.t0) / self.h;
        match self.kind {
            Active::Explicit => dopri5::eval(&self.c, s),
            Active::Implicit => rodas5p::eval(&self.c, s),
        }
    }
}

/// Jacobian and `df/dt` at the internal point, reused by every trial step from there (after a
/// rejection only the LU is redone). Never outlives the point, so it is not serialized.
#[derive(Clone, Debug)]
struct JacCache<const N: usize> {
    valid: bool,
    jac: SMatrix<f64, N, N>,
    f_t: SVector<f64, N>,
}

/// A cache: equal whatever it holds, so that a restored integrator equals the original.
impl<const N: usize> PartialEq for JacCache<N> {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl<const N: usize> Default for JacCache<N> {
    fn default() -> Self {
        Self {
            valid: false,
            jac: SMatrix::zeros(),
            f_t: SVector::zeros(),
        }
    }
}

// Step size control of DOPRI5 (Hairer's defaults): PI controller with beta = 0.04.
const SAFE: f64 = 0.9;
const PI_BETA: f64 = 0.04;
const PI_EXPO: f64 = 0.2 - PI_BETA * 0.75;
/// DOPRI5 keeps `FAC_MIN <= h_new / h <= FAC_MAX` (Hairer's FAC1, FAC2).
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// After a rejected trial whose stages crossed a kink of `f` (where `f` is continuous but its
/// derivative jumps, LuGre's `|v|`), both methods shrink the step as `err^(-1/2)`: the local
/// error of such a trial is of order `h^2` whatever the method's order, and the usual
/// `err^(-1/5)` of both shrinks too little, so that a crossing took up to five rejections in a
/// row, each shrinking by only 10 to 20%.
const KINK_EXPO: f64 = 0.5;
// Rodas5P: growth at most 6, shrink at most 5 per step, Gustafsson's predictive controller.
const R_FAC_MIN: f64 = 1.0 / 6.0;
const R_FAC_MAX: f64 = 5.0;

// Stiffness rule of [`Method::Auto`], see [`Integrator`].
const STIFF_H_LAMBDA: f64 = 2.8;
const STIFF_HITS: u32 = 15;
/// While no step was found stiff, only every `STIFF_SAMPLE`-th DOPRI5 step is tested.
const STIFF_SAMPLE: u64 = 8;
const NONSTIFF_RESET: u32 = 6;
const EXPLICIT_H_RHO: f64 = 2.0;
const EXPLICIT_HITS: u32 = 10;

/// One step attempt: its size, end, the size proposed before cutting it, the call's target.
#[derive(Clone, Copy)]
struct Step {
    h: f64,
    t_new: f64,
    h_prop: f64,
    t_end: f64,
}

/// Largest step size ever proposed: keeps `t + h` finite on solutions the methods integrate
/// exactly (where the step would grow without bound).
const H_LIMIT: f64 = 1e100;

/// An integrator with its whole state (step size, method, history): serde-serializable so that a
/// restored run continues bit-for-bit (with `serde_json`, enable its `float_roundtrip`).
///
/// It keeps two points: the user's point [`Integrator::t`], [`Integrator::state`] (the last
/// `t_end` reached) and the internal point of the last accepted step, at or after it. A call
/// whose `t_end` lies within the last accepted step is answered from that step's dense output
/// without stepping ([`Stats::served_from_dense_output`]); the run goes on from the internal
/// point, so the steps taken do not depend on how often one asks. After
/// [`Integrator::invalidate`] the next call starts from the user's point and cuts its last step
/// to land on `t_end` exactly, since the system is likely to change there again.
///
/// [`Method::Auto`] rule: it starts with DOPRI5. On every 8th DOPRI5 step, and on every step
/// once one was found stiff, it estimates `h |lambda| = h ||f(x1) - f(x6)|| / ||x1 - x6||` from
/// the two last stages (both at `t + h`; Hairer's DOPRI5 test, weighted norms, sampled as his
/// code does with NSTIFF). When that exceeds 2.8 (the stability boundary is about 3.3 in the
/// left half plane, and a step held at it by the controller gives estimates of 2.9 to 3.3: the
/// step is limited by stability, not accuracy) on 15 tested steps without 6 consecutive tested
/// steps below it in between, it switches to Rodas5P. While on Rodas5P it estimates
/// the spectral radius `rho` of the Jacobian by two power iterations per step (warm-started);
/// when the step Rodas5P proposes satisfies `h rho < 2` on 10 consecutive accepted steps (an
/// explicit step of that size would be stable), it switches back to DOPRI5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Integrator<const N: usize> {
    settings: Settings<N>,
    t: f64,
    x: SVector<f64, N>,
    stats: Stats,
    /// Internal point: end of the last accepted step (or the start point), with `f(tn, xn)`.
    tn: f64,
    xn: SVector<f64, N>,
    fxn: SVector<f64, N>,
    f_valid: bool,
    dense: Option<Dense<N>>,
    /// Proposed next step size; 0 until the first call chooses one.
    h: f64,
    active: Active,
    /// Set by `invalidate`: the next call restarts from `(t, x)`.
    restart: bool,
    // Step size controller memory.
    err_old: f64,
    h_old: f64,
    first_step: bool,
    rejected_last: bool,
    // Stiffness rule counters and the power iteration vector.
    stiff_hits: u32,
    nonstiff_hits: u32,
    explicit_hits: u32,
    power: SVector<f64, N>,
    #[serde(skip)]
    jac: JacCache<N>,
}

impl<const N: usize> Integrator<N> {
    pub fn new(settings: Settings<N>, t0: f64, x0: SVector<f64, N>) -> Self {
        Self {
            settings,
            t: t0,
            x: x0,
            stats: Stats::default(),
            tn: t0,
            xn: x0,
            fxn: SVector::zeros(),
            f_valid: false,
            dense: None,
            h: 0.0,
            active: match settings.method {
                Method::Implicit => Active::Implicit,
                Method::Auto | Method::Explicit => Active::Explicit,
            },
            restart: false,
            err_old: 1e-4,
            h_old: 0.0,
            first_step: true,
            rejected_last: false,
            stiff_hits: 0,
            nonstiff_hits: 0,
            explicit_hits: 0,
            power: power_start(),
            jac: JacCache::default(),
        }
    }

    /// Current time (the last `t_end` reached).
    pub fn t(&self) -> f64 {
        self.t
    }

    /// State at [`Integrator::t`].
    pub fn state(&self) -> SVector<f64, N> {
        self.x
    }

    pub fn settings(&self) -> &Settings<N> {
        &self.settings
    }

    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The method that takes the next step: `Explicit` or `Implicit` (for `Auto`, the one the
    /// stiffness rule chose).
    pub fn active_method(&self) -> Method {
        self.active.method()
    }

    /// The step size the next step will try (0 before the first call).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Starts over from `(t, x)` with the same settings: forgets step size, history and counters.
    pub fn reset(&mut self, t: f64, x: SVector<f64, N>) {
        *self = Self::new(self.settings, t, x);
    }

    /// Replaces the state at the current time (keeps the step size and the counters).
    pub fn set_state(&mut self, x: SVector<f64, N>) {
        self.x = x;
        self.invalidate();
    }

    /// New settings from the current point on (keeps the step size and the counters).
    pub fn set_settings(&mut self, settings: Settings<N>) {
        if settings.method != self.settings.method {
            self.active = match settings.method {
                Method::Implicit => Active::Implicit,
                Method::Explicit => Active::Explicit,
                Method::Auto => self.active,
            };
        }
        self.settings = settings;
        self.invalidate();
    }

    /// The system changed at the current time (a parameter, the state): the next call restarts
    /// from the current state instead of continuing an accepted step, with a fresh step size
    /// controller memory (the step size and the method are kept).
    pub fn invalidate(&mut self) {
        self.restart = true;
        self.reset_controller();
    }

    /// An input jumped at the current time while the state stays continuous (only `f` jumps):
    /// the next call restarts from the current state like after [`Integrator::invalidate`],
    /// but the step size controller's memory carries over with the step size, the method and
    /// the stiffness counters, all still valid for the same trajectory.
    pub fn input_changed(&mut self) {
        self.restart = true;
    }

    /// Integrates to exactly `t_end` (`t()` becomes `t_end` bit for bit). On error, `t()` and
    /// `state()` are the last accepted point (not before the previous `t()`), and a further call
    /// continues from there.
    pub fn integrate_to<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t_end: f64,
    ) -> Result<(), SolverError> {
        if !t_end.is_finite() || !self.t.is_finite() || t_end < self.t {
            return Err(SolverError::InvalidTarget { t: self.t, t_end });
        }
        if t_end == self.t {
            return Ok(());
        }
        let clip = self.restart;
        if self.restart {
            self.restart_here();
        }
        if !self.f_valid {
            let f = sys.rhs(self.tn, &self.xn);
            self.stats.rhs_evals += 1;
            if !finite(&f) {
                return Err(SolverError::NonFinite { t: self.tn });
            }
            self.fxn = f;
            self.f_valid = true;
        }
        if !(self.h > 0.0 && self.h.is_finite()) {
            self.h = self.initial_step(sys, t_end);
        }
        let mut stepped = false;
        let mut attempts: u64 = 0;
        loop {
            if t_end <= self.tn {
                if let Some(d) = &self.dense {
                    self.x = if t_end == self.tn {
                        self.xn
                    } else {
                        d.eval(t_end)
                    };
                    self.t = t_end;
                    if !stepped {
                        self.stats.served_from_dense_output += 1;
                    }
                    return Ok(());
                }
            }
            let remaining = t_end - self.tn;
            let res = resolution(self.tn, t_end);
            if remaining <= res {
                // Closer than the time resolution: one Euler step of a few ulps.
                self.x = self.xn + self.fxn * remaining;
                self.t = t_end;
                return Ok(());
            }
            attempts += 1;
            if attempts > self.settings.max_steps {
                return Err(self.fail(SolverError::TooManySteps {
                    t: self.tn,
                    max_steps: self.settings.max_steps,
                }));
            }
            let h_prop = self.h.min(self.settings.max_step).min(H_LIMIT);
            let (h, land) = if clip && remaining <= 1.01 * h_prop {
                (remaining, true)
            } else {
                (h_prop, false)
            };
            if h < res || h.is_nan() {
                return Err(self.fail(SolverError::StepTooSmall { t: self.tn, h }));
            }
            let t_new = if land { t_end } else { self.tn + h };
            let step = Step {
                h,
                t_new,
                h_prop,
                t_end,
            };
            let accepted = match self.active {
                Active::Explicit => self.step_explicit(sys, &step)?,
                Active::Implicit => self.step_implicit(sys, &step)?,
            };
            stepped |= accepted;
        }
    }

    /// Restart at the user's point: the system changed, so `f` and the Jacobian are stale; the
    /// step size is kept (the controller memory was reset by `invalidate`, if at all).
    fn restart_here(&mut self) {
        self.restart = false;
        self.tn = self.t;
        self.xn = self.x;
        self.f_valid = false;
        self.dense = None;
        self.jac.valid = false;
    }

    fn reset_controller(&mut self) {
        self.err_old = 1e-4;
        self.h_old = 0.0;
        self.first_step = true;
        self.rejected_last = false;
    }

    /// Moves the user's point to the last accepted one and hands the error back.
    fn fail(&mut self, e: SolverError) -> SolverError {
        if self.tn > self.t {
            self.t = self.tn;
            self.x = self.xn;
        }
        e
    }

    /// Hairer's starting step (HINIT in DOPRI5): from `||x||`, `||f||` and a second derivative
    /// estimate by one Euler step.
    fn initial_step<S: OdeSystem<N>>(&mut self, sys: &S, t_end: f64) -> f64 {
        let order = match self.active {
            Active::Explicit => 5.0,
            Active::Implicit => 4.0,
        };
        let (rtol, atol) = (self.settings.rtol, &self.settings.atol);
        let sk = weights(&self.xn, &self.xn, rtol, atol);
        let dnf = err_norm(&self.fxn, &sk);
        let dny = err_norm(&self.xn, &sk);
        let span = t_end - self.tn;
        let h_max = self.settings.max_step.min(span);
        let mut h = if dnf <= 1e-5 || dny <= 1e-5 {
            1e-6
        } else {
            0.01 * dny / dnf
        };
        h = h.min(h_max);
        let x1 = self.xn + self.fxn * h;
        let f1 = sys.rhs(self.tn + h, &x1);
        self.stats.rhs_evals += 1;
        let der2 = err_norm(&(f1 - self.fxn), &sk) / h;
        let der12 = der2.max(dnf);
        let h1 = if der12 <= 1e-15 || !der12.is_finite() {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(1.0 / order)
        };
        let h = (100.0 * h).min(h1).min(h_max);
        if h > 0.0 && h.is_finite() {
            h
        } else {
            span.min(1e-6)
        }
    }

    fn switch_to(&mut self, to: Active) {
        self.active = to;
        self.stats.method_switches += 1;
        self.stiff_hits = 0;
        self.nonstiff_hits = 0;
        self.explicit_hits = 0;
        self.reset_controller();
    }

    /// A rejected trial that produced a non-finite value: shrink hard, give up at the time
    /// resolution.
    fn reject_non_finite(&mut self, h: f64, t_end: f64) -> Result<bool, SolverError> {
        self.stats.rejected_steps += 1;
        self.rejected_last = true;
        self.h = 0.1 * h;
        if self.h < resolution(self.tn, t_end) {
            return Err(self.fail(SolverError::NonFinite { t: self.tn }));
        }
        Ok(false)
    }

    /// One DOPRI5 attempt; `Ok(true)` if accepted.
    fn step_explicit<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        step: &Step,
    ) -> Result<bool, SolverError> {
        let Step {
            h,
            t_new,
            h_prop,
            t_end,
        } = *step;
        let k = 1.0 / dopri5::LOCAL_TOL_FRACTION;
        let (rtol, atol) = (self.settings.rtol / k, self.settings.atol / k);
        let test = self.settings.method == Method::Auto
            && (self.stiff_hits > 0 || self.stats.steps.is_multiple_of(STIFF_SAMPLE));
        let stiffness = test.then_some(STIFF_H_LAMBDA);
        let tr = dopri5::trial(sys, self.tn, &self.xn, &self.fxn, h, rtol, &atol, stiffness);
        self.stats.rhs_evals += tr.rhs_calls;
        let err_sq = tr.err_sq;
        if !err_sq.is_finite() {
            return self.reject_non_finite(h, t_end);
        }
        // The controller sits on the critical path from one step to the next: it takes the
        // logarithm of the squared error (no square root) and multiplies by the growth factor
        // `1/fac` (no division).
        let ln_err = 0.5 * err_sq.ln();
        if err_sq <= 1.0 {
            let growth = (SAFE * (PI_BETA * self.err_old.ln() - PI_EXPO * ln_err).exp())
                .clamp(FAC_MIN, FAC_MAX);
            let mut h_new = h * growth;
            if self.rejected_last {
                h_new = h_new.min(h);
            }
            self.err_old = err_sq.sqrt().max(1e-4);
            self.rejected_last = false;
            self.dense = Some(Dense {
                kind: Active::Explicit,
                t0: self.tn,
                h,
                c: tr.dense,
            });
            self.tn = t_new;
            self.xn = tr.x1;
            self.fxn = tr.k7;
            self.stats.steps += 1;
            self.h = if h < h_prop { h_new.max(h_prop) } else { h_new };
            if test {
                if tr.stiff {
                    self.nonstiff_hits = 0;
                    self.stiff_hits += 1;
                    if self.stiff_hits >= STIFF_HITS {
                        self.switch_to(Active::Implicit);
                    }
                } else {
                    self.nonstiff_hits += 1;
                    if self.nonstiff_hits >= NONSTIFF_RESET {
                        self.stiff_hits = 0;
                    }
                }
            }
            Ok(true)
        } else {
            // A trial across a kink has an error of order h^2, not h^5: shrink for that.
            let expo = if tr.smooth { PI_EXPO } else { KINK_EXPO };
            self.h = h * FAC_MIN.max(SAFE * (-expo * ln_err).exp());
            self.stats.rejected_steps += 1;
            self.rejected_last = true;
            Ok(false)
        }
    }

    /// One Rodas5P attempt; `Ok(true)` if accepted.
    fn step_implicit<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        step: &Step,
    ) -> Result<bool, SolverError> {
        let Step {
            h,
            t_new,
            h_prop,
            t_end,
        } = *step;
        if !self.jac.valid {
            self.jac.jac = sys.jacobian(self.tn, &self.xn);
            self.stats.jacobian_evals += 1;
            self.jac.f_t = match sys.time_derivative(self.tn, &self.xn) {
                Some(f_t) => f_t,
                None => {
                    let t1 = self.tn + f64::EPSILON.sqrt() * self.tn.abs().max(h);
                    let f = sys.rhs(t1, &self.xn);
                    self.stats.rhs_evals += 1;
                    (f - self.fxn) / (t1 - self.tn)
                }
            };
            self.jac.valid = true;
            if !(finite_m(&self.jac.jac) && finite(&self.jac.f_t)) {
                self.jac.valid = false;
                return Err(self.fail(SolverError::NonFinite { t: self.tn }));
            }
        }
        let lu = rodas5p::factor(&self.jac.jac, h);
        self.stats.lu_decompositions += 1;
        let Some(lu) = lu else {
            return self.reject_non_finite(h, t_end);
        };
        let k = 1.0 / rodas5p::LOCAL_TOL_FRACTION;
        let (rtol, atol) = (self.settings.rtol / k, self.settings.atol / k);
        let tr = rodas5p::trial(
            sys,
            self.tn,
            &self.xn,
            &self.fxn,
            &self.jac.f_t,
            &lu,
            h,
            rtol,
            &atol,
        );
        self.stats.rhs_evals += tr.rhs_calls;
        let err = tr.err;
        if !err.is_finite() {
            return self.reject_non_finite(h, t_end);
        }
        let fac = (err.powf(rodas5p::ERR_EXPO) / SAFE).clamp(R_FAC_MIN, R_FAC_MAX);
        if err > 1.0 {
            self.h = if tr.smooth {
                h / fac
            } else {
                // Across a kink the error is of order h^2, not h^5: shrink for that.
                h * (SAFE * err.powf(-KINK_EXPO)).max(1.0 / R_FAC_MAX)
            };
            self.stats.rejected_steps += 1;
            self.rejected_last = true;
            return Ok(false);
        }
        let f1 = sys.rhs(t_new, &tr.x1);
        self.stats.rhs_evals += 1;
        if !finite(&f1) {
            return self.reject_non_finite(h, t_end);
        }
        let mut fac = fac;
        if !self.first_step {
            let pred = (self.h_old / h) * (err * err / self.err_old).powf(rodas5p::ERR_EXPO) / SAFE;
            fac = fac.max(pred.clamp(R_FAC_MIN, R_FAC_MAX));
        }
        let mut h_new = h / fac;
        if self.rejected_last {
            h_new = h_new.min(h);
        }
        self.first_step = false;
        self.h_old = h;
        self.err_old = err.max(0.01);
        self.rejected_last = false;
        let rho = if self.settings.method == Method::Auto {
            self.spectral_radius()
        } else {
            0.0
        };
        self.dense = Some(Dense {
            kind: Active::Implicit,
            t0: self.tn,
            h,
            c: tr.dense,
        });
        self.tn = t_new;
        self.xn = tr.x1;
        self.fxn = f1;
        self.jac.valid = false;
        self.stats.steps += 1;
        self.stats.implicit_steps += 1;
        self.h = if h < h_prop { h_new.max(h_prop) } else { h_new };
        if self.settings.method == Method::Auto {
            if self.h * rho < EXPLICIT_H_RHO {
                self.explicit_hits += 1;
                if self.explicit_hits >= EXPLICIT_HITS {
                    self.switch_to(Active::Explicit);
                }
            } else {
                self.explicit_hits = 0;
            }
        }
        Ok(true)
    }

    /// `sqrt(||J^2 v|| / ||v||)` with `v` carried over from the previous step: converges to the
    /// spectral radius of the Jacobian as the run goes on.
    fn spectral_radius(&mut self) -> f64 {
        let mut v = self.power;
        let nv = v.norm();
        if !(nv > 0.0 && nv.is_finite()) {
            v = power_start();
        }
        let nv = v.norm();
        let w = self.jac.jac * (self.jac.jac * v);
        let nw = w.norm();
        if nw > 0.0 && nw.is_finite() {
            self.power = w / nw;
            (nw / nv).sqrt()
        } else {
            self.power = power_start();
            0.0
        }
    }
}

/// Start of the power iteration: no structure, so that it is unlikely to be an eigenvector or
/// in a null space (unlike a vector of ones).
fn power_start<const N: usize>() -> SVector<f64, N> {
    SVector::from_fn(|i, _| {
        let a = 1.0 + 0.618_033_988_749_895 * i as f64;
        if i % 2 == 0 {
            a
        } else {
            -0.5 * a
        }
    })
}

/// Smallest meaningful step near `t` (a few ulps of the larger of `t` and the target).
#[inline]
fn resolution(t: f64, t_end: f64) -> f64 {
    4.0 * f64::EPSILON * t.abs().max(t_end.abs())
}

#[inline]
fn finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.iter().all(|a| a.is_finite())
}

/// No NaN and no infinity in `m`, decided by the sum of its entries: one pass of adds instead of
/// a branch per entry (it runs twice per implicit step, on the Jacobian and on the inverse, and
/// the branches cost that step some 15%). Entries so large that their sum overflows count as
/// non-finite; the step they would enter overflows anyway.
#[inline]
fn finite_m<const N: usize>(m: &SMatrix<f64, N, N>) -> bool {
    m.sum().is_finite()
}

/// Inverse error weights `1 / (atol_i + rtol max(|x0_i|, |x1_i|))` (Hairer's `1 / sk`).
#[inline]
fn weights<const N: usize>(
    x0: &SVector<f64, N>,
    x1: &SVector<f64, N>,
    rtol: f64,
    atol: &SVector<f64, N>,
) -> SVector<f64, N> {
    SVector::from_fn(|i, _| {
        let s = atol[i] + rtol * x0[i].abs().max(x1[i].abs());
        if s > 0.0 {
            1.0 / s
        } else {
            1.0 / f64::MIN_POSITIVE
        }
    })
}

/// Weighted mean square `mean((e_i w_i)^2)`.
#[inline]
fn wms<const N: usize>(e: &SVector<f64, N>, w: &SVector<f64, N>) -> f64 {
    let s: f64 = e.iter().zip(w.iter()).map(|(a, b)| (a * b) * (a * b)).sum();
    s / N as f64
}

/// Weighted RMS norm `sqrt(mean((e_i w_i)^2))`.
#[inline]
fn err_norm<const N: usize>(e: &SVector<f64, N>, w: &SVector<f64, N>) -> f64 {
    wms(e, w).sqrt()
}

/// Bitwise equality (NaN-safe, tells `0.0` from `-0.0`): a restored run must be the same run.
fn same<const N: usize>(a: &SVector<f64, N>, b: &SVector<f64, N>) -> bool {
    a.iter()
        .zip(b.iter())
        .all(|(p, q)| p.to_bits() == q.to_bits())
}

/// Most a counter of [`Stats`] may hold in a restored integrator: far above any run, and far
/// enough below `u64::MAX` that counting on cannot overflow.
const STATS_LIMIT: u64 = 1 << 62;

impl<const N: usize> Integrator<N> {
    /// Checks an integrator that was read from outside (a serialized FMU state) against `sys`
    /// and the user's point `(t, x)` it must stand at, so that it is one that a run could have
    /// produced. The fields the continuation is computed from (internal point, `f` there, the
    /// last step's dense output) are recomputed from the last step's start point and must match
    /// bit for bit; the controller memory and the counters must lie in the ranges a run gives
    /// (any value there continues correctly, within the tolerances). `continues`: the next
    /// call continues from the internal point (the caller will not [`Integrator::invalidate`]
    /// first), so the system must be the one of the last step. Costs up to five steps.
    pub fn check_restored<S: OdeSystem<N>>(
        &self,
        sys: &S,
        t: f64,
        x: &SVector<f64, N>,
        continues: bool,
    ) -> Result<(), String> {
        let fail = |what: &str| Err(format!("its integrator state is inconsistent: {what}"));
        let st = &self.stats;
        let floats = [self.t, self.tn, self.h, self.err_old, self.h_old];
        if !(floats.iter().all(|v| v.is_finite())
            && finite(&self.x)
            && finite(&self.xn)
            && finite(&self.fxn)
            && finite(&self.power))
        {
            return fail("a non-finite value");
        }
        if self.t.to_bits() != t.to_bits() || !same(&self.x, x) {
            return fail("its time or state differs from the instance's");
        }
        let counters = [
            st.steps,
            st.rejected_steps,
            st.rhs_evals,
            st.jacobian_evals,
            st.lu_decompositions,
            st.method_switches,
            st.served_from_dense_output,
            st.implicit_steps,
        ];
        if counters.iter().any(|&c| c > STATS_LIMIT)
            || st.implicit_steps > st.steps
            || st.rhs_evals < 6 * (st.steps - st.implicit_steps)
            || st.lu_decompositions < st.implicit_steps
            || st.jacobian_evals > st.lu_decompositions
        {
            return fail("its step counters contradict each other");
        }
        let method = self.settings.method;
        match (method, self.active) {
            (Method::Explicit, Active::Implicit) | (Method::Implicit, Active::Explicit) => {
                return fail("the active method is not the one set");
            }
            _ => {}
        }
        let auto = method == Method::Auto;
        if self.stiff_hits >= STIFF_HITS
            || self.explicit_hits >= EXPLICIT_HITS
            || self.nonstiff_hits > u32::MAX / 2
            || (!auto && (self.stiff_hits | self.nonstiff_hits | self.explicit_hits) != 0)
            || (self.active == Active::Implicit && (self.stiff_hits | self.nonstiff_hits) != 0)
            || (self.active == Active::Explicit && self.explicit_hits != 0)
        {
            return fail("the stiffness counters are out of range");
        }
        let norm = self.power.norm();
        if !(same(&self.power, &power_start()) || (norm - 1.0).abs() <= 1e-12) {
            return fail("the power iteration vector is not normalized");
        }
        if !(1e-4..=1.0).contains(&self.err_old)
            || self.first_step != (self.h_old == 0.0)
            || !(0.0..=H_LIMIT).contains(&self.h_old)
            || self.rejected_last
        {
            return fail("the step size controller memory is out of range");
        }
        if !(0.0..=10.0 * H_LIMIT).contains(&self.h) {
            return fail("the proposed step size is out of range");
        }
        let Some(d) = &self.dense else {
            if st.steps == 0 && self.h != 0.0 && self.t == self.tn {
                return fail("a step size without a step");
            }
            if self.restart || !continues {
                return Ok(());
            }
            let at_point = self.tn.to_bits() == self.t.to_bits() && same(&self.xn, &self.x);
            let euler = self.f_valid
                && self.t > self.tn
                && self.t - self.tn <= resolution(self.tn, self.t)
                && same(&(self.xn + self.fxn * (self.t - self.tn)), &self.x);
            if !(at_point || euler) {
                return fail("its internal point is not the instance's point");
            }
            if self.f_valid && !euler && !same(&self.fxn, &sys.rhs(self.tn, &self.xn)) {
                return fail("f at the internal point is not the system's");
            }
            return Ok(());
        };
        if st.steps == 0 {
            return fail("a dense output without a step");
        }
        if !(d.t0.is_finite() && d.h > 0.0 && d.h <= H_LIMIT && d.c.iter().all(finite)) {
            return fail("the dense output interval or coefficients are out of range");
        }
        if self.h < 0.2 * d.h * (1.0 - 1e-15) || self.h > (10.0 * d.h).max(H_LIMIT) {
            return fail("the proposed step size does not follow from the last step");
        }
        if d.kind != self.active && !(auto && self.first_step) {
            return fail("the last step's method contradicts the active one");
        }
        match d.kind {
            Active::Explicit if !self.first_step => {
                return fail("implicit controller memory after an explicit step");
            }
            Active::Implicit if !self.first_step && self.h_old.to_bits() != d.h.to_bits() => {
                return fail("the implicit controller memory is not the last step's");
            }
            _ => {}
        }
        if self.tn.to_bits() != (d.t0 + d.h).to_bits()
            && (self.tn - d.t0).to_bits() != d.h.to_bits()
        {
            return fail("the internal time is not the end of the last step");
        }
        if self.restart || !continues {
            // The next call starts over at (t, x): nothing else is used.
            return Ok(());
        }
        // Where the user's point lies in the last step.
        let x_at_t = if self.t == self.tn {
            self.xn
        } else if self.t < self.tn && self.t >= d.t0 {
            d.eval(self.t)
        } else if self.t > self.tn && self.t - self.tn <= resolution(self.tn, self.t) {
            self.xn + self.fxn * (self.t - self.tn)
        } else {
            return fail("the instance's time lies outside the last step");
        };
        if !same(&x_at_t, &self.x) || !self.f_valid {
            return fail("the instance's state is not the last step's solution");
        }
        // The last step again, from its start point. `f` there is the previous step's last
        // stage, evaluated at that step's end, which may differ from `t0` by rounding.
        let x0 = d.c[0];
        let (mut up, mut down) = (d.t0, d.t0);
        if self.same_step(sys, d, &sys.rhs(d.t0, &x0)) {
            return Ok(());
        }
        for _ in 0..2 {
            up = up.next_up();
            down = down.next_down();
            for t_f in [up, down] {
                if self.same_step(sys, d, &sys.rhs(t_f, &x0)) {
                    return Ok(());
                }
            }
        }
        fail("its last step does not follow from the step's start point")
    }

    /// Whether the last step, taken again from `d.c[0]` with `f = k1`, gives the stored
    /// internal point, `f` there and the dense output, bit for bit.
    fn same_step<S: OdeSystem<N>>(&self, sys: &S, d: &Dense<N>, k1: &SVector<f64, N>) -> bool {
        let x0 = &d.c[0];
        let (x1, f1, c) = match d.kind {
            Active::Explicit => {
                let k = 1.0 / dopri5::LOCAL_TOL_FRACTION;
                let (rtol, atol) = (self.settings.rtol / k, self.settings.atol / k);
                let tr = dopri5::trial(sys, d.t0, x0, k1, d.h, rtol, &atol, None);
                (tr.x1, tr.k7, tr.dense)
            }
            Active::Implicit => {
                let jac = sys.jacobian(d.t0, x0);
                let f_t = match sys.time_derivative(d.t0, x0) {
                    Some(f_t) => f_t,
                    None => {
                        let t1 = d.t0 + f64::EPSILON.sqrt() * d.t0.abs().max(d.h);
                        (sys.rhs(t1, x0) - k1) / (t1 - d.t0)
                    }
                };
                let Some(lu) = rodas5p::factor(&jac, d.h) else {
                    return false;
                };
                let k = 1.0 / rodas5p::LOCAL_TOL_FRACTION;
                let (rtol, atol) = (self.settings.rtol / k, self.settings.atol / k);
                let tr = rodas5p::trial(sys, d.t0, x0, k1, &f_t, &lu, d.h, rtol, &atol);
                let f1 = sys.rhs(self.tn, &tr.x1);
                (tr.x1, f1, tr.dense)
            }
        };
        same(&x1, &self.xn)
            && same(&f1, &self.fxn)
            && c.iter().zip(d.c.iter()).all(|(a, b)| same(a, b))
    }
}

/// Serializes an `f64` that may be infinite (`max_step`): JSON has no infinity.
mod serde_f64 {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else if v.is_nan() {
            s.serialize_str("nan")
        } else if *v > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Num(f64),
        Text(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Repr::deserialize(d)? {
            Repr::Num(v) => Ok(v),
            Repr::Text(s) => match s.as_str() {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                "nan" => Ok(f64::NAN),
                _ => Err(D::Error::custom(format!("not a number: {s}"))),
            },
        }
    }
}
