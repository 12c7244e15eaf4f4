//! Drive 100-bubble foams (CV 0.2, seeds 1–3) from φ = 0.25 down to 0.08 in steps of 0.002
//! (0.01 above 0.18) with the default solver; print the steps below 0.12 and every step that
//! did not converge, with its reason. Shows where the Morse–Witten validity limit is reached.
//!
//! `cargo run --release --example deep_compression`

use mwfoam::{analysis, generate, solver};

fn main() {
    let params = solver::SolverParams::default();
    for seed in 1..=3 {
        println!("N = 100, CV 0.2, seed {seed}");
        let mut foam = generate::random_unjammed(100, 0.2, 0.25, seed).expect("unjammed start");
        let mut phis: Vec<f64> = (0..7).map(|k| 0.25 - 0.01 * k as f64).collect();
        phis.extend((1..=50).map(|k| 0.18 - 0.002 * k as f64));
        for phi in phis {
            foam.set_liquid_fraction(phi).expect("valid φ");
            let r = solver::relax(&mut foam, &params);
            if !r.converged || phi < 0.121 {
                println!(
                    "  φ = {phi:.3}: {} after {} steps, ε = {:.3e}",
                    r.stop,
                    r.iterations,
                    analysis::energy_per_bubble(&foam)
                );
            }
        }
    }
}
