//! Rewrites the variable table of README.md (between `<!-- gen:variables -->` and
//! `<!-- /gen:variables -->`) from the variable table of the code:
//! `cargo run --example readme_variables`. tests/variable_table.rs checks that it is current.

use motion_stage::instance::documentation::fill_readme;

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");
    let readme = std::fs::read_to_string(path).unwrap_or_else(|e| {
        eprintln!("{path}: {e}");
        std::process::exit(1)
    });
    let Some(filled) = fill_readme(&readme) else {
        eprintln!("{path}: no <!-- gen:variables --> ... <!-- /gen:variables --> markers");
        std::process::exit(1)
    };
    if let Err(e) = std::fs::write(path, filled) {
        eprintln!("{path}: {e}");
        std::process::exit(1)
    }
}
