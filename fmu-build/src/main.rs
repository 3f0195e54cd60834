//! Builds `target/fmu/MotionStageAlpha.fmu` and `target/fmu/MotionStageBeta.fmu` (FMI 2.0) and
//! `target/fmu/fmi3/MotionStageAlpha.fmu` and `target/fmu/fmi3/MotionStageBeta.fmu` (FMI 3.0):
//! the release library of each version, the model descriptions (also written to
//! `modelDescription/` and `modelDescription/fmi3/`), the documentation, and a check of each
//! archive and of each binary in it.
//!
//! `fmu-build` packs the native platform's binary; `fmu-build --all-platforms` packs linux64,
//! win64 and darwin64 (see `platforms.rs`) into the FMI 2.0 FMUs and the same platforms'
//! FMI 3.0 libraries into x86_64-linux, x86_64-windows, x86_64-darwin and aarch64-darwin, with
//! aarch64-linux besides;
//! `--out-dir DIR` writes the FMUs elsewhere (FMI 3.0 in `DIR/fmi3`);
//! `--check-binary PLATFORM FILE` only checks one binary.

mod binary_check;
mod docs_assets;
mod macos_sdk;
mod platforms;

use std::fs;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use motion_stage::instance::documentation::index_html;
use motion_stage::instance::model_description::{
    generated_guid, generated_instantiation_token, model_description_xml, model_description_xml3,
    model_identifier,
};
use motion_stage::model::System;

use binary_check::{
    check_binary, check_binary_of, check_macho_slice, macho_slices, FMI2_FUNCTIONS,
};
use object::Architecture;
use platforms::{Dirs, Platform};

const SYSTEMS: [System; 2] = [System::Alpha, System::Beta];

/// The FMI version of an FMU: its model description, binary folders, exports and place.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fmi {
    V2,
    V3,
}

impl Fmi {
    /// The library's cargo feature with this version's C interface.
    fn feature(self) -> &'static str {
        match self {
            Fmi::V2 => "fmi2",
            Fmi::V3 => "fmi3",
        }
    }

    fn xml(self, system: System) -> String {
        match self {
            Fmi::V2 => model_description_xml(system),
            Fmi::V3 => model_description_xml3(system),
        }
    }

    fn functions(self) -> &'static [&'static str] {
        match self {
            Fmi::V2 => &FMI2_FUNCTIONS,
            Fmi::V3 => &motion_stage::fmi3::FMI3_FUNCTIONS,
        }
    }

    /// The platforms of `--all-platforms`: FMI 3.0 adds ARM64 Linux, which FMI 2.0 has no
    /// folder for.
    fn platforms(self) -> Vec<Platform> {
        let mut all = platforms::ALL.to_vec();
        if self == Fmi::V3 {
            all.push(Platform::LinuxAarch64);
        }
        all
    }

    /// The binaries of this version's FMU from the built libraries: FMI 2.0 has one folder per
    /// platform; FMI 3.0 one per architecture, so the universal macOS library is split into
    /// its slices (each is the linked, signed file that went into it).
    fn binaries(self, libs: &[(Platform, Vec<u8>)]) -> Result<Vec<Binary>, String> {
        let mut out = Vec::new();
        for (platform, data) in libs {
            let whole = |folder, description| Binary {
                folder,
                description,
                platform: *platform,
                slice: None,
                data: data.clone(),
            };
            match (self, platform) {
                (Fmi::V2, Platform::LinuxAarch64) => {
                    return Err("FMI 2.0 has no platform folder for ARM64 Linux".into())
                }
                (Fmi::V2, p) => out.push(whole(p.folder(), p.description())),
                (Fmi::V3, Platform::LinuxAarch64) => {
                    out.push(whole("aarch64-linux", platform.description()))
                }
                (Fmi::V3, Platform::Linux64) => {
                    out.push(whole("x86_64-linux", platform.description()))
                }
                (Fmi::V3, Platform::Win64) => {
                    out.push(whole("x86_64-windows", platform.description()))
                }
                (Fmi::V3, Platform::Darwin64) => {
                    for (arch, slice) in macho_slices(data, "built darwin64 binary")? {
                        let (folder, description) = match arch {
                            Architecture::Aarch64 => (
                                "aarch64-darwin",
                                "macOS on Apple silicon (arm64), 11 or newer",
                            ),
                            Architecture::X86_64 => {
                                ("x86_64-darwin", "macOS on Intel (x86_64), 10.12 or newer")
                            }
                            a => return Err(format!("darwin64 binary: unexpected slice {a:?}")),
                        };
                        out.push(Binary {
                            folder,
                            description,
                            platform: *platform,
                            slice: Some(arch),
                            data: slice.to_vec(),
                        });
                    }
                }
            }
        }
        out.sort_by_key(|b| b.folder);
        Ok(out)
    }

    /// The subfolder of `modelDescription/` and of the FMU folder.
    fn subdir(self) -> &'static str {
        match self {
            Fmi::V2 => "",
            Fmi::V3 => "fmi3",
        }
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
}

