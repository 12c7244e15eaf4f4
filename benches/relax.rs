//! Whole relaxations: time to equilibrium vs N and φ for each scheme, a 100-bubble sweep, and
//! run time against error for a tolerance ladder.
//!
//! - `relax/<scheme>-phi<φ>/N`, N = 100, 1000, 10^4, φ = 0.14 and 0.13 (quick mode: N = 100,
//!   φ = 0.14): the jammed state
//!   `common::jammed(N, φ + 0.01)` compressed affinely to φ (contacts and forces kept, as a
//!   sweep step does), relaxed with default parameters (1e-4 γ). The paper's scheme runs with
//!   an iteration cap of [`PAPER_CAP`]; whether it converged, its stop reason and iteration
//!   count are printed (a jammed foam never meets its criterion: contact flicker).
//!   A workload whose first run takes more than [`single_run_above`] is timed by that one
//!   run only (`[relax] … single run`), not by criterion, which would need ten more.
//! - `sweep/fire/100` (the default scheme): a 100-bubble foam from its equilibrium at φ = 0.19 stepped through
//!   φ = 0.180, 0.179, …, 0.120 (61 steps, affine compression + default relaxation each).
//! - `tolerance/<scheme>-N<N>/<tol>`: N = 100 and 1000, φ = 0.14 (start as above), net-force
//!   tolerance 1e-2 … 1e-8 γ: the time to reach it (quick mode: N = 100, the default scheme,
//!   1e-2, 1e-4, 1e-6). The errors of each
//!   result against a reference relaxed to 1e-10 γ are computed once, outside the timing, and
//!   printed (`[tolerance] …`): ε (eq. 18), centre positions (largest displacement of a
//!   non-rattler after removing the mean), contact forces (largest difference over the union
//!   of both networks).
//!
//! - `skip/g-blocks-<kept|rebuilt>/N`, N = 100 and 1000 (quick mode: 100), φ = 0.14 (start
//!   as above): the default relaxation with `fire.reuse_blocks` on and off — the saving of
//!   keeping a bubble's g-matrix block while its contact directions barely turn. The two
//!   runs follow slightly different trajectories, so iterations are printed too.
//!
//! Everything runs on one rayon thread unless `MWFOAM_BENCH_THREADS` says otherwise.
//! `MWFOAM_BENCH_SINGLE_RUN_S=<s>` lowers the single-run thresholds (to fit the whole
//! ladder into minutes on a 2-core machine: every workload above it is timed by one run).

mod common;

use common::Clock;
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use mwfoam::analysis;
use mwfoam::foam::Foam;
use mwfoam::math::{Real, Vec2};
use mwfoam::solver::{relax, Scheme, SolveReport, SolverParams};
use std::collections::HashMap;
use std::hint::black_box;
use std::time::Duration;

/// Iteration cap of the paper's scheme in these benchmarks.
const PAPER_CAP: usize = 20_000;
/// Workloads whose first run takes longer are reported from that single run (60 s, or
/// `MWFOAM_BENCH_SINGLE_RUN_S` seconds).
fn single_run_above() -> Duration {
    single_run_env().unwrap_or(Duration::from_secs(60))
}
/// The same for the tolerance ladder (the paper's scheme runs to its cap at every rung): 20 s,
/// or `MWFOAM_BENCH_SINGLE_RUN_S`.
fn ladder_single_run_above() -> Duration {
    single_run_env().unwrap_or(Duration::from_secs(20))
}
fn single_run_env() -> Option<Duration> {
    std::env::var("MWFOAM_BENCH_SINGLE_RUN_S")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .map(Duration::from_secs_f64)
}
const SIZES: [usize; 3] = [100, 1_000, 10_000];
const PHIS: [Real; 2] = [0.14, 0.13];
/// The net-force tolerances of the ladder (γ).
const LADDER: [Real; 7] = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8];
const LADDER_QUICK: [Real; 3] = [1e-2, 1e-4, 1e-6];
/// The tolerance of the reference of the ladder (γ).
const REFERENCE_TOLERANCE: Real = 1e-10;

