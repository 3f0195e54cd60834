//! The checked-in modelDescription/fmi3/*.xml are exactly what the code generates (run
//! `cargo run --release -p fmu-build` after changing the interface), their instantiation tokens
//! are the ones fmi3Instantiate* accept, and they list the same variables as the FMI 2.0 ones.

mod fmi_common;
use fmi_common::{assert_braced_uuid, assert_checked_in, SYSTEMS};

use motion_stage::instance::model_description::{
    guid, instantiation_token, model_description_xml, model_description_xml3,
};
use motion_stage::instance::variables::VARIABLES;

#[test]
fn checked_in_fmi3_model_descriptions_equal_the_generated_ones() {
    assert_checked_in("modelDescription/fmi3", model_description_xml3);
}

#[test]
fn tokens_are_uuids_distinct_from_each_other_and_from_the_guids() {
    let tokens = SYSTEMS.map(instantiation_token);
    assert_ne!(tokens[0], tokens[1]);
    for (s, t) in SYSTEMS.into_iter().zip(tokens) {
        assert_ne!(t, guid(s), "FMI 3.0 and 2.0 describe different interfaces");
        assert_braced_uuid(t);
        let xml = model_description_xml3(s);
        assert!(xml.contains(&format!("instantiationToken=\"{t}\"")));
        assert!(xml.contains("fmiVersion=\"3.0\""));
    }
}

/// Every variable of the FMI 2.0 description is in the FMI 3.0 one with its name, value
/// reference, causality, variability and start value; plus the independent variable `time`.
#[test]
fn fmi3_lists_the_same_variables_as_fmi2() {
    for s in SYSTEMS {
        let x2 = model_description_xml(s);
        let x3 = model_description_xml3(s);
        for v in VARIABLES.iter() {
            let tag = format!("name=\"{}\" valueReference=\"{}\"", v.name, v.vr);
            assert_eq!(x3.contains(&tag), v.in_system(s), "{s:?} {}", v.name);
            if !v.in_system(s) {
                continue;
            }
            let at2 = x2.find(&tag).unwrap();
            let at3 = x3.find(&tag).unwrap();
            let line2 = &x2[at2..at2 + x2[at2..].find("</ScalarVariable>").unwrap()];
            let line3 = &x3[at3..at3 + x3[at3..].find('\n').unwrap()];
            for attr in [
                "causality",
                "variability",
                "start",
                "unit",
                "min",
                "max",
                "nominal",
            ] {
                let get = |l: &str| {
                    l.find(&format!(" {attr}=\""))
                        .map(|i| l[i..].split('"').nth(1).unwrap().to_string())
                };
                assert_eq!(get(line2), get(line3), "{s:?} {} {attr}", v.name);
            }
        }
        assert!(x3.contains(
            "<Float64 name=\"time\" valueReference=\"0\" description=\"simulation time\" \
             causality=\"independent\" variability=\"continuous\" unit=\"s\"/>"
        ));
        assert_eq!(
            x3.matches("<ContinuousStateDerivative ").count(),
            s.n_states()
        );
        assert_eq!(x3.matches(" derivative=\"").count(), s.n_states());
    }
}
