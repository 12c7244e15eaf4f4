//! The cost of one iteration of each scheme, N = 10^2 … 10^6.
//!
//! What is measured (throughput N bubbles, so criterion reports bubbles per second):
//!
//! - `force_solve/<workload>-<accuracy>/N`: one force evaluation of the default scheme at fixed centres,
//!   `ForceSolver::prepare` (per-bubble g-blocks) + `ForceSolver::solve` (projected Newton–CG)
//!   at two accuracies (`tight`: default `ForceSolveSettings`; `loose`: KKT tolerance
//!   1e-6 R0, as the default scheme solves far from equilibrium), warm-started from the forces of the relaxed state, on the
//!   candidate pairs of the perturbed centres (pairs within R_i + R_j + B_i + B_j + 0.02 with
//!   the bulge bound B of the relaxed forces, as the default scheme picks them). The
//!   candidate search itself is not included (see the grid benchmark).
//! - `fire_step/<workload>/N`: one FIRE step of the default scheme as `relax` runs it (FIRE
//!   update, neighbour-list check, candidate selection, force solve, net forces). The public
//!   API exposes no single step, so this is the *marginal* cost of a step:
//!   [t(relax, max_iterations = K) − t(relax, max_iterations = 1)] / (K − 1), both timed
//!   on fresh copies of the same perturbed state (custom timing, fixed K per N, below). The
//!   fixed costs of a call (first neighbour-list build, first force solve, the final
//!   equilibrium check) cancel.
//! - `paper_iteration/<workload>/N`: one iteration of the paper's scheme, the same marginal
//!   way with `Scheme::Paper` and default `PaperParams` (a = 0.9, b = 0.1).
//!
//! Workloads (fixed seeds, built once per process outside the timed loops):
//!
//! - `disordered`: the polydisperse jammed foam of `common::jammed(N, 0.14)` (log-normal
//!   radii CV 0.2, from `random_unjammed(N, 0.2, 0.25, 1)` compressed by 0.01 per step with
//!   a relaxation per step), every centre then moved by up to 1e-3 R0. N ≤ 10^4 (building
//!   larger jammed states takes too long on the benchmark machine; see BENCHMARKS.md).
//! - `hexagonal`: the monodisperse hexagonal foam at φ = 0.08 (Δφ = 0.013 below the wet
//!   limit 0.0931; at 0.14 a lattice has no contacts) with its equilibrium forces (one force
//!   solve: the perfect lattice balances by symmetry), then every centre moved by up to
//!   1e-3 R0: the large-N workload, N = 10^2 … 10^6 exactly (`common::hexagonal`).
//!
//! At N = 10^6 the tight force solve and the default scheme are skipped (see
//! `tight_max_n`); the loose force solve and the paper's scheme are measured.
//!
//! Every run is on one rayon thread unless `MWFOAM_BENCH_THREADS` says otherwise.

mod common;

use common::Clock;
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use mwfoam::contacts::ContactStore;
use mwfoam::foam::Foam;
use mwfoam::grid::CellGrid;
use mwfoam::math::Real;
use mwfoam::morse_witten::G_MAX;
use mwfoam::solver::forces::{ForceSolveSettings, ForceSolver};
use mwfoam::solver::{relax, Scheme, SolverParams};
use std::collections::HashMap;
use std::f64::consts::PI;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

const DISORDERED_SIZES: [usize; 3] = [100, 1_000, 10_000];
const HEXAGONAL_SIZES: [usize; 5] = [100, 1_000, 10_000, 100_000, 1_000_000];
/// Liquid fraction of the hexagonal workload.
const PHI_HEX: Real = 0.08;
/// Candidate skin of the default scheme beyond the bulge bound (R0), as in `solver::fire`.
const CANDIDATE_SKIN: Real = 0.02;

/// Above this N the tight force solve, and so the default scheme's `relax`, are not
/// benchmarked (override: `MWFOAM_BENCH_TIGHT_MAX_N`): at this commit the tight solve does
/// not converge for the 10^6-bubble lattice (NotConverged at a KKT residual of 1.6e-8 after
/// 60 Newton iterations and 857 s; see BENCHMARKS.md).
fn tight_max_n() -> usize {
    std::env::var("MWFOAM_BENCH_TIGHT_MAX_N")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .map_or(100_000, |v| v as usize)
}

