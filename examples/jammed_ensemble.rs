//! Ensemble average of the jamming packing fraction φ_J of `generate::jammed_packing`
//! (the O'Hern et al. 2003 protocol): one packing per seed, then the mean, the sample
//! standard deviation and the standard error of the mean.
//!
//! `cargo run --release --example jammed_ensemble -- [N] [CV] [SEEDS] [ASPECT]`
//! (defaults 256 0.2 20 1). Compare with φ_J ≈ 0.84 for polydisperse disks (O'Hern et al.,
//! PRE 68, 011306 (2003): 0.842 ± 0.003 for bidisperse 1:1.4 disks; Dunne et al. 2019:
//! φc ≈ 0.843 ± 0.003 for the Morse–Witten foams). Results: docs/generate.md.

use mwfoam::generate::{jammed_packing, JammingProtocol};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |k: usize, d: &str| args.get(k).cloned().unwrap_or_else(|| d.to_string());
    let n: usize = arg(0, "256").parse().expect("N");
    let cv: f64 = arg(1, "0.2").parse().expect("CV");
    let seeds: u64 = arg(2, "20").parse().expect("SEEDS");
    let aspect: f64 = arg(3, "1").parse().expect("ASPECT");
    let protocol = JammingProtocol::default();
    println!(
        "seed phi_J phi_unjammed E_per_N contacts rattlers z_nonrattler steps fire_steps wall_s"
    );
    let mut phis = Vec::new();
    for seed in 1..=seeds {
        let t = Instant::now();
        match jammed_packing(n, cv, aspect, seed, &protocol) {
            Ok(j) => {
                let s = j.stats;
                let live = n - s.rattlers;
                let z = 2.0 * s.contacts_nonrattler as f64 / live.max(1) as f64;
                println!(
                    "{seed} {:.7} {:.7} {:.2e} {} {} {:.4} {} {} {:.1}",
                    s.packing_fraction,
                    s.packing_unjammed,
                    s.energy_per_particle,
                    s.contacts,
                    s.rattlers,
                    z,
                    s.steps,
                    s.fire_steps,
                    t.elapsed().as_secs_f64()
                );
                phis.push(s.packing_fraction);
            }
            Err(e) => println!("{seed} failed: {e}"),
        }
    }
    let k = phis.len() as f64;
    if phis.len() >= 2 {
        let mean = phis.iter().sum::<f64>() / k;
        let sd = (phis.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / (k - 1.0)).sqrt();
        println!(
            "N = {n}, CV = {cv}, aspect {aspect}: mean phi_J = {mean:.4} ± {:.4} (sem), sd {sd:.4}, \
             {} of {seeds} packings; liquid fraction 1 − phi_J = {:.4}",
            sd / k.sqrt(),
            phis.len(),
            1.0 - mean
        );
    }
}
