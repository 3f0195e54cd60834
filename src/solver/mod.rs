//! Integrators for any [`OdeSystem`] with a fixed-size state. Nothing here knows of friction.
//!
//! PLACEHOLDER API: the public types and signatures below are the contract that the FMI layer
//! codes against. The bodies are a provisional fixed-step RK4 until the adaptive methods land.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::fmt;

use crate::ode::OdeSystem;

/// Which integration method `integrate_to` uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Method {
    /// Starts explicit, switches to the implicit method when stiffness is detected and back.
    #[default]
    Auto,
    /// Dormand-Prince 5(4).
    Explicit,
    /// L-stable implicit method with the analytic Jacobian.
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
            Method::Implicit => "implicit",
        }
    }

    /// One-line description for documentation and the modelDescription.
    pub fn description(self) -> &'static str {
        match self {
            Method::Auto => "explicit, switching to implicit while the problem is stiff",
            Method::Explicit => "Dormand-Prince 5(4), adaptive, explicit",
            Method::Implicit => "L-stable implicit method using the analytic Jacobian",
        }
    }
}

/// Integrator settings. `atol` is per component (from the state nominals times `rtol`, usually).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings<const N: usize> {
    pub method: Method,
    pub rtol: f64,
    pub atol: SVector<f64, N>,
    /// Largest internal step; `f64::INFINITY` for no limit.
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

/// An integrator with its whole state (step size, method, history): serde-serializable so that a
/// restored run continues bit-for-bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Integrator<const N: usize> {
    settings: Settings<N>,
    t: f64,
    x: SVector<f64, N>,
    stats: Stats,
}

impl<const N: usize> Integrator<N> {
    pub fn new(settings: Settings<N>, t0: f64, x0: SVector<f64, N>) -> Self {
        Self {
            settings,
            t: t0,
            x: x0,
            stats: Stats::default(),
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

    /// Starts over from `(t, x)` with the same settings: forgets step size and history.
    pub fn reset(&mut self, t: f64, x: SVector<f64, N>) {
        self.t = t;
        self.x = x;
    }

    /// The system changed at the current time (an input, a parameter): the next call restarts
    /// from the current state instead of continuing an accepted step.
    pub fn invalidate(&mut self) {}

    /// Integrates to exactly `t_end`.
    pub fn integrate_to<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t_end: f64,
    ) -> Result<(), SolverError> {
        if !t_end.is_finite() || t_end < self.t {
            return Err(SolverError::InvalidTarget { t: self.t, t_end });
        }
        let h_max = self.settings.max_step.min(1e-5);
        while self.t < t_end {
            let h = (t_end - self.t).min(h_max);
            let (t, x) = (self.t, self.x);
            let k1 = sys.rhs(t, &x);
            let k2 = sys.rhs(t + h / 2.0, &(x + k1 * (h / 2.0)));
            let k3 = sys.rhs(t + h / 2.0, &(x + k2 * (h / 2.0)));
            let k4 = sys.rhs(t + h, &(x + k3 * h));
            let xn = x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            if !xn.iter().all(|v| v.is_finite()) {
                return Err(SolverError::NonFinite { t });
            }
            self.x = xn;
            self.t = if t_end - t <= h_max { t_end } else { t + h };
            self.stats.steps += 1;
            self.stats.rhs_evals += 4;
        }
        Ok(())
    }
}
