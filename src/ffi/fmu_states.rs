//! The FMU-state functions of both interfaces: the same steps on each one's registry, with its
//! own function and argument names in the messages. The instance call is passed in, so each
//! interface keeps its own call-sequence rules.

use std::ffi::c_void;
use std::ptr;

use super::handles::{Registry, CAPACITY};
use super::{out_ptr, slice, slice_mut, tri};
use crate::instance::fmu_state::FmuState;
use crate::instance::{Instance, Status};

/// What one interface calls its FMU-state functions and their state argument.
pub struct Names {
    pub get: &'static str,
    pub free: &'static str,
    pub size: &'static str,
    pub serialize: &'static str,
    pub deserialize: &'static str,
    /// `FMUstate` (FMI 2.0) or `FMUState` (FMI 3.0).
    pub arg: &'static str,
}

/// One interface's live FMU states, behind opaque handles.
pub struct FmuStates {
    registry: Registry<FmuState>,
    pub names: Names,
}

type New = Result<Option<Box<FmuState>>, Status>;

impl FmuStates {
    pub const fn new(kind: usize, names: Names) -> Self {
        Self {
            registry: Registry::new(kind),
            names,
        }
    }

    /// The FMU state behind the handle `s`, if it is a live one of this registry.
    pub fn lookup<'a>(&self, s: *mut c_void) -> Option<&'a mut FmuState> {
        let p = self.registry.get(s as usize)?;
        // SAFETY: the registry owns the boxed state until the FreeFMUState function removes it;
        // the importer does not use one state in two calls at once.
        Some(unsafe { &mut *p })
    }

    /// As [`Self::lookup`], for reading.
    pub fn state<'a>(&self, s: *mut c_void) -> Option<&'a FmuState> {
        self.lookup(s).map(|s| &*s)
    }

    /// Registers a new FMU state; its handle, or an error when the registry is full.
    fn insert(
        &self,
        inst: &Instance,
        fname: &str,
        st: Box<FmuState>,
    ) -> Result<*mut c_void, Status> {
        match self.registry.insert(st) {
            Some(h) => Ok(h as *mut c_void),
            None => {
                inst.log_error(&format!(
                    "{fname}: too many live FMU states ({CAPACITY}); free some with {}",
                    self.names.free
                ));
                Err(Status::Error)
            }
        }
    }

    /// GetFMUState: `copy` writes into the importer's state `*slot` or returns a new one.
    ///
    /// # Safety
    /// `slot`: NULL or a valid pointer to the importer's state variable.
    pub unsafe fn get(
        &self,
        inst: &mut Instance,
        slot: *mut *mut c_void,
        copy: impl FnOnce(&mut Instance, Option<&mut FmuState>) -> New,
    ) -> Status {
        let n = &self.names;
        let slot = tri!(unsafe { out_ptr(inst, n.get, n.arg, slot) });
        let existing = if slot.is_null() {
            None
        } else {
            match self.lookup(*slot) {
                Some(s) => Some(s),
                None => {
                    inst.log_error(&format!(
                        "{}: *{} is not NULL and not a state of this FMU",
                        n.get, n.arg
                    ));
                    return Status::Error;
                }
            }
        };
        match copy(inst, existing) {
            Ok(Some(new)) => {
                *slot = tri!(self.insert(inst, n.get, new));
                Status::Ok
            }
            Ok(None) => Status::Ok,
            Err(s) => s,
        }
    }

    /// FreeFMUState after the instance allowed it (`allowed`); sets `*slot` to NULL.
    ///
    /// # Safety
    /// `slot`: NULL or a valid pointer to the importer's state variable.
    pub unsafe fn free(&self, inst: &Instance, slot: *mut *mut c_void, allowed: Status) -> Status {
        if allowed != Status::Ok || slot.is_null() {
            return allowed;
        }
        // SAFETY: non-NULL pointer to the importer's state variable.
        let slot = unsafe { &mut *slot };
        if slot.is_null() {
            return Status::Ok;
        }
        if self.registry.remove(*slot as usize).is_none() {
            let n = &self.names;
            inst.log_error(&format!(
                "{}: *{} is not a live state of this FMU (already freed, or never returned by \
                 {} / {})",
                n.free, n.arg, n.get, n.deserialize
            ));
            return Status::Error;
        }
        *slot = ptr::null_mut();
        Status::Ok
    }

    /// SerializedFMUStateSize: `size_of` the state `s` into `*size`.
    ///
    /// # Safety
    /// `size`: NULL or valid for writing.
    pub unsafe fn size(
        &self,
        inst: &Instance,
        s: *mut c_void,
        size: *mut usize,
        size_of: impl FnOnce(&Instance, Option<&FmuState>) -> Result<usize, Status>,
    ) -> Status {
        let out = tri!(unsafe { out_ptr(inst, self.names.size, "size", size) });
        *out = tri!(size_of(inst, self.state(s)));
        Status::Ok
    }

    /// SerializeFMUState: `write` the state `s` into the importer's buffer.
    ///
    /// # Safety
    /// `buffer`: NULL or valid for writing `size` bytes.
    pub unsafe fn serialize(
        &self,
        inst: &Instance,
        s: *mut c_void,
        buffer: *mut u8,
        size: usize,
        write: impl FnOnce(&Instance, Option<&FmuState>, &mut [u8]) -> Status,
    ) -> Status {
        let fname = self.names.serialize;
        let out = tri!(unsafe { slice_mut(inst, fname, "serializedState", buffer, size) });
        write(inst, self.state(s), out)
    }

    /// DeserializeFMUState: `read` the bytes into the importer's state `*slot` or a new one.
    ///
    /// # Safety
    /// `buffer`: NULL or valid for reading `size` bytes; `slot`: NULL or a valid pointer to the
    /// importer's state variable.
    pub unsafe fn deserialize(
        &self,
        inst: &mut Instance,
        buffer: *const u8,
        size: usize,
        slot: *mut *mut c_void,
        read: impl FnOnce(&mut Instance, &[u8], Option<&mut FmuState>) -> New,
    ) -> Status {
        let n = &self.names;
        let bytes = tri!(unsafe { slice(inst, n.deserialize, "serializedState", buffer, size) });
        let slot = tri!(unsafe { out_ptr(inst, n.deserialize, n.arg, slot) });
        match read(inst, bytes, self.lookup(*slot)) {
            Ok(Some(new)) => *slot = tri!(self.insert(inst, n.deserialize, new)),
            Ok(None) => {}
            Err(s) => return s,
        }
        Status::Ok
    }
}