/// One binary in an FMU: its folder under `binaries/`, what it runs on, and its bytes (a
/// whole platform library, or one architecture's slice of the macOS one).
struct Binary {
    folder: &'static str,
    description: &'static str,
    platform: Platform,
    slice: Option<Architecture>,
    data: Vec<u8>,
}

impl Binary {
    fn entry(&self, system: System) -> String {
        format!(
            "binaries/{}/{}.{}",
            self.folder,
            model_identifier(system),
            self.platform.ext()
        )
    }

    /// Exactly `functions` exported, and the platform's checks (binary_check).
    fn check(&self, what: &str, functions: &[&str]) -> Result<(), String> {
        match self.slice {
            None => check_binary_of(self.platform, &self.data, what, functions),
            Some(arch) => check_macho_slice(&self.data, arch, what, functions),
        }
    }
}

/// The documentation's platform section and, for FMI 3.0, what differs from FMI 2.0.
fn platform_notes(fmi: Fmi, bins: &[Binary]) -> String {
    let rows: Vec<(&str, &str)> = bins.iter().map(|b| (b.folder, b.description)).collect();
    let platforms = docs_assets::platforms_html(&rows);
    match fmi {
        Fmi::V2 => platforms,
        Fmi::V3 => format!(
            "<h2 id=\"fmi3\">FMI 3.0</h2>\n<p>This is the FMI 3.0 form of the FMU, from the \
             same core and variable table as the FMI 2.0 one: the Reals are Float64, the \
             enumerations Int64 (<code>fmi3GetInt64</code> / <code>fmi3SetInt64</code>), the \
             Integer forms of the options Int32; the independent variable <code>time</code> \
             has value reference 0. Co-Simulation has no Event Mode and no intermediate \
             update (inputs are held over a communication step); fmi3DoStep never returns \
             early. Directional and adjoint derivatives come from the analytic Jacobian. \
             No clocks, no Scheduled Execution, no structural parameters.</p>\n{platforms}"
        ),
    }
}

