//! Linear stability of System alpha or beta at the slipping equilibrium, or a stability map.
//!
//! ```text
//! cargo run --release -p study --example stability -- --system beta --set k_d=1000 --set k_FI=4e5 --json
//! cargo run --release -p study --example stability -- --map k_p:1e3:1e7:200:log --map k_d:1:1e4:200:log --out map.csv
//! ```
//! Errors (unknown parameter, malformed value, invalid parameter set) print one line on stderr
//! and exit with status 2.

use study::cli;

fn main() {
    let result = cli::parse_args(std::env::args().skip(1))
        .and_then(|a| cli::run(&a, &mut std::io::stdout().lock()));
    if let Err(e) = result {
        eprintln!("stability: {e}");
        std::process::exit(e.exit_code());
    }
}
