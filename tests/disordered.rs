//! Convergence of the default solver on disordered polydisperse foams compressed through the
//! jamming point (issue: "Convergence on disordered foams").
//!
//! Protocol: `generate::random_unjammed(n, cv, 0.25, seed)` (random centres relaxed as soft
//! disks, overlap-free), compressed with the Morse–Witten solver to 0.19 in steps of 0.01,
//! then from 0.18 down to 0.12 in steps of 0.001, each step starting from the previous
//! equilibrium (affine rescaling that keeps contacts and forces). Every step down to 0.125
//! must converge — all of conditions (A)–(D) within the default tolerances — or stop with the
//! Morse–Witten validity reason.

use mwfoam::analysis::{coordination, energy_per_bubble};
use mwfoam::equilibrium::{check, Tolerances};
use mwfoam::generate::random_unjammed;
use mwfoam::solver::{relax, SolverParams, StopReason};

struct Step {
    phi: f64,
    converged: bool,
    validity: bool,
    iterations: usize,
    energy: f64,
    z: f64,
}

fn sweep(n: usize, cv: f64, seed: u64) -> Vec<Step> {
    let params = SolverParams::default();
    let mut foam = random_unjammed(n, cv, 0.25, seed).expect("unjammed start");
    let mut steps = Vec::new();
    let phis = (0..6)
        .map(|k| 0.24 - 0.01 * k as f64)
        .chain((0..=60).map(|k| 0.18 - 0.001 * k as f64));
    for phi in phis {
        foam.set_liquid_fraction(phi).unwrap();
        let report = relax(&mut foam, &params);
        for p in foam.positions() {
            assert!(p.is_finite(), "N={n} cv={cv} φ={phi}: non-finite centre");
        }
        if report.converged {
            // Independently re-checked: eq. 10, eq. 11, net force, F ≥ 0, no eq. 17 overlap.
            let c = check(&foam);
            assert!(
                c.passes(&Tolerances::default()),
                "{:?}",
                c.failure(&Tolerances::default())
            );
            assert!(foam.contacts().force.iter().all(|f| *f > 0.0));
        } else {
            assert!(
                !matches!(report.stop, StopReason::Converged),
                "a non-converged report must carry its reason"
            );
        }
        steps.push(Step {
            phi,
            converged: report.converged,
            validity: matches!(report.stop, StopReason::ValidityExceeded { .. }),
            iterations: report.iterations,
            energy: energy_per_bubble(&foam),
            z: coordination(&foam).z_nonrattler,
        });
    }
    steps
}

fn check_sweep(n: usize, cv: f64, seed: u64) {
    let steps = sweep(n, cv, seed);
    let mut line = String::new();
    for s in steps.iter().filter(|s| s.phi <= 0.1805) {
        line += &format!(
            "{:.3}:{}{}/{:.1e}/{:.2} ",
            s.phi,
            if s.converged { "ok" } else { "FAIL" },
            if s.validity { "(validity)" } else { "" },
            s.energy,
            s.z
        );
    }
    println!("N={n} cv={cv} seed={seed}: {line}");
    let max_iter = steps.iter().map(|s| s.iterations).max().unwrap();
    println!("N={n} cv={cv}: largest iteration count {max_iter}");
    for s in steps.iter().filter(|s| s.phi >= 0.1245) {
        assert!(
            s.converged || s.validity,
            "N={n} cv={cv} seed={seed}: no convergence at φ = {:.3}",
            s.phi
        );
        assert!(
            s.converged,
            "validity limit reached at φ = {:.3} (N={n} cv={cv})",
            s.phi
        );
    }
    // Unjammed at the start: zero energy up to the noise floor that the 1e-4 γ net-force
    // tolerance leaves (residual forces ≲ 1e-4 give ε ≲ 1e-8).
    assert!(
        steps[0].energy < 1e-7,
        "ε = {} at φ = 0.24",
        steps[0].energy
    );
    // Jammed and rising at the end: the jamming point is where ε first exceeds 1e-6.
    let jam = steps
        .iter()
        .position(|s| s.energy > 1e-6)
        .expect("the foam must jam above φ = 0.12");
    for s in &steps[..jam.saturating_sub(1)] {
        assert!(s.energy < 1e-6);
    }
    let below = &steps[jam..];
    let last = below.last().unwrap();
    assert!(last.energy > 1e-4, "ε = {} at φ = 0.12", last.energy);
    assert!(last.energy > 30.0 * below[0].energy);
    let rising = below
        .windows(2)
        .filter(|w| w[1].energy > w[0].energy)
        .count();
    assert!(
        rising as f64 >= 0.8 * (below.len() - 1) as f64,
        "ε rises on only {rising} of {} steps below the jamming point φ = {:.3}",
        below.len() - 1,
        below[0].phi
    );
    println!(
        "N={n} cv={cv}: jamming (ε > 1e-6) at φ = {:.3}; ε(0.12) = {:.3e}; Z(0.12) = {:.2}",
        below[0].phi, last.energy, last.z
    );
}

#[test]
fn ten_bubbles_cv_012() {
    check_sweep(10, 0.12, 1);
}

#[test]
fn ten_bubbles_cv_02() {
    check_sweep(10, 0.2, 1);
}

#[test]
fn thirty_bubbles_cv_012() {
    check_sweep(30, 0.12, 1);
}

#[test]
fn thirty_bubbles_cv_02() {
    check_sweep(30, 0.2, 1);
}

#[test]
fn hundred_bubbles_cv_012() {
    check_sweep(100, 0.12, 1);
}

#[test]
fn hundred_bubbles_cv_02() {
    check_sweep(100, 0.2, 1);
}
