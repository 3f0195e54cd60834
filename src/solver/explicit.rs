//! A DOPRI5 step with its PI step size controller and the stiffness test of [`Method::Auto`].

use super::*;
use crate::math;
use crate::ode::OdeSystem;

impl<const N: usize> Integrator<N> {
    /// One DOPRI5 attempt; `Ok(true)` if accepted.
    pub(super) fn step_explicit<S: OdeSystem<N>>(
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
        // The landing steps' matrix belongs to the implicit method (after a switch to DOPRI5).
        self.landing = None;
        let (rtol, atol) = self.local_tol(dopri5::LOCAL_TOL_FRACTION);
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
        // logarithm of the squared error (no square root), remembers the logarithm for the next
        // step's PI term (no second logarithm) and multiplies by the growth factor `1/fac` (no
        // division).
        let ln_err = 0.5 * math::ln(err_sq);
        if err_sq <= 1.0 {
            let growth = (SAFE * math::exp(PI_BETA * self.ln_err_old - PI_EXPO * ln_err))
                .clamp(FAC_MIN, FAC_MAX);
            let mut h_new = h * growth;
            if self.rejected_last {
                h_new = h_new.min(h);
            }
            self.ln_err_old = ln_err.max(LN_ERR_FLOOR);
            self.rejected_last = false;
            self.dense = Some(Dense {
                kind: StepKind::Explicit,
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
            self.h = h * FAC_MIN.max(SAFE * math::exp(-expo * ln_err));
            self.stats.rejected_steps += 1;
            self.rejected_last = true;
            Ok(false)
        }
    }
}