fn params(scheme: Scheme, tolerance: Real) -> SolverParams {
    let mut p = SolverParams {
        scheme,
        ..SolverParams::default()
    };
    p.tolerances.net_force = tolerance;
    if scheme == Scheme::Paper {
        p.max_iterations = PAPER_CAP;
    }
    p
}

/// The start of a relaxation at `phi`: the equilibrium at φ + 0.01, compressed affinely.
fn start(n: usize, phi: Real) -> Foam {
    let mut foam = common::jammed(n, phi + common::COMPRESSION_STEP)
        .foam
        .clone();
    foam.set_liquid_fraction(phi).expect("liquid fraction");
    foam
}

fn scheme_label(report: &SolveReport) -> String {
    if report.converged {
        format!("converged in {} iterations", report.iterations)
    } else {
        format!(
            "NOT converged ({}) after {} iterations, max net force {:.2e}",
            report.stop, report.iterations, report.max_net_force
        )
    }
}

/// Where a benchmark sits: its group and function names, and its parameter.
struct Id<'a> {
    group: &'a str,
    function: &'a str,
    parameter: String,
}

impl Id<'_> {
    /// Whether criterion's filter selects it (`common::selected`).
    fn selected(&self) -> bool {
        common::selected_at(self.group, self.function, &self.parameter)
    }
}

/// Time relaxing `foam` with `p` under criterion, or by one run if that is long; `None`
/// (nothing run) when the filter does not select `id`.
#[allow(clippy::too_many_arguments)]
fn bench_relax(
    group: &mut criterion::BenchmarkGroup<'_, Clock>,
    clock: &Clock,
    id: Id,
    label: &str,
    foam: &Foam,
    p: &SolverParams,
    single_run_above: Duration,
) -> Option<(SolveReport, Foam, Duration)> {
    if !id.selected() {
        return None;
    }
    let id = BenchmarkId::new(id.function, id.parameter);
    let mut probe = foam.clone();
    let (report, t) = clock.time(|| relax(&mut probe, p));
    let n = foam.len();
    if t > single_run_above && !common::quick() {
        eprintln!(
            "[relax] {label} N = {n}: single run, {:.1} s ({}): {:.0} ns/bubble, {:.0} \
             ns/bubble/iteration; {}",
            t.as_secs_f64(),
            clock.name(),
            t.as_nanos() as f64 / n as f64,
            t.as_nanos() as f64 / n as f64 / report.iterations.max(1) as f64,
            scheme_label(&report)
        );
        return Some((report, probe, t));
    }
    eprintln!(
        "[relax] {label} N = {n}: {}; one run {:.3} s",
        scheme_label(&report),
        t.as_secs_f64()
    );
    common::tune(group, t);
    group.throughput(common::bubbles(n));
    group.bench_function(id, |b| {
        b.iter_batched_ref(
            || foam.clone(),
            |f| black_box(relax(f, p).converged),
            BatchSize::LargeInput,
        )
    });
    Some((report, probe, t))
}

/// [`bench_relax`] with the id `group/label/N` and the default single-run threshold.
fn bench_relax_at_n(
    group: &mut criterion::BenchmarkGroup<'_, Clock>,
    clock: &Clock,
    group_name: &str,
    label: &str,
    foam: &Foam,
    p: &SolverParams,
) -> Option<(SolveReport, Foam, Duration)> {
    let id = Id {
        group: group_name,
        function: label,
        parameter: foam.len().to_string(),
    };
    bench_relax(group, clock, id, label, foam, p, single_run_above())
}

/// The sizes of `sizes` that the disordered workloads are built for (N ≤ 100 in quick mode).
fn disordered_sizes(sizes: &[usize]) -> Vec<usize> {
    common::sizes(sizes)
        .into_iter()
        .filter(|&n| n <= common::disordered_max_n())
        .filter(|&n| !common::quick() || n <= 100)
        .collect()
}

