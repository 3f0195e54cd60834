//! Rewrites the generated tables of the documentation from the tables of the code: the variable
//! table of README.md (between `<!-- gen:variables -->` markers) and the parameter table of
//! docs/MODEL.md (between `<!-- gen:params -->` markers):
//! `cargo run --example generated_tables`. tests/variable_table.rs checks that both are current.

use motion_stage::instance::documentation::{fill_model_doc, fill_readme};

fn fill(relative: &str, f: fn(&str) -> Option<String>) {
    let path = format!("{}/{relative}", env!("CARGO_MANIFEST_DIR"));
    let fail = |msg: String| -> ! {
        eprintln!("{path}: {msg}");
        std::process::exit(1)
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| fail(e.to_string()));
    let filled = f(&text).unwrap_or_else(|| fail("the gen markers are missing".into()));
    std::fs::write(&path, filled).unwrap_or_else(|e| fail(e.to_string()));
}

fn main() {
    fill("README.md", fill_readme);
    fill("docs/MODEL.md", fill_model_doc);
}
