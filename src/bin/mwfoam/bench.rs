//! `mwfoam bench`: a fixed, seeded suite of run time against error, written for dashboards.
//!
//! Every case is a whole relaxation (or sweep) made by the same library calls as `relax` and
//! `sweep`, from a start made by the same generators: nothing is perturbed near an
//! equilibrium. Each records wall time, process CPU time (`CLOCK_PROCESS_CPUTIME_ID`),
//! iterations, the final residuals of the equilibrium conditions (eq. 13 net force, eq. 10
//! and eq. 11 residuals) and, where an exact answer exists, the error against it:
//! - `hexagonal`: the hexagonal foam at Δφ = 0.01, every centre perturbed by up to 1e-3 R0
//!   (seeded), relaxed back; error = the largest relative deviation of a contact force from
//!   the analytic Morse–Witten force (docs/physics.md, Reference 2), at tolerances 1e-2 to
//!   1e-8 γ, for each scheme.
//! - `packed`: disordered foams (CV 0.2, seed 1) packed at φ = 0.14 by `generate --packed`
//!   and relaxed there (N = 100, 1000; 10⁴ in the full suite; 10⁵, fire at 1e-4 γ only,
//!   with `--large`); the fire scheme at every tolerance for N = 1000, each scheme at 1e-4 γ.
//! - `sweep`: a 100-bubble foam from 0.18 to 0.12 by 0.001 (61 relaxations), the paper's
//!   protocol.
//!
//! Output: `DIR/benchmark.json`, a list of `{name, unit, value}` records, all smaller-is-
//! better (the "customSmallerIsBetter" input of github-action-benchmark; bencher reads the
//! same), and `DIR/records.json`, one rich record per case (see docs/benchmarks.md).

use crate::cli::BenchArgs;
use crate::util::{ensure_dir, thread_pool, CliError};
use mwfoam::analysis::energy_per_bubble;
use mwfoam::foam::Foam;
use mwfoam::generate::{hexagonal, random_unjammed, soft_disk_packing_in};
use mwfoam::io;
use mwfoam::math::Vec2;
use mwfoam::reference::{hexagonal_force, hexagonal_wet_limit};
use mwfoam::solver::{relax, Scheme, SolveReport, SolverParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::time::Instant;

/// One case of the suite: what ran and what it gave.
#[derive(Debug, Serialize)]
struct Record {
    name: String,
    family: &'static str,
    n: usize,
    scheme: &'static str,
    /// Net-force tolerance of the relaxation (γ).
    tolerance: f64,
    wall_s: f64,
    cpu_s: f64,
    iterations: usize,
    /// Relaxations in the case (61 for the sweep, else 1) and how many converged.
    relaxations: usize,
    converged: usize,
    /// The stop reason of the last relaxation.
    stop: String,
    /// Largest eq. (13) net force at the end (γ; the largest over a sweep's steps).
    max_net_force: f64,
    /// Largest eq. (10) / eq. (11) residual at the end (R0).
    deformation_residual: f64,
    /// Error against the exact answer (relative), where there is one.
    error: Option<f64>,
    error_against: Option<&'static str>,
    energy_per_bubble: f64,
}

/// The cases to run: those whose name contains the `--only` text (all without it).
struct Only(Option<String>);

impl Only {
    fn runs(&self, name: &str) -> bool {
        self.0.as_ref().is_none_or(|o| name.contains(o.as_str()))
    }
}

/// Process CPU time (s): every thread of the process.
fn cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    if rc != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

fn params(scheme: Scheme, tolerance: f64) -> SolverParams {
    let mut p = SolverParams {
        scheme,
        ..SolverParams::default()
    };
    p.tolerances.net_force = tolerance;
    if scheme == Scheme::Paper {
        // The paper's scheme does not settle jammed foams (docs/physics.md, Reference 4):
        // its cap is part of the case.
        p.max_iterations = 20_000;
    }
    p
}

/// Time one relaxation of `start` (already at its φ).
fn timed_relax(start: &Foam, p: &SolverParams) -> (Foam, SolveReport, f64, f64) {
    let mut foam = start.clone();
    let (w0, c0) = (Instant::now(), cpu_seconds());
    let report = relax(&mut foam, p);
    let (wall, cpu) = (w0.elapsed().as_secs_f64(), cpu_seconds() - c0);
    (foam, report, wall, cpu)
}

fn record(
    name: String,
    family: &'static str,
    p: &SolverParams,
    foam: &Foam,
    r: &SolveReport,
    wall_s: f64,
    cpu_s: f64,
) -> Record {
    Record {
        name,
        family,
        n: foam.len(),
        scheme: p.scheme.name(),
        tolerance: p.tolerances.net_force,
        wall_s,
        cpu_s,
        iterations: r.iterations,
        relaxations: 1,
        converged: r.converged as usize,
        stop: r.stop.code().to_string(),
        max_net_force: r.conditions.net_force.value,
        deformation_residual: r.conditions.eq10.value.max(r.conditions.eq11.value),
        error: None,
        error_against: None,
        energy_per_bubble: energy_per_bubble(foam),
    }
}

fn hexagonal_cases(only: &Only, out: &mut Vec<Record>) -> Result<(), CliError> {
    let dphi = 0.01;
    let mut start = hexagonal(12, 12, hexagonal_wet_limit() - dphi)
        .map_err(|e| CliError::Input(format!("hexagonal start: {e}")))?;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let moved: Vec<Vec2> = start
        .positions()
        .iter()
        .map(|p| *p + 1e-3 * Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5))
        .collect();
    start.set_positions(&moved);
    let exact = hexagonal_force(dphi);
    for scheme in Scheme::ALL {
        for tolerance in [1e-2, 1e-4, 1e-6, 1e-8] {
            let name = format!("hexagonal/{scheme}/{tolerance:e}");
            if !only.runs(&name) {
                continue;
            }
            let p = params(scheme, tolerance);
            let (foam, r, wall, cpu) = timed_relax(&start, &p);
            let mut rec = record(name, "hexagonal", &p, &foam, &r, wall, cpu);
            let forces = &foam.contacts().force;
            // Six contacts per bubble, each at the analytic force; a missing one counts fully.
            let error = if forces.len() == 3 * foam.len() {
                forces
                    .iter()
                    .map(|f| ((f - exact) / exact).abs())
                    .fold(0.0, f64::max)
            } else {
                1.0
            };
            rec.error = Some(error);
            rec.error_against = Some("analytic hexagonal force (docs/physics.md, Reference 2)");
            out.push(rec);
        }
    }
    Ok(())
}

