//! Compiles fmu-build's documentation pictures inside the main crate's tests, so that their unit
//! tests run with `cargo test` before fmu-build wires the module into its binary.

#[path = "../fmu-build/src/docs_assets.rs"]
mod docs_assets;

#[test]
fn svg_documents_write_to_disk() {
    let dir = std::env::temp_dir().join("motion-stage-docs-assets");
    std::fs::create_dir_all(&dir).unwrap();
    for beta in [false, true] {
        let name = if beta { "beta" } else { "alpha" };
        std::fs::write(
            dir.join(format!("schematic_{name}.svg")),
            docs_assets::schematic_svg(beta),
        )
        .unwrap();
        std::fs::write(
            dir.join(format!("default_run_{name}.svg")),
            docs_assets::default_run_svg(beta),
        )
        .unwrap();
    }
}
