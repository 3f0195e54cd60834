//! A Rodas5P step with the Jacobian cache and Gustafsson's predictive step size controller, and
//! the Rodas3 landing step of [`Method::Auto`].

use nalgebra::SVector;

use super::*;
use crate::math;
use crate::ode::OdeSystem;

impl<const N: usize> Integrator<N> {
    /// One Rodas5P attempt; `Ok(true)` if accepted.
    pub(super) fn step_implicit<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        step: &Step,
    ) -> Result<bool, SolverError> {
        let Step {
            h, t_new, t_end, ..
        } = *step;
        self.ensure_jacobian(sys, h)?;
        if self.settings.method == Method::Auto
            && t_new == t_end
            && h <= LANDING_FRACTION * step.h_prop
            && self.step_landing(sys, step)
        {
            return Ok(true);
        }
        let lu = iteration::factor(&self.jac.jac, h, rodas5p::GAMMA, S::UNIT_ROWS);
        self.stats.lu_decompositions += 1;
        let Some(lu) = lu else {
            return self.reject_non_finite(h, t_end);
        };
        let (rtol, atol) = self.local_tol(rodas5p::LOCAL_TOL_FRACTION);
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
        let fac = (math::powf(err, rodas5p::ERR_EXPO) / SAFE).clamp(R_FAC_MIN, R_FAC_MAX);
        if err > 1.0 {
            self.h = if tr.smooth {
                h / fac
            } else {
                // Across a kink the error is of order h^2, not h^5: shrink for that.
                h * (SAFE * math::powf(err, -KINK_EXPO)).max(1.0 / R_FAC_MAX)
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
        self.accept_implicit(step, fac, err, tr, f1);
        Ok(true)
    }

    /// A Rodas3 step landing on the target (the rule is documented on [`Integrator`]); `false`
    /// leaves everything but the counters as it was, for Rodas5P to take the step.
    fn step_landing<S: OdeSystem<N>>(&mut self, sys: &S, step: &Step) -> bool {
        let Step { h, t_new, .. } = *step;
        let lu = iteration::factor(&self.jac.jac, h, rodas3::GAMMA, S::UNIT_ROWS);
        self.stats.lu_decompositions += 1;
        let Some(lu) = lu else {
            return false;
        };
        let (rtol, atol) = self.local_tol(rodas3::LOCAL_TOL_FRACTION);
        let tr = rodas3::trial(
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
        self.stats.rhs_evals += 2;
        // NaN fails the comparison.
        if !(tr.smooth && tr.err <= 1.0) {
            return false;
        }
        let zero = SVector::<f64, N>::zeros();
        self.dense = Some(Dense {
            kind: StepKind::Landing,
            t0: self.tn,
            h,
            c: [self.xn, tr.x1, zero, zero, zero],
        });
        // `f` at the new point is left to the next call: the input is likely to change there,
        // and then `f` is evaluated anew anyway (a call that continues evaluates the same `f`).
        self.accept_point(t_new, tr.x1, self.fxn);
        self.f_valid = false;
        true
    }

    /// The new internal point of an accepted implicit step, and the stiffness rule's count
    /// towards DOPRI5 with the step size now proposed.
    #[inline]
    fn accept_point(&mut self, t_new: f64, x1: SVector<f64, N>, f1: SVector<f64, N>) {
        let rho = if self.settings.method == Method::Auto {
            self.spectral_radius()
        } else {
            0.0
        };
        self.rejected_last = false;
        self.tn = t_new;
        self.xn = x1;
        self.fxn = f1;
        self.jac.valid = false;
        self.stats.steps += 1;
        self.stats.implicit_steps += 1;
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
    }

    /// The Jacobian and `df/dt` at the internal point, unless the cache holds them already.
    #[inline]
    pub(super) fn ensure_jacobian<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        h: f64,
    ) -> Result<(), SolverError> {
        if self.jac.valid {
            return Ok(());
        }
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
        Ok(())
    }

    /// Takes the accepted trial: the next step size (Gustafsson's predictive controller), the
    /// dense output, the new internal point and the stiffness rule's count towards DOPRI5.
    #[inline]
    fn accept_implicit(
        &mut self,
        step: &Step,
        fac: f64,
        err: f64,
        tr: rodas5p::Trial<N>,
        f1: SVector<f64, N>,
    ) {
        let Step {
            h, t_new, h_prop, ..
        } = *step;
        let mut fac = fac;
        if !self.first_step {
            let pred =
                (self.h_old / h) * math::powf(err * err / self.err_old, rodas5p::ERR_EXPO) / SAFE;
            fac = fac.max(pred.clamp(R_FAC_MIN, R_FAC_MAX));
        }
        let mut h_new = h / fac;
        if self.rejected_last {
            h_new = h_new.min(h);
        }
        self.first_step = false;
        self.h_old = h;
        self.err_old = err.max(0.01);
        self.dense = Some(Dense {
            kind: StepKind::Implicit,
            t0: self.tn,
            h,
            c: tr.dense,
        });
        self.h = if h < h_prop { h_new.max(h_prop) } else { h_new };
        self.accept_point(t_new, tr.x1, f1);
    }
}