fn packed_cases(a: &BenchArgs, only: &Only, out: &mut Vec<Record>) -> Result<(), CliError> {
    let full = a.full;
    let mut sizes = vec![100, 1000];
    if full {
        sizes.push(10_000);
    }
    if a.large {
        sizes.push(100_000);
    }
    for n in sizes {
        let mut cases: Vec<(Scheme, f64)> = vec![(Scheme::Fire, 1e-4)];
        if n < 100_000 {
            // Newton's sparse LU at 10⁵ bubbles needs gigabytes: fire only there.
            cases.push((Scheme::Newton, 1e-4));
        }
        if n == 1000 {
            cases.extend([1e-2, 1e-6, 1e-8].map(|t| (Scheme::Fire, t)));
        }
        if n == 100 || full && n == 1000 {
            cases.push((Scheme::Paper, 1e-4));
        }
        let name =
            |(scheme, tolerance): &(Scheme, f64)| format!("packed/{n}/{scheme}/{tolerance:e}");
        cases.retain(|c| only.runs(&name(c)));
        if cases.is_empty() {
            continue;
        }
        let start = soft_disk_packing_in(n, 0.2, 0.14, 1.0, 1)
            .map_err(|e| CliError::Input(format!("packed start of {n}: {e}")))?
            .foam;
        for case in cases {
            let (scheme, tolerance) = case;
            let p = params(scheme, tolerance);
            let (foam, r, wall, cpu) = timed_relax(&start, &p);
            out.push(record(name(&case), "packed", &p, &foam, &r, wall, cpu));
        }
    }
    Ok(())
}

fn sweep_case(only: &Only, out: &mut Vec<Record>) -> Result<(), CliError> {
    let name = "sweep/100/fire/1e-4";
    if !only.runs(name) {
        return Ok(());
    }
    let p = params(Scheme::Fire, 1e-4);
    let mut foam = random_unjammed(100, 0.2, 0.18, 1)
        .map_err(|e| CliError::Input(format!("sweep start: {e}")))?;
    let (w0, c0) = (Instant::now(), cpu_seconds());
    let (mut iterations, mut converged, mut worst, mut residual) = (0, 0, 0.0_f64, 0.0_f64);
    let mut last = None;
    for k in 0..=60 {
        let phi = 0.18 - 0.001 * k as f64;
        foam.set_liquid_fraction(phi)
            .map_err(|e| CliError::Input(format!("sweep at φ = {phi}: {e}")))?;
        let r = relax(&mut foam, &p);
        iterations += r.iterations;
        converged += r.converged as usize;
        worst = worst.max(r.conditions.net_force.value);
        residual = residual.max(r.conditions.eq10.value.max(r.conditions.eq11.value));
        last = Some(r);
    }
    let (wall, cpu) = (w0.elapsed().as_secs_f64(), cpu_seconds() - c0);
    let r = last.expect("61 steps");
    let mut rec = record(name.into(), "sweep", &p, &foam, &r, wall, cpu);
    rec.iterations = iterations;
    rec.relaxations = 61;
    rec.converged = converged;
    rec.max_net_force = worst;
    rec.deformation_residual = residual;
    out.push(rec);
    Ok(())
}

