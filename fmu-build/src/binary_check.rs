//! Checks of one platform binary read from its bytes: the right format and architectures, exactly
//! the FMI 2.0 functions exported, no debug information, and (macOS) only the system library
//! linked.

use object::read::macho::{FatArch, MachOFatFile32};
use object::{Architecture, BinaryFormat, NameOrOrdinal, Object};

use crate::platforms::Platform;

/// The 44 functions of the FMI 2.0 C interface (fmi2Functions.h): 25 common, 10 Model Exchange,
/// 9 Co-Simulation.
pub const FMI2_FUNCTIONS: [&str; 44] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The macOS libraries the library may link: the system library only.
const DARWIN_LIBRARIES: [&str; 1] = ["/usr/lib/libSystem.B.dylib"];

/// Checks `data`, the binary for `platform`; `what` names it in the errors.
pub fn check_binary(platform: Platform, data: &[u8], what: &str) -> Result<(), String> {
    match platform {
        Platform::Linux64 => check_single(data, BinaryFormat::Elf, Architecture::X86_64, what),
        Platform::Win64 => check_single(data, BinaryFormat::Pe, Architecture::X86_64, what),
        Platform::Darwin64 => check_universal(data, what),
    }
}

/// A universal Mach-O with exactly an x86_64 and an arm64 slice, each checked on its own.
fn check_universal(data: &[u8], what: &str) -> Result<(), String> {
    let fat = MachOFatFile32::parse(data)
        .map_err(|e| format!("{what}: not a universal (fat) Mach-O library: {e}"))?;
    let mut arches: Vec<Architecture> = Vec::new();
    for arch in fat.arches() {
        let slice = arch
            .data(data)
            .map_err(|e| format!("{what}: unreadable slice: {e}"))?;
        let a = arch.architecture();
        check_single(
            slice,
            BinaryFormat::MachO,
            a,
            &format!("{what} ({a:?} slice)"),
        )?;
        arches.push(a);
    }
    arches.sort_by_key(|a| format!("{a:?}"));
    let want = [Architecture::Aarch64, Architecture::X86_64];
    if arches != want {
        return Err(format!(
            "{what}: slices {arches:?}, expected exactly {want:?}"
        ));
    }
    Ok(())
}

fn check_single(
    data: &[u8],
    format: BinaryFormat,
    arch: Architecture,
    what: &str,
) -> Result<(), String> {
    let file = object::File::parse(data).map_err(|e| format!("{what}: unreadable binary: {e}"))?;
    if file.format() != format || file.architecture() != arch {
        return Err(format!(
            "{what}: {:?} {:?}, expected {format:?} {arch:?}",
            file.format(),
            file.architecture()
        ));
    }
    if file.has_debug_symbols() {
        return Err(format!("{what}: carries debug information (not stripped)"));
    }
    let names = exported_names(&file, what)?;
    compare_exports(&names, what)?;
    if format == BinaryFormat::MachO {
        let libs = file
            .import_libraries()
            .map_err(|e| format!("{what}: unreadable load commands: {e}"))?;
        for lib in libs {
            let lib = lib.map_err(|e| format!("{what}: unreadable load command: {e}"))?;
            let name = String::from_utf8_lossy(lib.name());
            if !DARWIN_LIBRARIES.contains(&name.as_ref()) {
                return Err(format!(
                    "{what}: links {name}; only {DARWIN_LIBRARIES:?} is allowed"
                ));
            }
        }
    }
    Ok(())
}

fn exported_names(file: &object::File, what: &str) -> Result<Vec<String>, String> {
    let exports = file
        .exports()
        .map_err(|e| format!("{what}: unreadable export table: {e}"))?;
    let mut names = Vec::new();
    for export in exports {
        let export = export.map_err(|e| format!("{what}: unreadable export: {e}"))?;
        let name = match export.name() {
            NameOrOrdinal::Name(n) => String::from_utf8_lossy(n).into_owned(),
            NameOrOrdinal::Ordinal(o) => format!("#{o}"),
        };
        // Mach-O symbol names carry the C prefix `_`.
        let name = match (file.format(), name.strip_prefix('_')) {
            (BinaryFormat::MachO, Some(n)) => n.to_string(),
            _ => name,
        };
        names.push(name);
    }
    names.sort();
    Ok(names)
}

/// Exactly the FMI 2.0 functions, each once, and nothing else.
pub fn compare_exports(names: &[String], what: &str) -> Result<(), String> {
    let missing: Vec<&str> = FMI2_FUNCTIONS
        .iter()
        .copied()
        .filter(|f| !names.iter().any(|n| n == f))
        .collect();
    let extra: Vec<&String> = names
        .iter()
        .filter(|n| !FMI2_FUNCTIONS.contains(&n.as_str()))
        .collect();
    let mut dup = names.to_vec();
    dup.dedup();
    if !missing.is_empty() || !extra.is_empty() || dup.len() != names.len() {
        return Err(format!(
            "{what}: exports {} symbols, expected the {} fmi2 functions; missing {missing:?}, \
             not allowed {extra:?}",
            names.len(),
            FMI2_FUNCTIONS.len()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all() -> Vec<String> {
        let mut v: Vec<String> = FMI2_FUNCTIONS.iter().map(|s| s.to_string()).collect();
        v.sort();
        v
    }

    #[test]
    fn the_function_list_has_44_distinct_names() {
        let mut v = all();
        v.dedup();
        assert_eq!(v.len(), 44);
    }

    #[test]
    fn extra_missing_and_duplicate_exports_are_errors() {
        assert!(compare_exports(&all(), "x").is_ok());
        let mut extra = all();
        extra.push("rust_eh_personality".into());
        let e = compare_exports(&extra, "x").unwrap_err();
        assert!(e.contains("rust_eh_personality"), "{e}");
        let mut missing = all();
        missing.retain(|n| n != "fmi2DoStep");
        assert!(compare_exports(&missing, "x")
            .unwrap_err()
            .contains("fmi2DoStep"));
        let mut dup = all();
        dup.push("fmi2DoStep".into());
        dup.sort();
        assert!(compare_exports(&dup, "x").is_err());
    }

    #[test]
    fn non_binaries_are_rejected() {
        for p in [Platform::Linux64, Platform::Win64, Platform::Darwin64] {
            assert!(check_binary(p, b"not a library", "junk").is_err());
        }
    }
}
