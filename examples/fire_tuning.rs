//! FIRE parameters against the number of steps of the default solver.
//!
//! With a number N: a foam of N bubbles (CV 0.2, seed 1) generated unjammed at φ = 0.25 is
//! compressed to φ = 0.2, 0.17, 0.155, 0.145, 0.14, relaxed at each; prints FIRE steps and
//! wall time per step. With `FILE PHI` instead: the foam of FILE (XYZ or state) relaxed at
//! PHI, e.g. a `generate --packed` start. Parameters from the environment: DTMAX, NMIN,
//! ALPHA, FALPHA, FINC, FDEC, REGION (`FireParams::region_bubbles`) (defaults:
//! SolverParams::default()).
//!
//! `cargo run --release --example fire_tuning -- 300`
//! `FALPHA=0.99 cargo run --release --example fire_tuning -- 300`
//! `FINC=1.02 cargo run --release --example fire_tuning -- packed.xyz 0.14`

use mwfoam::{generate, solver};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut params = solver::SolverParams::default();
    let read = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = read("DTMAX") {
        params.fire.dt_max = v;
    }
    if let Some(v) = read("NMIN") {
        params.fire.n_min = v as usize;
    }
    if let Some(v) = read("ALPHA") {
        params.fire.alpha_start = v;
    }
    if let Some(v) = read("FALPHA") {
        params.fire.f_alpha = v;
    }
    if let Some(v) = read("FINC") {
        params.fire.f_inc = v;
    }
    if let Some(v) = read("FDEC") {
        params.fire.f_dec = v;
    }
    if let Some(v) = read("REGION") {
        params.fire.region_bubbles = v as usize;
    }
    if let [file, phi] = &args[..] {
        let phi: f64 = phi.parse().expect("PHI");
        let mut foam = mwfoam::io::read_input(std::path::Path::new(file), None)
            .expect("readable foam")
            .foam;
        foam.set_liquid_fraction(phi).expect("valid φ");
        let t = std::time::Instant::now();
        let r = solver::relax(&mut foam, &params);
        println!(
            "{file} at φ = {phi}: {} after {} steps, {:.3} s",
            r.stop,
            r.iterations,
            t.elapsed().as_secs_f64()
        );
        return;
    }
    let n: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(100);
    let mut foam = generate::random_unjammed(n, 0.2, 0.25, 1).expect("unjammed start");
    let (mut steps, mut wall) = (0, 0.0);
    for phi in [0.2, 0.17, 0.155, 0.145, 0.14] {
        foam.set_liquid_fraction(phi).expect("valid φ");
        let t = std::time::Instant::now();
        let r = solver::relax(&mut foam, &params);
        let s = t.elapsed().as_secs_f64();
        println!(
            "φ = {phi}: {} after {} steps, {s:.3} s, {:.2} µs per bubble per step",
            r.stop,
            r.iterations,
            s * 1e6 / (n as f64 * r.iterations.max(1) as f64)
        );
        steps += r.iterations;
        wall += s;
    }
    println!("total: {steps} steps, {wall:.2} s");
}
