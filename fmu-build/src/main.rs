//! Builds `target/fmu/MotionStageAlpha.fmu` and `target/fmu/MotionStageBeta.fmu`: the release
//! library, both model descriptions (also written to `modelDescription/`), the documentation,
//! and a check of each archive's layout.

use std::fs;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use motion_stage::instance::documentation::index_html;
use motion_stage::instance::model_description::{model_description_xml, model_identifier};
use motion_stage::model::System;

const SYSTEMS: [System; 2] = [System::Alpha, System::Beta];

/// The FMI platform folder and the library's file name as cargo writes it.
fn platform() -> Result<(&'static str, &'static str, &'static str), String> {
    Ok(match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => ("linux64", "libmotion_stage.so", "so"),
        ("macos", _) => ("darwin64", "libmotion_stage.dylib", "dylib"),
        ("windows", "x86_64") => ("win64", "motion_stage.dll", "dll"),
        (os, arch) => return Err(format!("no FMI 2.0 platform name for {os}/{arch}")),
    })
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

fn build_library(root: &Path) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root)
        .args(["build", "--release", "--lib", "-p", "motion-stage"])
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "cargo build --release --lib -p motion-stage failed ({status})"
        ))
    }
}

fn write_fmu(
    out: &Path,
    system: System,
    xml: &str,
    lib: &[u8],
    platform: &str,
    ext: &str,
) -> Result<(), String> {
    let id = model_identifier(system);
    let file =
        fs::File::create(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let html = index_html(system);
    let entries: [(String, &[u8]); 3] = [
        ("modelDescription.xml".into(), xml.as_bytes()),
        (format!("binaries/{platform}/{id}.{ext}"), lib),
        ("documentation/index.html".into(), html.as_bytes()),
    ];
    for (name, data) in entries {
        zip.start_file(name.as_str(), opts)
            .and_then(|_| zip.write_all(data).map_err(Into::into))
            .map_err(|e| format!("cannot write {name} into {}: {e}", out.display()))?;
    }
    zip.finish()
        .map_err(|e| format!("cannot finish {}: {e}", out.display()))?;
    Ok(())
}

/// Re-reads the archive: exactly the expected entries, forward slashes, no absolute paths, and
/// a modelDescription.xml equal to the generated one.
fn check_fmu(
    path: &Path,
    system: System,
    xml: &str,
    platform: &str,
    ext: &str,
) -> Result<(), String> {
    let id = model_identifier(system);
    let file = fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let mut zip =
        zip::ZipArchive::new(file).map_err(|e| format!("{} is not a zip: {e}", path.display()))?;
    let mut names: Vec<String> = zip.file_names().map(str::to_string).collect();
    names.sort();
    let mut expected = vec![
        format!("binaries/{platform}/{id}.{ext}"),
        "documentation/index.html".to_string(),
        "modelDescription.xml".to_string(),
    ];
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
    Ok(())
}

fn run() -> Result<(), String> {
    let root = workspace_root();
    let skip_build = std::env::args().any(|a| a == "--xml-only");
    let xml_dir = root.join("modelDescription");
    fs::create_dir_all(&xml_dir)
        .map_err(|e| format!("cannot create {}: {e}", xml_dir.display()))?;
    for system in SYSTEMS {
        let path = xml_dir.join(format!("{}.xml", model_identifier(system)));
        fs::write(&path, model_description_xml(system))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    if skip_build {
        return Ok(());
    }
    build_library(&root)?;
    let (platform, lib_name, ext) = platform()?;
    let target = target_dir(&root);
    let lib_path = target.join("release").join(lib_name);
    let lib =
        fs::read(&lib_path).map_err(|e| format!("cannot read {}: {e}", lib_path.display()))?;
    let fmu_dir = target.join("fmu");
    fs::create_dir_all(&fmu_dir)
        .map_err(|e| format!("cannot create {}: {e}", fmu_dir.display()))?;
    for system in SYSTEMS {
        let xml = model_description_xml(system);
        let out = fmu_dir.join(format!("{}.fmu", model_identifier(system)));
        write_fmu(&out, system, &xml, &lib, platform, ext)?;
        check_fmu(&out, system, &xml, platform, ext)?;
        println!("wrote {}", out.display());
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

    #[test]
    fn a_written_fmu_passes_the_layout_check() {
        let xml = model_description_xml(System::Alpha);
        let p = tmp("ok.fmu");
        write_fmu(&p, System::Alpha, &xml, b"lib", "linux64", "so").unwrap();
        check_fmu(&p, System::Alpha, &xml, "linux64", "so").unwrap();
    }

    #[test]
    fn wrong_layouts_are_reported() {
        let xml = model_description_xml(System::Beta);
        let p = tmp("beta.fmu");
        write_fmu(&p, System::Beta, &xml, b"lib", "linux64", "so").unwrap();
        // Checked as the other model, platform or description: each is an error.
        let e = check_fmu(
            &p,
            System::Alpha,
            &model_description_xml(System::Alpha),
            "linux64",
            "so",
        );
        assert!(e.unwrap_err().contains("MotionStageAlpha.so"));
        assert!(check_fmu(&p, System::Beta, &xml, "win64", "dll").is_err());
        let e = check_fmu(&p, System::Beta, "<x/>", "linux64", "so").unwrap_err();
        assert!(e.contains("differs"));
        let junk = tmp("junk.fmu");
        fs::write(&junk, b"not a zip").unwrap();
        assert!(check_fmu(&junk, System::Beta, &xml, "linux64", "so")
            .unwrap_err()
            .contains("not a zip"));
    }
}
