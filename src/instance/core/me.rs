//! Model Exchange: time, continuous states, derivatives, nominals, and the directional
//! derivatives of both interfaces.

use super::*;

impl<const N: usize> Core<N>
where
    Stage<N>: StageModel<N>,
{
    // ----- Model Exchange ------------------------------------------------------------------

    pub fn set_time(&mut self, t: f64) -> Result<(), Rejected> {
        if !t.is_finite() {
            return Err(format!("time = {t}: allowed is a finite time"));
        }
        self.time = t;
        self.sync_input_signal();
        Ok(())
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Rejected> {
        self.check_len("nx", x.len())?;
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(format!(
                "state {} = {v}: allowed are finite values only",
                <Stage<N> as StageModel<N>>::STATE_NAMES[i]
            ));
        }
        self.x.as_mut_slice().copy_from_slice(x);
        Ok(())
    }

    pub(super) fn check_len(&self, what: &str, n: usize) -> Result<(), Rejected> {
        if n == N {
            Ok(())
        } else {
            Err(format!(
                "{what} = {n}: this model has {N} continuous states"
            ))
        }
    }

    pub fn get_continuous_states(&self, out: &mut [f64]) -> Result<(), Rejected> {
        self.check_len("nx", out.len())?;
        if let Some((i, v)) = self.x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(format!(
                "state {} = {v} is not finite at t = {}",
                <Stage<N> as StageModel<N>>::STATE_NAMES[i],
                self.time
            ));
        }
        out.copy_from_slice(self.x.as_slice());
        Ok(())
    }

    pub fn get_derivatives(&self, out: &mut [f64]) -> Result<(), Rejected> {
        self.check_len("nx", out.len())?;
        let f = self.stage.rhs(self.time, &self.x);
        out.copy_from_slice(f.as_slice());
        if out.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(format!("non-finite derivative at t = {}", self.time))
        }
    }

    pub fn get_nominals(&self, out: &mut [f64]) -> Result<(), Rejected> {
        self.check_len("nx", out.len())?;
        let nominals = self.stage.state_nominals();
        if let Some((i, v)) = nominals
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v > 0.0))
        {
            return Err(format!(
                "nominal of state {} = {v} is not a finite value > 0",
                <Stage<N> as StageModel<N>>::STATE_NAMES[i]
            ));
        }
        out.copy_from_slice(nominals.as_slice());
        Ok(())
    }

    // ----- directional derivatives ---------------------------------------------------------

    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), Rejected> {
        if let Some(d) = dv_known.iter().find(|d| !d.is_finite()) {
            return Err(format!("dvKnown = {d}: allowed are finite values"));
        }
        let sys = self.system();
        let mut seed_x = SVector::<f64, N>::zeros();
        let mut seed_u = SVector::<f64, 4>::zeros();
        for (&vr, &dv) in knowns.iter().zip(dv_known) {
            let v = self.lookup(vr)?;
            match v.slot {
                Slot::State(s) => seed_x[s.index(sys).unwrap_or(0)] += dv,
                Slot::Input(i) => seed_u[i.index()] += dv,
                _ => {
                    return Err(format!(
                        "{} as a known: allowed are states and inputs",
                        describe(v)
                    ))
                }
            }
        }
        let dx =
            self.stage.jacobian(self.time, &self.x) * seed_x + self.stage.input_jacobian() * seed_u;
        let s = self.stage.output_jacobian(&self.x);
        let seed_ref = self.stage.reference_input_jacobian() * seed_u;
        let dy = s.dx * seed_x + s.dref * seed_ref;
        for (k, &vr) in unknowns.iter().enumerate() {
            let v = self.lookup(vr)?;
            dv_unknown[k] = match v.slot {
                Slot::Derivative(st) => dx[st.index(sys).unwrap_or(0)],
                Slot::State(st) => seed_x[st.index(sys).unwrap_or(0)],
                Slot::Output(o) => dy[o.index()],
                _ => {
                    return Err(format!(
                        "{} as an unknown: allowed are state derivatives and outputs",
                        describe(v)
                    ))
                }
            };
        }
        if let Some(d) = dv_unknown.iter().find(|d| !d.is_finite()) {
            return Err(format!(
                "directional derivative {d} is not finite at t = {}",
                self.time
            ));
        }
        Ok(())
    }
}
