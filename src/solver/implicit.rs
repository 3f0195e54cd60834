//! A Rodas5P step with the Jacobian cache and Gustafsson's predictive step size controller, and
//! the ROS34PW2 landing step of [`Method::Auto`] with its shared iteration matrix.

use nalgebra::SVector;

use super::*;
use crate::math;
use crate::ode::OdeSystem;

/// How a landing step's trial ended.
enum Landing {
    Taken,
    /// Its error estimate missed the tolerance: a fresh matrix may do.
    Inaccurate,
    /// A stage crossed a kink, or the matrix is singular: Rodas5P takes the step.
    Refused,
}

impl<const N: usize> Integrator<N> {
    /// One Rodas5P attempt, or the landing step that replaces it; `Ok(true)` if accepted.
    pub(super) fn step_implicit<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        step: &Step,
    ) -> Result<bool, SolverError> {
        let Step {
            h, t_new, t_end, ..
        } = *step;
        if self.settings.method == Method::Auto
            && t_new == t_end
            && h <= LANDING_FRACTION * step.h_prop
            && self.step_landing(sys, step)?
        {
            return Ok(true);
        }
        self.landing = None;
        self.ensure_jacobian(sys, h)?;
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
        // One logarithm serves the factor, the kink rule and Gustafsson's prediction.
        let ln_err = math::ln(err);
        let fac = (math::exp(rodas5p::ERR_EXPO * ln_err) / SAFE).clamp(R_FAC_MIN, R_FAC_MAX);
        if err > 1.0 {
            self.h = if tr.smooth {
                h / fac
            } else {
                // Across a kink the error is of order h^2, not h^5: shrink for that.
                h * (SAFE * math::exp(-KINK_EXPO * ln_err)).max(1.0 / R_FAC_MAX)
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
        self.accept_implicit(step, fac, ln_err, tr, f1);
        Ok(true)
    }

    /// A ROS34PW2 step landing on the target (the rule is documented on [`Integrator`]), with
    /// the shared iteration matrix if it fits, else (or if that misses the tolerance) with one
    /// formed here; `Ok(false)` leaves everything but the counters and the shared matrix as it
    /// was, for Rodas5P to take the step.
    fn step_landing<S: OdeSystem<N>>(&mut self, sys: &S, step: &Step) -> Result<bool, SolverError> {
        let h = step.h;
        if let Some(w) = self.landing.as_mut().filter(|w| w.fits(h)) {
            w.reuses += 1;
            match self.try_landing(sys, step) {
                Landing::Taken => return Ok(true),
                Landing::Inaccurate => {}
                Landing::Refused => {
                    self.landing = None;
                    return Ok(false);
                }
            }
        }
        self.ensure_jacobian(sys, h)?;
        let lu = iteration::factor(&self.jac.jac, h, ros34pw2::GAMMA, S::UNIT_ROWS);
        self.stats.lu_decompositions += 1;
        self.landing = lu.map(|lu| LandingMatrix {
            t: self.tn,
            x: self.xn,
            f_t: self.jac.f_t,
            h,
            reuses: 0,
            rho: 0.0,
            formed: Formed(Some((self.jac.jac, lu))),
        });
        if matches!(self.try_landing(sys, step), Landing::Taken) {
            return Ok(true);
        }
        self.landing = None;
        Ok(false)
    }

    /// The landing step with the shared matrix as it stands.
    fn try_landing<S: OdeSystem<N>>(&mut self, sys: &S, step: &Step) -> Landing {
        let Step { h, t_new, .. } = *step;
        let (rtol, atol) = self.local_tol(ros34pw2::LOCAL_TOL_FRACTION);
        let Some(w) = self.landing.as_mut() else {
            return Landing::Refused;
        };
        let (f_t, fresh) = (w.f_t, w.reuses == 0);
        let Some((jac, lu)) = w.formed(sys) else {
            return Landing::Refused;
        };
        let tr = ros34pw2::trial(sys, self.tn, &self.xn, &self.fxn, &f_t, lu, h, rtol, &atol);
        self.stats.rhs_evals += 3;
        if !tr.smooth {
            return Landing::Refused;
        }
        if tr.err > 1.0 || tr.err.is_nan() {
            return Landing::Inaccurate;
        }
        // Steps that share a matrix share its Jacobian, and so its spectral radius.
        let rho = if fresh {
            spectral_radius(&mut self.power, jac)
        } else {
            w.rho
        };
        w.rho = rho;
        let zero = SVector::<f64, N>::zeros();
        self.dense = Some(Dense {
            kind: StepKind::Landing,
            t0: self.tn,
            h,
            c: [self.xn, tr.x1, zero, zero, zero],
        });
        // `f` at the new point is left to the next call: the input is likely to change there,
        // and then `f` is evaluated anew anyway (a call that continues evaluates the same `f`).
        self.accept_point(t_new, tr.x1, self.fxn, rho);
        self.f_valid = false;
        Landing::Taken
    }

    /// The new internal point of an accepted implicit step, and the stiffness rule's count
    /// towards DOPRI5 with the step size now proposed (`rho`: the spectral radius estimate).
    #[inline]
    fn accept_point(&mut self, t_new: f64, x1: SVector<f64, N>, f1: SVector<f64, N>, rho: f64) {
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
    #[inline(always)]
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
        ln_err: f64,
        tr: rodas5p::Trial<N>,
        f1: SVector<f64, N>,
    ) {
        let Step {
            h, t_new, h_prop, ..
        } = *step;
        let mut fac = fac;
        if !self.first_step {
            let pred = (self.h_old / h)
                * math::exp(rodas5p::ERR_EXPO * (2.0 * ln_err - self.ln_err_old))
                / SAFE;
            fac = fac.max(pred.clamp(R_FAC_MIN, R_FAC_MAX));
        }
        let mut h_new = h / fac;
        if self.rejected_last {
            h_new = h_new.min(h);
        }
        self.first_step = false;
        self.h_old = h;
        self.ln_err_old = ln_err.max(R_LN_ERR_FLOOR);
        self.dense = Some(Dense {
            kind: StepKind::Implicit,
            t0: self.tn,
            h,
            c: tr.dense,
        });
        self.h = if h < h_prop { h_new.max(h_prop) } else { h_new };
        let rho = if self.settings.method == Method::Auto {
            spectral_radius(&mut self.power, &self.jac.jac)
        } else {
            0.0
        };
        self.accept_point(t_new, tr.x1, f1, rho);
    }
}
