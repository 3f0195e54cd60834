//! `fmi2Get*` / `fmi2Set*`: values by value reference, the checks of a set and the stability
//! analysis that a retuned parameter refreshes.

use super::*;
use crate::model::{InputVar, OutputVar, Reference};

impl<const N: usize> Core<N>
where
    Stage<N>: StageModel<N>,
{
    // ----- values --------------------------------------------------------------------------

    /// The stability verdict, computed when outdated.
    pub(super) fn stability(&mut self) -> (f64, bool) {
        if let Some(s) = self.stability {
            return s;
        }
        let s = match analysis::linear_stability(self.system(), &self.stage.params) {
            Ok(st) => (st.lambda_max, st.stable),
            Err(_) => (f64::NAN, false),
        };
        self.stability = Some(s);
        s
    }

    /// Recomputes lambda_max; a warning text when there is no slipping equilibrium.
    pub fn update_stability(&mut self) -> Option<String> {
        self.stability = None;
        match analysis::linear_stability(self.system(), &self.stage.params) {
            Ok(st) => {
                self.stability = Some((st.lambda_max, st.stable));
                None
            }
            Err(e) => {
                self.stability = Some((f64::NAN, false));
                Some(format!(
                    "linear stability analysis not available ({e}): lambda_max is undefined \
                     (fmi2GetReal refuses it), linearly_stable = false"
                ))
            }
        }
    }

    /// `get_real` when every reference is a state or an output with a finite value (a master
    /// reading its signals after each step): the same values, computed as there, in a tighter
    /// loop. `false` leaves the call to `get_real` (`out` may be partly written).
    #[inline]
    pub fn get_signals(&self, vrs: &[u32], out: &mut [f64]) -> bool {
        if self.read_state_vector(vrs, out) {
            return true;
        }
        let targets = variables::read_targets(self.system());
        let mut reference = None;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            let Some(&target) = targets.get(vr as usize) else {
                return false;
            };
            let y = if let Some(&x) = self.x.as_slice().get(target.slot()) {
                x
            } else if let Some(k) = target.output_var() {
                self.output_at(k, &mut reference)
            } else {
                return false;
            };
            if !y.is_finite() {
                return false;
            }
            *o = y;
        }
        true
    }

    /// A read of every state in state order (what an observer reads after each step): one
    /// comparison of the references and a copy. `false`: not such a read, or a state is not
    /// finite (the general path refuses it with the message).
    #[inline]
    fn read_state_vector(&self, vrs: &[u32], out: &mut [f64]) -> bool {
        let (Ok(requested), Ok(out), Some(states)) = (
            <&[u32; N]>::try_from(vrs),
            <&mut [f64; N]>::try_from(out),
            variables::state_vector_vrs::<N>(self.system()),
        ) else {
            return false;
        };
        if requested != states {
            return false;
        }
        // Without early exits, so that the test of all states compiles to a few vector
        // instructions.
        if !self.x.iter().fold(true, |ok, x| ok & x.is_finite()) {
            return false;
        }
        *out = self.x.into();
        true
    }

    /// Output `k` now, with the reference computed at the first output of a call. Out of line,
    /// so that a read of states only keeps the small frame of its loop.
    #[inline(never)]
    fn output_at(&self, k: OutputVar, reference: &mut Option<Reference>) -> f64 {
        let re = reference.get_or_insert_with(|| self.stage.reference(self.time));
        self.stage.output(k, re, &self.x)
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), Rejected> {
        let mut reference = None;
        let mut derivs = None;
        for (k, &vr) in vrs.iter().enumerate() {
            // The states straight from the state vector (a non-finite one takes the general
            // path below, which refuses it with the message).
            if let Some(&x) = variables::state_index(self.system(), vr).and_then(|i| self.x.get(i))
            {
                if x.is_finite() {
                    out[k] = x;
                    continue;
                }
            }
            let v = self.lookup(vr)?;
            if v.kind != Kind::Real {
                return Err(Self::kind_error(v, "Real"));
            }
            out[k] = match v.slot {
                Slot::Param(id) => self.stage.params.value(id),
                Slot::RelTol => self.rel_tol,
                Slot::MaxStep => self.max_step,
                Slot::Input(i) => self.inputs.get(i),
                Slot::State(s) => s.index(self.system()).map_or(f64::NAN, |i| self.x[i]),
                Slot::Derivative(s) => {
                    let f = *derivs.get_or_insert_with(|| self.stage.rhs(self.time, &self.x));
                    s.index(self.system()).map_or(f64::NAN, |i| f[i])
                }
                Slot::Output(o) => {
                    let re = *reference.get_or_insert_with(|| self.stage.reference(self.time));
                    self.stage.output(o, &re, &self.x)
                }
                Slot::LambdaMax => self.stability().0,
                _ => return Err(Self::kind_error(v, "Real")),
            };
            // Never OK with a non-finite value. lambda_max is undefined when no slipping
            // equilibrium exists (v_r = 0; a warning was logged at exitInitializationMode).
            if !out[k].is_finite() {
                return Err(if v.slot == Slot::LambdaMax {
                    format!(
                        "{} is undefined: no linear analysis at the slipping equilibrium for \
                         v_r = {} and the current parameters",
                        describe(v),
                        self.stage.params.v_r
                    )
                } else {
                    format!(
                        "{} = {} is not finite at t = {}",
                        describe(v),
                        out[k],
                        self.time
                    )
                });
            }
        }
        Ok(())
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), Rejected> {
        for (k, &vr) in vrs.iter().enumerate() {
            let v = self.lookup(vr)?;
            out[k] = match v.option_type() {
                Some(e) => self.option_value(e),
                None => return Err(Self::kind_error(v, "Integer")),
            };
        }
        Ok(())
    }

    /// The 1-based value of option `e`, as both its forms report it.
    pub(super) fn option_value(&self, e: EnumType) -> i32 {
        match e {
            EnumType::ReferenceSource => {
                variables::reference_source_value(self.stage.options.reference_source)
            }
            EnumType::Solver => variables::method_value(self.method),
        }
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), Rejected> {
        for (k, &vr) in vrs.iter().enumerate() {
            let v = self.lookup(vr)?;
            out[k] = match v.slot {
                Slot::UseInternalController => self.stage.options.use_internal_controller,
                Slot::UseFeedforward => self.stage.options.use_feedforward,
                Slot::LinearlyStable => self.stability().1,
                _ => return Err(Self::kind_error(v, "Boolean")),
            } as i32;
        }
        Ok(())
    }

    /// Whether `v` may be set now (FMI 2.0 section 4.2.4 / 3.2.3). The sets masters make at
    /// every step (inputs, tunable parameters between steps) are decided inline.
    #[inline]
    pub(super) fn check_settable(&self, v: &Variable) -> Result<(), Rejected> {
        use FmiState::*;
        let st = self.state;
        let allowed = match (v.causality, v.variability) {
            (Causality::Input, _) => matches!(
                st,
                StepComplete | EventMode | ContinuousTimeMode | Instantiated | InitializationMode
            ),
            (Causality::Parameter, Variability::Tunable) => match self.fmu_type {
                FmuType::CoSimulation => st == StepComplete,
                FmuType::ModelExchange => st == EventMode,
            },
            _ => false,
        };
        if allowed {
            Ok(())
        } else {
            self.check_settable_slow(v)
        }
    }

    #[cold]
    pub(super) fn check_settable_slow(&self, v: &Variable) -> Result<(), Rejected> {
        use FmiState::*;
        let st = self.state;
        let before_init = matches!(st, Instantiated | InitializationMode);
        let ok = match (v.causality, v.variability) {
            (Causality::Parameter, Variability::Fixed) => before_init,
            (Causality::Parameter, Variability::Tunable) => {
                before_init
                    || match self.fmu_type {
                        FmuType::CoSimulation => st == StepComplete,
                        FmuType::ModelExchange => st == EventMode,
                    }
            }
            (Causality::Input, _) => {
                before_init || matches!(st, StepComplete | EventMode | ContinuousTimeMode)
            }
            (Causality::Output, _) if v.is_state() => before_init,
            _ => {
                return Err(format!(
                    "{} is {}: it cannot be set",
                    describe(v),
                    match v.causality {
                        Causality::CalculatedParameter => "a calculated parameter",
                        Causality::Local => "a state derivative",
                        _ => "a calculated output",
                    }
                ))
            }
        };
        if ok {
            return Ok(());
        }
        let allowed = match (v.causality, v.variability, self.fmu_type) {
            (Causality::Parameter, Variability::Fixed, _) => {
                "it is a fixed parameter, settable only before fmi2ExitInitializationMode"
            }
            (Causality::Parameter, _, FmuType::CoSimulation) => {
                "it is a tunable parameter, settable before fmi2ExitInitializationMode and \
                 between communication steps"
            }
            (Causality::Parameter, _, FmuType::ModelExchange) => {
                "it is a tunable parameter, settable before fmi2ExitInitializationMode and in \
                 Event Mode"
            }
            (Causality::Output, _, _) => {
                "it is a state, whose start value is settable only before \
                 fmi2ExitInitializationMode"
            }
            _ => "inputs are not settable in this state",
        };
        Err(format!(
            "{} cannot be set in state {:?}: {allowed}",
            describe(v),
            st
        ))
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<Option<String>, Rejected> {
        self.set_real_checked(vrs, values)
    }

    /// Where a set of reals may skip the general path: `None` outside the states where
    /// fmi2SetReal sets inputs, else the slots of [`variables::SETTABLE`] it may write (the
    /// inputs, and where they are settable too, the tunable parameters).
    #[inline(always)]
    fn fast_sets(&self) -> Option<&'static [u8; variables::LOOKUP_LEN]> {
        use FmiState::*;
        let tunables = match (self.fmu_type, self.state) {
            (FmuType::CoSimulation, StepComplete) | (FmuType::ModelExchange, EventMode) => true,
            (_, StepComplete | EventMode | ContinuousTimeMode) => false,
            _ => return None,
        };
        Some(variables::set_slots(self.system(), tunables))
    }

    /// The current values of the Reals a set after initialization may write, in the slot order
    /// of [`variables::SETTABLE`]: copies, so that each set value costs one indexed load.
    #[inline(always)]
    fn settable_values(&self) -> [f64; variables::SETTABLE] {
        let mut v = [0.0; variables::SETTABLE];
        let (inputs, gains) = v.split_at_mut(InputVar::ALL.len());
        inputs.copy_from_slice(&self.inputs.to_array());
        gains.copy_from_slice(&self.stage.params.tunable_values());
        v
    }

    /// The call of a master that sets its connected inputs before every step to the values they
    /// have: `true` if every value is the current value (bit for bit) of a Real input, or of a
    /// tunable parameter, in a state of [`Self::fast_sets`] (where `fmi2SetReal` is allowed, so
    /// that a `true` needs no call-sequence check). Such a set changes nothing. It reads only,
    /// calls nothing and cannot panic, so that the C entry answers it without a stack frame of
    /// saved registers; `false` leaves the call to `set_real`.
    #[inline(always)]
    pub fn set_inputs_unchanged(&self, vrs: &[u32], values: &[f64]) -> bool {
        let Some(slots) = self.fast_sets() else {
            return false;
        };
        let current = self.settable_values();
        for (&vr, &value) in vrs.iter().zip(values) {
            let c = slots
                .get(vr as usize)
                .and_then(|&s| current.get(s as usize));
            if c.map(|c| c.to_bits()) != Some(value.to_bits()) {
                return false;
            }
        }
        true
    }

    /// The call of a master that sets its connected inputs before every step, answered without
    /// the general path's setup: `true` if every value is a finite value of a Real input, or of
    /// a tunable parameter that it leaves unchanged (bit for bit), in a state of
    /// [`Self::fast_sets`]; then the inputs are set as `set_real` sets them (an unchanged one
    /// changes nothing). `false` changes nothing and leaves the call to `set_real`.
    pub fn set_inputs_fast(&mut self, vrs: &[u32], values: &[f64]) -> bool {
        let Some(slots) = self.fast_sets() else {
            return false;
        };
        let mut current = self.settable_values();
        let mut changed = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let slot = slots.get(vr as usize).map_or(usize::MAX, |&s| s as usize);
            let Some(c) = current.get_mut(slot) else {
                return false;
            };
            // The current value is finite: only a change needs the check. A changed tunable
            // parameter takes the general path (it retunes the controller).
            if c.to_bits() != value.to_bits() {
                if slot >= InputVar::ALL.len() || !value.is_finite() {
                    return false;
                }
                *c = value;
                changed = true;
            }
        }
        if changed {
            // As `apply_reals`: the state stays continuous, the integrator keeps its step size
            // controller.
            let mut inputs = [0.0; InputVar::ALL.len()];
            inputs.copy_from_slice(&current[..InputVar::ALL.len()]);
            self.inputs = Inputs::from_array(inputs);
            self.integrator.input_changed();
            self.sync_input_signal();
        }
        true
    }

    #[inline(never)]
    pub(super) fn set_real_checked(
        &mut self,
        vrs: &[u32],
        values: &[f64],
    ) -> Result<Option<String>, Rejected> {
        let before_init = matches!(
            self.state,
            FmiState::Instantiated | FmiState::InitializationMode
        );
        let (params, any_change) = self.check_reals(vrs, values)?;
        if !(any_change || before_init) {
            return Ok(None);
        }
        if let (Some(params), false) = (params, before_init) {
            params
                .validate()
                .map_err(|e| format!("rejected, the parameters would be invalid: {e}"))?;
        }
        self.apply_reals(vrs, values, before_init)
    }

    /// The checks of `set_real` before anything changes: the parameters as the call would leave
    /// them (`None` if it changes none) and whether it changes any value at all.
    #[inline(always)]
    pub(super) fn check_reals(
        &self,
        vrs: &[u32],
        values: &[f64],
    ) -> Result<(Option<Params>, bool), Rejected> {
        // Pass 1: check everything, so that a rejected call changes nothing. A parameter or
        // input set to the value it has (bit for bit: -0.0 is a change from 0.0, NaN is
        // refused) changes nothing and needs no further check: masters that set every
        // connected input before every step pay for the call only.
        // The parameters as this call would leave them, copied at the first changed one.
        let mut params: Option<Params> = None;
        let mut any_change = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.lookup(vr)?;
            if v.kind != Kind::Real {
                return Err(Self::kind_error(v, "Real"));
            }
            self.check_settable(v)?;
            if !value.is_finite() {
                return Err(format!(
                    "{} = {value}: allowed are finite values only",
                    describe(v)
                ));
            }
            match v.slot {
                Slot::Param(id)
                    if params
                        .as_ref()
                        .unwrap_or(&self.stage.params)
                        .value(id)
                        .to_bits()
                        != value.to_bits() =>
                {
                    id.check(value)?;
                    *params.get_or_insert(self.stage.params).value_mut(id) = value;
                    any_change = true;
                }
                Slot::Input(i) => {
                    any_change |= self.inputs.get(i).to_bits() != value.to_bits();
                }
                Slot::RelTol => {
                    let (lo, hi) = (v.min().unwrap_or(0.0), v.max.unwrap_or(1.0));
                    if !(lo..=hi).contains(&value) {
                        return Err(format!(
                            "{} = {value}: allowed is {lo:e} <= rel_tol <= {hi}",
                            describe(v)
                        ));
                    }
                }
                Slot::MaxStep if value < 0.0 => {
                    return Err(format!(
                        "{} = {value}: allowed is max_step >= 0 (0: no limit)",
                        describe(v)
                    ));
                }
                _ => {}
            }
        }
        Ok((params, any_change))
    }

    /// Applies a checked `set_real`.
    #[inline(always)]
    pub(super) fn apply_reals(
        &mut self,
        vrs: &[u32],
        values: &[f64],
        before_init: bool,
    ) -> Result<Option<String>, Rejected> {
        // Pass 2: apply; values that did not change leave the integrator alone.
        let mut retuned = false;
        let mut changed = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let Some(v) = variables::find(self.system(), vr) else {
                continue;
            };
            match v.slot {
                Slot::Param(id) if self.stage.params.value(id).to_bits() != value.to_bits() => {
                    *self.stage.params.value_mut(id) = value;
                    retuned = true;
                }
                Slot::RelTol => {
                    self.rel_tol = value;
                    self.rel_tol_set = true;
                }
                Slot::MaxStep => self.max_step = value,
                Slot::Input(i) => {
                    let slot = self.inputs.get_mut(i);
                    if slot.to_bits() != value.to_bits() {
                        *slot = value;
                        // The state stays continuous: the integrator keeps its step size
                        // controller (synced below, so the next step needs no `dirty`).
                        // Before initialization there is nothing to keep: exit rebuilds it.
                        if !matches!(
                            self.state,
                            FmiState::Instantiated | FmiState::InitializationMode
                        ) {
                            self.integrator.input_changed();
                        }
                        changed = true;
                    }
                }
                Slot::State(s) => {
                    if let Some(i) = s.index(self.system()) {
                        self.x[i] = value;
                    }
                }
                _ => {}
            }
        }
        if changed || retuned || before_init {
            self.sync_input_signal();
        }
        if retuned {
            self.dirty = true;
            if before_init {
                self.stability = None;
            } else {
                return Ok(self.update_stability());
            }
        }
        Ok(None)
    }

    /// Sets options through their Enumeration or Integer form. Both forms hold one value; a set
    /// of the default through one form does not undo a non-default value set through the other
    /// (tools that write every parameter write the untouched form's default), and two different
    /// non-default values through the two forms are refused.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Rejected> {
        // Pass 1: check everything and work out the new option values, so that a rejected
        // call changes nothing.
        let mut sets = self.option_sets;
        let mut chosen = EnumType::ALL.map(|e| self.option_value(e));
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = self.lookup(vr)?;
            let (Kind::Integer | Kind::Enumeration(_), Some(e)) = (v.kind, v.option_type()) else {
                return Err(Self::kind_error(v, "Integer"));
            };
            self.check_settable(v)?;
            let n = e.items().len() as i32;
            if !(1..=n).contains(&value) {
                return Err(format!(
                    "{} = {value}: allowed are {}",
                    describe(v),
                    e.mapping()
                ));
            }
            let (k, form) = (e.index(), usize::from(v.kind == Kind::Integer));
            let is_default = value == e.default_value();
            if let Some(held) = sets[k][1 - form].filter(|&h| h != value) {
                if is_default {
                    sets[k][form] = None;
                    continue;
                }
                let other = variables::of_system(self.system())
                    .find(|o| o.option_type() == Some(e) && o.kind != v.kind)
                    .map_or_else(String::new, describe);
                return Err(format!(
                    "{} = {value} conflicts with {other} = {held} set before: both are forms \
                     of one option ({}); set one of them, or both to the same value",
                    describe(v),
                    e.mapping()
                ));
            }
            sets[k][form] = (!is_default).then_some(value);
            chosen[k] = value;
        }
        // Pass 2: apply; an option set to the value it has changes nothing.
        // Every value was checked against the items above.
        let reference_source =
            variables::reference_source_of(chosen[EnumType::ReferenceSource.index()])
                .unwrap_or(self.stage.options.reference_source);
        let method = variables::method_of(chosen[EnumType::Solver.index()]).unwrap_or(self.method);
        self.option_sets = sets;
        if reference_source != self.stage.options.reference_source || method != self.method {
            self.stage.options.reference_source = reference_source;
            self.method = method;
            self.dirty = true;
        }
        Ok(())
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), Rejected> {
        for &vr in vrs {
            let v = self.lookup(vr)?;
            if v.kind != Kind::Boolean {
                return Err(Self::kind_error(v, "Boolean"));
            }
            self.check_settable(v)?;
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let Some(v) = variables::find(self.system(), vr) else {
                continue;
            };
            let flag = match v.slot {
                Slot::UseInternalController => &mut self.stage.options.use_internal_controller,
                Slot::UseFeedforward => &mut self.stage.options.use_feedforward,
                _ => continue,
            };
            // A set to the value it has changes nothing (the integrator continues).
            if *flag != (value != 0) {
                *flag = value != 0;
                self.dirty = true;
            }
        }
        Ok(())
    }

    /// Makes `stage.input` the signal of the current step: held values plus slopes from `time`.
    pub(super) fn sync_input_signal(&mut self) {
        self.stage.input.t0 = self.time;
        self.stage.input.value = self.inputs;
        self.stage.input.slope = self.slopes;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::TUNABLES;

    /// Each slot of the unchanged-set test holds the value that fmi2GetReal reads for its
    /// variable, and a set of every settable variable to its value is taken as unchanged while
    /// one that differs in a single bit of any value is not.
    fn check<const N: usize>(system: System)
    where
        Stage<N>: StageModel<N>,
    {
        let mut core = Core::<N>::new(FmuType::CoSimulation);
        core.inputs = Inputs::from_array([1.25, 2.5, 3.75, 5.0]);
        for (k, &id) in TUNABLES.iter().enumerate() {
            *core.stage.params.value_mut(id) = 100.0 + k as f64;
        }
        core.state = FmiState::StepComplete;
        let slots = variables::set_slots(system, true);
        let vrs: Vec<u32> = (0..slots.len() as u32)
            .filter(|&vr| slots[vr as usize] != u8::MAX)
            .collect();
        assert_eq!(vrs.len(), variables::SETTABLE, "{system:?}");
        let mut values = vec![0.0; vrs.len()];
        core.get_real(&vrs, &mut values).unwrap();
        let current = core.settable_values();
        for (&vr, &v) in vrs.iter().zip(&values) {
            assert_eq!(
                current[slots[vr as usize] as usize], v,
                "{system:?} vr {vr}"
            );
        }
        let before = (core.inputs, core.stage.params);
        assert!(core.set_inputs_unchanged(&vrs, &values), "{system:?}");
        assert!(core.set_inputs_fast(&vrs, &values), "{system:?}");
        assert_eq!((core.inputs, core.stage.params), before);
        for k in 0..vrs.len() {
            let mut other = values.clone();
            other[k] = f64::from_bits(other[k].to_bits() ^ 1);
            let tunable = slots[vrs[k] as usize] as usize >= InputVar::ALL.len();
            assert!(
                !core.set_inputs_unchanged(&vrs, &other),
                "{system:?} vr {}",
                vrs[k]
            );
            // A changed input is taken (and set); a changed gain is left to the general path.
            assert_eq!(
                core.set_inputs_fast(&vrs, &other),
                !tunable,
                "{system:?} vr {}",
                vrs[k]
            );
            assert!(core.set_inputs_fast(&vrs, &values), "{system:?}");
        }
    }

    #[test]
    fn settable_slots_hold_their_variables_values() {
        check::<4>(System::Alpha);
        check::<6>(System::Beta);
    }
}
