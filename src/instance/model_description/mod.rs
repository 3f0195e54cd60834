//! `modelDescription.xml` generated from the variable table (quick-xml + serde), and the GUID:
//! a SHA-256 of the XML written with an empty `guid`, so it changes exactly when the interface
//! does. fmu-build and fmi2Instantiate both call [`guid`], so they always agree. The schema is
//! [`schema`], its filling from the variable table `render`.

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
    render(system, guid(system))
}

/// The GUID of `system`: `{8-4-4-4-12}` hex digits of SHA-256(XML with `guid=""`).
pub fn guid(system: System) -> &'static str {
    // The interface is fixed at compile time, so each GUID is computed once per process: hashing
    // the whole description on every fmi2Instantiate would dominate its cost.
    static ALPHA: OnceLock<String> = OnceLock::new();
    static BETA: OnceLock<String> = OnceLock::new();
    let cell = match system {
        System::Alpha => &ALPHA,
        System::Beta => &BETA,
    };
    cell.get_or_init(|| compute_guid(system))
}

/// The FMI 3.0 model description of `system` as XML text.
pub fn model_description_xml3(system: System) -> String {
    render3(system, instantiation_token(system))
}

/// The FMI 3.0 `instantiationToken` of `system`, derived like the FMI 2.0 GUID: `{8-4-4-4-12}`
/// hex digits of SHA-256(FMI 3.0 XML with `instantiationToken=""`).
pub fn instantiation_token(system: System) -> &'static str {
    static ALPHA: OnceLock<String> = OnceLock::new();
    static BETA: OnceLock<String> = OnceLock::new();
    let cell = match system {
        System::Alpha => &ALPHA,
        System::Beta => &BETA,
    };
    cell.get_or_init(|| uuid_of(&render3(system, "")))
}

fn compute_guid(system: System) -> String {
    uuid_of(&render(system, ""))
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