/// Writes the archive to `out` through a temporary file in the same folder, renamed only once
/// the archive is complete and checked: a failure never leaves a half-written FMU.
fn write_fmu(
    out: &Path,
    fmi: Fmi,
    system: System,
    xml: &str,
    bins: &[Binary],
) -> Result<(), String> {
    let tmp = out.with_extension("fmu.part");
    let result = write_zip(&tmp, fmi, system, xml, bins)
        .and_then(|_| check_fmu(&tmp, fmi, system, xml, bins))
        .and_then(|_| {
            fs::rename(&tmp, out)
                .map_err(|e| format!("cannot rename {} to {}: {e}", tmp.display(), out.display()))
        });
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

fn write_zip(
    out: &Path,
    fmi: Fmi,
    system: System,
    xml: &str,
    bins: &[Binary],
) -> Result<(), String> {
    let file =
        fs::File::create(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    // Deflate streams written by Zopfli (the zip crate takes levels above 9 for Zopfli, with
    // `level - 9` iterations): any unzip reads them, and they are about 3.5 % smaller than
    // level 9's, which keeps each all-platform FMU within its 2.5 MB.
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .compression_level(Some(15));
    let figures = docs_assets::figures_html(system == System::Beta) + &platform_notes(fmi, bins);
    let html = match fmi {
        Fmi::V2 => index_html(system, &figures),
        Fmi::V3 => {
            motion_stage::instance::v3::fmi3_text(&index_html(system, &figures)).into_owned()
        }
    };
    let mut entries: Vec<(String, &[u8])> = vec![("modelDescription.xml".into(), xml.as_bytes())];
    for b in bins {
        entries.push((b.entry(system), &b.data));
    }
    entries.push(("documentation/index.html".into(), html.as_bytes()));
    for (name, data) in entries {
        zip.start_file(name.as_str(), opts)
            .and_then(|_| zip.write_all(data).map_err(Into::into))
            .map_err(|e| format!("cannot write {name} into {}: {e}", out.display()))?;
    }
    zip.finish()
        .map_err(|e| format!("cannot finish {}: {e}", out.display()))?;
    Ok(())
}

/// Re-reads the archive: exactly the expected entries, forward slashes, no absolute paths, a
/// modelDescription.xml equal to the generated one, and each declared platform's binary equal
/// to the built one and passing [`check_binary`].
fn check_fmu(
    path: &Path,
    fmi: Fmi,
    system: System,
    xml: &str,
    bins: &[Binary],
) -> Result<(), String> {
    let id = model_identifier(system);
    let file = fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let mut zip =
        zip::ZipArchive::new(file).map_err(|e| format!("{} is not a zip: {e}", path.display()))?;
    let mut names: Vec<String> = zip.file_names().map(str::to_string).collect();
    names.sort();
    let mut expected = vec![
        "documentation/index.html".to_string(),
        "modelDescription.xml".to_string(),
    ];
    expected.extend(bins.iter().map(|b| b.entry(system)));
    expected.sort();
    if names != expected {
        return Err(format!(
            "{}: entries {names:?}, expected {expected:?}",
            path.display()
        ));
    }
    for n in &names {
        if n.contains('\\') || n.starts_with('/') || n.starts_with('.') {
            return Err(format!("{}: bad entry name {n}", path.display()));
        }
    }
    let mut text = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|e| e.to_string())?
        .read_to_string(&mut text)
        .map_err(|e| e.to_string())?;
    if text != xml {
        return Err(format!(
            "{}: modelDescription.xml differs from the generated one",
            path.display()
        ));
    }
    if !text.contains(&format!("modelIdentifier=\"{id}\"")) {
        return Err(format!("{}: modelIdentifier {id} missing", path.display()));
    }
    for b in bins {
        let name = b.entry(system);
        let mut data = Vec::new();
        zip.by_name(&name)
            .map_err(|e| e.to_string())?
            .read_to_end(&mut data)
            .map_err(|e| format!("{}: cannot read {name}: {e}", path.display()))?;
        if data != b.data {
            return Err(format!(
                "{}: {name} differs from the built one",
                path.display()
            ));
        }
        b.check(&format!("{}: {name}", path.display()), fmi.functions())?;
        accepts_model_description(&format!("{}: {name}", path.display()), fmi, system, &data)?;
    }
    Ok(())
}

/// The library takes the GUID (FMI 3.0: the instantiation token) it accepts from
/// `modelDescription/` at compile time: the binary must carry the one of the model description
/// it is packed with, or every importer's instantiation would fail.
fn accepts_model_description(
    what: &str,
    fmi: Fmi,
    system: System,
    binary: &[u8],
) -> Result<(), String> {
    let (attr, id) = match fmi {
        Fmi::V2 => ("guid", generated_guid(system)),
        Fmi::V3 => ("instantiationToken", generated_instantiation_token(system)),
    };
    if binary.windows(id.len()).any(|w| w == id.as_bytes()) {
        Ok(())
    } else {
        Err(format!(
            "{what} does not accept the model description's {attr} {id}: it was built from \
             another modelDescription/; build again"
        ))
    }
}

struct Args {
    xml_only: bool,
    all_platforms: bool,
    out_dir: Option<PathBuf>,
    check_binary: Option<(Platform, PathBuf)>,
}

fn parse_platform(s: &str) -> Result<Platform, String> {
    platforms::ALL
        .into_iter()
        .find(|p| p.folder() == s)
        .ok_or_else(|| format!("unknown platform {s:?}: expected linux64, win64 or darwin64"))
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        xml_only: false,
        all_platforms: false,
        out_dir: None,
        check_binary: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--xml-only" => args.xml_only = true,
            "--all-platforms" => args.all_platforms = true,
            "--out-dir" => args.out_dir = Some(it.next().ok_or("--out-dir needs a folder")?.into()),
            "--check-binary" => {
                let p = parse_platform(&it.next().ok_or("--check-binary needs PLATFORM FILE")?)?;
                let f = it.next().ok_or("--check-binary needs PLATFORM FILE")?;
                args.check_binary = Some((p, f.into()));
            }
            _ => {
                return Err(format!(
                    "unknown argument {a:?}; usage: fmu-build [--all-platforms] [--out-dir DIR] \
                     [--xml-only] [--check-binary linux64|win64|darwin64 FILE]"
                ))
            }
        }
    }
    Ok(args)
}

