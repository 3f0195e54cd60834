//! The FMI platforms and how each binary is built: the native one with the cargo that runs
//! fmu-build, all three (`--all-platforms`) with cross tools from Debian and PyPI.
//!
//! Cross builds use one toolchain, Debian's Rust (`rustc-web`, `cargo-web`) with the standard
//! library's source (`rust-web-src`): `-Zbuild-std` compiles std for targets that have no
//! prebuilt std here, with `panic_unwind` so that the FFI guard keeps catching panics.
//! Linkers: zig (through cargo-zigbuild) for Linux against glibc 2.17; mingw-w64's gcc for
//! Windows; LLVM's Mach-O linker `ld64.lld` (Debian's lld-16) for macOS, against zig's stub of
//! libSystem (see `macos_sdk.rs`), and llvm-lipo joins the two macOS slices. zig's own Mach-O
//! linker is not used: it ignores `-exported_symbols_list`, so every Rust symbol was exported,
//! and it exports `__mh_dylib_header` and `___dso_handle`; ld64.lld applies rustc's list (only
//! the fmi2 functions) and signs the arm64 slice ad hoc, as Apple silicon requires.

use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::macos_sdk;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Platform {
    Linux64,
    Win64,
    Darwin64,
    /// ARM64 Linux: FMI 3.0 only (FMI 2.0 names no folder for it).
    LinuxAarch64,
}

/// The desktop platforms, the ones with an FMI 2.0 folder.
pub const ALL: [Platform; 3] = [Platform::Linux64, Platform::Win64, Platform::Darwin64];

impl Platform {
    /// The folder under `binaries/` (FMI 2.0 standard, section 2.3; ARM64 Linux has only FMI
    /// 3.0's platform tuple).
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::Darwin64 => "darwin64",
            Platform::LinuxAarch64 => "aarch64-linux",
        }
    }

    pub fn ext(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::LinuxAarch64 => "so",
            Platform::Win64 => "dll",
            Platform::Darwin64 => "dylib",
        }
    }

    /// What the documentation says of the binary.
    pub fn description(self) -> &'static str {
        match self {
            Platform::Linux64 => "x86_64 Linux, glibc 2.17 or newer",
            Platform::LinuxAarch64 => "ARM64 (aarch64) Linux, glibc 2.17 or newer",
            Platform::Win64 => "x86_64 Windows 10 or newer",
            Platform::Darwin64 => {
                "macOS, one universal library: x86_64 (10.12 or newer) and arm64 (11 or newer)"
            }
        }
    }

    fn lib_name(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::LinuxAarch64 => "libmotion_stage.so",
            Platform::Win64 => "motion_stage.dll",
            Platform::Darwin64 => "libmotion_stage.dylib",
        }
    }

    /// The platform this fmu-build runs on.
    pub fn native() -> Result<Platform, String> {
        match (std::env::consts::OS, std::env::consts::ARCH) {
            ("linux", "x86_64") => Ok(Platform::Linux64),
            ("linux", "aarch64") => Ok(Platform::LinuxAarch64),
            ("macos", _) => Ok(Platform::Darwin64),
            ("windows", "x86_64") => Ok(Platform::Win64),
            (os, arch) => Err(format!("no FMI 2.0 platform name for {os}/{arch}")),
        }
    }
}

pub struct Dirs {
    pub root: PathBuf,
    pub target: PathBuf,
}

fn run(mut cmd: Command, what: &str) -> Result<(), String> {
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run {what}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{what} failed ({status})"))
    }
}

