//! Checks of an integrator read from a serialized FMU state: recomputed, not trusted.

use nalgebra::SVector;

use super::*;
use crate::ode::OdeSystem;

/// Most a counter of [`Stats`] may hold in a restored integrator: far above any run, and far
/// enough below `u64::MAX` that counting on cannot overflow.
const STATS_LIMIT: u64 = 1 << 62;

fn inconsistent(what: &str) -> Result<(), String> {
    Err(format!("its integrator state is inconsistent: {what}"))
}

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
        self.check_point(t, x)?;
        self.check_counters()?;
        self.check_controller()?;
        self.check_landing_matrix(sys)?;
        match &self.dense {
            None => self.check_without_step(sys, continues),
            Some(d) => self.check_last_step(sys, d, continues),
        }
    }

    /// The shared matrix of the landing steps: only in [`Method::Auto`], only after a landing
    /// step (or a restart from one), formed at a finite point for a step size in range,
    /// regular there, and with the system's `df/dt` there where the system has one. That the
    /// last step took it is checked with the step.
    fn check_landing_matrix<S: OdeSystem<N>>(&self, sys: &S) -> Result<(), String> {
        let Some(w) = &self.landing else {
            return Ok(());
        };
        let after_landing = match &self.dense {
            None => true,
            Some(d) => d.kind == StepKind::Landing && w.t <= d.t0,
        };
        if self.settings.method != Method::Auto || !after_landing {
            return inconsistent("a landing matrix without a landing step");
        }
        if !(w.t.is_finite()
            && finite(&w.x)
            && finite(&w.f_t)
            && w.h > 0.0
            && w.h <= H_LIMIT
            && w.reuses <= LANDING_REUSES
            && w.rho.is_finite()
            && w.rho >= 0.0)
        {
            return inconsistent("the landing matrix is out of range");
        }
        let f_t = sys.time_derivative(w.t, &w.x);
        let jac = sys.jacobian(w.t, &w.x);
        if f_t.is_some_and(|f_t| !same(&f_t, &w.f_t))
            || !finite_m(&jac)
            || iteration::factor(&jac, w.h, ros34pw2::GAMMA, S::UNIT_ROWS).is_none()
        {
            return inconsistent("the landing matrix is not one the system gives");
        }
        Ok(())
    }

    /// Finite values, standing at the instance's point `(t, x)`.
    fn check_point(&self, t: f64, x: &SVector<f64, N>) -> Result<(), String> {
        let floats = [self.t, self.tn, self.h, self.ln_err_old, self.h_old];
        if !(floats.iter().all(|v| v.is_finite())
            && finite(&self.x)
            && finite(&self.xn)
            && finite(&self.fxn)
            && finite(&self.power))
        {
            return inconsistent("a non-finite value");
        }
        if self.t.to_bits() != t.to_bits() || !same(&self.x, x) {
            return inconsistent("its time or state differs from the instance's");
        }
        Ok(())
    }

    /// The counters in the ranges a run gives and consistent with each other.
    fn check_counters(&self) -> Result<(), String> {
        let st = &self.stats;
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
            || st.implicit_steps > (1 + u64::from(LANDING_REUSES)) * st.lu_decompositions
            || st.jacobian_evals > st.lu_decompositions
        {
            return inconsistent("its step counters contradict each other");
        }
        Ok(())
    }

    /// The method, the stiffness counters and the step size controller memory.
    fn check_controller(&self) -> Result<(), String> {
        let method = self.settings.method;
        match (method, self.active) {
            (Method::Explicit, Active::Implicit) | (Method::Implicit, Active::Explicit) => {
                return inconsistent("the active method is not the one set");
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
            return inconsistent("the stiffness counters are out of range");
        }
        let norm = self.power.norm();
        if !(same(&self.power, &power_start()) || (norm - 1.0).abs() <= 1e-12) {
            return inconsistent("the power iteration vector is not normalized");
        }
        if !(LN_ERR_FLOOR..=0.0).contains(&self.ln_err_old)
            || self.first_step != (self.h_old == 0.0)
            || !(0.0..=H_LIMIT).contains(&self.h_old)
            || self.rejected_last
        {
            return inconsistent("the step size controller memory is out of range");
        }
        if !(0.0..=10.0 * H_LIMIT).contains(&self.h) {
            return inconsistent("the proposed step size is out of range");
        }
        Ok(())
    }

    /// Before the first step: the internal point is the instance's (or an Euler step of the
    /// time resolution from it), with the system's `f` there.
    fn check_without_step(&self, sys: &impl OdeSystem<N>, continues: bool) -> Result<(), String> {
        if self.stats.steps == 0 && self.h != 0.0 && self.t == self.tn {
            return inconsistent("a step size without a step");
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
            return inconsistent("its internal point is not the instance's point");
        }
        if self.f_valid && !euler && !same(&self.fxn, &sys.rhs(self.tn, &self.xn)) {
            return inconsistent("f at the internal point is not the system's");
        }
        Ok(())
    }

    /// The last step's dense output and, if the run continues from it, the step recomputed from
    /// its start point, bit for bit.
    fn check_last_step(
        &self,
        sys: &impl OdeSystem<N>,
        d: &Dense<N>,
        continues: bool,
    ) -> Result<(), String> {
        if self.stats.steps == 0 {
            return inconsistent("a dense output without a step");
        }
        if !(d.t0.is_finite() && d.h > 0.0 && d.h <= H_LIMIT && d.c.iter().all(finite)) {
            return inconsistent("the dense output interval or coefficients are out of range");
        }
        if self.h < 0.2 * d.h * (1.0 - 1e-15) || self.h > (10.0 * d.h).max(H_LIMIT) {
            return inconsistent("the proposed step size does not follow from the last step");
        }
        let auto = self.settings.method == Method::Auto;
        if d.kind.active() != self.active && !(auto && self.first_step) {
            return inconsistent("the last step's method contradicts the active one");
        }
        match d.kind {
            StepKind::Explicit if !self.first_step => {
                return inconsistent("implicit controller memory after an explicit step");
            }
            StepKind::Implicit if !self.first_step && self.h_old.to_bits() != d.h.to_bits() => {
                return inconsistent("the implicit controller memory is not the last step's");
            }
            StepKind::Landing
                if !auto
                    || d.h > LANDING_FRACTION * self.h.min(self.settings.max_step)
                    || !d.c[2..].iter().all(|c| c.iter().all(|&v| v == 0.0)) =>
            {
                return inconsistent("the landing step does not follow the rule of its method");
            }
            _ => {}
        }
        if self.tn.to_bits() != (d.t0 + d.h).to_bits()
            && (self.tn - d.t0).to_bits() != d.h.to_bits()
        {
            return inconsistent("the internal time is not the end of the last step");
        }
        if self.restart || !continues {
            // The next call starts over at (t, x): nothing else is used (a landing matrix is
            // checked above; any such matrix serves, within the tolerance).
            return Ok(());
        }
        // A landing step took the matrix: formed at its start point, or at an earlier one
        // (re-used) for the same step size.
        if d.kind == StepKind::Landing {
            let formed_here = |w: &LandingMatrix<N>| {
                w.t.to_bits() == d.t0.to_bits()
                    && same(&w.x, &d.c[0])
                    && w.h.to_bits() == d.h.to_bits()
            };
            match &self.landing {
                Some(w) if (d.h - w.h).abs() <= LANDING_H_TOL * w.h => {
                    if (w.reuses == 0) != formed_here(w) || (w.reuses > 0 && w.t >= d.t0) {
                        return inconsistent("the landing matrix is not the last step's");
                    }
                }
                _ => return inconsistent("the landing matrix is not the last step's"),
            }
        }
        // Where the user's point lies in the last step.
        let x_at_t = if self.t == self.tn {
            self.xn
        } else if self.t < self.tn && self.t >= d.t0 {
            d.eval(self.t)
        } else if self.t > self.tn && self.t - self.tn <= resolution(self.tn, self.t) {
            self.xn + self.fxn * (self.t - self.tn)
        } else {
            return inconsistent("the instance's time lies outside the last step");
        };
        // A landing step leaves `f` at its end to the next call; every other step computes it.
        if !same(&x_at_t, &self.x) || (!self.f_valid && d.kind != StepKind::Landing) {
            return inconsistent("the instance's state is not the last step's solution");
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
        inconsistent("its last step does not follow from the step's start point")
    }
    /// Whether the last step, taken again from `d.c[0]` with `f = k1`, gives the stored
    /// internal point, `f` there and the dense output, bit for bit.
    pub(super) fn same_step<S: OdeSystem<N>>(
        &self,
        sys: &S,
        d: &Dense<N>,
        k1: &SVector<f64, N>,
    ) -> bool {
        let x0 = &d.c[0];
        let (x1, f1, c) = match d.kind {
            StepKind::Explicit => {
                let (rtol, atol) = self.local_tol(dopri5::LOCAL_TOL_FRACTION);
                let tr = dopri5::trial(sys, d.t0, x0, k1, d.h, rtol, &atol, None);
                (tr.x1, tr.k7, tr.dense)
            }
            StepKind::Implicit => {
                let jac = sys.jacobian(d.t0, x0);
                let f_t = match sys.time_derivative(d.t0, x0) {
                    Some(f_t) => f_t,
                    None => {
                        let t1 = d.t0 + f64::EPSILON.sqrt() * d.t0.abs().max(d.h);
                        (sys.rhs(t1, x0) - k1) / (t1 - d.t0)
                    }
                };
                let Some(lu) = iteration::factor(&jac, d.h, rodas5p::GAMMA, S::UNIT_ROWS) else {
                    return false;
                };
                let (rtol, atol) = self.local_tol(rodas5p::LOCAL_TOL_FRACTION);
                let tr = rodas5p::trial(sys, d.t0, x0, k1, &f_t, &lu, d.h, rtol, &atol);
                (tr.x1, sys.rhs(self.tn, &tr.x1), tr.dense)
            }
            StepKind::Landing => {
                // With the shared matrix, formed again from its point (checked by the caller).
                let Some(w) = &self.landing else {
                    return false;
                };
                let jac = sys.jacobian(w.t, &w.x);
                let Some(lu) = iteration::factor(&jac, w.h, ros34pw2::GAMMA, S::UNIT_ROWS) else {
                    return false;
                };
                let (rtol, atol) = self.local_tol(ros34pw2::LOCAL_TOL_FRACTION);
                let tr = ros34pw2::trial(sys, d.t0, x0, k1, &w.f_t, &lu, d.h, rtol, &atol);
                if !(tr.smooth && tr.err <= 1.0) {
                    return false;
                }
                let zero = SVector::<f64, N>::zeros();
                (
                    tr.x1,
                    sys.rhs(self.tn, &tr.x1),
                    [*x0, tr.x1, zero, zero, zero],
                )
            }
        };
        same(&x1, &self.xn)
            && (!self.f_valid || same(&f1, &self.fxn))
            && c.iter().zip(d.c.iter()).all(|(a, b)| same(a, b))
    }
}