fn relax_vs_n(c: &mut Criterion<Clock>) {
    let mut group = c.benchmark_group("relax");
    let clock = Clock::from_env();
    let sizes = disordered_sizes(&SIZES);
    // Quick mode: φ = 0.14 only.
    let phis: &[Real] = if common::quick() { &PHIS[..1] } else { &PHIS };
    const SCHEMES: [Scheme; 3] = [Scheme::Newton, Scheme::Fire, Scheme::Paper];
    for &phi in phis {
        for &n in &sizes {
            let label = |scheme: Scheme| format!("{scheme}-phi{phi}");
            if !SCHEMES
                .iter()
                .any(|&s| common::selected_at("relax", &label(s), n))
            {
                continue;
            }
            let foam = start(n, phi);
            let mut iterations = Vec::new();
            for scheme in SCHEMES {
                let p = params(scheme, SolverParams::default().tolerances.net_force);
                let label = label(scheme);
                if let Some((r, _, _)) =
                    bench_relax_at_n(&mut group, &clock, "relax", &label, &foam, &p)
                {
                    iterations.push((scheme, r.iterations, r.converged));
                }
            }
            // The ratio line needs all three schemes.
            if iterations.len() < SCHEMES.len() {
                continue;
            }
            let paper = iterations[2].1;
            let line: Vec<String> = iterations
                .iter()
                .map(|(scheme, k, converged)| {
                    let note = match (converged, scheme) {
                        (true, _) => String::new(),
                        (false, Scheme::Paper) => format!(" (not converged, cap {PAPER_CAP})"),
                        (false, _) => " (not converged)".to_string(),
                    };
                    format!(
                        "{scheme} {k}{note} (paper/{scheme} {:.1})",
                        paper as Real / (*k).max(1) as Real
                    )
                })
                .collect();
            eprintln!(
                "[relax] iterations at φ = {phi}, N = {n}: {}",
                line.join(", ")
            );
        }
    }
    group.finish();
}