fn run() -> Result<(), String> {
    let args = parse_args()?;
    if let Some((platform, file)) = &args.check_binary {
        let data = fs::read(file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
        check_binary(*platform, &data, &file.display().to_string())?;
        println!(
            "{}: {} binary passes the checks",
            file.display(),
            platform.folder()
        );
        return Ok(());
    }
    let root = workspace_root();
    for fmi in [Fmi::V2, Fmi::V3] {
        let xml_dir = root.join("modelDescription").join(fmi.subdir());
        fs::create_dir_all(&xml_dir)
            .map_err(|e| format!("cannot create {}: {e}", xml_dir.display()))?;
        for system in SYSTEMS {
            let path = xml_dir.join(format!("{}.xml", model_identifier(system)));
            fs::write(&path, fmi.xml(system))
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            println!("wrote {}", path.display());
        }
    }
    if args.xml_only {
        return Ok(());
    }
    let dirs = Dirs {
        target: target_dir(&root),
        root,
    };
    // Every binary of both versions is built and checked before the first FMU is written.
    let mut versions = Vec::new();
    for fmi in [Fmi::V2, Fmi::V3] {
        let libs = if args.all_platforms {
            platforms::build_all(&dirs, fmi.feature(), &fmi.platforms())?
        } else {
            vec![platforms::build_native(&dirs, fmi.feature())?]
        };
        let bins = fmi.binaries(&libs)?;
        for b in &bins {
            b.check(&format!("built {} binary", b.folder), fmi.functions())?;
        }
        versions.push((fmi, bins));
    }
    let fmu_root = args.out_dir.unwrap_or_else(|| dirs.target.join("fmu"));
    for (fmi, bins) in &versions {
        let fmu_dir = fmu_root.join(fmi.subdir());
        fs::create_dir_all(&fmu_dir)
            .map_err(|e| format!("cannot create {}: {e}", fmu_dir.display()))?;
        for system in SYSTEMS {
            let xml = fmi.xml(system);
            let out = fmu_dir.join(format!("{}.fmu", model_identifier(system)));
            write_fmu(&out, *fmi, system, &xml, bins)?;
            let size = fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
            let folders: Vec<&str> = bins.iter().map(|b| b.folder).collect();
            println!(
                "wrote {} ({}, {:.2} MB)",
                out.display(),
                folders.join(", "),
                size as f64 / 1e6
            );
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-build: error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fmu-build-test-{}", std::process::id()));
        fs::create_dir_all(&d).unwrap();
        d.join(name)
    }

    fn fake(platforms: &[Platform]) -> Vec<Binary> {
        let libs: Vec<(Platform, Vec<u8>)> =
            platforms.iter().map(|p| (*p, b"lib".to_vec())).collect();
        Fmi::V2.binaries(&libs).unwrap()
    }

    #[test]
    fn wrong_layouts_are_reported() {
        let xml = model_description_xml(System::Beta);
        let p = tmp("beta.fmu");
        let libs = fake(&[Platform::Linux64]);
        write_zip(&p, Fmi::V2, System::Beta, &xml, &libs).unwrap();
        // Checked as the other model, with another platform set or description: each is an error.
        let e = check_fmu(
            &p,
            Fmi::V2,
            System::Alpha,
            &model_description_xml(System::Alpha),
            &libs,
        );
        assert!(e.unwrap_err().contains("MotionStageAlpha.so"));
        let e = check_fmu(&p, Fmi::V2, System::Beta, &xml, &fake(&platforms::ALL)).unwrap_err();
        assert!(e.contains("binaries/win64/MotionStageBeta.dll"), "{e}");
        let e = check_fmu(&p, Fmi::V2, System::Beta, "<x/>", &libs).unwrap_err();
        assert!(e.contains("differs"));
        // The right layout reaches the binary check, which rejects the fake library.
        let e = check_fmu(&p, Fmi::V2, System::Beta, &xml, &libs).unwrap_err();
        assert!(e.contains("unreadable binary"), "{e}");
        let junk = tmp("junk.fmu");
        fs::write(&junk, b"not a zip").unwrap();
        assert!(check_fmu(&junk, Fmi::V2, System::Beta, &xml, &libs)
            .unwrap_err()
            .contains("not a zip"));
    }

    #[test]
    fn a_binary_without_the_descriptions_guid_is_rejected() {
        let guid = generated_guid(System::Beta);
        let with = [b"lib ".as_slice(), guid.as_bytes(), b" lib"].concat();
        assert!(accepts_model_description("lib", Fmi::V2, System::Beta, &with).is_ok());
        let other = generated_guid(System::Alpha);
        let e =
            accepts_model_description("lib", Fmi::V2, System::Beta, other.as_bytes()).unwrap_err();
        assert!(e.contains(guid) && e.contains("guid"), "{e}");
        // The FMI 3.0 binary must carry the token, not the FMI 2.0 GUID.
        let e = accepts_model_description("lib", Fmi::V3, System::Beta, &with).unwrap_err();
        assert!(e.contains("instantiationToken"), "{e}");
    }

    #[test]
    fn every_platform_is_packed_under_its_folder() {
        let xml = model_description_xml(System::Alpha);
        let p = tmp("all.fmu");
        write_zip(&p, Fmi::V2, System::Alpha, &xml, &fake(&platforms::ALL)).unwrap();
        let mut zip = zip::ZipArchive::new(fs::File::open(&p).unwrap()).unwrap();
        let mut html = String::new();
        zip.by_name("documentation/index.html")
            .unwrap()
            .read_to_string(&mut html)
            .unwrap();
        let section = &html[html.find("id=\"platforms\"").expect("Platforms section")..];
        for p in platforms::ALL {
            assert!(
                section.contains(&format!("binaries/{}", p.folder())),
                "{p:?}"
            );
        }
        let mut names: Vec<&str> = zip.file_names().collect();
        names.sort();
        assert_eq!(
            names,
            [
                "binaries/darwin64/MotionStageAlpha.dylib",
                "binaries/linux64/MotionStageAlpha.so",
                "binaries/win64/MotionStageAlpha.dll",
                "documentation/index.html",
                "modelDescription.xml"
            ]
        );
    }

    #[test]
    fn fmi3_binaries_go_into_its_platform_tuples() {
        let libs = vec![
            (Platform::Win64, b"dll".to_vec()),
            (Platform::Linux64, b"so".to_vec()),
        ];
        let bins = Fmi::V3.binaries(&libs).unwrap();
        let entries: Vec<String> = bins.iter().map(|b| b.entry(System::Beta)).collect();
        assert_eq!(
            entries,
            [
                "binaries/x86_64-linux/MotionStageBeta.so",
                "binaries/x86_64-windows/MotionStageBeta.dll"
            ]
        );
        // The macOS library is split into its slices: it must be a universal one.
        let e = Fmi::V3
            .binaries(&[(Platform::Darwin64, b"dylib".to_vec())])
            .err()
            .unwrap();
        assert!(e.contains("universal"), "{e}");
    }

    #[test]
    fn a_failed_check_leaves_no_fmu_and_keeps_the_previous_one() {
        let xml = model_description_xml(System::Alpha);
        let out = tmp("failed.fmu");
        let _ = fs::remove_file(&out);
        assert!(write_fmu(
            &out,
            Fmi::V2,
            System::Alpha,
            &xml,
            &fake(&[Platform::Linux64])
        )
        .is_err());
        assert!(!out.exists());
        assert!(!out.with_extension("fmu.part").exists());
        fs::write(&out, b"previous").unwrap();
        assert!(write_fmu(&out, Fmi::V2, System::Alpha, &xml, &fake(&platforms::ALL)).is_err());
        assert_eq!(fs::read(&out).unwrap(), b"previous");
        assert!(!out.with_extension("fmu.part").exists());
    }
}
