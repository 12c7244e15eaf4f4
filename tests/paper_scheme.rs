//! The paper's scheme of section 4 (`Scheme::Paper`), run as published, against the reference
//! numbers of the physics notes (Reference 2: hexagonal foam; Reference 4: what a literal
//! reading does).
//!
//! Findings these tests pin down (numbers printed with `-- --nocapture`):
//! - Hexagonal foam: the paper's net-force criterion passes at iteration 1 (the net force
//!   vanishes by symmetry) with forces 11–30 % too small; the full check of eq. (10) catches
//!   it. Iterating on until eq. (10) and (11) hold (here: calling `relax` again while the
//!   report says `ConditionsFailed`) reaches the analytic forces to ≤ 5e-6 in 6–19
//!   iterations. With b = 0.1 and the centres moving, the lattice breaks symmetry at
//!   Δφ ≤ 0.015; b = 0.07 keeps it (Reference 4).
//! - Ten bidisperse bubbles and thirty/hundred polydisperse ones: the paper's criterion is met
//!   only until the foam is rigidly jammed, a few thousandths below the first contacts; then
//!   contacts flicker (eq. 17 creates a contact, step 4 removes it) and the iteration settles
//!   into a limit cycle that never meets it. Wherever it is met with contacts of unequal
//!   bubbles, eq. (10) fails (the fixed R_j : R_i split of eqs. 15 and 17 contradicts eq. 7),
//!   so `relax` reports `ConditionsFailed`, never `Converged`.
//!
//! Slow measurements are `#[ignore]`d; each names its command.

use mwfoam::bubbles::Bubbles;
use mwfoam::foam::Foam;
use mwfoam::generate::{hexagonal, random_unjammed};
use mwfoam::math::Vec2;
use mwfoam::solver::{relax, Scheme, SolveReport, SolverParams, StopReason};
use std::f64::consts::PI;
use std::time::Instant;

fn paper_params(net_force: f64, max_iterations: usize) -> SolverParams {
    let mut p = SolverParams {
        scheme: Scheme::Paper,
        max_iterations,
        ..SolverParams::default()
    };
    p.tolerances.net_force = net_force;
    p
}

/// ε = (1 / (4π R0 N)) Σ_contacts F (x_ij + x_ji), R0 the mean radius (physics notes).
fn excess_energy(foam: &Foam) -> f64 {
    let cs = foam.contacts();
    let sum: f64 = (0..cs.len())
        .map(|c| cs.force[c] * (cs.x_ij[c] + cs.x_ji[c]))
        .sum();
    sum / (4.0 * PI * foam.bubbles().mean_radius() * foam.len() as f64)
}

/// Every number in the foam is finite.
fn all_finite(foam: &Foam) -> bool {
    let cs = foam.contacts();
    foam.positions().iter().all(|p| p.is_finite())
        && cs.force.iter().all(|f| f.is_finite())
        && cs.x_ij.iter().all(|x| x.is_finite())
        && cs.x_ji.iter().all(|x| x.is_finite())
        && cs.normal.iter().all(|n| n.is_finite())
}

/// Did the paper's own criterion (largest net force below the tolerance) stop the solve?
/// `ConditionsFailed` means it did, and the full check then failed.
fn paper_criterion_met(rep: &SolveReport) -> bool {
    matches!(
        rep.stop,
        StopReason::Converged | StopReason::ConditionsFailed { .. }
    )
}

// ---------------------------------------------------------------------------------------
// Reference 2: the hexagonal foam.
// ---------------------------------------------------------------------------------------

/// (Δφ, tabulated Morse–Witten ε) of Reference 2.
const HEXAGONAL: [(f64, f64); 6] = [
    (0.001, 1.644207e-06),
    (0.002, 6.625696e-06),
    (0.005, 4.240482e-05),
    (0.010, 1.775589e-04),
    (0.015, 4.228123e-04),
    (0.020, 8.100918e-04),
];

/// The analytic force of Reference 2: k f − f²/8 = 1 − sqrt(φh / (φh + Δφ)), smaller root.
fn hexagonal_force(dphi: f64) -> f64 {
    let k = (6.0 - 3f64.sqrt() * PI) / (2.0 * PI);
    let phi_h = PI / (2.0 * 3f64.sqrt());
    let y = 1.0 - (phi_h / (phi_h + dphi)).sqrt();
    4.0 * (k - (k * k - 0.5 * y).sqrt())
}