fn sweep(c: &mut Criterion<Clock>) {
    let n = 100;
    let scheme = SolverParams::default().scheme;
    if !common::selected_at("sweep", scheme.name(), n) {
        return;
    }
    let mut group = c.benchmark_group("sweep");
    let first = common::jammed(n, 0.19).foam.clone();
    let phis: Vec<Real> = (0..=60).map(|k| (180 - k) as Real / 1000.0).collect();
    let p = SolverParams::default();
    let run = |foam: &mut Foam| {
        let (mut iterations, mut converged) = (0, 0);
        for &phi in &phis {
            foam.set_liquid_fraction(phi).expect("liquid fraction");
            let r = relax(foam, &p);
            iterations += r.iterations;
            converged += r.converged as usize;
        }
        (iterations, converged)
    };
    let mut probe = first.clone();
    let ((iterations, converged), t) = common::time_once(|| run(&mut probe));
    eprintln!(
        "[sweep] N = {n}, φ = 0.180 … 0.120 by 0.001 ({} steps): {converged} converged, \
         {iterations} iterations in all ({scheme}); one run {:.3} s wall",
        phis.len(),
        t.as_secs_f64()
    );
    common::tune(&mut group, t);
    group.throughput(common::bubbles(n));
    group.bench_function(BenchmarkId::new(scheme.name(), n), |b| {
        b.iter_batched_ref(
            || first.clone(),
            |f| black_box(run(f)),
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

/// Errors of `foam` against `reference`: (|Δε| / ε_ref, largest displacement of a
/// non-rattler centre of the reference after removing the mean displacement of those centres,
/// largest contact-force difference over both networks, mean reference force). Rattlers
/// (fewer than 3 contacts, recursively) are free to sit anywhere in their cage, so their
/// positions are not compared.
fn errors(foam: &Foam, reference: &Foam) -> (Real, Real, Real, Real) {
    let (e, e_ref) = (
        analysis::energy_per_bubble(foam),
        analysis::energy_per_bubble(reference),
    );
    let bx = reference.periodic_box();
    let rattler = analysis::rattlers(reference);
    let d: Vec<Vec2> = reference
        .positions()
        .iter()
        .zip(foam.positions())
        .zip(&rattler)
        .filter(|(_, r)| !**r)
        .map(|((r, p), _)| bx.min_image(*r, *p))
        .collect();
    let mean = d.iter().copied().sum::<Vec2>() / d.len().max(1) as Real;
    let dx = d.iter().map(|v| (*v - mean).length()).fold(0.0, Real::max);
    let forces = |f: &Foam| -> HashMap<(u32, u32, i32, i32), Real> {
        let cs = f.contacts();
        (0..cs.len()).map(|c| (cs.key(c), cs.force[c])).collect()
    };
    let (a, b) = (forces(foam), forces(reference));
    let mut df: Real = 0.0;
    for (k, fa) in &a {
        df = df.max((fa - b.get(k).copied().unwrap_or(0.0)).abs());
    }
    for (k, fb) in &b {
        if !a.contains_key(k) {
            df = df.max(fb.abs());
        }
    }
    let mean_force = b.values().sum::<Real>() / b.len().max(1) as Real;
    ((e - e_ref).abs() / e_ref.abs(), dx, df, mean_force)
}

fn tolerance_ladder(c: &mut Criterion<Clock>) {
    let mut group = c.benchmark_group("tolerance");
    let clock = Clock::from_env();
    let phi = 0.14;
    let sizes: Vec<usize> = if common::quick() {
        vec![100]
    } else {
        common::sizes(&[100, 1_000])
            .into_iter()
            .filter(|&n| n <= common::disordered_max_n())
            .collect()
    };
    let schemes: &[Scheme] = if common::quick() {
        &[Scheme::Newton]
    } else {
        &[Scheme::Newton, Scheme::Fire, Scheme::Paper]
    };
    let ladder: &[Real] = if common::quick() {
        &LADDER_QUICK
    } else {
        &LADDER
    };
    for n in sizes {
        let function = |scheme: Scheme| format!("{scheme}-N{n}");
        let wanted = |scheme: Scheme, tol: Real| {
            Id {
                group: "tolerance",
                function: &function(scheme),
                parameter: format!("{tol:.0e}"),
            }
            .selected()
        };
        if !schemes
            .iter()
            .any(|&s| ladder.iter().any(|&tol| wanted(s, tol)))
        {
            continue;
        }
        let foam = start(n, phi);
        let mut reference = foam.clone();
        let r = relax(&mut reference, &params(Scheme::Fire, REFERENCE_TOLERANCE));
        eprintln!(
            "[tolerance] N = {n}, φ = {phi}: reference (fire, {REFERENCE_TOLERANCE:.0e} γ): {}; \
             ε = {:.9e}",
            scheme_label(&r),
            analysis::energy_per_bubble(&reference)
        );
        for &scheme in schemes {
            for &tol in ladder {
                let p = params(scheme, tol);
                let name = function(scheme);
                let id = Id {
                    group: "tolerance",
                    function: &name,
                    parameter: format!("{tol:.0e}"),
                };
                let label = format!("tolerance {name} {tol:.0e}");
                let Some((r, out, t)) = bench_relax(
                    &mut group,
                    &clock,
                    id,
                    &label,
                    &foam,
                    &p,
                    ladder_single_run_above(),
                ) else {
                    continue;
                };
                let (de, dx, df, mean_f) = errors(&out, &reference);
                eprintln!(
                    "[tolerance] {scheme} N = {n} tol {tol:.0e}: {}; one run {:.4} s ({}); \
                     rel. error ε {de:.2e}, positions {dx:.2e} R0, forces {df:.2e} γ \
                     ({:.2e} of the mean force {mean_f:.3e})",
                    scheme_label(&r),
                    t.as_secs_f64(),
                    clock.name(),
                    df / mean_f
                );
            }
        }
    }
    group.finish();
}

fn block_reuse(c: &mut Criterion<Clock>) {
    let mut group = c.benchmark_group("skip");
    let clock = Clock::from_env();
    let label = |reuse: bool| format!("g-blocks-{}", if reuse { "kept" } else { "rebuilt" });
    for n in disordered_sizes(&[100, 1000]) {
        if ![true, false]
            .iter()
            .any(|&reuse| common::selected_at("skip", &label(reuse), n))
        {
            continue;
        }
        let foam = start(n, 0.14);
        for reuse in [true, false] {
            let mut p = SolverParams::default();
            p.fire.reuse_blocks = reuse;
            bench_relax_at_n(&mut group, &clock, "skip", &label(reuse), &foam, &p);
        }
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = sweep, block_reuse, tolerance_ladder, relax_vs_n
}
criterion_main!(benches);