fn read(path: &Path) -> Result<Vec<u8>, String> {
    fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// The native library, built by the cargo running fmu-build (as before `--all-platforms`),
/// with the C interface of `feature` only (`fmi2` or `fmi3`).
pub fn build_native(dirs: &Dirs, feature: &str) -> Result<(Platform, Vec<u8>), String> {
    let platform = Platform::native()?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    // As `cdylib` alone, so that the release profile's LTO applies (see `cross_cargo`).
    let args = [
        "rustc",
        "--release",
        "--lib",
        "-p",
        "motion-stage",
        "--no-default-features",
        "--features",
        feature,
        "--crate-type",
        "cdylib",
    ];
    cmd.current_dir(&dirs.root).args(args);
    run(cmd, &format!("cargo {}", args.join(" ")))?;
    let lib = read(&dirs.target.join("release").join(platform.lib_name()))?;
    Ok((platform, lib))
}

/// The cross tools, each with the Debian or PyPI package that provides it.
struct Tools {
    cargo: PathBuf,
    rustc: PathBuf,
    mingw_gcc: PathBuf,
    lipo: PathBuf,
    ld64_lld: PathBuf,
    /// zig's text stub of macOS's libSystem, for ld64.lld.
    libsystem_tbd: PathBuf,
    /// Prepended to PATH: cargo-zigbuild and zig, then the cross cargo and rustc.
    path: OsString,
}

/// `name` as a path if it has a slash, else looked up on PATH.
fn find(name: &str, path: &OsString) -> Option<PathBuf> {
    let p = Path::new(name);
    if name.contains('/') {
        return p.is_file().then(|| p.to_path_buf());
    }
    std::env::split_paths(path)
        .map(|d| d.join(name))
        .find(|c| c.is_file())
}

/// The tool named by the environment variable `var`, else the first of `names` found; recorded
/// in `missing` with its package when there is none.
fn lookup(
    var: &str,
    names: &[&str],
    package: &str,
    path: &OsString,
    missing: &mut Vec<String>,
) -> PathBuf {
    let found = match std::env::var(var) {
        Ok(name) => find(&name, path),
        Err(_) => names.iter().find_map(|n| find(n, path)),
    };
    found.unwrap_or_else(|| {
        missing.push(format!("{} ({package})", names[0]));
        PathBuf::new()
    })
}

/// Finds every cross tool and reports all missing ones at once, naming the packages.
fn find_tools(dirs: &Dirs) -> Result<Tools, String> {
    let tools_dir = std::env::var_os("FMU_BUILD_TOOLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| dirs.target.join("cross-tools"));
    let shim = dirs.target.join("cross").join("bin");
    let mut paths = vec![shim.clone(), tools_dir.join("bin")];
    paths.extend(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    ));
    let path = std::env::join_paths(paths).map_err(|e| format!("bad PATH: {e}"))?;
    let mut missing = Vec::new();
    let m = &mut missing;
    let cargo = lookup(
        "FMU_BUILD_CROSS_CARGO",
        &["/usr/bin/cargo"],
        "cargo of Debian's Rust, apt package cargo-web",
        &path,
        m,
    );
    let rustc = lookup(
        "FMU_BUILD_CROSS_RUSTC",
        &["/usr/bin/rustc"],
        "rustc of Debian's Rust, apt package rustc-web",
        &path,
        m,
    );
    if rustc.is_file() {
        check_std_source(&rustc, m);
    }
    let mingw_gcc = lookup(
        "FMU_BUILD_MINGW_GCC",
        &["x86_64-w64-mingw32-gcc"],
        "apt package gcc-mingw-w64-x86-64",
        &path,
        m,
    );
    let llvm = |n: &str| {
        [
            n.to_string(),
            format!("{n}-16"),
            format!("{n}-15"),
            format!("{n}-14"),
        ]
    };
    let lipo_names = llvm("llvm-lipo");
    let lipo_names: Vec<&str> = lipo_names.iter().map(String::as_str).collect();
    let lipo = lookup("FMU_BUILD_LIPO", &lipo_names, "apt package llvm", &path, m);
    let ld64_lld = lookup(
        "FMU_BUILD_LD64_LLD",
        &["ld64.lld-16", "ld64.lld"],
        "LLVM's Mach-O linker, apt package lld-16",
        &path,
        m,
    );
    // rustc strips Apple binaries with `rust-objcopy` from PATH (rustup ships it, Debian's
    // Rust does not): LLVM's objcopy under that name. The arm64 slice's signature is checked
    // after it (binary_check).
    let objcopy_names = llvm("llvm-objcopy");
    let objcopy_names: Vec<&str> = objcopy_names.iter().map(String::as_str).collect();
    let objcopy = lookup(
        "FMU_BUILD_OBJCOPY",
        &objcopy_names,
        "apt package llvm",
        &path,
        m,
    );
    if find("cargo-zigbuild", &path).is_none() {
        m.push(format!(
            "cargo-zigbuild (PyPI package cargo-zigbuild, in {})",
            tools_dir.display()
        ));
    }
    let libsystem_tbd = zig_lib_dir(&dirs.root, &tools_dir, &path)
        .map(|d| d.join("libc").join("darwin").join("libSystem.tbd"));
    match &libsystem_tbd {
        None => m.push(format!(
            "zig (PyPI package ziglang, in {})",
            tools_dir.display()
        )),
        Some(t) if !t.is_file() => m.push(format!(
            "zig's stub of macOS's libSystem at {} (PyPI package ziglang)",
            t.display()
        )),
        Some(_) => {}
    }
    if !missing.is_empty() {
        return Err(format!(
            "--all-platforms needs tools that are missing:\n  - {}\nrun `bash \
             scripts/platforms.sh`, which installs them",
            missing.join("\n  - ")
        ));
    }
    // cargo-zigbuild runs `cargo` from PATH: make it the cross one.
    fs::create_dir_all(&shim).map_err(|e| format!("cannot create {}: {e}", shim.display()))?;
    for (name, to) in [
        ("cargo", &cargo),
        ("rustc", &rustc),
        ("rust-objcopy", &objcopy),
    ] {
        let link = shim.join(name);
        let _ = fs::remove_file(&link);
        symlink(to, &link)?;
    }
    Ok(Tools {
        cargo,
        rustc,
        mingw_gcc,
        lipo,
        ld64_lld,
        libsystem_tbd: libsystem_tbd.unwrap_or_default(),
        path,
    })
}

/// `-Zbuild-std` needs the standard library's source beside `rustc`.
fn check_std_source(rustc: &Path, missing: &mut Vec<String>) {
    let sysroot = Command::new(rustc)
        .args(["--print", "sysroot"])
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let src = Path::new(&sysroot).join("lib/rustlib/src/rust/library/std");
    if !src.is_dir() {
        missing.push(format!(
            "the standard library's source for {} at {} (apt package rust-web-src)",
            rustc.display(),
            src.display()
        ));
    }
}

/// zig's library folder, from `zig env` (`.lib_dir = "..."`, relative to the folder it ran in):
/// the ziglang of `tools_dir`, else a zig on PATH.
fn zig_lib_dir(root: &Path, tools_dir: &Path, path: &OsString) -> Option<PathBuf> {
    let mut venv = Command::new(tools_dir.join("bin").join("python3"));
    venv.args(["-m", "ziglang", "env"]);
    let on_path = find("zig", path).map(|z| {
        let mut c = Command::new(z);
        c.arg("env");
        c
    });
    for mut cmd in std::iter::once(venv).chain(on_path) {
        let Ok(out) = cmd.current_dir(root).output() else {
            continue;
        };
        if !out.status.success() {
            continue;
        }
        let text = String::from_utf8_lossy(&out.stdout);
        // The value is the line's last quoted string (ZON and the older JSON alike).
        let Some(line) = text.lines().find(|l| l.contains("lib_dir")) else {
            continue;
        };
        let parts: Vec<&str> = line.split('"').collect();
        let Some(dir) = parts.len().checked_sub(2).map(|i| parts[i]) else {
            continue;
        };
        return Some(root.join(dir));
    }
    None
}

#[cfg(unix)]
fn symlink(to: &Path, link: &Path) -> Result<(), String> {
    std::os::unix::fs::symlink(to, link)
        .map_err(|e| format!("cannot link {} to {}: {e}", link.display(), to.display()))
}

#[cfg(not(unix))]
fn symlink(_: &Path, _: &Path) -> Result<(), String> {
    Err("--all-platforms runs on a Linux machine".into())
}

/// Each platform has its own target directory, so that the three builds run side by side; the
/// FMI 2.0 and FMI 3.0 libraries of a platform are built one after the other in the same one and
/// share every dependency.
fn cross_dir(dirs: &Dirs, platform: Platform) -> PathBuf {
    dirs.target.join("cross").join(platform.folder())
}

/// A cargo command of the cross toolchain for `target`.
fn cross_cargo(
    tools: &Tools,
    dirs: &Dirs,
    feature: &str,
    platform: Platform,
    zig: bool,
    target: &str,
) -> Command {
    // `rustc --crate-type cdylib`: built as `cdylib` alone, the library gets the release
    // profile's LTO (with `rlib` beside it, cargo passes none); one target per command then.
    let mut cmd = if zig {
        Command::new("cargo-zigbuild")
    } else {
        Command::new(&tools.cargo)
    };
    cmd.arg("rustc");
    cmd.current_dir(&dirs.root)
        .env("PATH", &tools.path)
        .env("RUSTC", &tools.rustc)
        .env("CARGO", &tools.cargo)
        .env("RUSTC_BOOTSTRAP", "1")
        .env("CARGO_TARGET_DIR", cross_dir(dirs, platform))
        .env_remove("RUSTUP_TOOLCHAIN")
        .env_remove("RUSTFLAGS")
        .env_remove("CARGO_ENCODED_RUSTFLAGS")
        // Only the C interface of `feature` (fmi2 or fmi3) is exported.
        .args(["--release", "--lib", "-p", "motion-stage"])
        .args(["--no-default-features", "--features", feature])
        .args(["--crate-type", "cdylib", "--target", target]);
    cmd
}

fn cross_lib(dirs: &Dirs, target: &str, platform: Platform) -> PathBuf {
    // cargo-zigbuild's glibc suffix is not part of the output folder.
    let folder = target.split(".2.").next().unwrap_or(target);
    cross_dir(dirs, platform)
        .join(folder)
        .join("release")
        .join(platform.lib_name())
}

/// Starts all commands, then waits for each; the first failure is the error.
fn run_all(cmds: Vec<(Command, String)>) -> Result<(), String> {
    let mut results = Vec::new();
    let mut children = Vec::new();
    for (mut cmd, what) in cmds {
        match cmd.spawn() {
            Ok(c) => children.push((c, what)),
            Err(e) => results.push(Err(format!("cannot run {what}: {e}"))),
        }
    }
    for (mut child, what) in children {
        results.push(match child.wait() {
            Ok(s) if s.success() => Ok(()),
            Ok(s) => Err(format!("{what} failed ({s})")),
            Err(e) => Err(format!("{what}: {e}")),
        });
    }
    results.into_iter().collect()
}

/// Builds the binaries of `platforms` with the C interface of `feature`; any failure stops
/// before an FMU is written.
pub fn build_all(
    dirs: &Dirs,
    feature: &str,
    platforms: &[Platform],
) -> Result<Vec<(Platform, Vec<u8>)>, String> {
    let tools = find_tools(dirs)?;
    let mut cmds = Vec::new();
    for p in platforms {
        cmds.extend(build_commands(&tools, dirs, feature, *p)?);
    }
    // Side by side (the two macOS slices share a target folder and take turns).
    run_all(cmds)?;
    platforms
        .iter()
        .map(|p| Ok((*p, built_library(&tools, dirs, *p)?)))
        .collect()
}

/// The target triples of a platform's binary: one, or one per macOS slice. The Linux ones carry
/// cargo-zigbuild's glibc version suffix.
fn targets(platform: Platform) -> &'static [&'static str] {
    match platform {
        Platform::Linux64 => &["x86_64-unknown-linux-gnu.2.17"],
        Platform::LinuxAarch64 => &["aarch64-unknown-linux-gnu.2.17"],
        Platform::Win64 => &["x86_64-pc-windows-gnu"],
        Platform::Darwin64 => &["x86_64-apple-darwin", "aarch64-apple-darwin"],
    }
}

