//! FMU states: a copy of the core for `fmi2GetFMUstate`, and a byte format for
//! `fmi2SerializeFMUstate` that holds no pointers and is valid in another process.
//!
//! Layout (little endian): magic `MSTAGE\r\n` (8 bytes), format version u32, system u8
//! (1 alpha, 2 beta), fmuType u8 (0 ME, 1 CS), 2 reserved zero bytes, payload length u64, the
//! MessagePack payload (self-describing, so the integrator's own serde forms work; exact for
//! every f64), and an FNV-1a 64 checksum of everything before it.
//!
//! The checksum only catches corruption: anyone can recompute it. So a decoded state is then
//! checked as strictly as the API checks what it is given ([`check_core`]): a buffer is
//! accepted only if a sequence of valid calls could have produced it.

use super::core::Core;
use super::variables::{self, VR_REL_TOL};
use super::{AnyCore, FmiState, FmuType};
use crate::model::{Inputs, ParamId, Stage, StageModel, System};

pub const MAGIC: [u8; 8] = *b"MSTAGE\r\n";
pub const FORMAT_VERSION: u32 = 2;
const HEADER: usize = 8 + 4 + 1 + 1 + 2 + 8;

/// What an `fmi2FMUstate` handle stands for (the handle itself is checked in [`crate::fmi2`]).
#[derive(Clone)]
pub struct FmuState {
    pub core: AnyCore,
}

impl FmuState {
    pub fn new(core: AnyCore) -> Self {
        Self { core }
    }

    /// Whether this state can be restored into `target` (same system and interface).
    pub fn check_fits(&self, target: &AnyCore) -> Result<(), String> {
        if self.core.system() != target.system() || self.core.fmu_type() != target.fmu_type() {
            return Err(format!(
                "the FMU state belongs to {:?}/{:?}, this instance is {:?}/{:?}",
                self.core.system(),
                self.core.fmu_type(),
                target.system(),
                target.fmu_type()
            ));
        }
        Ok(())
    }
}

/// 64-bit FNV-1a.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn system_id(s: System) -> u8 {
    match s {
        System::Alpha => 1,
        System::Beta => 2,
    }
}

fn type_id(t: FmuType) -> u8 {
    match t {
        FmuType::ModelExchange => 0,
        FmuType::CoSimulation => 1,
    }
}

