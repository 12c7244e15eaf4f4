//! Generate a foam, relax it, read energy, Z and forces, write it for OVITO:
//! `cargo run --release --example quickstart`.

use mwfoam::{coordination, energy_per_bubble, random_unjammed, relax, write_xyz, SolverParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // 100 bubbles, polydispersity (CV of R) 0.2, generated unjammed at φ = 0.25, seed 1.
    let mut foam = random_unjammed(100, 0.2, 0.25, 1)?;
    foam.set_liquid_fraction(0.14)?;
    let report = relax(&mut foam, &SolverParams::default());
    let largest = foam
        .net_forces()
        .iter()
        .map(|f| f.length())
        .fold(0.0, f64::max);
    let forces = &foam.contacts().force;
    println!(
        "{} after {} iterations ({})",
        if report.converged {
            "converged"
        } else {
            "NOT converged"
        },
        report.iterations,
        report.stop
    );
    println!(
        "ε = {:.4e}, Z = {:.3}, {} contacts, mean force {:.4}, largest net force {largest:.1e}",
        energy_per_bubble(&foam),
        coordination(&foam).z,
        forces.len(),
        forces.iter().sum::<f64>() / forces.len() as f64
    );
    write_xyz(std::path::Path::new("quickstart.xyz"), &foam, &[])?;
    Ok(())
}