/// The cargo commands that build a platform's binary, each with its description.
fn build_commands(
    tools: &Tools,
    dirs: &Dirs,
    feature: &str,
    platform: Platform,
) -> Result<Vec<(Command, String)>, String> {
    let build_std = "-Zbuild-std=std,panic_unwind";
    // The macOS SDK stub, once for both slices.
    let sdk = match platform {
        Platform::Darwin64 => Some(macos_sdk::write(
            &dirs.target.join("cross").join("MacOSX.sdk"),
            &tools.libsystem_tbd,
        )?),
        _ => None,
    };
    let mut cmds = Vec::new();
    for &t in targets(platform) {
        let cargo = |zig| cross_cargo(tools, dirs, feature, platform, zig, t);
        let cmd = match platform {
            // The prebuilt std of Debian's Rust, linked by zig against glibc 2.17's symbols.
            Platform::Linux64 => (cargo(true), format!("cargo zigbuild rustc --target {t}")),
            // No prebuilt std for ARM here: built from source, linked by zig as for x86_64.
            Platform::LinuxAarch64 => {
                let mut c = cargo(true);
                c.arg(build_std);
                (c, format!("cargo zigbuild rustc {build_std} --target {t}"))
            }
            Platform::Win64 => {
                let mut c = cargo(false);
                c.arg(build_std).env(
                    "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER",
                    &tools.mingw_gcc,
                );
                (c, format!("cargo rustc {build_std} --target {t}"))
            }
            // ld64.lld with rustc's arguments for Apple's ld64 (linker flavor ld64.lld), the
            // SDK stub as SDKROOT; the install name carries no build folder.
            Platform::Darwin64 => {
                let flags = format!(
                    "-C linker-flavor=ld64.lld -C link-arg=-install_name -C link-arg=@rpath/{}",
                    platform.lib_name()
                );
                let var = t.to_uppercase().replace('-', "_");
                let mut c = cargo(false);
                c.arg(build_std)
                    .env("SDKROOT", sdk.as_deref().unwrap_or(Path::new("")))
                    .env(format!("CARGO_TARGET_{var}_LINKER"), &tools.ld64_lld)
                    .env(format!("CARGO_TARGET_{var}_RUSTFLAGS"), &flags);
                (c, format!("cargo rustc {build_std} --target {t}"))
            }
        };
        cmds.push(cmd);
    }
    Ok(cmds)
}

/// The built binary of a platform; the macOS slices joined into one universal library.
fn built_library(tools: &Tools, dirs: &Dirs, platform: Platform) -> Result<Vec<u8>, String> {
    let libs: Vec<PathBuf> = targets(platform)
        .iter()
        .map(|t| cross_lib(dirs, t, platform))
        .collect();
    if platform != Platform::Darwin64 {
        return read(&libs[0]);
    }
    let universal = cross_dir(dirs, platform).join("libmotion_stage.universal.dylib");
    let mut lipo = Command::new(&tools.lipo);
    lipo.arg("-create")
        .args(&libs)
        .arg("-output")
        .arg(&universal);
    run(lipo, &format!("{} -create", tools.lipo.display()))?;
    read(&universal)
}
