//! The variable table is complete and every entry is wired: each parameter, option and input
//! of the table changes something the model computes (a derivative, an output, lambda_max, or
//! the states after a Co-Simulation step), and every field of `Params` is a row of the table.

use motion_stage::instance::core::Core;
use motion_stage::instance::variables::{self, Causality, Kind, Slot, Variable, VARIABLES};
use motion_stage::instance::FmuType;
use motion_stage::model::{ParamId, Params, Stage, StageModel, System, PARAMS};

/// Everything observable about one configured instance, as bit patterns.
fn observe<const N: usize>(c: &mut Core<N>) -> Vec<u64>
where
    Stage<N>: StageModel<N>,
{
    let mut seen = Vec::new();
    let mut f = vec![0.0; N];
    c.get_derivatives(&mut f).unwrap();
    seen.extend(f.iter().map(|v| v.to_bits()));
    for v in variables::of_system(c.system()) {
        if matches!(v.slot, Slot::Output(_) | Slot::LambdaMax) {
            let mut y = [0.0];
            c.get_real(&[v.vr], &mut y).unwrap();
            seen.push(y[0].to_bits());
        }
    }
    c.do_step(0.0, 0.01).unwrap();
    seen.extend(c.x.iter().map(|v| v.to_bits()));
    seen
}

/// A value different from the default that the table admits.
fn other_value<const N: usize>(c: &mut Core<N>, v: &Variable) -> Vec<i32>
where
    Stage<N>: StageModel<N>,
{
    let mut now = [0];
    match v.kind {
        Kind::Boolean => {
            c.get_boolean(&[v.vr], &mut now).unwrap();
            vec![1 - now[0]]
        }
        _ => {
            c.get_integer(&[v.vr], &mut now).unwrap();
            let n = v.option_type().unwrap().items().len() as i32;
            (1..=n).filter(|&k| k != now[0]).collect()
        }
    }
}

/// Observations with `v` perturbed by `set` (none: the default), in both reference modes.
fn run<const N: usize>(external: bool, set: &dyn Fn(&mut Core<N>)) -> Vec<u64>
where
    Stage<N>: StageModel<N>,
{
    let mut c = Core::<N>::new(FmuType::CoSimulation);
    // A generic state and inputs, so that no term vanishes by a zero factor.
    let x = [1.1e-3, 1.2e-3, 0.012, 0.011, 1.3e-6, 2e-4];
    let x: Vec<f64> = match c.system() {
        System::Alpha => vec![x[0], x[2], x[4], x[5]],
        System::Beta => x.to_vec(),
    };
    let state_vrs: Vec<u32> = variables::of_system(c.system())
        .filter(|v| v.is_state())
        .map(|v| v.vr)
        .collect();
    c.set_real(&state_vrs, &x).unwrap();
    let inputs = [
        variables::VR_R,
        variables::VR_R_DOT,
        variables::VR_R_DDOT,
        variables::VR_F_EXT,
    ];
    c.set_real(&inputs, &[1e-3, 0.011, 0.2, 0.3]).unwrap();
    if external {
        c.set_integer(&[variables::VR_REFERENCE_SOURCE], &[2])
            .unwrap();
    }
    set(&mut c);
    c.setup_experiment(None, 0.0, None).unwrap();
    c.exit_initialization().unwrap();
    observe(&mut c)
}

/// One way of changing a variable before initialization.
type Setter<const N: usize> = Box<dyn Fn(&mut Core<N>)>;