/// The dashboard records of one case: smaller is better for every one.
fn dashboard(r: &Record) -> Vec<serde_json::Value> {
    let mut v = vec![
        serde_json::json!({"name": format!("{} wall", r.name), "unit": "s", "value": r.wall_s}),
        serde_json::json!({"name": format!("{} cpu", r.name), "unit": "s", "value": r.cpu_s}),
        serde_json::json!({"name": format!("{} iterations", r.name), "unit": "iterations",
                           "value": r.iterations}),
        serde_json::json!({"name": format!("{} max net force", r.name), "unit": "γ",
                           "value": r.max_net_force}),
    ];
    if let Some(e) = r.error {
        v.push(
            serde_json::json!({"name": format!("{} error", r.name), "unit": "relative",
                                  "value": e}),
        );
    }
    v
}

/// What the records were measured on.
fn machine() -> serde_json::Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    serde_json::json!({"cpu": cpu, "cores": cores, "os": std::env::consts::OS})
}

/// The commit of the source tree this binary was built from, if that tree is still a git
/// checkout here ("+dirty" with uncommitted changes).
fn commit() -> String {
    let dir = env!("CARGO_MANIFEST_DIR");
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(dir)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "HEAD"]) {
        Some(hash) => match git(&["status", "--porcelain", "--untracked-files=no"]) {
            Some(s) if !s.is_empty() => format!("{hash}+dirty"),
            _ => hash,
        },
        None => "unknown".into(),
    }
}

pub fn run(a: &BenchArgs) -> Result<(), CliError> {
    ensure_dir(&a.output)?;
    let pool = thread_pool(a.threads)?;
    let suite = match (a.full, a.large) {
        (true, true) => "full and large",
        (true, false) => "full",
        (false, true) => "quick and large",
        (false, false) => "quick",
    };
    let only = Only(a.only.clone());
    let t = Instant::now();
    let mut records = Vec::new();
    pool.install(|| -> Result<(), CliError> {
        hexagonal_cases(&only, &mut records)?;
        packed_cases(a, &only, &mut records)?;
        sweep_case(&only, &mut records)
    })?;
    if records.is_empty() {
        return Err(CliError::Input(format!(
            "--only {:?}: no case of the {suite} suite has that in its name (`mwfoam bench \
             --help` lists them)",
            a.only.as_deref().unwrap_or("")
        )));
    }
    for r in &records {
        log!(
            "  {:<28} {:>9.3} s wall {:>9.3} s cpu {:>7} iterations, max net force {:.2e} γ{}",
            r.name,
            r.wall_s,
            r.cpu_s,
            r.iterations,
            r.max_net_force,
            r.error
                .map_or(String::new(), |e| format!(", error {e:.2e}"))
        );
    }
    let board: Vec<serde_json::Value> = records.iter().flat_map(dashboard).collect();
    let rich = serde_json::json!({
        "schema": "mwfoam-bench/1",
        "suite": suite,
        "only": a.only,
        "commit": commit(),
        "machine": machine(),
        "threads": pool.current_num_threads(),
        "version": env!("CARGO_PKG_VERSION"),
        "records": records,
    });
    let text = |v: &serde_json::Value| serde_json::to_string_pretty(v).expect("JSON of numbers");
    io::write_atomic(
        &a.output.join("benchmark.json"),
        text(&board.into()).as_bytes(),
    )?;
    io::write_atomic(&a.output.join("records.json"), text(&rich).as_bytes())?;
    log!(
        "bench: {} cases of the {suite} suite on {} threads in {:.1} s → {}/benchmark.json, \
         {}/records.json",
        records.len(),
        pool.current_num_threads(),
        t.elapsed().as_secs_f64(),
        a.output.display(),
        a.output.display()
    );
    Ok(())
}
