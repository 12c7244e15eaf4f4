//! The benchmark suite of `mwfoam bench`: a fixed, seeded set of run time against error.
//!
//! Every case is a whole relaxation (or sweep) made by the same library calls as `relax` and
//! `sweep`, from a start made by the same generators: nothing is perturbed near an
//! equilibrium. Each records wall time, CPU time (read by the caller's clock: see
//! [`run_bench`]), iterations, the final residuals of the equilibrium conditions (eq. 13 net
//! force, eq. 10 and eq. 11 residuals) and, where an exact answer exists, the error against it:
//! - `hexagonal`: the hexagonal foam at Δφ = 0.01, every centre perturbed by up to 1e-3 R0
//!   (seeded), relaxed back; error = the largest relative deviation of a contact force from
//!   the analytic Morse–Witten force (docs/physics.md, Reference 2), at tolerances 1e-2 to
//!   1e-8 γ, for each scheme.
//! - `packed`: disordered foams (CV 0.2, seed 1) packed at φ = 0.14 by `generate --packed`
//!   and relaxed there (N = 100, 1000; 10⁴ in the full suite; 10⁵, fire and lbfgs at
//!   1e-4 γ only, with `large`); the fire scheme at every tolerance for N = 1000, each
//!   scheme at 1e-4 γ.
//! - `sweep`: a 100-bubble foam from 0.18 to 0.12 by 0.001 (61 relaxations), the paper's
//!   protocol.
//!
//! [`dashboard_json`] makes the list of `{name, unit, value}` records, all smaller-is-better
//! (the "customSmallerIsBetter" input of github-action-benchmark; bencher reads the same),
//! and [`records_json`] the rich document, one record per case (docs/benchmarks.md).

use super::StudyError;
use crate::analysis::energy_per_bubble;
use crate::foam::Foam;
use crate::generate::{hexagonal, random_unjammed, soft_disk_packing_in};
use crate::math::Vec2;
use crate::reference::{hexagonal_force, hexagonal_wet_limit};
use crate::solver::{relax, Scheme, SolveReport, SolverParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::time::Instant;

/// Which cases to run.
#[derive(Debug, Clone, Default)]
pub struct BenchSpec {
    /// The full suite: adds the 10⁴-bubble packed cases and the paper's scheme at N = 1000.
    pub full: bool,
    /// Adds the 10⁵-bubble packed cases (fire and lbfgs at 1e-4 γ).
    pub large: bool,
    /// Only the cases whose name contains this text (all without it).
    pub only: Option<String>,
}

impl BenchSpec {
    /// The suite's name as the records state it: "quick", "full", "quick and large" or
    /// "full and large".
    pub fn suite(&self) -> &'static str {
        match (self.full, self.large) {
            (true, true) => "full and large",
            (true, false) => "full",
            (false, true) => "quick and large",
            (false, false) => "quick",
        }
    }

    fn runs(&self, name: &str) -> bool {
        self.only.as_ref().is_none_or(|o| name.contains(o.as_str()))
    }
}

/// One case of the suite: what ran and what it gave.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRecord {
    /// The case, e.g. `hexagonal/fire/1e-2` (family/[N/]scheme/tolerance).
    pub name: String,
    /// `hexagonal`, `packed` or `sweep`.
    pub family: &'static str,
    /// Bubbles.
    pub n: usize,
    /// The relaxation scheme's name.
    pub scheme: &'static str,
    /// Net-force tolerance of the relaxation (γ).
    pub tolerance: f64,
    /// Wall time of the case (s).
    pub wall_s: f64,
    /// CPU time of the case (s), by the clock given to [`run_bench`].
    pub cpu_s: f64,
    /// Iterations (summed over a sweep's steps).
    pub iterations: usize,
    /// Relaxations in the case (61 for the sweep, else 1).
    pub relaxations: usize,
    /// How many of them converged.
    pub converged: usize,
    /// The stop reason of the last relaxation.
    pub stop: String,
    /// Largest eq. (13) net force at the end (γ; the largest over a sweep's steps).
    pub max_net_force: f64,
    /// Largest eq. (10) / eq. (11) residual at the end (R0).
    pub deformation_residual: f64,
    /// Error against the exact answer (relative), where there is one.
    pub error: Option<f64>,
    /// What the error is measured against.
    pub error_against: Option<&'static str>,
    /// Energy per bubble of the final state (eq. 18).
    pub energy_per_bubble: f64,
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

/// Wall and CPU time of a piece of work.
struct Timer<'a> {
    cpu_seconds: &'a dyn Fn() -> f64,
    wall: Instant,
    cpu: f64,
}

impl<'a> Timer<'a> {
    fn start(cpu_seconds: &'a dyn Fn() -> f64) -> Self {
        let cpu = cpu_seconds();
        Timer {
            cpu_seconds,
            wall: Instant::now(),
            cpu,
        }
    }

    /// (wall, cpu) seconds since the start.
    fn stop(&self) -> (f64, f64) {
        (
            self.wall.elapsed().as_secs_f64(),
            (self.cpu_seconds)() - self.cpu,
        )
    }
}