fn every_variable_has_an_effect<const N: usize>()
where
    Stage<N>: StageModel<N>,
{
    let system = <Stage<N> as StageModel<N>>::SYSTEM;
    let mut checked = 0;
    for v in variables::of_system(system) {
        if !matches!(v.causality, Causality::Parameter | Causality::Input) {
            continue;
        }
        let mut effect = false;
        for external in [false, true] {
            let base = run::<N>(external, &|_| {});
            let sets: Vec<Setter<N>> = match v.kind {
                Kind::Real => {
                    let vr = v.vr;
                    vec![Box::new(move |c: &mut Core<N>| {
                        let mut now = [0.0];
                        c.get_real(&[vr], &mut now).unwrap();
                        // 10 % more, or a small value where the value is 0 (max_step); rel_tol
                        // has an upper bound of 0.1.
                        let new = if now[0] == 0.0 { 1e-4 } else { now[0] * 1.1 };
                        let new = if vr == variables::VR_REL_TOL {
                            1e-3
                        } else {
                            new
                        };
                        c.set_real(&[vr], &[new]).unwrap();
                    })]
                }
                _ => {
                    let mut probe = Core::<N>::new(FmuType::CoSimulation);
                    let (vr, boolean) = (v.vr, v.kind == Kind::Boolean);
                    other_value(&mut probe, v)
                        .into_iter()
                        .map(|k| {
                            Box::new(move |c: &mut Core<N>| {
                                if boolean {
                                    c.set_boolean(&[vr], &[k]).unwrap();
                                } else {
                                    c.set_integer(&[vr], &[k]).unwrap();
                                }
                            }) as Setter<N>
                        })
                        .collect()
                }
            };
            for set in &sets {
                effect |= run::<N>(external, set.as_ref()) != base;
            }
        }
        assert!(
            effect,
            "{system:?}: variable {} has no effect on the model",
            v.name
        );
        checked += 1;
    }
    assert!(checked > 20, "{system:?}: only {checked} variables checked");
}

#[test]
fn every_parameter_option_and_input_of_alpha_has_an_effect() {
    every_variable_has_an_effect::<4>();
}

#[test]
fn every_parameter_option_and_input_of_beta_has_an_effect() {
    every_variable_has_an_effect::<6>();
}

/// Each `ParamId` is one row of the parameter table and one FMU variable, and the FMU variable
/// of each parameter is the field that serializes under its name: a field of `Params` that is
/// not in the table, or a table row mapped to the wrong field, fails here.
#[test]
fn every_field_of_params_is_a_row_of_the_table() {
    let json = serde_json::to_value(Params::default()).unwrap();
    let fields = json.as_object().unwrap();
    assert_eq!(
        fields.len(),
        PARAMS.len(),
        "fields of Params vs rows of PARAMS"
    );
    for spec in PARAMS {
        let rows: Vec<&Variable> = VARIABLES
            .iter()
            .filter(|v| v.slot == Slot::Param(spec.id))
            .collect();
        assert_eq!(rows.len(), 1, "{} in the variable table", spec.name);
        assert_eq!(rows[0].name, spec.name);
        assert_eq!(rows[0].in_system(System::Alpha), !spec.beta_only);
        assert_eq!(
            fields[spec.name].as_f64(),
            Some(spec.default),
            "{}",
            spec.name
        );
        let mut p = Params::default();
        *p.value_mut(spec.id) = 12345.5;
        let changed = serde_json::to_value(p).unwrap();
        for (name, value) in changed.as_object().unwrap() {
            assert_eq!(
                value.as_f64() == Some(12345.5),
                name == spec.name,
                "setting {} changed field {name}",
                spec.name
            );
        }
        assert_eq!(ParamId::from_name(spec.name), Some(spec.id));
    }
}

/// README.md's variable table is the generated one (`cargo run --example generated_tables`).
#[test]
fn readme_variable_table_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");
    let readme = std::fs::read_to_string(path).unwrap();
    let filled = motion_stage::instance::documentation::fill_readme(&readme)
        .expect("README.md has the gen:variables markers");
    assert!(
        filled == readme,
        "README.md's variable table is out of date: run `cargo run --example generated_tables`"
    );
    for v in VARIABLES.iter() {
        assert!(
            readme.contains(&format!("| `{}`", v.name)),
            "{} in README.md",
            v.name
        );
    }
}

/// docs/MODEL.md's parameter table is the generated one (`cargo run --example generated_tables`)
/// and names every parameter with its default.
#[test]
fn model_parameter_table_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/MODEL.md");
    let doc = std::fs::read_to_string(path).unwrap();
    let filled = motion_stage::instance::documentation::fill_model_doc(&doc)
        .expect("docs/MODEL.md has the gen:params markers");
    assert!(
        filled == doc,
        "docs/MODEL.md's parameter table is out of date: run `cargo run --example generated_tables`"
    );
    for s in &motion_stage::model::PARAMS {
        let row = doc
            .lines()
            .find(|l| l.starts_with(&format!("| `{}` |", s.name)))
            .unwrap_or_else(|| panic!("{} has no row in docs/MODEL.md", s.name));
        let default: f64 = row.split('|').nth(4).unwrap().trim().parse().unwrap();
        assert_eq!(default, s.default, "{}", s.name);
    }
}
