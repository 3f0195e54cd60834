//! Checks of one platform binary read from its bytes: the right format and architectures, exactly
//! the FMI 2.0 functions exported, no debug information, and (macOS) only the system library
//! linked and a valid code signature on the arm64 slice.

use object::read::macho::{FatArch, MachOFatFile32};
use object::{Architecture, BinaryFormat, NameOrOrdinal, Object};
use sha2::{Digest, Sha256};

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

/// Checks `data`, the FMI 2.0 binary for `platform`; `what` names it in the errors.
pub fn check_binary(platform: Platform, data: &[u8], what: &str) -> Result<(), String> {
    check_binary_of(platform, data, what, &FMI2_FUNCTIONS)
}

/// As [`check_binary`], for a binary that must export exactly `functions`.
pub fn check_binary_of(
    platform: Platform,
    data: &[u8],
    what: &str,
    functions: &[&str],
) -> Result<(), String> {
    let f = functions;
    match platform {
        Platform::Linux64 => check_single(data, BinaryFormat::Elf, Architecture::X86_64, what, f),
        Platform::LinuxAarch64 => {
            check_single(data, BinaryFormat::Elf, Architecture::Aarch64, what, f)
        }
        Platform::Win64 => check_single(data, BinaryFormat::Pe, Architecture::X86_64, what, f),
        Platform::Darwin64 => check_universal(data, what, f),
    }
}

/// A universal Mach-O with exactly an x86_64 and an arm64 slice, each checked on its own.
fn check_universal(data: &[u8], what: &str, functions: &[&str]) -> Result<(), String> {
    let slices = macho_slices(data, what)?;
    for (a, slice) in &slices {
        check_macho_slice(slice, *a, &format!("{what} ({a:?} slice)"), functions)?;
    }
    let mut arches: Vec<Architecture> = slices.iter().map(|(a, _)| *a).collect();
    arches.sort_by_key(|a| format!("{a:?}"));
    let want = [Architecture::Aarch64, Architecture::X86_64];
    if arches != want {
        return Err(format!(
            "{what}: slices {arches:?}, expected exactly {want:?}"
        ));
    }
    Ok(())
}

/// The slices of a universal (fat) Mach-O library, with their architectures.
pub fn macho_slices<'a>(
    data: &'a [u8],
    what: &str,
) -> Result<Vec<(Architecture, &'a [u8])>, String> {
    let fat = MachOFatFile32::parse(data)
        .map_err(|e| format!("{what}: not a universal (fat) Mach-O library: {e}"))?;
    fat.arches()
        .iter()
        .map(|arch| {
            let slice = arch
                .data(data)
                .map_err(|e| format!("{what}: unreadable slice: {e}"))?;
            Ok((arch.architecture(), slice))
        })
        .collect()
}

/// One thin Mach-O library of architecture `arch`; an arm64 one must carry a valid signature.
pub fn check_macho_slice(
    data: &[u8],
    arch: Architecture,
    what: &str,
    functions: &[&str],
) -> Result<(), String> {
    check_single(data, BinaryFormat::MachO, arch, what, functions)?;
    if arch == Architecture::Aarch64 {
        check_code_signature(data, what)?;
    }
    Ok(())
}

