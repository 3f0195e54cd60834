//! The smallest macOS SDK that LLVM's Mach-O linker (`ld64.lld`) needs to link the library:
//! `usr/lib/libSystem.tbd`, the text stub of the system library, taken from zig's copy
//! (PyPI package `ziglang`, `lib/libc/darwin/libSystem.tbd`), and `libc.tbd`, `libm.tbd` (in
//! Apple's SDK links to libSystem.tbd, named by rustc's `-lc -lm`).
//!
//! zig's stub names its Apple silicon targets `arm64e-macos` (and `arm64e.x1-macos`, which
//! LLVM 16's stub reader rejects), while rustc links `arm64-macos`; Apple's own SDK lists both
//! for every libSystem symbol. [`for_lld`] rewrites each `targets: [...]` list accordingly: the
//! symbols are the same, only the list of architectures that may link them changes.

use std::fs;
use std::path::{Path, PathBuf};

/// An architecture entry is kept if LLVM 16's TextAPI knows it (no sub-variant like `.x1`).
fn known(target: &str) -> bool {
    let arch = target.split('-').next().unwrap_or("");
    !arch.contains('.')
}

/// `tbd` with every `targets: [ ... ]` list made readable by ld64.lld and linkable for arm64.
pub fn for_lld(tbd: &str) -> Result<String, String> {
    let mut out = String::with_capacity(tbd.len() + 4096);
    let mut rest = tbd;
    let mut lists = 0usize;
    while let Some(at) = rest.find("targets:") {
        let after = &rest[at + "targets:".len()..];
        let open = after.trim_start();
        if !open.starts_with('[') {
            return Err(format!(
                "libSystem.tbd: `targets:` without a [ list ] near {:?}",
                &after[..after.len().min(40)]
            ));
        }
        let close = open
            .find(']')
            .ok_or("libSystem.tbd: a `targets: [` list is not closed")?;
        let mut items: Vec<&str> = open[1..close]
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty() && known(s))
            .collect();
        if items.contains(&"arm64e-macos") && !items.contains(&"arm64-macos") {
            items.push("arm64-macos");
        }
        out.push_str(&rest[..at]);
        out.push_str("targets: [ ");
        out.push_str(&items.join(", "));
        out.push_str(" ]");
        rest = &open[close + 1..];
        lists += 1;
    }
    out.push_str(rest);
    if lists == 0 || !out.contains("arm64-macos") || !out.contains("x86_64-macos") {
        return Err(
            "libSystem.tbd: no x86_64-macos and arm64(e)-macos targets: not a macOS stub".into(),
        );
    }
    Ok(out)
}

/// Writes the SDK under `dir` from zig's libSystem.tbd at `zig_tbd`; returns `dir`.
pub fn write(dir: &Path, zig_tbd: &Path) -> Result<PathBuf, String> {
    let tbd = fs::read_to_string(zig_tbd)
        .map_err(|e| format!("cannot read {}: {e}", zig_tbd.display()))?;
    let tbd = for_lld(&tbd).map_err(|e| format!("{}: {e}", zig_tbd.display()))?;
    let lib = dir.join("usr").join("lib");
    fs::create_dir_all(&lib).map_err(|e| format!("cannot create {}: {e}", lib.display()))?;
    for name in ["libSystem.tbd", "libc.tbd", "libm.tbd"] {
        let path = lib.join(name);
        // Unchanged content keeps the file's time, so cargo's fingerprints stay fresh.
        if fs::read_to_string(&path).ok().as_deref() != Some(tbd.as_str()) {
            fs::write(&path, &tbd).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
    }
    Ok(dir.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    const STUB: &str = "--- !tapi-tbd\ntbd-version:     4\n\
        targets:         [ x86_64-macos, x86_64-maccatalyst, arm64e-macos, arm64e-maccatalyst, \n\
        \x20                  arm64e.x1-macos, arm64e.x1-maccatalyst ]\n\
        install-name:    '/usr/lib/libSystem.B.dylib'\n\
        exports:\n  - targets:         [ x86_64-macos, arm64-macos, arm64e-macos ]\n\
        \x20   symbols:         [ _malloc, _free ]\n";

    #[test]
    fn arm64_is_added_and_unknown_variants_dropped() {
        let out = for_lld(STUB).unwrap();
        assert!(out.contains(
            "targets: [ x86_64-macos, x86_64-maccatalyst, arm64e-macos, arm64e-maccatalyst, \
             arm64-macos ]"
        ));
        assert!(!out.contains(".x1"), "{out}");
        // A list that already has arm64-macos is left as it was, apart from spacing.
        assert!(out.contains("targets: [ x86_64-macos, arm64-macos, arm64e-macos ]"));
        assert_eq!(out.matches("arm64-macos").count(), 2);
        // Everything outside the lists is unchanged.
        assert!(out.contains("install-name:    '/usr/lib/libSystem.B.dylib'"));
        assert!(out.contains("symbols:         [ _malloc, _free ]"));
    }

    #[test]
    fn a_file_that_is_no_macos_stub_is_an_error() {
        assert!(for_lld("not a stub").is_err());
        assert!(for_lld("targets: [ x86_64-linux ]").is_err());
        assert!(for_lld("targets: [ x86_64-macos, arm64-macos").is_err());
        assert!(for_lld("targets: x86_64-macos").is_err());
    }
}
