//! Co-Simulation: `fmi2DoStep` and the input and output derivatives.

use super::*;

impl<const N: usize> Core<N>
where
    Stage<N>: StageModel<N>,
{
    // ----- Co-Simulation -------------------------------------------------------------------

    /// The end `tc + h` of a communication step, after the checks of its arguments (the
    /// message is formatted only when one fails).
    #[inline(always)]
    fn step_end(&self, tc: f64, h: f64) -> Result<f64, BadStep> {
        // `h` finite and > 0 is `1 <= bits <= f64::MAX's bits` (zero, negatives, infinity and
        // NaN lie outside): one comparison, where `h > 0.0 && h < INFINITY` compiles to a
        // dozen integer tests of the bits.
        if h.to_bits().wrapping_sub(1) >= f64::MAX.to_bits() {
            return Err(BadStep::Size);
        }
        let tol = TIME_RTOL * self.time.abs().max(h);
        if !(tc.abs() < f64::INFINITY && (tc - self.time).abs() <= tol) {
            return Err(BadStep::Point { tol });
        }
        // The step ends on the importer's clock, `tc + h`: summing step sizes here would drift
        // from it (1e-12 relative after 1e5 steps of 1 ms). `tc` equals the FMU's time within
        // the tolerance, so a restored state fed the same `tc` continues identically.
        let t_end = tc + h;
        if t_end <= self.time {
            return Err(BadStep::Resolution);
        }
        match self.stop_time {
            Some(stop) if t_end > stop + TIME_RTOL * stop.abs().max(h) => {
                Err(BadStep::PastStop { t_end, stop })
            }
            _ => Ok(t_end),
        }
    }

    #[cold]
    fn bad_step(&self, e: BadStep, tc: f64, h: f64) -> Rejected {
        match e {
            BadStep::Size => format!("communicationStepSize = {h}: allowed is a finite value > 0"),
            BadStep::Point { tol } => format!(
                "currentCommunicationPoint = {tc} does not match the FMU's time {} \
                 (allowed difference {tol:e})",
                self.time
            ),
            BadStep::Resolution => format!(
                "communicationStepSize = {h} is below the time resolution at t = {}",
                self.time
            ),
            BadStep::PastStop { t_end, stop } => format!(
                "step to t = {t_end} ends past stopTime = {stop} set in fmi2SetupExperiment"
            ),
        }
    }

    /// The start of `do_step` when nothing was set since the last step (a master's grid): the
    /// same checks, then the point served from the integrator's last step if it lies within
    /// it, else the end to integrate to with [`Self::integrate_step`]. [`Quick::General`]
    /// changes nothing and leaves the call to `do_step` (which also reports what the checks
    /// refused). The caller has checked the call sequence.
    #[inline]
    pub fn step_quick(&mut self, tc: f64, h: f64) -> Quick {
        if self.dirty || self.slopes != Inputs::default() {
            return Quick::General;
        }
        let Ok(t_end) = self.step_end(tc, h) else {
            return Quick::General;
        };
        if self.integrator.may_serve() && self.integrator.serve_within(t_end) {
            self.x = self.integrator.state();
            self.step_done(t_end);
            return Quick::Served;
        }
        Quick::Integrate(t_end)
    }

    /// One communication step to exactly `tc + h`. No allocation unless it fails.
    pub fn do_step(&mut self, tc: f64, h: f64) -> Result<(), Rejected> {
        let t_end = self.step_end(tc, h).map_err(|e| self.bad_step(e, tc, h))?;
        if self.dirty {
            self.sync_input_signal();
            self.integrator.invalidate();
            self.dirty = false;
        }
        self.integrate_step(t_end)
    }

    /// The integration of a communication step to `t_end`, after its checks.
    #[inline(never)]
    pub fn integrate_step(&mut self, t_end: f64) -> Result<(), Rejected> {
        if let Err(e) = self.integrator.integrate_to(&self.stage.prepared(), t_end) {
            self.state = FmiState::Error;
            return Err(format!(
                "integration from t = {} to {t_end} failed: {e}; outputs stay at the last \
                 successful time {}",
                self.time, self.last_successful_time
            ));
        }
        let x = self.integrator.state();
        if !x.iter().all(|v| v.is_finite()) {
            self.state = FmiState::Error;
            return Err(format!(
                "non-finite state at t = {t_end}; outputs stay at the last successful time {}",
                self.last_successful_time
            ));
        }
        self.x = x;
        // Interpolated inputs continue to the communication point, then are held.
        if self.slopes != Inputs::default() {
            self.inputs = self.stage.input.at(t_end);
            self.slopes = Inputs::default();
            self.dirty = true;
        }
        self.step_done(t_end);
        Ok(())
    }

    /// The time and the held inputs at the end of an accepted communication step.
    #[inline]
    fn step_done(&mut self, t_end: f64) {
        self.time = t_end;
        self.last_successful_time = t_end;
        self.stage.input.t0 = t_end;
        self.stage.input.value = self.inputs;
    }

    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Rejected> {
        for k in 0..vrs.len() {
            let v = self.lookup(vrs[k])?;
            if v.causality != Causality::Input {
                return Err(format!("{} is not an input", describe(v)));
            }
            if orders[k] != 1 {
                return Err(format!(
                    "order {} for {}: allowed is 1 (first derivative only)",
                    orders[k],
                    describe(v)
                ));
            }
            if !values[k].is_finite() {
                return Err(format!(
                    "derivative of {} = {}: allowed are finite values only",
                    describe(v),
                    values[k]
                ));
            }
        }
        let mut a = self.slopes.to_array();
        for k in 0..vrs.len() {
            if let Some(Variable {
                slot: Slot::Input(i),
                ..
            }) = variables::find(self.system(), vrs[k])
            {
                a[i.index()] = values[k];
            }
        }
        self.slopes = Inputs::from_array(a);
        self.dirty = true;
        self.sync_input_signal();
        Ok(())
    }

    pub fn get_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        out: &mut [f64],
    ) -> Result<(), Rejected> {
        let f = self.stage.rhs(self.time, &self.x);
        let dy = self.stage.output_derivatives(self.time, &self.x);
        for k in 0..vrs.len() {
            let v = self.lookup(vrs[k])?;
            if v.causality != Causality::Output {
                return Err(format!("{} is not an output", describe(v)));
            }
            if orders[k] != 1 {
                return Err(format!(
                    "order {} for {}: allowed is 1 (maxOutputDerivativeOrder)",
                    orders[k],
                    describe(v)
                ));
            }
            out[k] = match v.slot {
                Slot::State(s) => s.index(self.system()).map_or(f64::NAN, |i| f[i]),
                Slot::Output(o) => dy[o.index()],
                _ => f64::NAN,
            };
            if !out[k].is_finite() {
                return Err(format!(
                    "derivative of {} = {} is not finite at t = {}",
                    describe(v),
                    out[k],
                    self.time
                ));
            }
        }
        Ok(())
    }
}

/// What [`Core::step_quick`] did.
pub enum Quick {
    /// The step is done, from the integrator's last step.
    Served,
    /// The checks passed; the step integrates to this end.
    Integrate(f64),
    /// Nothing done: the step needs `do_step`.
    General,
}

/// What [`Core::step_end`] refused.
enum BadStep {
    /// `h` not finite or not positive.
    Size,
    /// `tc` not the FMU's time within `tol`.
    Point { tol: f64 },
    /// `tc + h` not after the FMU's time.
    Resolution,
    /// `tc + h` past the stop time.
    PastStop { t_end: f64, stop: f64 },
}
