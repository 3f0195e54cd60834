//! What the C interfaces of FMI 2.0 ([`crate::fmi2`]) and FMI 3.0 ([`crate::fmi3`]) do alike:
//! handle registries, the error barrier, and C arguments checked and converted into slices and
//! strings. Like them, the only other place with `unsafe` code.

pub mod fmu_states;
pub mod handles;

use std::ffi::{c_void, CStr, CString};
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use self::handles::Registry;
use crate::instance::{Instance, Status};

/// The object behind an instance handle.
pub struct Component {
    pub instance: Instance,
}

// SAFETY: FMI lets the importer call an instance from any thread, one call at a time; the only
// non-Send parts are the importer's logger and environment pointers, which it gave for exactly
// that use.
unsafe impl Send for Component {}

/// A C string without interior NULs.
pub fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        format!("panic: {s}")
    } else if let Some(s) = p.downcast_ref::<String>() {
        format!("panic: {s}")
    } else {
        "panic".to_string()
    }
}

/// The component behind the handle `c`, if it is a live one of `registry` (never for NULL, a
/// freed instance, an FMU state or any other value).
fn component<'a>(registry: &Registry<Component>, c: *mut c_void) -> Option<&'a mut Component> {
    let p = registry.get(c as usize)?;
    // SAFETY: the registry owns the boxed component until the FreeInstance function removes it,
    // and the importer makes one call at a time on an instance, so nothing else aliases it.
    Some(unsafe { &mut *p })
}

/// The error barrier of every function that takes an instance: an unknown handle is an error,
/// a panic puts the instance into its error state.
pub fn guard(
    registry: &Registry<Component>,
    c: *mut c_void,
    name: &'static str,
    f: impl FnOnce(&mut Instance) -> Status,
) -> Status {
    let Some(comp) = component(registry, c) else {
        return Status::Error;
    };
    match catch_unwind(AssertUnwindSafe(|| f(&mut comp.instance))) {
        Ok(s) => s,
        Err(p) => {
            let text = panic_text(p.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| comp.instance.poison(name, &text)));
            Status::Error
        }
    }
}

/// [`Instance::set_inputs_unchanged`] on the instance behind `c`: the call of a master that
/// sets its connected inputs before every step to the values they have, answered before the
/// general path sets up its frame and its argument checks' messages. `false` (an unknown
/// handle, a NULL array, a count that differs, any set that changes or cannot change a value)
/// leaves the call to the general path, which sets the values or reports what is wrong.
///
/// # Safety
/// As [`slice`] for `vr` and `value`.
#[inline(always)]
pub unsafe fn set_inputs_unchanged(
    registry: &Registry<Component>,
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    value: *const f64,
    nvalue: usize,
) -> bool {
    let Some(comp) = component(registry, c) else {
        return false;
    };
    if nvr != nvalue || (nvr > 0 && (vr.is_null() || value.is_null())) {
        return false;
    }
    // SAFETY: non-NULL (checked) and valid for `nvr` values (the caller's guarantee).
    let (vrs, values) = unsafe {
        (
            std::slice::from_raw_parts(vr, nvr),
            std::slice::from_raw_parts(value, nvr),
        )
    };
    // The test cannot panic; the barrier costs nothing where nothing can unwind.
    catch_unwind(AssertUnwindSafe(|| {
        comp.instance.set_inputs_unchanged(vrs, values)
    }))
    .unwrap_or(false)
}

/// A slice from a C array; NULL is allowed only for `n == 0`.
///
/// # Safety
/// A non-NULL `p` points to `n` initialized values that stay valid and unaliased for `'a`.
pub unsafe fn slice<'a, T>(
    inst: &Instance,
    fname: &str,
    what: &str,
    p: *const T,
    n: usize,
) -> Result<&'a [T], Status> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(null_array(inst, fname, what, n));
    }
    // SAFETY: the caller guarantees `n` valid elements (the FMI calling convention).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As [`slice`], for writing.
pub unsafe fn slice_mut<'a, T>(
    inst: &Instance,
    fname: &str,
    what: &str,
    p: *mut T,
    n: usize,
) -> Result<&'a mut [T], Status> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(null_array(inst, fname, what, n));
    }
    // SAFETY: as in `slice`, for writing.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// A non-NULL `p` points to writable memory of its type, valid for `'a`.
pub unsafe fn out_ptr<'a, T>(
    inst: &Instance,
    fname: &str,
    what: &str,
    p: *mut T,
) -> Result<&'a mut T, Status> {
    if p.is_null() {
        return Err(null_pointer(inst, fname, what));
    }
    // SAFETY: a non-NULL output argument points to writable memory of its type.
    Ok(unsafe { &mut *p })
}

/// Out of line and cold, so that the calls with valid arguments neither build the message's
/// arguments nor load the logger.
#[cold]
#[inline(never)]
fn null_array(inst: &Instance, fname: &str, what: &str, n: usize) -> Status {
    inst.log_error(&format!("{fname}: {what} is NULL but its length is {n}"));
    Status::Error
}

#[cold]
#[inline(never)]
fn null_pointer(inst: &Instance, fname: &str, what: &str) -> Status {
    inst.log_error(&format!("{fname}: {what} is NULL"));
    Status::Error
}

/// The value of an `Ok`, or return the status of an `Err`.
macro_rules! tri {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(s) => return s,
        }
    };
}
pub(crate) use tri;

/// # Safety
/// A non-NULL `p` is a NUL-terminated string valid for `'a`.
pub unsafe fn str_arg<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        return None;
    }
    // SAFETY: a non-NULL string argument is NUL-terminated.
    unsafe { CStr::from_ptr(p) }.to_str().ok()
}
