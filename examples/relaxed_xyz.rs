//! Write a relaxed 100-bubble foam as extended XYZ (`mwfoam::io::write_state_xyz`), the file
//! the ASE and OVITO check of docs/formats.md reads:
//!
//! ```text
//! cargo run --example relaxed_xyz -- relaxed.xyz
//! ```
//!
//! The foam is `random_unjammed(100, 0.2, 0.25, 1)` compressed to φ = 0.14 in steps of 0.01,
//! each step relaxed from the previous one; the file records the last solve.

use mwfoam::generate::random_unjammed;
use mwfoam::io::write_state_xyz;
use mwfoam::solver::{relax, SolverParams};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let Some(path) = std::env::args_os().nth(1).map(PathBuf::from) else {
        eprintln!("usage: relaxed_xyz OUT.xyz");
        return ExitCode::FAILURE;
    };
    let params = SolverParams::default();
    let mut foam = random_unjammed(100, 0.2, 0.25, 1).expect("unjammed start");
    let mut report = None;
    for k in 1..=11 {
        let phi = 0.25 - 0.01 * k as f64;
        foam.set_liquid_fraction(phi).expect("φ in (0, 1)");
        report = Some(relax(&mut foam, &params));
    }
    let report = report.expect("at least one step");
    let command = "cargo run --example relaxed_xyz".to_string();
    if let Err(e) = write_state_xyz(&path, &foam, Some(&report), &[("command", command)]) {
        eprintln!("{e}");
        return ExitCode::FAILURE;
    }
    eprintln!("{}: φ = 0.14, {}", path.display(), report.stop);
    ExitCode::SUCCESS
}
