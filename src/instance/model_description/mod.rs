//! `modelDescription.xml` generated from the variable table (quick-xml + serde), and the GUID:
//! a SHA-256 of the XML written with an empty `guid`, so it changes exactly when the interface
//! does. fmu-build writes the generated XML to `modelDescription/` before it builds the
//! library, and the library takes the GUID it accepts ([`guid`]) from that file at compile
//! time, so that neither the renderer nor SHA-256 is linked into the FMU's binary; fmu-build
//! checks that every binary it packs carries its XML's GUID. The schema is [`schema`], its
//! filling from the variable table `render`.

use nalgebra::SVector;
use sha2::{Digest, Sha256};
use std::sync::OnceLock;

use crate::model::{Options, OutputVar, Params, ReferenceSource, Stage, StageModel, System};
use crate::ode::OdeSystem;

mod render;
mod schema;
mod schema3;

use render::render;
pub use render::start_values;
use render::v3::render3;
pub use render::v3::VR_TIME;

/// `MotionStageAlpha` / `MotionStageBeta`: the model name and the library's file name.
pub fn model_identifier(system: System) -> &'static str {
    match system {
        System::Alpha => "MotionStageAlpha",
        System::Beta => "MotionStageBeta",
    }
}

fn model_summary(system: System) -> &'static str {
    match system {
        System::Alpha => {
            "Precision motion stage with LuGre friction, PID + feedforward (System alpha: \
             conventional stage, one body)"
        }
        System::Beta => {
            "Precision motion stage with LuGre friction, PID + feedforward and a friction \
             isolator between table and bearing (System beta)"
        }
    }
}

/// `author` of the model description and holder of its `copyright`.
pub const AUTHOR: &str = "The motion-stage authors";

/// `generationDateAndTime`: a fixed date, not the build time, so that the XML and with it the
/// GUID depend only on the interface. Moved forward when the interface changes.
pub const GENERATION_DATE: &str = "2026-12-15T00:00:00Z";

/// The model description of `system` as XML text.
pub fn model_description_xml(system: System) -> String {
    render(system, generated_guid(system))
}

/// The FMI 3.0 model description of `system` as XML text.
pub fn model_description_xml3(system: System) -> String {
    render3(system, generated_instantiation_token(system))
}

/// The GUID that fmi2Instantiate accepts for `system`: the one of `modelDescription/`, equal to
/// [`generated_guid`] whenever that folder is up to date (`tests/fmi_xml.rs` asserts both).
pub fn guid(system: System) -> &'static str {
    match system {
        System::Alpha => checked_in::GUID_ALPHA,
        System::Beta => checked_in::GUID_BETA,
    }
}

/// The `instantiationToken` that the FMI 3.0 instantiation functions accept for `system`: the
/// one of `modelDescription/fmi3/`, as [`guid`].
pub fn instantiation_token(system: System) -> &'static str {
    match system {
        System::Alpha => checked_in::TOKEN_ALPHA,
        System::Beta => checked_in::TOKEN_BETA,
    }
}

/// The GUID of `system` from the variable table: `{8-4-4-4-12}` hex digits of SHA-256(XML
/// with `guid=""`).
pub fn generated_guid(system: System) -> &'static str {
    static CELLS: [OnceLock<String>; 2] = [OnceLock::new(), OnceLock::new()];
    once_per_system(&CELLS, system, || uuid_of(&render(system, "")))
}

/// The FMI 3.0 `instantiationToken` of `system` from the variable table, derived like the FMI
/// 2.0 GUID: `{8-4-4-4-12}` hex digits of SHA-256(FMI 3.0 XML with `instantiationToken=""`).
pub fn generated_instantiation_token(system: System) -> &'static str {
    static CELLS: [OnceLock<String>; 2] = [OnceLock::new(), OnceLock::new()];
    once_per_system(&CELLS, system, || uuid_of(&render3(system, "")))
}

/// `make()` computed once per process and system: fmu-build and the tests render each
/// description many times.
fn once_per_system(
    cells: &'static [OnceLock<String>; 2],
    system: System,
    make: impl FnOnce() -> String,
) -> &'static str {
    let cell = match system {
        System::Alpha => &cells[0],
        System::Beta => &cells[1],
    };
    cell.get_or_init(make)
}

/// The GUIDs and tokens of the checked-in model descriptions, read at compile time. Each is
/// copied into an array of its own, so that the binary carries the 38 characters and not the
/// whole file.
mod checked_in {
    /// `pub static $name: &str`, the attribute `$attr` of `modelDescription/$file`.
    macro_rules! uuid_of_file {
        ($name:ident, $file:literal, $attr:literal) => {
            pub static $name: &str = {
                static BYTES: [u8; 38] = attribute(
                    include_str!(concat!("../../../modelDescription/", $file)),
                    $attr,
                );
                text(&BYTES)
            };
        };
    }
    uuid_of_file!(GUID_ALPHA, "MotionStageAlpha.xml", b"guid");
    uuid_of_file!(GUID_BETA, "MotionStageBeta.xml", b"guid");
    uuid_of_file!(
        TOKEN_ALPHA,
        "fmi3/MotionStageAlpha.xml",
        b"instantiationToken"
    );
    uuid_of_file!(
        TOKEN_BETA,
        "fmi3/MotionStageBeta.xml",
        b"instantiationToken"
    );

