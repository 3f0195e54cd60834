//! Integrators for any [`crate::ode::OdeSystem`] with a fixed-size state. Nothing here knows of friction.
//!
//! - [`Method::Explicit`]: Dormand-Prince 5(4) with FSAL, PI step size control and its 4th-order
//!   dense output, whose mid-step defect also checks each step (robust at kinks of `f`).
//! - [`Method::Implicit`]: Rodas5P, an L-stable, stiffly accurate Rosenbrock method of order
//!   5(4) with the analytic Jacobian (one inverse of the iteration matrix per step; Jacobian and
//!   `df/dt` reused after a rejected step) and a 4th-order dense output, checked by its filtered
//!   mid-step defect.
//! - [`Method::Auto`]: DOPRI5 while the problem is not stiff, Rodas5P while it is, and the
//!   W-method ROS34PW2 (order 3 with an iteration matrix shared over several steps) for the
//!   short implicit steps that land on a call's target after an input change (the rules are
//!   documented on [`Integrator`]).
//!
//! `rtol`/`atol` aim at the global error (see [`Settings`]). Everything lives on the stack: no
//! allocation per step (tests/solver_alloc.rs counts them).

mod dopri5;
mod driver;
mod explicit;
mod implicit;
mod iteration;
mod norms;
mod restore;
mod rodas5p;
mod ros34pw2;
mod stiffness;

use norms::*;
use stiffness::{power_start, spectral_radius};

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::fmt;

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

/// The formula of an accepted step: what its dense output is and how a restored step is taken
/// again.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum StepKind {
    /// DOPRI5.
    Explicit,
    /// Rodas5P.
    Implicit,
    /// ROS34PW2, on a step that lands on the call's target (see [`Integrator`]). Its dense output
    /// is the line between the step's ends: such a step ends on the point asked for, and the
    /// next call starts there, so only the ends are ever read.
    Landing,
}

impl StepKind {
    /// The method of the stiffness rule that the step belongs to.
    fn active(self) -> Active {
        match self {
            StepKind::Explicit => Active::Explicit,
            StepKind::Implicit | StepKind::Landing => Active::Implicit,
        }
    }
}

/// Continuous extension of the last accepted step `[t0, t0 + h]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Dense<const N: usize> {
    kind: StepKind,
    t0: f64,
    h: f64,
    c: [SVector<f64, N>; 5],
}

impl<const N: usize> Dense<N> {
    #[inline]
    fn eval(&self, t: f64) -> SVector<f64, N> {
        let s = (t - self.t0) / self.h;
        match self.kind {
            StepKind::Explicit => dopri5::eval(&self.c, s),
            // The landing step's coefficients beyond the ends are zero: Rodas5P's formula is
            // then the line between them.
            StepKind::Implicit | StepKind::Landing => rodas5p::eval(&self.c, s),
        }
    }
}

/// The iteration matrix that landing steps share: formed at the internal point `(t, x)` for
/// the step size `h` from the Jacobian there, with `f_t = df/dt` there. `reuses`: the landing
/// steps taken with it after the one that formed it. Serialized as the point it was formed
/// at, so that a restored run forms the same matrix again and continues bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct LandingMatrix<const N: usize> {
    t: f64,
    x: SVector<f64, N>,
    f_t: SVector<f64, N>,
    h: f64,
    reuses: u32,
    /// The spectral radius estimate of the Jacobian, for the stiffness rule.
    rho: f64,
    #[serde(skip)]
    formed: Formed<N>,
}

/// The Jacobian at a [`LandingMatrix`]'s point and the inverse of its iteration matrix; empty
/// after a restore until the next landing step forms them again. A cache, equal whatever it
/// holds, like [`JacCache`].
#[derive(Clone, Debug, Default)]
struct Formed<const N: usize>(Option<(SMatrix<f64, N, N>, iteration::Solver<N>)>);

impl<const N: usize> PartialEq for Formed<N> {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl<const N: usize> LandingMatrix<N> {
    /// Whether a landing step of size `h` may take the matrix: it has served fewer than
    /// [`LANDING_REUSES`] further steps and was formed for `h` (within [`LANDING_H_TOL`]: the
    /// steps between equidistant points differ in their last bits).
    #[inline]
    fn fits(&self, h: f64) -> bool {
        self.reuses < LANDING_REUSES && (h - self.h).abs() <= LANDING_H_TOL * self.h
    }