/// Steps K of the long call in the marginal timing. From 10⁶ bubbles on the fixed cost of a
/// call (≈ 4 s of set-up at 10⁶) varies by more than 4 iterations cost, so with K = 5 some
/// samples came out ≤ 0 and criterion refused the run; K = 21 makes the marginal part
/// larger than that variation.
fn steps_for(n: usize) -> usize {
    if n <= 10_000 {
        11
    } else if n < 1_000_000 {
        5
    } else {
        21
    }
}

struct Workload {
    name: &'static str,
    /// The perturbed state every iteration starts from.
    foam: Foam,
}

/// The workloads of `kind` for the sizes `wanted` accepts (built only for those).
fn workloads(kind: &'static str, wanted: &dyn Fn(usize) -> bool) -> Vec<Workload> {
    let sizes: Vec<usize> = match kind {
        "disordered" => common::sizes(&DISORDERED_SIZES)
            .into_iter()
            .filter(|&n| n <= common::disordered_max_n())
            .collect(),
        _ => common::sizes(&HEXAGONAL_SIZES),
    };
    sizes
        .into_iter()
        .filter(|&n| wanted(n))
        .map(|n| {
            let relaxed: Arc<common::Prepared> = match kind {
                "disordered" => common::jammed(n, common::PHI_JAMMED),
                _ => common::hexagonal_equilibrium(n, PHI_HEX),
            };
            Workload {
                name: kind,
                foam: common::perturbed(&relaxed.foam, common::PERTURBATION, common::SEED + 1),
            }
        })
        .collect()
}

/// The candidate pairs of the default scheme at the foam's centres, warm-started with the
/// foam's contact forces; geometry refreshed and indexed, ready for `ForceSolver::prepare`.
fn candidates(foam: &Foam) -> ContactStore {
    let n = foam.len();
    let (bx, pos, radii) = (foam.periodic_box(), foam.positions(), foam.radii());
    let cs = foam.contacts();
    let mut warm = HashMap::new();
    let mut sum = vec![0.0; n];
    for c in 0..cs.len() {
        let (i, j) = (cs.i[c], cs.j[c]);
        let key = cs.key(c);
        let f = cs.force[c].max(0.0);
        warm.insert(key, f);
        sum[i as usize] += f;
        sum[j as usize] += f;
    }
    let bulge: Vec<Real> = sum
        .iter()
        .zip(radii)
        .map(|(s, r)| r * G_MAX * s / (2.0 * PI))
        .collect();
    let margin = 2.0 * bulge.iter().copied().fold(0.0, Real::max) + CANDIDATE_SKIN;
    let mut pairs = Vec::new();
    CellGrid::new().candidate_pairs(bx, pos, radii, margin, &mut pairs);
    let mut out = ContactStore::new();
    for p in &pairs {
        let (i, j) = (p.i as usize, p.j as usize);
        let reach = radii[i] + radii[j] + bulge[i] + bulge[j] + CANDIDATE_SKIN;
        if bx.displacement(pos[i], pos[j], p.shift).length_squared() < reach * reach {
            let f = warm
                .get(&(p.i, p.j, p.shift.x, p.shift.y))
                .copied()
                .unwrap_or(0.0);
            out.push(p.i, p.j, p.shift, f);
        }
    }
    out.refresh_geometry(bx, pos);
    out.index(n);
    out
}

