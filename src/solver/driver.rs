//! The driver: `integrate_to` over accepted steps, serving points from dense output,
//! restarts, the first step size and the handling of failed trials.

use super::*;
use crate::math;
use crate::ode::OdeSystem;

impl<const N: usize> Integrator<N> {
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
        self.ensure_f(sys)?;
        if !(self.h > 0.0 && self.h.is_finite()) {
            self.h = self.initial_step(sys, t_end);
        }
        let mut stepped = false;
        let mut attempts: u64 = 0;
        loop {
            if t_end <= self.tn && self.serve_from_dense(t_end, stepped) {
                return Ok(());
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

    /// Evaluates `f(tn, xn)` unless it is known.
    #[inline]
    fn ensure_f<S: OdeSystem<N>>(&mut self, sys: &S) -> Result<(), SolverError> {
        if !self.f_valid {
            let f = sys.rhs(self.tn, &self.xn);
            self.stats.rhs_evals += 1;
            if !finite(&f) {
                return Err(SolverError::NonFinite { t: self.tn });
            }
            self.fxn = f;
            self.f_valid = true;
        }
        Ok(())
    }

    /// Whether a point after `t()` could be served from the last step's dense output (no
    /// restart pending, `f` known): the precondition of [`Self::serve_within`].
    #[inline]
    pub fn may_serve(&self) -> bool {
        !self.restart && self.f_valid && self.dense.is_some() && self.t < self.tn
    }

    /// `integrate_to(t_end)` when [`Self::may_serve`] holds, `t < t_end <= tn` and the state
    /// there is finite: the point from dense output, with the same result and statistics,
    /// without the rest of its entry. `false` changes nothing.
    #[inline]
    pub fn serve_within(&mut self, t_end: f64) -> bool {
        debug_assert!(self.may_serve());
        if !(t_end > self.t && t_end <= self.tn) {
            return false;
        }
        let Some(d) = &self.dense else {
            return false;
        };
        let x = if t_end == self.tn {
            self.xn
        } else {
            d.eval(t_end)
        };
        if !finite(&x) {
            return false;
        }
        self.x = x;
        self.t = t_end;
        self.stats.served_from_dense_output += 1;
        true
    }

    /// The state at `t_end <= tn` from the last step's dense output, if there is one; `stepped`:
    /// whether this call took a step (else the point counts as served from dense output).
    #[inline]
    fn serve_from_dense(&mut self, t_end: f64, stepped: bool) -> bool {
        let Some(d) = &self.dense else {
            return false;
        };
        self.x = if t_end == self.tn {
            self.xn
        } else {
            d.eval(t_end)
        };
        self.t = t_end;
        if !stepped {
            self.stats.served_from_dense_output += 1;
        }
        true
    }

    /// Restart at the user's point: the system changed, so `f` and the Jacobian are stale; the
    /// step size is kept (the controller memory was reset by `invalidate`, if at all).
    pub(super) fn restart_here(&mut self) {
        self.restart = false;
        self.tn = self.t;
        self.xn = self.x;
        self.f_valid = false;
        self.dense = None;
        self.jac.valid = false;
    }

    /// The tolerances a method holds its local error estimate to: `fraction` of the user's.
    #[inline]
    pub(super) fn local_tol(&self, fraction: f64) -> (f64, SVector<f64, N>) {
        let k = 1.0 / fraction;
        (self.settings.rtol / k, self.settings.atol / k)
    }

    pub(super) fn reset_controller(&mut self) {
        self.ln_err_old = LN_ERR_FLOOR;
        self.h_old = 0.0;
        self.first_step = true;
        self.rejected_last = false;
    }

    /// Moves the user's point to the last accepted one and hands the error back.
    pub(super) fn fail(&mut self, e: SolverError) -> SolverError {
        if self.tn > self.t {
            self.t = self.tn;
            self.x = self.xn;
        }
        e
    }

    /// Hairer's starting step (HINIT in DOPRI5): from `||x||`, `||f||` and a second derivative
    /// estimate by one Euler step.
    pub(super) fn initial_step<S: OdeSystem<N>>(&mut self, sys: &S, t_end: f64) -> f64 {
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
            math::powf(0.01 / der12, 1.0 / order)
        };
        let h = (100.0 * h).min(h1).min(h_max);
        if h > 0.0 && h.is_finite() {
            h
        } else {
            span.min(1e-6)
        }
    }

    /// A rejected trial that produced a non-finite value: shrink hard, give up at the time
    /// resolution.
    pub(super) fn reject_non_finite(&mut self, h: f64, t_end: f64) -> Result<bool, SolverError> {
        self.stats.rejected_steps += 1;
        self.rejected_last = true;
        self.h = 0.1 * h;
        if self.h < resolution(self.tn, t_end) {
            return Err(self.fail(SolverError::NonFinite { t: self.tn }));
        }
        Ok(false)
    }
}