    /// The Jacobian and the inverse, formed again from the point if the cache is empty; `None`
    /// if the matrix is singular there.
    #[inline]
    fn formed<S: crate::ode::OdeSystem<N>>(
        &mut self,
        sys: &S,
    ) -> Option<&(SMatrix<f64, N, N>, iteration::Solver<N>)> {
        if self.formed.0.is_none() {
            let jac = sys.jacobian(self.t, &self.x);
            let lu = iteration::factor(&jac, self.h, ros34pw2::GAMMA, S::UNIT_ROWS)?;
            self.formed.0 = Some((jac, lu));
        }
        self.formed.0.as_ref()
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
/// `ln(1e-4)`: DOPRI5 remembers an error of at least `1e-4` (Hairer's), and a reset starts from
/// it.
const LN_ERR_FLOOR: f64 = -4.0 * std::f64::consts::LN_10;
/// After a rejected trial whose stages crossed a kink of `f` (where `f` is continuous but its
/// derivative jumps, LuGre's `|v|`), both methods shrink the step as `err^(-1/2)`: the local
/// error of such a trial is of order `h^2` whatever the method's order, and the usual
/// `err^(-1/5)` of both shrinks too little, so that a crossing took up to five rejections in a
/// row, each shrinking by only 10 to 20%.
const KINK_EXPO: f64 = 0.5;
// Rodas5P: growth at most 6, shrink at most 5 per step, Gustafsson's predictive controller.
const R_FAC_MIN: f64 = 1.0 / 6.0;
const R_FAC_MAX: f64 = 5.0;
/// `ln(0.01)`: Rodas5P remembers an error of at least `0.01` for Gustafsson's prediction.
const R_LN_ERR_FLOOR: f64 = -2.0 * std::f64::consts::LN_10;

// Stiffness rule of [`Method::Auto`], see [`Integrator`].
const STIFF_H_LAMBDA: f64 = 2.8;
const STIFF_HITS: u32 = 15;
/// While no step was found stiff, only every `STIFF_SAMPLE`-th DOPRI5 step is tested.
const STIFF_SAMPLE: u64 = 8;
const NONSTIFF_RESET: u32 = 6;
const EXPLICIT_H_RHO: f64 = 2.0;
const EXPLICIT_HITS: u32 = 10;
/// In [`Method::Auto`], an implicit step that lands on the call's target and is at most this
/// fraction of the proposed step is tried with ROS34PW2 (see [`Integrator`]).
const LANDING_FRACTION: f64 = 0.5;
/// Most landing steps that take an iteration matrix after the one that formed it.
const LANDING_REUSES: u32 = 8;
/// Relative difference of step sizes within which landing steps share an iteration matrix.
const LANDING_H_TOL: f64 = 1e-9;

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
///
/// A step cut to land on the call's target after [`Integrator::input_changed`] or
/// [`Integrator::invalidate`] is shorter than the step the controller proposes, at times far
/// shorter (a master whose input changes at every 1 ms communication point, where Rodas5P
/// proposes 3 to 10 ms). While on Rodas5P in [`Method::Auto`], such a step of at most half the
/// proposed one is first tried with ROS34PW2 (order 3, three new right-hand side calls instead
/// of seven): it is taken if its error estimate meets the tolerance (held to a sixth of
/// Rodas5P's share of it: the estimate is that of an order-2 solution) and no stage crossed a
/// kink of `f`; else Rodas5P takes the step as before. A landing step leaves the proposed step
/// size and the controller memory as they were: both belong to Rodas5P's steps. ROS34PW2 is a
/// W-method, of order 3 with any iteration matrix, so up to [`LANDING_REUSES`] further landing
/// steps of the same size share the matrix (and `df/dt`, and the spectral radius estimate) of
/// the first, formed at its start point, without a Jacobian or an inverse of their own. The matrix is formed anew when a step with it fails its
/// error test, and dropped by a step crossing a kink, by any other step and by
/// [`Integrator::invalidate`]; [`Integrator::input_changed`] keeps it.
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
    // Step size controller memory: the logarithm of the last accepted step's error (floored),
    // kept as the logarithm the controllers take of it.
    ln_err_old: f64,
    h_old: f64,
    first_step: bool,
    rejected_last: bool,
    // Stiffness rule counters and the power iteration vector.
    stiff_hits: u32,
    nonstiff_hits: u32,
    explicit_hits: u32,
    power: SVector<f64, N>,
    /// The iteration matrix of the landing steps, if the last step was one.
    landing: Option<LandingMatrix<N>>,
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
            ln_err_old: LN_ERR_FLOOR,
            h_old: 0.0,
            first_step: true,
            rejected_last: false,
            stiff_hits: 0,
            nonstiff_hits: 0,
            explicit_hits: 0,
            power: power_start(),
            landing: None,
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

    /// Starts over from `(t, x)` with the same settings: forgets step size, history and counters.
    pub fn reset(&mut self, t: f64, x: SVector<f64, N>) {
        *self = Self::new(self.settings, t, x);
    }

    /// The system changed at the current time (a parameter, the state): the next call restarts
    /// from the current state instead of continuing an accepted step, with a fresh step size
    /// controller memory (the step size and the method are kept).
    pub fn invalidate(&mut self) {
        self.restart = true;
        self.landing = None;
        self.reset_controller();
    }

    /// An input jumped at the current time while the state stays continuous (only `f` jumps):
    /// the next call restarts from the current state like after [`Integrator::invalidate`],
    /// but the step size controller's memory carries over with the step size, the method and
    /// the stiffness counters, all still valid for the same trajectory.
    pub fn input_changed(&mut self) {
        self.restart = true;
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