/// The two accuracies of the force solve: `tight`, the library default (the accuracy at
/// which the default scheme judges a state), and `loose`, a KKT tolerance of 1e-6 R0 (the
/// loosest the default scheme uses while FIRE is far from equilibrium).
fn force_settings() -> [(&'static str, ForceSolveSettings); 2] {
    let tight = ForceSolveSettings::default();
    let loose = ForceSolveSettings {
        tolerance: 1e-6,
        ..tight
    };
    [("tight", tight), ("loose", loose)]
}

fn force_solve(c: &mut Criterion<Clock>) {
    let mut group = c.benchmark_group("force_solve");
    let wanted_at = |kind: &str, accuracy: &str, n: usize| {
        common::selected_at("force_solve", &format!("{kind}-{accuracy}"), n)
    };
    for kind in ["disordered", "hexagonal"] {
        let wanted = |n: usize| {
            force_settings()
                .iter()
                .any(|(accuracy, _)| wanted_at(kind, accuracy, n))
        };
        for w in workloads(kind, &wanted) {
            let n = w.foam.len();
            let cand = candidates(&w.foam);
            let radii = w.foam.radii().to_vec();
            let mut solver = ForceSolver::new();
            for (accuracy, settings) in force_settings() {
                let name = format!("{}-{accuracy}", w.name);
                if !wanted_at(kind, accuracy, n) {
                    continue;
                }
                if accuracy == "tight" && n > tight_max_n() {
                    eprintln!(
                        "[force_solve] {name} N = {n}: skipped (N above {}, see the docs of \
                         tight_max_n)",
                        tight_max_n()
                    );
                    continue;
                }
                let mut probe = cand.clone();
                let (stats, t) = common::time_once(|| {
                    solver.prepare(&probe, &radii);
                    solver.solve(&mut probe, &settings)
                });
                let active = probe.force.iter().filter(|f| **f > 0.0).count();
                let outcome = match stats {
                    Ok(s) => format!(
                        "{} Newton / {} CG iterations, residual {:.1e}",
                        s.newton_iterations, s.cg_iterations, s.residual
                    ),
                    Err(e) => format!("solve failed: {e:?}"),
                };
                eprintln!(
                    "[force_solve] {name} N = {n}: {} candidates, {active} contacts, tolerance \
                     {:.0e}: {outcome}",
                    cand.len(),
                    settings.tolerance
                );
                common::tune(&mut group, t);
                group.throughput(common::bubbles(n));
                group.bench_function(BenchmarkId::new(name, n), |b| {
                    b.iter_batched_ref(
                        || cand.clone(),
                        |cs| {
                            solver.prepare(cs, &radii);
                            black_box(solver.solve(cs, &settings).is_ok())
                        },
                        BatchSize::LargeInput,
                    )
                });
            }
        }
    }
    group.finish();
}

/// Marginal cost of one iteration of `scheme`, see the module docs.
fn marginal(c: &mut Criterion<Clock>, group_name: &str, scheme: Scheme) {
    let mut group = c.benchmark_group(group_name);
    let clock = Clock::from_env();
    for kind in ["disordered", "hexagonal"] {
        let wanted = |n: usize| common::selected_at(group_name, kind, n);
        for w in workloads(kind, &wanted) {
            let n = w.foam.len();
            if scheme == Scheme::Fire && n > tight_max_n() {
                eprintln!(
                    "[{group_name}] {kind} N = {n}: skipped (N above {}, see the docs of \
                     tight_max_n)",
                    tight_max_n()
                );
                continue;
            }
            let k = steps_for(n);
            let params = |cap: usize| SolverParams {
                scheme,
                max_iterations: cap,
                ..SolverParams::default()
            };
            let (long, short) = (params(k), params(1));
            // One probe of each call: iteration counts (a call that stops early would make
            // the difference meaningless) and the time to tune the sampling.
            let mut f = w.foam.clone();
            let (r_long, t_long) = common::time_once(|| relax(&mut f, &long));
            let mut f = w.foam.clone();
            let (r_short, t_short) = common::time_once(|| relax(&mut f, &short));
            eprintln!(
                "[{group_name}] {kind} N = {n}: K = {k}: {}; K = 1: {}; one call of each \
                 {:.3} s + {:.3} s",
                common::describe(&r_long),
                common::describe(&r_short),
                t_long.as_secs_f64(),
                t_short.as_secs_f64()
            );
            if r_long.iterations != k || r_short.iterations != 1 {
                eprintln!(
                    "[{group_name}] {kind} N = {n}: warning: the calls stopped after {} and {} \
                     iterations instead of {k} and 1; the marginal cost is not one iteration",
                    r_long.iterations, r_short.iterations
                );
            }
            // Each criterion iteration runs both calls: tune on their sum.
            common::tune(&mut group, t_long + t_short);
            group.throughput(common::bubbles(n));
            group.bench_function(BenchmarkId::new(w.name, n), |b| {
                b.iter_custom(|iters| {
                    let mut total = Duration::ZERO;
                    let mut shorter = Duration::ZERO;
                    for _ in 0..iters {
                        let mut a = w.foam.clone();
                        let (_, tl) = clock.time(|| black_box(relax(&mut a, &long)));
                        let mut b = w.foam.clone();
                        let (_, ts) = clock.time(|| black_box(relax(&mut b, &short)));
                        total += tl;
                        shorter += ts;
                    }
                    total.saturating_sub(shorter) / (k as u32 - 1)
                })
            });
        }
    }
    group.finish();
}

fn fire_step(c: &mut Criterion<Clock>) {
    marginal(c, "fire_step", Scheme::Fire);
}

fn paper_iteration(c: &mut Criterion<Clock>) {
    marginal(c, "paper_iteration", Scheme::Paper);
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = force_solve, fire_step, paper_iteration
}
criterion_main!(benches);
