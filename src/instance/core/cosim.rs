//! Co-Simulation: `fmi2DoStep` and the input and output derivatives.

use super::*;

impl<const N: usize> Core<N>
where
    Stage<N>: StageModel<N>,
{
    // ----- Co-Simulation -------------------------------------------------------------------

    /// One communication step to exactly `tc + h`. No allocation unless it fails.
    pub fn do_step(&mut self, tc: f64, h: f64) -> Result<(), Rejected> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(format!(
                "communicationStepSize = {h}: allowed is a finite value > 0"
            ));
        }
        let tol = TIME_RTOL * self.time.abs().max(h);
        if !tc.is_finite() || (tc - self.time).abs() > tol {
            return Err(format!(
                "currentCommunicationPoint = {tc} does not match the FMU's time {} \
                 (allowed difference {tol:e})",
                self.time
            ));
        }
        // The step ends on the importer's clock, `tc + h`: summing step sizes here would drift
        // from it (1e-12 relative after 1e5 steps of 1 ms). `tc` equals the FMU's time within
        // the tolerance, so a restored state fed the same `tc` continues identically.
        let t_end = tc + h;
        if t_end <= self.time {
            return Err(format!(
                "communicationStepSize = {h} is below the time resolution at t = {}",
                self.time
            ));
        }
        if let Some(stop) = self.stop_time {
            if t_end > stop + TIME_RTOL * stop.abs().max(h) {
                return Err(format!(
                    "step to t = {t_end} ends past stopTime = {stop} set in fmi2SetupExperiment"
                ));
            }
        }
        if self.dirty {
            self.sync_input_signal();
            self.integrator.invalidate();
            self.dirty = false;
        }
        if let Err(e) = self.integrator.integrate_to(&self.stage, t_end) {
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
        self.time = t_end;
        self.last_successful_time = t_end;
        self.stage.input.t0 = t_end;
        self.stage.input.value = self.inputs;
        Ok(())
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