fn max_relative_force_error(foam: &Foam, f: f64) -> f64 {
    foam.contacts()
        .force
        .iter()
        .map(|x| ((x - f) / f).abs())
        .fold(0.0, f64::max)
}

/// Hexagonal 6 × 6 foam started directly at φ = φc − Δφ (no contacts: they come from eq. 17).
///
/// The net force vanishes by symmetry, so the paper's criterion (here 1e-10 γ) is met at the
/// first iteration, with the forces of the linear solve damped by a = 0.9 — far from the
/// answer. `relax` reports `ConditionsFailed` (eq. 10). The decision taken here: call `relax`
/// again, each call continuing from the stored forces and deformations, until the full check
/// passes (eq. 10 and 11 to 1e-8 R0, which is what `report.converged` demands). Each call is
/// one iteration of steps 1–6; step 7 would move the centres by b × (round-off), which the
/// criterion skips.
#[test]
fn hexagonal_foam_reaches_the_analytic_forces_once_eq10_is_demanded() {
    let phi_c = 1.0 - PI / (2.0 * 3f64.sqrt());
    let p = paper_params(1e-10, 10_000);
    println!("Δφ      first-stop   F err at it. 1   iterations   max F rel. err   ε rel. err");
    for (dphi, eps_table) in HEXAGONAL {
        let mut foam = hexagonal(6, 6, phi_c - dphi).unwrap();
        let f = hexagonal_force(dphi);
        let first = relax(&mut foam, &p);
        assert_eq!(first.iterations, 1);
        assert_eq!(
            foam.contacts().len(),
            108,
            "six contacts per bubble from eq. (17)"
        );
        assert_eq!(first.contact_changes, 108);
        assert!(
            matches!(first.stop, StopReason::ConditionsFailed { .. }),
            "the paper's criterion should stop at iteration 1 and the eq. (10) check fail: {}",
            first.stop
        );
        let first_error = max_relative_force_error(&foam, f);
        assert!(first_error > 0.05, "Δφ = {dphi}: {first_error}");
        let mut iterations = first.iterations;
        let mut rep = first.clone();
        while !rep.converged && iterations < 500 {
            rep = relax(&mut foam, &p);
            iterations += rep.iterations;
            assert!(paper_criterion_met(&rep), "{}", rep.stop);
        }
        assert!(rep.converged, "Δφ = {dphi}: {}", rep.stop);
        assert_eq!(foam.contacts().len(), 108);
        let error = max_relative_force_error(&foam, f);
        let eps = excess_energy(&foam);
        let eps_error = ((eps - eps_table) / eps_table).abs();
        println!(
            "{dphi:.3}   {:10}   {first_error:14.3e}   {iterations:10}   {error:14.3e}   {eps_error:10.3e}",
            first.iterations
        );
        assert!(error < 1e-4, "Δφ = {dphi}: force error {error:e}");
        assert!(
            eps_error < 1e-4,
            "Δφ = {dphi}: ε = {eps:e}, table {eps_table:e}"
        );
    }
}

/// Past the validity limit of Reference 2 (Δφ ≈ 0.0294) the lagged force iteration has no
/// fixed point: asked for Δφ = 0.04, the forces run away and the solve says so
/// (`Diverged`), leaving a finite state in the foam.
#[test]
fn hexagonal_foam_beyond_the_validity_limit_diverges_cleanly() {
    let phi_c = 1.0 - PI / (2.0 * 3f64.sqrt());
    let mut foam = hexagonal(6, 6, phi_c - 0.04).unwrap();
    let p = paper_params(1e-10, 10_000);
    let mut iterations = 0;
    let rep = loop {
        let rep = relax(&mut foam, &p);
        iterations += rep.iterations;
        if !matches!(rep.stop, StopReason::ConditionsFailed { .. }) || iterations > 1000 {
            break rep;
        }
    };
    println!("Δφ = 0.04: {} after {iterations} iterations", rep.stop);
    assert!(
        matches!(rep.stop, StopReason::Diverged { .. }),
        "{}",
        rep.stop
    );
    assert!(all_finite(&foam));
    assert!(!rep.converged);
}

