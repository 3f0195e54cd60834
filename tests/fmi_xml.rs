//! The checked-in modelDescription/*.xml are exactly what the code generates (run
//! `cargo run --release -p fmu-build` after changing the interface), and their GUIDs are the
//! ones fmi2Instantiate accepts.

mod fmi_support;
use fmi_support::*;

use motion_stage::instance::model_description::{
    generated_guid, generated_instantiation_token, instantiation_token, model_description_xml,
};
use motion_stage::model::{Alpha, Beta, StageModel};

#[test]
fn checked_in_model_descriptions_equal_the_generated_ones() {
    assert_checked_in("modelDescription", model_description_xml);
}

#[test]
fn guids_are_well_formed_distinct_and_in_the_xml() {
    let ga = guid(System::Alpha);
    let gb = guid(System::Beta);
    assert_ne!(ga, gb);
    for (s, g) in [(System::Alpha, &ga), (System::Beta, &gb)] {
        assert_braced_uuid(g);
        assert!(model_description_xml(s).contains(&format!("guid=\"{g}\"")));
        assert_eq!(&guid(s), g, "deterministic");
    }
}

/// The GUIDs and tokens the library accepts, read from `modelDescription/` at compile time, are
/// the ones the variable table gives now.
#[test]
fn accepted_guids_and_tokens_are_the_generated_ones() {
    for s in SYSTEMS {
        let stale = "modelDescription/ is out of date: run `cargo run --release -p fmu-build`";
        assert_eq!(guid(s), generated_guid(s), "{stale}");
        assert_eq!(
            instantiation_token(s),
            generated_instantiation_token(s),
            "{stale}"
        );
    }
}

/// Every variable of the table is in the XML of its systems, with its value reference.
#[test]
fn xml_lists_the_variable_table() {
    for s in SYSTEMS {
        let xml = model_description_xml(s);
        for v in VARIABLES.iter() {
            let tag = format!("name=\"{}\" valueReference=\"{}\"", v.name, v.vr);
            assert_eq!(xml.contains(&tag), v.in_system(s), "{s:?} {}", v.name);
        }
        let n_der = xml.matches("derivative=\"").count();
        assert_eq!(n_der, s.n_states());
        let z_nominal = format!("nominal=\"{:e}\"", 5.1 / 2.2e6);
        assert!(xml.contains(&z_nominal), "z nominal = f_C/sigma_0");
        assert!(xml.contains("<DefaultExperiment startTime=\"0\" stopTime=\"2\" tolerance=\"1e-6\" stepSize=\"0.001\"/>"));
        for unit in ["mm", "mm/s", "um"] {
            assert!(xml.contains(&format!("<DisplayUnit name=\"{unit}\"")));
        }
    }
    // The ModelStructure/Derivatives order is the state order of the model.
    for (s, names) in [
        (System::Alpha, &Alpha::STATE_NAMES[..]),
        (System::Beta, &Beta::STATE_NAMES[..]),
    ] {
        let xml = model_description_xml(s);
        let index_of = |name: &str| {
            let at = xml
                .find(&format!("<ScalarVariable name=\"{name}\""))
                .unwrap();
            xml[..at].matches("<ScalarVariable ").count() + 1
        };
        let ders = &xml[xml.find("<Derivatives>").unwrap()..xml.find("</Derivatives>").unwrap()];
        let listed: Vec<usize> = ders
            .split("index=\"")
            .skip(1)
            .map(|t| t[..t.find('"').unwrap()].parse().unwrap())
            .collect();
        let expected: Vec<usize> = names
            .iter()
            .map(|n| index_of(&format!("der({n})")))
            .collect();
        assert_eq!(listed, expected, "{s:?}");
    }
}
