//! A logger that records messages, for the Rust tests and benchmarks that import the C interface.

use std::ptr;

use super::common::{text, Records};
use motion_stage::fmi2::types::*;

/// One log call as the importer saw it.
#[derive(Clone, Debug, PartialEq)]
pub struct LogRecord {
    /// The componentEnvironment passed back by the FMU.
    pub env: usize,
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    /// The message with `%%` turned back into `%`.
    pub message: String,
    /// The format string as received.
    pub raw: String,
}

/// Collects log calls; its address is the componentEnvironment of [`LogRecorder::callbacks`].
#[derive(Debug, Default)]
pub struct LogRecorder {
    records: Records<LogRecord>,
}

extern "C" fn record(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the address of a live LogRecorder (see `callbacks`).
    let rec = unsafe { &*(env as *const LogRecorder) };
    let raw = text(message);
    let entry = LogRecord {
        env: env as usize,
        instance: text(instance),
        status,
        category: text(category),
        message: raw.replace("%%", "%"),
        raw,
    };
    rec.records.push(entry);
}

impl LogRecorder {
    pub fn new() -> Box<Self> {
        Box::default()
    }

    /// Callbacks whose componentEnvironment is this recorder; it must outlive the instances.
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: variadic_logger(record),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: self as *const Self as *mut std::ffi::c_void,
        }
    }

    /// The address that log calls must carry as their environment.
    pub fn env(&self) -> usize {
        self as *const Self as usize
    }

    pub fn take(&self) -> Vec<LogRecord> {
        self.records.take()
    }

    pub fn records(&self) -> Vec<LogRecord> {
        self.records.all()
    }
}

/// Callbacks with no logger at all (allowed by importers that do not log).
pub fn silent_callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: ptr::null_mut(),
    }
}

/// A logger with a fixed argument list, for importers written in stable Rust (which cannot
/// define variadic functions). It receives the format string, which this FMU always passes with
/// no further arguments and with `%` escaped as `%%`.
pub type FixedLogger =
    extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);

/// `logger` as the variadic `fmi2CallbackLogger`. Sound for callers that, like this FMU, pass
/// no variadic arguments: on the supported C ABIs the fixed arguments are passed identically.
pub fn variadic_logger(logger: FixedLogger) -> fmi2CallbackLogger {
    // SAFETY: same fixed parameters; the callee never reads variadic arguments (see above).
    Some(unsafe {
        std::mem::transmute::<
            FixedLogger,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(logger)
    })
}