pub fn serialize(core: &AnyCore) -> Vec<u8> {
    // Encoding cannot fail on these plain structs; an empty payload would be rejected on read.
    let payload = rmp_serde::to_vec(core).unwrap_or_default();
    let mut out = Vec::with_capacity(HEADER + payload.len() + 8);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.push(system_id(core.system()));
    out.push(type_id(core.fmu_type()));
    out.extend_from_slice(&[0, 0]);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let sum = fnv1a64(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// Reads bytes written by [`serialize`], checking every field.
pub fn deserialize(bytes: &[u8], system: System, fmu_type: FmuType) -> Result<AnyCore, String> {
    if bytes.len() < HEADER + 8 {
        return Err(format!(
            "serialized state of {} bytes is too short (at least {} expected)",
            bytes.len(),
            HEADER + 8
        ));
    }
    if bytes[..8] != MAGIC {
        return Err("not a serialized MotionStage FMU state (wrong magic bytes)".into());
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != FORMAT_VERSION {
        return Err(format!(
            "serialized state has format version {version}, this FMU reads {FORMAT_VERSION}"
        ));
    }
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[16..24]);
    let len = u64::from_le_bytes(len);
    if len != (bytes.len() - HEADER - 8) as u64 {
        return Err(format!(
            "serialized state is truncated or padded: payload length {len}, {} bytes present",
            bytes.len() - HEADER - 8
        ));
    }
    let body = &bytes[..bytes.len() - 8];
    let mut sum = [0u8; 8];
    sum.copy_from_slice(&bytes[bytes.len() - 8..]);
    if u64::from_le_bytes(sum) != fnv1a64(body) {
        return Err("serialized state is corrupted (checksum mismatch)".into());
    }
    if bytes[12] != system_id(system) || bytes[13] != type_id(fmu_type) {
        return Err(format!(
            "serialized state belongs to another model or interface (system id {}, type {}), \
             this instance is {:?}/{:?}",
            bytes[12], bytes[13], system, fmu_type
        ));
    }
    let core: AnyCore = rmp_serde::from_slice(&body[HEADER..])
        .map_err(|e| format!("serialized state cannot be decoded: {e}"))?;
    if core.system() != system || core.fmu_type() != fmu_type {
        return Err("serialized state does not match its header".into());
    }
    let mut core = core;
    match &mut core {
        AnyCore::Alpha(c) => check_core(c),
        AnyCore::Beta(c) => check_core(c),
    }
    .map_err(|e| format!("serialized state refused: {e}"))?;
    Ok(core)
}

fn finite_inputs(u: &Inputs) -> bool {
    u.to_array().iter().all(|v| v.is_finite())
}

/// Whether `c` is a state that valid calls could have produced; recomputes what is derived
/// (the stability verdict) instead of trusting it. The integrator must be the fresh one before
/// initialization, and consistent after it; its last step is recomputed where it is used next
/// (Co-Simulation between steps). In the Error state only fmi2Reset or another state can
/// follow, so the integrator a failed step left is not checked.
pub fn check_core<const N: usize>(c: &mut Core<N>) -> Result<(), String>
where
    Stage<N>: StageModel<N>,
{
    use FmiState::*;
    let before_init = matches!(c.state, Instantiated | InitializationMode);
    let cs = c.fmu_type == FmuType::CoSimulation;
    match (c.state, cs) {
        (EventMode | ContinuousTimeMode, true) | (StepComplete, false) => {
            return Err(format!(
                "state {:?} does not exist in {:?}",
                c.state, c.fmu_type
            ));
        }
        _ => {}
    }
    check_parameters(c, before_init)?;
    check_settings(c)?;
    check_times(c, cs)?;
    check_values(c, cs)?;
    check_integrator(c, cs, before_init)
}

/// Each parameter as fmi2SetReal checks it, the whole set as fmi2ExitInitializationMode does
/// once past it.
fn check_parameters<const N: usize>(c: &Core<N>, before_init: bool) -> Result<(), String>
where
    Stage<N>: StageModel<N>,
{
    let p = &c.stage.params;
    for id in ParamId::ALL {
        let v = p.value(id);
        if !v.is_finite() {
            return Err(format!(
                "parameter {} = {v}: allowed are finite values only",
                id.name()
            ));
        }
        id.check(v)?;
    }
    if !before_init {
        p.validate().map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// rel_tol, max_step and the experiment's tolerance in their ranges.
fn check_settings<const N: usize>(c: &Core<N>) -> Result<(), String>
where
    Stage<N>: StageModel<N>,
{
    if let Some(v) = variables::find(c.system(), VR_REL_TOL) {
        let (lo, hi) = (v.min().unwrap_or(0.0), v.max.unwrap_or(1.0));
        if !(lo..=hi).contains(&c.rel_tol) {
            return Err(format!(
                "rel_tol = {}: allowed is {lo:e} <= rel_tol <= {hi}",
                c.rel_tol
            ));
        }
    }
    if !(c.max_step.is_finite() && c.max_step >= 0.0) {
        return Err(format!(
            "max_step = {}: allowed is max_step >= 0 (0: no limit)",
            c.max_step
        ));
    }
    if let Some(tol) = c.setup_tolerance {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(format!("tolerance = {tol}: allowed is a finite value > 0"));
        }
    }
    Ok(())
}

/// Finite times; in Co-Simulation the last successful time is the time, not after the stop
/// time.
fn check_times<const N: usize>(c: &Core<N>, cs: bool) -> Result<(), String>
where
    Stage<N>: StageModel<N>,
{
    if !(c.time.is_finite() && c.last_successful_time.is_finite()) {
        return Err(format!(
            "time = {}, last successful time = {}: allowed are finite times",
            c.time, c.last_successful_time
        ));
    }
    if cs && c.last_successful_time.to_bits() != c.time.to_bits() {
        return Err(format!(
            "last successful time {} differs from the time {}",
            c.last_successful_time, c.time
        ));
    }
    if let Some(stop) = c.stop_time {
        let slack = 1e-9 * stop.abs().max(c.time.abs());
        if !stop.is_finite() || (cs && c.time > stop + slack) {
            return Err(format!(
                "stopTime = {stop}: allowed is a finite time, not before the time {}",
                c.time
            ));
        }
    }
    Ok(())
}

/// Finite states and inputs, and the model's input signal the one the inputs give.
fn check_values<const N: usize>(c: &Core<N>, cs: bool) -> Result<(), String>
where
    Stage<N>: StageModel<N>,
{
    if let Some((i, v)) = c.x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(format!(
            "state {} = {v}: allowed are finite values only",
            <Stage<N> as StageModel<N>>::STATE_NAMES[i]
        ));
    }
    if !(finite_inputs(&c.inputs) && finite_inputs(&c.slopes)) {
        return Err("an input or input derivative is not finite".into());
    }
    if c.slopes != Inputs::default() && !(cs && c.dirty) {
        // fmi2SetRealInputDerivatives marks the step to come as a restart.
        return Err("input derivatives pending without a restart of the integrator".into());
    }
    // The input signal of the model is the inputs held from the current time on; after a step
    // with input derivatives it still carries their slopes until the next step restarts.
    let sig = &c.stage.input;
    let slope_ok = sig.slope == c.slopes
        || (cs && c.dirty && c.slopes == Inputs::default() && finite_inputs(&sig.slope));
    if sig.t0.to_bits() != c.time.to_bits() || sig.value != c.inputs || !slope_ok {
        return Err("the model's input signal differs from the inputs".into());
    }
    Ok(())
}

/// The stability verdict recomputed; the integrator fresh before initialization, else with
/// the settings the parameters give and recomputed by [`crate::solver::Integrator::check_restored`].
fn check_integrator<const N: usize>(
    c: &mut Core<N>,
    cs: bool,
    before_init: bool,
) -> Result<(), String>
where
    Stage<N>: StageModel<N>,
{
    // Derived: recomputed, never taken from the buffer.
    if !before_init || c.stability.is_some() {
        let _ = c.update_stability();
    }
    if before_init {
        // fmi2Instantiate and fmi2Reset create it; nothing touches it before initialization.
        if c.integrator != Core::<N>::new(c.fmu_type).integrator {
            return Err("an integrator state before initialization".into());
        }
        return Ok(());
    }
    if c.state != FmiState::Error {
        let expected = c.integrator_settings();
        if *c.integrator.settings() != expected {
            return Err(format!(
                "its integrator settings are not the ones the parameters give (rel_tol, \
                 max_step, solver, nominals, at most {} internal steps per doStep)",
                expected.max_steps
            ));
        }
        if cs && c.state == FmiState::StepComplete {
            c.integrator
                .check_restored(&c.stage.prepared(), c.time, &c.x, !c.dirty)?;
        } else {
            // Not used again (ME, Terminated): only its own consistency.
            let (t, x) = (c.integrator.t(), c.integrator.state());
            c.integrator
                .check_restored(&c.stage.prepared(), t, &x, false)?;
        }
    }
    Ok(())
}