fn check_single(
    data: &[u8],
    format: BinaryFormat,
    arch: Architecture,
    what: &str,
    functions: &[&str],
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
    compare_exports_of(&names, what, functions)?;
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

fn u32_at(data: &[u8], at: usize, big: bool) -> Option<u32> {
    let b: [u8; 4] = data.get(at..at.checked_add(4)?)?.try_into().ok()?;
    Some(if big {
        u32::from_be_bytes(b)
    } else {
        u32::from_le_bytes(b)
    })
}

/// Apple silicon maps only signed pages: the slice's code directory (SHA-256, ad hoc from the
/// linker) must cover the file up to the signature and every page hash must match, also after
/// the strip that follows the link.
pub fn check_code_signature(macho: &[u8], what: &str) -> Result<(), String> {
    let bad = |m: &str| format!("{what}: code signature: {m}");
    let ncmds = u32_at(macho, 16, false).ok_or_else(|| bad("truncated header"))?;
    let mut at = 32usize;
    let mut sig = None;
    for _ in 0..ncmds {
        let cmd = u32_at(macho, at, false).ok_or_else(|| bad("truncated load command"))?;
        let size = u32_at(macho, at + 4, false).ok_or_else(|| bad("truncated load command"))?;
        if cmd == 0x1d {
            sig = u32_at(macho, at + 8, false);
        }
        at += size.max(8) as usize;
    }
    let base = sig.ok_or_else(|| bad("missing (no LC_CODE_SIGNATURE)"))? as usize;
    let be = |off: usize| u32_at(macho, off, true).ok_or_else(|| bad("truncated"));
    if be(base)? != 0xfade_0cc0 {
        return Err(bad("no embedded signature blob"));
    }
    for i in 0..be(base + 8)? as usize {
        let (slot, off) = (be(base + 12 + 8 * i)?, be(base + 16 + 8 * i)? as usize);
        let cd = base + off;
        if slot != 0 || be(cd)? != 0xfade_0c02 {
            continue;
        }
        let hash_off = be(cd + 16)? as usize;
        let n_code = be(cd + 28)? as usize;
        let code_limit = be(cd + 32)? as usize;
        let fields = macho
            .get(cd + 36..cd + 40)
            .ok_or_else(|| bad("truncated"))?;
        let (hash_size, hash_type, page_log2) = (fields[0], fields[1], fields[3]);
        if hash_type != 2 || hash_size != 32 {
            return Err(bad(&format!("hash type {hash_type}, expected SHA-256")));
        }
        let page = 1usize << page_log2.min(30);
        if code_limit != base || n_code != code_limit.div_ceil(page) {
            return Err(bad(&format!(
                "{n_code} page hashes for {code_limit} bytes, signature at {base}"
            )));
        }
        for k in 0..n_code {
            let want = macho
                .get(cd + hash_off + 32 * k..cd + hash_off + 32 * (k + 1))
                .ok_or_else(|| bad("truncated hashes"))?;
            let got = Sha256::digest(&macho[k * page..((k + 1) * page).min(code_limit)]);
            if want != got.as_slice() {
                return Err(bad(&format!("page {k} does not match its hash")));
            }
        }
        return Ok(());
    }
    Err(bad("no code directory"))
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
#[cfg(test)]
pub fn compare_exports(names: &[String], what: &str) -> Result<(), String> {
    compare_exports_of(names, what, &FMI2_FUNCTIONS)
}

/// Whether `names` are exactly `functions`, each once.
pub fn compare_exports_of(names: &[String], what: &str, functions: &[&str]) -> Result<(), String> {
    let missing: Vec<&str> = functions
        .iter()
        .copied()
        .filter(|f| !names.iter().any(|n| n == f))
        .collect();
    let extra: Vec<&String> = names
        .iter()
        .filter(|n| !functions.contains(&n.as_str()))
        .collect();
    let mut dup = names.to_vec();
    dup.dedup();
    if !missing.is_empty() || !extra.is_empty() || dup.len() != names.len() {
        return Err(format!(
            "{what}: exports {} symbols, expected the {} {} functions; missing {missing:?}, \
             not allowed {extra:?}",
            names.len(),
            functions.len(),
            functions.first().map_or("", |f| &f[..4])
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

    /// A minimal 64-bit Mach-O: the header, an LC_CODE_SIGNATURE, 2.5 pages of code, then the
    /// signature's blobs with the SHA-256 of each 4 KiB page.
    fn signed_macho() -> Vec<u8> {
        let base = 10_240usize;
        let mut m: Vec<u8> = (0..base).map(|i| (i * 7 % 251) as u8).collect();
        let le =
            |m: &mut Vec<u8>, at: usize, v: u32| m[at..at + 4].copy_from_slice(&v.to_le_bytes());
        le(&mut m, 0, 0xfeed_facf);
        le(&mut m, 16, 1);
        le(&mut m, 32, 0x1d);
        le(&mut m, 36, 16);
        le(&mut m, 40, base as u32);
        let pages = base.div_ceil(4096);
        let be = |v: u32| v.to_be_bytes();
        m.extend(be(0xfade_0cc0));
        m.extend(be(0));
        m.extend(be(1));
        m.extend(be(0));
        m.extend(be(20));
        let mut cd = Vec::new();
        for v in [
            0xfade_0c02,
            0,
            0x20400,
            0,
            44,
            0,
            0,
            pages as u32,
            base as u32,
        ] {
            cd.extend(be(v));
        }
        cd.extend([32, 2, 0, 12, 0, 0, 0, 0]);
        for k in 0..pages {
            cd.extend(Sha256::digest(&m[k * 4096..((k + 1) * 4096).min(base)]));
        }
        m.extend(cd);
        m
    }

    #[test]
    fn a_code_signature_is_checked_page_by_page() {
        let good = signed_macho();
        assert_eq!(check_code_signature(&good, "x"), Ok(()));
        let mut tampered = good.clone();
        tampered[9000] ^= 1;
        let e = check_code_signature(&tampered, "x").unwrap_err();
        assert!(e.contains("page 2 does not match"), "{e}");
        let mut unsigned = good.clone();
        unsigned[32] = 0x19;
        let e = check_code_signature(&unsigned, "x").unwrap_err();
        assert!(e.contains("no LC_CODE_SIGNATURE"), "{e}");
        assert!(check_code_signature(&good[..10_300], "x").is_err());
    }

    #[test]
    fn non_binaries_are_rejected() {
        for p in [Platform::Linux64, Platform::Win64, Platform::Darwin64] {
            assert!(check_binary(p, b"not a library", "junk").is_err());
        }
    }
}