/// Time one relaxation of `start` (already at its φ).
fn timed_relax(
    start: &Foam,
    p: &SolverParams,
    cpu_seconds: &dyn Fn() -> f64,
) -> (Foam, SolveReport, f64, f64) {
    let mut foam = start.clone();
    let timer = Timer::start(cpu_seconds);
    let report = relax(&mut foam, p);
    let (wall, cpu) = timer.stop();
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
) -> BenchRecord {
    BenchRecord {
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

fn hexagonal_cases(
    spec: &BenchSpec,
    cpu_seconds: &dyn Fn() -> f64,
    out: &mut Vec<BenchRecord>,
) -> Result<(), StudyError> {
    let dphi = 0.01;
    let mut start = hexagonal(12, 12, hexagonal_wet_limit() - dphi)
        .map_err(|e| StudyError::Invalid(format!("hexagonal start: {e}")))?;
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
            if !spec.runs(&name) {
                continue;
            }
            let p = params(scheme, tolerance);
            let (foam, r, wall, cpu) = timed_relax(&start, &p, cpu_seconds);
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

fn packed_cases(
    spec: &BenchSpec,
    cpu_seconds: &dyn Fn() -> f64,
    out: &mut Vec<BenchRecord>,
) -> Result<(), StudyError> {
    let full = spec.full;
    let mut sizes = vec![100, 1000];
    if full {
        sizes.push(10_000);
    }
    if spec.large {
        sizes.push(100_000);
    }
    for n in sizes {
        let mut cases: Vec<(Scheme, f64)> = vec![(Scheme::Fire, 1e-4), (Scheme::Lbfgs, 1e-4)];
        if n < 100_000 {
            // Newton's sparse LU takes the memory: the full suite, whose largest Newton case
            // is this one at 10⁴, peaks at 612 MB resident, the fire relaxation of 10⁴ alone
            // at 61 MB (BENCHMARKS.md, "Whole relaxations"). It grows with N: fire only at 10⁵.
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
        cases.retain(|c| spec.runs(&name(c)));
        if cases.is_empty() {
            continue;
        }
        let start = soft_disk_packing_in(n, 0.2, 0.14, 1.0, 1)
            .map_err(|e| StudyError::Invalid(format!("packed start of {n}: {e}")))?
            .foam;
        for case in cases {
            let (scheme, tolerance) = case;
            let p = params(scheme, tolerance);
            let (foam, r, wall, cpu) = timed_relax(&start, &p, cpu_seconds);
            out.push(record(name(&case), "packed", &p, &foam, &r, wall, cpu));
        }
    }
    Ok(())
}

fn sweep_case(
    spec: &BenchSpec,
    cpu_seconds: &dyn Fn() -> f64,
    out: &mut Vec<BenchRecord>,
) -> Result<(), StudyError> {
    let name = "sweep/100/fire/1e-4";
    if !spec.runs(name) {
        return Ok(());
    }
    let p = params(Scheme::Fire, 1e-4);
    let mut foam = random_unjammed(100, 0.2, 0.18, 1)
        .map_err(|e| StudyError::Invalid(format!("sweep start: {e}")))?;
    let timer = Timer::start(cpu_seconds);
    let (mut iterations, mut converged, mut worst, mut residual) = (0, 0, 0.0_f64, 0.0_f64);
    let mut last = None;
    for k in 0..=60 {
        let phi = 0.18 - 0.001 * k as f64;
        foam.set_liquid_fraction(phi)
            .map_err(|e| StudyError::Invalid(format!("sweep at φ = {phi}: {e}")))?;
        let r = relax(&mut foam, &p);
        iterations += r.iterations;
        converged += r.converged as usize;
        worst = worst.max(r.conditions.net_force.value);
        residual = residual.max(r.conditions.eq10.value.max(r.conditions.eq11.value));
        last = Some(r);
    }
    let (wall, cpu) = timer.stop();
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

/// Run the cases of `spec` on the current rayon pool, in suite order (hexagonal, packed,
/// sweep). `cpu_seconds` reads a CPU clock in seconds (the `mwfoam` binary passes the
/// process clock, `CLOCK_PROCESS_CPUTIME_ID`, every thread counted; the library has no
/// portable one, so a caller without one may pass `&|| f64::NAN`); wall time is measured
/// here. No case matching `spec.only` gives an empty list.
pub fn run_bench(
    spec: &BenchSpec,
    cpu_seconds: &dyn Fn() -> f64,
) -> Result<Vec<BenchRecord>, StudyError> {
    let mut records = Vec::new();
    hexagonal_cases(spec, cpu_seconds, &mut records)?;
    packed_cases(spec, cpu_seconds, &mut records)?;
    sweep_case(spec, cpu_seconds, &mut records)?;
    Ok(records)
}

/// The dashboard records of one case: smaller is better for every one.
fn dashboard(r: &BenchRecord) -> Vec<serde_json::Value> {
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

/// The dashboard document (`benchmark.json`): a list of smaller-is-better
/// `{name, unit, value}` records, wall time, CPU time, iterations, the largest net force and
/// the error (where there is one) of each case.
pub fn dashboard_json(records: &[BenchRecord]) -> serde_json::Value {
    records
        .iter()
        .flat_map(dashboard)
        .collect::<Vec<_>>()
        .into()
}

/// The rich document (`records.json`, schema `mwfoam-bench/1`): the suite, `spec.only`, what
/// the caller says it ran on (`commit`, `machine`, `threads`), the crate version and every
/// record.
pub fn records_json(
    spec: &BenchSpec,
    records: &[BenchRecord],
    commit: &str,
    machine: serde_json::Value,
    threads: usize,
) -> serde_json::Value {
    serde_json::json!({
        "schema": "mwfoam-bench/1",
        "suite": spec.suite(),
        "only": spec.only,
        "commit": commit,
        "machine": machine,
        "threads": threads,
        "version": env!("CARGO_PKG_VERSION"),
        "records": records,
    })
}
