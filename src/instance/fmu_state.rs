//! FMU states: a copy of the core for `fmi2GetFMUstate`, and a byte format for
//! `fmi2SerializeFMUstate` that holds no pointers and is valid in another process.
//!
//! Layout (little endian): magic `MSTAGE\r\n` (8 bytes), format version u32, system u8
//! (1 alpha, 2 beta), fmuType u8 (0 ME, 1 CS), 2 reserved zero bytes, payload length u64, the
//! MessagePack payload (self-describing, so the integrator's own serde forms work; exact for
//! every f64), and an FNV-1a 64 checksum of everything before it.

use super::{AnyCore, FmuType};
use crate::model::System;

pub const MAGIC: [u8; 8] = *b"MSTAGE\r\n";
pub const FORMAT_VERSION: u32 = 1;
const HEADER: usize = 8 + 4 + 1 + 1 + 2 + 8;
const TAG: u64 = 0x4d53_5441_4745_5354;

/// What an `fmi2FMUstate` pointer points to.
#[derive(Clone)]
pub struct FmuState {
    /// Checked before use, to reject pointers that are not ours.
    tag: u64,
    pub core: AnyCore,
}

impl FmuState {
    pub fn new(core: AnyCore) -> Self {
        Self { tag: TAG, core }
    }

    /// Clears the tag before the memory is freed, so a second free is detected.
    pub fn invalidate(&mut self) {
        self.tag = 0;
    }

    pub fn is_valid(&self) -> bool {
        self.tag == TAG
    }

    /// Whether this state can be restored into `target` (same system and interface).
    pub fn check_fits(&self, target: &AnyCore) -> Result<(), String> {
        if !self.is_valid() {
            return Err("the FMU state pointer does not point to a state of this FMU".into());
        }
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
    Ok(core)
}