/// Reference 4: b = 0.1 is linearly unstable for the lattice at Δφ ≤ 0.015, b = 0.07 is
/// stable. Run the full iteration (tolerance 0: no stop on the net force, so step 7 moves the
/// centres every iteration) for 600 iterations and look at the forces: with b = 0.1 round-off
/// grows until the lattice loses its symmetry (and contacts) at every Δφ ≤ 0.015, with
/// b = 0.07 the six forces stay equal.
#[test]
fn hexagonal_lattice_is_unstable_under_step_01() {
    let phi_c = 1.0 - PI / (2.0 * 3f64.sqrt());
    println!("Δφ      b      contacts   (max F − min F)/f   contact changes");
    for (dphi, _) in HEXAGONAL {
        for b in [0.1, 0.07] {
            let mut foam = hexagonal(6, 6, phi_c - dphi).unwrap();
            let mut p = paper_params(0.0, 600);
            p.paper.step = b;
            let rep = relax(&mut foam, &p);
            assert_eq!(rep.stop, StopReason::IterationCap);
            assert!(all_finite(&foam));
            let forces = &foam.contacts().force;
            let spread = (forces.iter().cloned().fold(f64::MIN, f64::max)
                - forces.iter().cloned().fold(f64::MAX, f64::min))
                / hexagonal_force(dphi);
            println!(
                "{dphi:.3}   {b:.2}   {:8}   {spread:17.3e}   {}",
                foam.contacts().len(),
                rep.contact_changes
            );
            let intact = foam.contacts().len() == 108 && spread < 1e-8;
            if b < 0.1 || dphi > 0.0151 {
                assert!(intact, "Δφ = {dphi}, b = {b}: spread {spread:e}");
            } else {
                assert!(
                    !intact && spread > 0.1,
                    "Δφ = {dphi}, b = {b}: spread {spread:e}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Helpers for disordered foams.
// ---------------------------------------------------------------------------------------

/// Remove the overlaps of disks inflated by 0.1 % by FIRE on the soft-disk energy
/// ½ Σ overlap² (the protocol of `generate::random_unjammed`, for radii of our choice).
/// None if it cannot (the disks are jammed).
fn unjam(foam: &Foam) -> Option<Foam> {
    let bx = *foam.periodic_box();
    let radii = foam.radii().to_vec();
    let inflated: Vec<f64> = radii.iter().map(|r| r * 1.001).collect();
    let mut pos = foam.positions().to_vec();
    let n = pos.len();
    let mut pairs = Vec::new();
    let (mut force, mut vel) = (vec![Vec2::ZERO; n], vec![Vec2::ZERO; n]);
    let (mut dt, mut alpha, mut positive) = (0.05, 0.1, 0usize);
    let mut worst = f64::INFINITY;
    for _ in 0..200_000 {
        mwfoam::grid::brute_force_pairs(&bx, &pos, &inflated, 0.0, &mut pairs);
        force.fill(Vec2::ZERO);
        worst = 0.0;
        for p in &pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            let d = bx.displacement(pos[i], pos[j], p.shift);
            let overlap = inflated[i] + inflated[j] - d.length();
            worst = f64::max(worst, overlap);
            force[i] -= overlap * d.normalize();
            force[j] += overlap * d.normalize();
        }
        if worst < 1e-12 {
            break;
        }
        let power: f64 = force.iter().zip(&vel).map(|(f, v)| f.dot(*v)).sum();
        if power > 0.0 {
            let vn = vel.iter().map(|v| v.length_squared()).sum::<f64>().sqrt();
            let fn_ = force.iter().map(|f| f.length_squared()).sum::<f64>().sqrt();
            for (v, f) in vel.iter_mut().zip(&force) {
                *v = (1.0 - alpha) * *v + alpha * vn / fn_ * *f;
            }
            positive += 1;
            if positive > 5 {
                dt = f64::min(dt * 1.1, 0.3);
                alpha *= 0.99;
            }
        } else {
            positive = 0;
            dt *= 0.5;
            alpha = 0.1;
            vel.fill(Vec2::ZERO);
        }
        for ((p, v), f) in pos.iter_mut().zip(vel.iter_mut()).zip(&force) {
            *v += dt * *f;
            *p = bx.wrap(*p + dt * *v);
        }
    }
    if worst >= 1e-12 {
        return None;
    }
    Some(Foam::new(bx, Bubbles::new(pos, radii).unwrap()).unwrap())
}

/// Ten bubbles, bidisperse: radii 1 and 1.4 alternating (CV 0.167), centres from
/// `random_unjammed(10, 0.2, 0.6, seed)`, compressed from φ = 0.6 to 0.18 in steps of 0.01
/// with a soft-disk unjamming after each. Many seeds jam above 0.18 in so small a box (1, 2,
/// 3 do); seed 4 does not. None if jammed.
fn bidisperse10(seed: u64) -> Option<Foam> {
    let f = random_unjammed(10, 0.2, 0.6, seed).unwrap();
    let radii: Vec<f64> = (0..10)
        .map(|k| if k % 2 == 0 { 1.0 } else { 1.4 })
        .collect();
    let bubbles = Bubbles::new(f.positions().to_vec(), radii).unwrap();
    let mut foam = Foam::new(*f.periodic_box(), bubbles).unwrap();
    for k in (18..=60).rev() {
        foam.set_liquid_fraction(k as f64 / 100.0).unwrap();
        foam = unjam(&foam)?;
    }
    Some(foam)
}

/// `random_unjammed(n, 0.2, 0.18, seed)` for the first seed from 1 on that the generator
/// accepts (it refuses a sample it cannot unjam at 0.18), and that seed.
fn polydisperse(n: usize) -> (u64, Foam) {
    (1..=20)
        .find_map(|seed| random_unjammed(n, 0.2, 0.18, seed).ok().map(|f| (seed, f)))
        .expect("an unjammed sample among seeds 1..=20")
}

/// CPU time of the calling thread in seconds (Linux: /proc/thread-self/schedstat, in ns);
/// 0 where unavailable. Wall time alone is unreliable on a loaded machine.
fn thread_cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |ns| ns * 1e-9)
}

/// One step of a sweep.
struct Step {
    phi: f64,
    report: SolveReport,
    contacts: usize,
    seconds: f64,
    cpu_seconds: f64,
}

/// Sweep from φ = from/1000 down to to/1000 in steps of 0.001 (`set_liquid_fraction`, then
/// `relax`), printing one line per step. Asserts at every step: no non-finite value in the
/// foam, and a reason for every stop.
fn sweep(foam: &mut Foam, p: &SolverParams, from: i32, to: i32) -> Vec<Step> {
    println!(
        "   φ    paper-crit  full-check  iterations  contacts  changes  max net F  |F_ij−F_ji|  eq.10 res.   wall      cpu       stop"
    );
    let mut out = Vec::new();
    for k in (to..=from).rev() {
        let phi = k as f64 / 1000.0;
        foam.set_liquid_fraction(phi).unwrap();
        let (t, cpu) = (Instant::now(), thread_cpu_seconds());
        let report = relax(foam, p);
        let seconds = t.elapsed().as_secs_f64();
        let cpu_seconds = thread_cpu_seconds() - cpu;
        assert!(
            all_finite(foam),
            "φ = {phi}: non-finite value left in the foam"
        );
        if !report.converged {
            assert!(!report.stop.to_string().is_empty());
        }
        let mut reason = report.stop.to_string();
        reason.truncate(70);
        println!(
            "{phi:.3}  {:>10}  {:>10}  {:10}  {:8}  {:7}  {:9.2e}  {:11.2e}  {:10.2e}  {:7.3}s  {:7.3}s  {reason}",
            paper_criterion_met(&report),
            report.converged,
            report.iterations,
            foam.contacts().len(),
            report.contact_changes,
            report.max_net_force,
            report.action_reaction_residual,
            report.conditions.eq10.value,
            seconds,
            cpu_seconds,
        );
        out.push(Step {
            phi,
            report,
            contacts: foam.contacts().len(),
            seconds,
            cpu_seconds,
        });
    }
    out
}

fn summarise(name: &str, steps: &[Step]) {
    let met: Vec<&Step> = steps
        .iter()
        .filter(|s| paper_criterion_met(&s.report))
        .collect();
    let full = steps.iter().filter(|s| s.report.converged).count();
    let lowest_met = met.iter().map(|s| s.phi).fold(f64::INFINITY, f64::min);
    let first_miss = steps
        .iter()
        .find(|s| !paper_criterion_met(&s.report))
        .map(|s| s.phi);
    let iterations: Vec<usize> = met.iter().map(|s| s.report.iterations).collect();
    let changes: usize = steps.iter().map(|s| s.report.contact_changes).sum();
    println!(
        "{name}: paper criterion met at {}/{} steps (lowest φ {lowest_met:.3}, first miss {:?}), \
         full check passed at {full}; iterations of the met steps {:?}–{:?}; {changes} contact \
         changes in all; {:.2} s",
        met.len(),
        steps.len(),
        first_miss,
        iterations.iter().min(),
        iterations.iter().max(),
        steps.iter().map(|s| s.seconds).sum::<f64>(),
    );
}

// ---------------------------------------------------------------------------------------
// Ten bidisperse bubbles (Reference 4: converges at every step 0.18 → 0.12, 28–230
// iterations per step).
// ---------------------------------------------------------------------------------------

/// Reference 4 is not reproduced. Measured (seed 4): first contacts at 0.178, the paper's
/// criterion met at every step down to 0.170 (18–6358 iterations), then at none from 0.169 to
/// 0.120: each ends in a flicker limit cycle at the iteration cap (20 000, the count
/// Reference 4 uses), 2 × 10⁴–9 × 10⁴ contact changes per step. (The default scheme finds this
/// foam at z ≈ 3.8, isostatic, from 0.169 on.) Asserted: the steps without contacts converge
/// fully; wherever the paper's criterion is met with contacts the full check fails on
/// eq. (10); at least 90 % of the steps below 0.166 miss the paper's criterion, with contact
/// changes; never a NaN.
#[test]
fn ten_bidisperse_bubbles_swept_from_018_to_012() {
    let mut foam = bidisperse10(4).expect("seed 4 is unjammed at 0.18");
    let p = paper_params(1e-4, 20_000);
    let steps = sweep(&mut foam, &p, 180, 120);
    summarise("ten bidisperse bubbles", &steps);
    assert_eq!(steps.len(), 61);
    for s in &steps {
        if s.contacts == 0 && paper_criterion_met(&s.report) {
            assert!(s.report.converged, "φ = {}: {}", s.phi, s.report.stop);
        }
        if paper_criterion_met(&s.report) && s.contacts > 0 {
            assert!(!s.report.converged, "φ = {}", s.phi);
            assert!(s.report.conditions.eq10.value > 1e-6, "φ = {}", s.phi);
        }
    }
    assert!(paper_criterion_met(&steps[0].report) && steps[0].report.converged);
    let deep: Vec<&Step> = steps.iter().filter(|s| s.phi < 0.1655).collect();
    let missed = deep
        .iter()
        .filter(|s| !paper_criterion_met(&s.report) && s.report.contact_changes > 0)
        .count();
    assert!(
        missed * 10 >= deep.len() * 9,
        "{missed} of {} jammed steps missed the paper's criterion",
        deep.len()
    );
}

/// Calling `relax` again after the iteration cap continues the very same iterates: 300
/// iterations in one call equal 300 calls of one iteration, bit for bit.
#[test]
fn restarting_after_the_cap_continues_the_same_iteration() {
    let mut a = bidisperse10(4).unwrap();
    a.set_liquid_fraction(0.16).unwrap();
    let mut b = a.clone();
    let one_call = relax(&mut a, &paper_params(1e-12, 300));
    assert_eq!(one_call.stop, StopReason::IterationCap);
    let mut changes = 0;
    for _ in 0..300 {
        let r = relax(&mut b, &paper_params(1e-12, 1));
        assert_eq!(r.iterations, 1);
        changes += r.contact_changes;
    }
    assert_eq!(changes, one_call.contact_changes);
    assert_eq!(a.positions(), b.positions());
    assert_eq!(a.contacts(), b.contacts());
}

// ---------------------------------------------------------------------------------------
// Thirty and one hundred polydisperse bubbles (Reference 4: thirty converge only while
// unjammed; one hundred fail from 0.176 and diverge at 0.134).
// ---------------------------------------------------------------------------------------

/// The robust part, fast: 30 bubbles (CV 0.2) from 0.180 to 0.160 with a cap of 4000
/// iterations per step. Asserted: no NaN, a reason for every miss, the first (unjammed) step
/// converges, and the jammed steps show contact flicker.
#[test]
fn thirty_bubbles_converge_only_while_unjammed() {
    let (seed, mut foam) = polydisperse(30);
    println!("random_unjammed(30, 0.2, 0.18, {seed})");
    let p = paper_params(1e-4, 4_000);
    let steps = sweep(&mut foam, &p, 180, 160);
    summarise("thirty bubbles, 0.180 → 0.160, cap 4000", &steps);
    assert!(steps[0].report.converged, "{}", steps[0].report.stop);
    let missed: Vec<&Step> = steps
        .iter()
        .filter(|s| !paper_criterion_met(&s.report))
        .collect();
    assert!(
        !missed.is_empty(),
        "the jammed 30-bubble foam should not settle"
    );
    for s in &missed {
        assert!(
            matches!(
                s.report.stop,
                StopReason::IterationCap | StopReason::Diverged { .. }
            ),
            "φ = {}: {}",
            s.phi,
            s.report.stop
        );
    }
    let flicker: usize = missed.iter().map(|s| s.report.contact_changes).sum();
    println!(
        "contact changes over the {} missed steps: {flicker}",
        missed.len()
    );
    assert!(flicker > missed.len() * 100, "{flicker}");
}

/// The full sweep of Reference 4 for 30 bubbles, cap 20 000 per step. Measured (seed 2,
/// seed 1 is refused by the generator): criterion met at every step down to 0.163 (up to
/// 14 046 iterations and 1.2 × 10⁵ contact changes per step), at none from 0.162 to 0.120
/// (cap, 1.5–3.1 × 10⁵ changes per step, net force growing to 0.3 γ); no divergence.
/// `CARGO_TARGET_DIR=/tmp/target-paper cargo test --release --test paper_scheme thirty_bubbles_full_sweep -- --ignored --nocapture`
#[test]
#[ignore]
fn thirty_bubbles_full_sweep() {
    let (seed, mut foam) = polydisperse(30);
    println!("random_unjammed(30, 0.2, 0.18, {seed})");
    let steps = sweep(&mut foam, &paper_params(1e-4, 20_000), 180, 120);
    summarise("thirty bubbles, 0.180 → 0.120, cap 20000", &steps);
}

/// 100 bubbles, 0.18 → 0.12, cap 20 000 per step. Measured (seed 1): criterion met at every
/// step down to 0.163, at none from 0.162 to 0.120 (cap, 5–9 × 10⁵ changes per step, ≈ 40
/// per iteration); no divergence (Reference 4 saw one at 0.134).
/// `CARGO_TARGET_DIR=/tmp/target-paper cargo test --release --test paper_scheme hundred_bubbles_full_sweep -- --ignored --nocapture`
#[test]
#[ignore]
fn hundred_bubbles_full_sweep() {
    let (seed, mut foam) = polydisperse(100);
    println!("random_unjammed(100, 0.2, 0.18, {seed})");
    let steps = sweep(&mut foam, &paper_params(1e-4, 20_000), 180, 120);
    summarise("hundred bubbles, 0.180 → 0.120, cap 20000", &steps);
}

/// Iterations and wall time per φ step near φ = 0.14 for N = 100 and 1000: compressed from
/// `random_unjammed(N, 0.2, 0.18, 1)` in steps of 0.001 (cap 20 000 per step); the table is
/// printed for every step, the summary for 0.145 → 0.140.
/// `CARGO_TARGET_DIR=/tmp/target-paper cargo test --release --test paper_scheme cost_per_step_near_014 -- --ignored --nocapture`
#[test]
#[ignore]
fn cost_per_step_near_014() {
    for n in [100, 1000] {
        let (seed, mut foam) = polydisperse(n);
        println!("random_unjammed({n}, 0.2, 0.18, {seed})");
        let steps = sweep(&mut foam, &paper_params(1e-4, 20_000), 180, 140);
        let near: Vec<&Step> = steps.iter().filter(|s| s.phi < 0.1455).collect();
        let its: usize = near.iter().map(|s| s.report.iterations).sum();
        let secs: f64 = near.iter().map(|s| s.seconds).sum();
        let cpu: f64 = near.iter().map(|s| s.cpu_seconds).sum();
        println!(
            "N = {n}: steps 0.145–0.140: {} steps, {its} iterations, wall {secs:.2} s, CPU \
             {cpu:.2} s: {:.1} µs CPU per iteration, {:.3} µs CPU per bubble-iteration",
            near.len(),
            1e6 * cpu / its as f64,
            1e6 * cpu / (its as f64 * n as f64)
        );
        summarise(&format!("N = {n}, 0.180 → 0.140"), &steps);
    }
}