    /// The UUID as text, at compile time ([`attribute`] admits ASCII only).
    const fn text(uuid: &'static [u8; 38]) -> &'static str {
        match core::str::from_utf8(uuid) {
            Ok(s) => s,
            Err(_) => panic!("a checked UUID is ASCII"),
        }
    }

    /// The value of the first attribute ` name="..."` of `xml`, which must be a braced UUID;
    /// anything else stops the build.
    const fn attribute(xml: &str, name: &[u8]) -> [u8; 38] {
        let x = xml.as_bytes();
        let mut i = 1;
        while i + name.len() + 2 + 38 < x.len() {
            let mut j = 0;
            while j < name.len() && x[i + j] == name[j] {
                j += 1;
            }
            let at = i + name.len();
            if j == name.len() && x[i - 1] == b' ' && x[at] == b'=' && x[at + 1] == b'"' {
                let mut out = [0u8; 38];
                let mut k = 0;
                while k < 38 {
                    let c = x[at + 2 + k];
                    let ok = match k {
                        0 => c == b'{',
                        37 => c == b'}',
                        9 | 14 | 19 | 24 => c == b'-',
                        _ => c.is_ascii_hexdigit(),
                    };
                    assert!(ok, "the checked-in attribute is not a braced UUID");
                    out[k] = c;
                    k += 1;
                }
                assert!(
                    x[at + 40] == b'"',
                    "the checked-in attribute is not a braced UUID"
                );
                return out;
            }
            i += 1;
        }
        panic!("the checked-in model description has no such attribute")
    }
}

/// `{8-4-4-4-12}` hex digits of the SHA-256 of `text`.
fn uuid_of(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    let mut b = [0u8; 16];
    b.copy_from_slice(&digest[..16]);
    // Version 8 (custom) and the RFC 4122 variant, so the text is a well-formed UUID.
    b[6] = (b[6] & 0x0f) | 0x80;
    b[8] = (b[8] & 0x3f) | 0x80;
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// A number as an `xs:double` literal that reads back to the same value.
fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e7).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Structural dependencies, from the analytic Jacobians at a generic point with every
/// structural option switched on (external reference, controller, feedforward).
pub struct Dependencies {
    /// Per state (state order): the states and inputs its derivative depends on.
    pub derivatives: Vec<(Vec<usize>, Vec<usize>)>,
    /// Per non-state output (OutputVar order): states and inputs.
    pub outputs: Vec<(Vec<usize>, Vec<usize>)>,
}

fn generic_stage<const N: usize>() -> Stage<N> {
    Stage::<N>::new(
        Params::default(),
        Options {
            reference_source: ReferenceSource::External,
            use_internal_controller: true,
            use_feedforward: true,
        },
    )
}

fn pattern<const N: usize>(stage: &Stage<N>, x: &SVector<f64, N>) -> Dependencies
where
    Stage<N>: StageModel<N>,
{
    let j = stage.jacobian(0.3, x);
    let ju = stage.input_jacobian();
    let s = stage.output_jacobian(x);
    let derivatives = (0..N)
        .map(|i| {
            (
                (0..N).filter(|&k| j[(i, k)] != 0.0).collect(),
                (0..4).filter(|&k| ju[(i, k)] != 0.0).collect(),
            )
        })
        .collect();
    let outputs = (0..OutputVar::COUNT)
        .map(|i| {
            (
                (0..N).filter(|&k| s.dx[(i, k)] != 0.0).collect(),
                (0..3).filter(|&k| s.dref[(i, k)] != 0.0).collect(),
            )
        })
        .collect();
    Dependencies {
        derivatives,
        outputs,
    }
}

pub fn dependencies(system: System) -> Dependencies {
    match system {
        System::Alpha => pattern(
            &generic_stage::<4>(),
            &SVector::<f64, 4>::new(1.1e-3, 0.012, 1.3e-6, 2e-4),
        ),
        System::Beta => pattern(
            &generic_stage::<6>(),
            &SVector::<f64, 6>::from([1.1e-3, 1.2e-3, 0.012, 0.011, 1.3e-6, 2e-4]),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::variables::VARIABLES;

    #[test]
    fn every_unit_of_a_variable_is_defined() {
        let defined: Vec<&str> = render::unit_names().collect();
        for v in VARIABLES.iter() {
            if let Some(u) = v.unit {
                assert!(defined.contains(&u), "{}: unit {u} not defined", v.name);
            }
        }
    }
}
