//! Stress tests of issue 5, point 4: drive the engine to its limits and record, for every
//! foam, that nothing panicked, that no value is NaN, and why each non-converged foam stopped.
//!
//! ```text
//! cargo run --release --example stress -- <case> [options]
//! ```
//!
//! | case | what |
//! |---|---|
//! | `phi-down` | random foams (N = 30, 100; CV 0.12, 0.2; seeds 1–3) and a 12 × 12 hexagonal foam compressed in steps down to φ = 0.08; where each stops |
//! | `polydisperse` | log-normal CV 0.3, 0.4, 0.5 (N = 100) compressed to φ = 0.14; solver contacts vs brute-force eq. (17) |
//! | `ratio` | hand-built radius ratios above 10 (1 and 10.5; 0.7, 2 and 10.5; 0.5 and 6), compressed by 0.01 from 0.25 to φ = 0.12; grid vs brute force, eq. (17) vs brute force |
//! | `small-n` | N = 2 and 3: touching, deeply overlapping, far apart, dense as the minimum image allows |
//! | `kicks [--rounds 50]` | a jammed 100-bubble foam (φ = 0.14) kicked by random 1e-2 R0 displacements and re-relaxed, many times |
//! | `huge [--n 100000]` | one foam of N = 10^5 from `random_unjammed(N, 0.2, 0.25, 1)` compressed in a few steps to φ = 0.14; wall time per step |
//! | `all` | every case but `huge` |
//!
//! Every case prints one line per foam (`ok` / `STOP <reason>`), checks every foam it
//! leaves for non-finite values, and exits non-zero if any check (not a stop) failed.
//! The fast versions run as tests in `tests/stress.rs`, which includes this file.

#![allow(dead_code)]

use mwfoam::bubbles::Bubbles;
use mwfoam::equilibrium::check;
use mwfoam::foam::Foam;
use mwfoam::generate::{hexagonal, random_unjammed};
use mwfoam::grid::{brute_force_pairs, CandidatePair, CellGrid};
use mwfoam::math::{IVec2, Real, Vec2};
use mwfoam::morse_witten::{overlap_eq17, rho, G_ABS_MAX};
use mwfoam::solver::{relax, SolveReport, SolverParams, StopReason};
use mwfoam::space::PeriodicBox;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashSet;
use std::f64::consts::PI;
use std::time::Instant;

/// What happened to one foam at one step.
#[derive(Debug, Clone)]
pub struct Step {
    pub phi: Real,
    pub report: SolveReport,
    pub energy: Real,
    pub z: Real,
    pub seconds: Real,
}

/// A problem that must never happen (as opposed to a reported stop).
pub type Problems = Vec<String>;

/// Every stored number of the foam is finite (positions, contact geometry, forces,
/// deformations, net forces); names the first that is not.
pub fn non_finite(foam: &Foam) -> Option<String> {
    for (b, p) in foam.positions().iter().enumerate() {
        if !p.is_finite() {
            return Some(format!("position of bubble {b} is {p:?}"));
        }
    }
    let cs = foam.contacts();
    for c in 0..cs.len() {
        let vals = [
            ("force", cs.force[c]),
            ("x_ij", cs.x_ij[c]),
            ("x_ji", cs.x_ji[c]),
            ("distance", cs.distance[c]),
            ("normal.x", cs.normal[c].x),
            ("normal.y", cs.normal[c].y),
        ];
        for (what, v) in vals {
            if !v.is_finite() {
                return Some(format!(
                    "{what} of contact {c} ({}-{}) is {v}",
                    cs.i[c], cs.j[c]
                ));
            }
        }
    }
    for (b, f) in foam.net_forces().iter().enumerate() {
        if !f.is_finite() {
            return Some(format!("net force on bubble {b} is {f:?}"));
        }
    }
    None
}

/// Relax once and record; non-finite values and a non-converged foam without a reason are
/// pushed to `problems`.
pub fn relax_step(
    foam: &mut Foam,
    phi: Real,
    params: &SolverParams,
    problems: &mut Problems,
) -> Step {
    let t = Instant::now();
    let report = relax(foam, params);
    let seconds = t.elapsed().as_secs_f64();
    if let Some(what) = non_finite(foam) {
        problems.push(format!(
            "φ = {phi}: non-finite value left in the foam: {what}"
        ));
    }
    if !report.max_net_force.is_finite() {
        problems.push(format!(
            "φ = {phi}: report max_net_force {}",
            report.max_net_force
        ));
    }
    if report.converged != (report.stop == StopReason::Converged) {
        problems.push(format!(
            "φ = {phi}: converged = {} but stop {:?}",
            report.converged, report.stop
        ));
    }
    if !report.converged && report.stop.to_string().is_empty() {
        problems.push(format!("φ = {phi}: not converged and no reason"));
    }
    let c = mwfoam::analysis::coordination(foam);
    Step {
        phi,
        energy: mwfoam::analysis::energy_per_bubble(foam),
        z: c.z,
        report,
        seconds,
    }
}

pub fn describe(s: &Step) -> String {
    let r = &s.report;
    let head = if r.converged {
        "ok".to_string()
    } else {
        format!("STOP {}", r.stop)
    };
    format!(
        "φ = {:.4}  {head}  iters {}  |F|max {:.2e}  ε {:.4e}  Z {:.3}  {:.2} s",
        s.phi, r.iterations, r.max_net_force, s.energy, s.z, s.seconds
    )
}

/// The liquid fractions of the compression protocol from 0.25 down to `phi_end`: by 0.01 to
/// 0.19, then by 0.005.
pub fn schedule(phi_end: Real) -> Vec<Real> {
    let mut out = Vec::new();
    let mut k = 0;
    loop {
        let phi = if k <= 6 {
            0.25 - 0.01 * k as Real
        } else {
            0.19 - 0.005 * (k - 6) as Real
        };
        if phi < phi_end - 1e-12 {
            break;
        }
        out.push((phi * 1e6).round() / 1e6);
        k += 1;
    }
    out
}

/// Compress `foam` through `phis`, relaxing at each; stops at the first step that does not
/// converge (the foam then holds the last good state of that step). Returns every step.
pub fn compress(
    foam: &mut Foam,
    phis: &[Real],
    params: &SolverParams,
    problems: &mut Problems,
    verbose: bool,
) -> Vec<Step> {
    let mut steps = Vec::new();
    for &phi in phis {
        if let Err(e) = foam.set_liquid_fraction(phi) {
            problems.push(format!("φ = {phi}: set_liquid_fraction failed: {e}"));
            break;
        }
        let s = relax_step(foam, phi, params, problems);
        if verbose {
            println!("    {}", describe(&s));
        }
        let done = !s.report.converged;
        steps.push(s);
        if done {
            break;
        }
    }
    steps
}

// ---------------------------------------------------------------------------------------
// Grid and eq. (17) against brute force
// ---------------------------------------------------------------------------------------

fn canonical(i: u32, j: u32, s: IVec2) -> (u32, u32, i32, i32) {
    if i < j {
        (i, j, s.x, s.y)
    } else {
        (j, i, -s.x, -s.y)
    }
}

/// What a brute-force check of a final state found.
#[derive(Debug, Clone, Default)]
pub struct BruteCheck {
    /// Candidate pairs at the eq. (17) reach, by brute force.
    pub pairs: usize,
    /// Pairs the cell grid missed or invented at that reach (must be 0).
    pub grid_mismatch: usize,
    /// Contacts of the foam that brute force does not see as within reach (must be 0).
    pub contacts_out_of_reach: usize,
    /// Largest eq. (17) overlap of a non-contacting pair, over all pairs (brute force).
    pub worst_overlap: Real,
    /// The same from `equilibrium::check` (0 if none).
    pub check_overlap: Real,
}

/// Brute-force eq. (17) over every pair and image within reach (bulge bound with |g| ≤
/// G_ABS_MAX), compared with the cell grid and with `equilibrium::check`.
pub fn brute_check(foam: &Foam) -> BruteCheck {
    let cs = foam.contacts();
    let (bx, pos, radii) = (foam.periodic_box(), foam.positions(), foam.radii());
    let bulge: Vec<Real> = (0..foam.len())
        .map(|b| {
            let sum: Real = cs
                .slots_of(b)
                .map(|s| cs.force[cs.slot_contact(s)].abs())
                .sum();
            radii[b] * G_ABS_MAX * sum / (2.0 * PI)
        })
        .collect();
    let margin = 2.0 * bulge.iter().copied().fold(0.0, Real::max) + 1e-6;
    let mut brute: Vec<CandidatePair> = Vec::new();
    brute_force_pairs(bx, pos, radii, margin, &mut brute);
    let mut grid: Vec<CandidatePair> = Vec::new();
    CellGrid::new().candidate_pairs(bx, pos, radii, margin, &mut grid);
    let bs: HashSet<_> = brute
        .iter()
        .map(|p| (p.i, p.j, p.shift.x, p.shift.y))
        .collect();
    let gs: HashSet<_> = grid
        .iter()
        .map(|p| (p.i, p.j, p.shift.x, p.shift.y))
        .collect();
    let grid_mismatch = bs.symmetric_difference(&gs).count();
    let contacts: HashSet<_> = (0..cs.len())
        .map(|c| canonical(cs.i[c], cs.j[c], cs.shift[c]))
        .collect();
    let contacts_out_of_reach = contacts.difference(&bs).count();
    let mut worst = Real::NEG_INFINITY;
    for p in &brute {
        if contacts.contains(&(p.i, p.j, p.shift.x, p.shift.y)) {
            continue;
        }
        let (i, j) = (p.i as usize, p.j as usize);
        let d = bx.displacement(pos[i], pos[j], p.shift);
        let dist = d.length();
        let u = d / dist;
        let profile = |b: usize, dir: Vec2| {
            rho(
                radii[b],
                dir,
                cs.slots_of(b)
                    .map(|s| (cs.slot_direction(s), cs.force[cs.slot_contact(s)])),
            )
        };
        let v = overlap_eq17(radii[i], radii[j], profile(i, u), profile(j, -u), dist);
        worst = worst.max(v);
    }
    BruteCheck {
        pairs: brute.len(),
        grid_mismatch,
        contacts_out_of_reach,
        worst_overlap: worst,
        check_overlap: check(foam).overlap.map_or(0.0, |o| o.value),
    }
}

/// Push a problem unless the brute-force check agrees with the solver's contacts.
pub fn judge_brute(
    label: &str,
    foam: &Foam,
    params: &SolverParams,
    problems: &mut Problems,
) -> BruteCheck {
    let b = brute_check(foam);
    if b.grid_mismatch != 0 {
        problems.push(format!(
            "{label}: cell grid and brute force differ on {} pairs",
            b.grid_mismatch
        ));
    }
    if b.contacts_out_of_reach != 0 {
        problems.push(format!(
            "{label}: {} contacts not found by brute force",
            b.contacts_out_of_reach
        ));
    }
    // A converged state has no eq. (17) overlap among non-contacts by brute force either,
    // and check() saw the same worst overlap the brute force did.
    if b.worst_overlap > params.tolerances.overlap && check(foam).passes(&params.tolerances) {
        problems.push(format!(
            "{label}: check() passes but brute force finds an eq. (17) overlap {:.3e}",
            b.worst_overlap
        ));
    }
    if b.worst_overlap > 0.0 && (b.worst_overlap - b.check_overlap).abs() > 1e-12 {
        problems.push(format!(
            "{label}: brute-force worst overlap {:.3e} but check() reports {:.3e}",
            b.worst_overlap, b.check_overlap
        ));
    }
    b
}

// ---------------------------------------------------------------------------------------
// Configurations built by hand
// ---------------------------------------------------------------------------------------

/// Random sequential addition of the given radii (largest first) in a square box at liquid
/// fraction `phi` (dilute, e.g. 0.5), no two disks closer than 1e-3; None if a disk finds no
/// place in 100 000 tries.
pub fn rsa(radii: &[Real], phi: Real, seed: u64) -> Option<Foam> {
    let area: Real = radii.iter().map(|r| PI * r * r).sum();
    let side = (area / (1.0 - phi)).sqrt();
    let bx = PeriodicBox::new(side, side).ok()?;
    let mut order: Vec<usize> = (0..radii.len()).collect();
    order.sort_by(|&a, &b| radii[b].total_cmp(&radii[a]));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pos = vec![Vec2::ZERO; radii.len()];
    let mut placed: Vec<usize> = Vec::new();
    for &b in &order {
        let mut ok = false;
        for _ in 0..100_000 {
            let p = Vec2::new(rng.random::<Real>() * side, rng.random::<Real>() * side);
            if placed
                .iter()
                .all(|&o| bx.min_image(pos[o], p).length() > radii[o] + radii[b] + 1e-3)
            {
                pos[b] = p;
                placed.push(b);
                ok = true;
                break;
            }
        }
        if !ok {
            return None;
        }
    }
    Foam::new(bx, Bubbles::new(pos, radii.to_vec()).ok()?).ok()
}

/// A foam of two or three bubbles in a square box of side `side`.
pub fn tiny(positions: &[(Real, Real)], radii: &[Real], side: Real) -> Foam {
    let bx = PeriodicBox::new(side, side).unwrap();
    let pos = positions.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
    Foam::new(bx, Bubbles::new(pos, radii.to_vec()).unwrap()).unwrap()
}

// ---------------------------------------------------------------------------------------
// Cases
// ---------------------------------------------------------------------------------------

/// One row of a case's summary.
#[derive(Debug, Clone)]
pub struct Row {
    pub label: String,
    pub outcome: String,
}

fn print_rows(rows: &[Row]) {
    for r in rows {
        println!("  {:<48} {}", r.label, r.outcome);
    }
}

/// Compress each foam to `phi_end`; one row per foam: the last converged φ and the stop.
pub fn case_phi_down(
    ns: &[usize],
    cvs: &[Real],
    seeds: &[u64],
    phi_end: Real,
    hex: bool,
    verbose: bool,
    problems: &mut Problems,
) -> Vec<Row> {
    let params = SolverParams::default();
    let phis = schedule(phi_end);
    let mut rows = Vec::new();
    let mut run = |label: String, mut foam: Foam, phis: &[Real], problems: &mut Problems| {
        if verbose {
            println!("  {label}");
        }
        let t = Instant::now();
        let steps = compress(&mut foam, phis, &params, problems, verbose);
        let last_ok = steps.iter().rfind(|s| s.report.converged);
        let last = steps.last().expect("at least one step");
        let outcome = if last.report.converged && (last.phi - phi_end).abs() < 1e-9 {
            format!(
                "converged at every step down to φ = {:.3} (ε {:.3e}, Z {:.2}, max {} iters, {:.1} s)",
                last.phi,
                last.energy,
                last.z,
                steps.iter().map(|s| s.report.iterations).max().unwrap_or(0),
                t.elapsed().as_secs_f64()
            )
        } else {
            format!(
                "last converged φ = {}; stops at φ = {:.3}: {} ({:.1} s)",
                last_ok.map_or("none".into(), |s| format!("{:.3}", s.phi)),
                last.phi,
                last.report.stop,
                t.elapsed().as_secs_f64()
            )
        };
        rows.push(Row { label, outcome });
    };
    for &n in ns {
        for &cv in cvs {
            for &seed in seeds {
                match random_unjammed(n, cv, 0.25, seed) {
                    Ok(f) => run(format!("N = {n}, CV {cv}, seed {seed}"), f, &phis, problems),
                    Err(e) => {
                        problems.push(format!("random_unjammed({n}, {cv}, 0.25, {seed}): {e}"))
                    }
                }
            }
        }
    }
    if hex {
        // The ordered foam: wet limit φc = 0.0931, validity limit at Δφ ≈ 0.0294.
        let f = hexagonal(12, 12, 0.095).unwrap();
        let hex_phis: Vec<Real> = (0..)
            .map(|k| 0.095 - 0.0025 * k as Real)
            .take_while(|p| *p > phi_end - 0.02 - 1e-12)
            .collect();
        run(
            "hexagonal 12 × 12, φ 0.095 → 0.06 by 0.0025".into(),
            f,
            &hex_phis,
            problems,
        );
    }
    rows
}

/// Log-normal polydispersity up to 0.5: compress to 0.14, brute-force check the end state.
pub fn case_polydisperse(
    n: usize,
    cvs: &[Real],
    verbose: bool,
    problems: &mut Problems,
) -> Vec<Row> {
    let params = SolverParams::default();
    let mut rows = Vec::new();
    for &cv in cvs {
        // Log-normal radii are refused when a radius would be ≤ 0.05: try seeds until not.
        let mut made = None;
        for seed in 1..50u64 {
            match random_unjammed(n, cv, 0.25, seed) {
                Ok(f) => {
                    made = Some((seed, f));
                    break;
                }
                Err(e) => {
                    if verbose {
                        println!("    CV {cv} seed {seed}: {e}");
                    }
                }
            }
        }
        let Some((seed, mut foam)) = made else {
            rows.push(Row {
                label: format!("CV {cv}, N = {n}"),
                outcome: "no seed < 50 gives radii > 0.05".into(),
            });
            continue;
        };
        let ratio = foam.bubbles().max_radius()
            / foam.radii().iter().copied().fold(Real::INFINITY, Real::min);
        let label = format!("log-normal CV {cv}, N = {n}, seed {seed}, Rmax/Rmin {ratio:.1}");
        if verbose {
            println!("  {label}");
        }
        let steps = compress(
            &mut foam,
            &[0.2, 0.17, 0.155, 0.145, 0.14],
            &params,
            problems,
            verbose,
        );
        let b = judge_brute(&label, &foam, &params, problems);
        let last = steps.last().unwrap();
        rows.push(Row {
            label,
            outcome: format!(
                "{} at φ = {:.3} ({} contacts; brute force: {} pairs, grid differs on {}, worst eq. 17 overlap {:.1e})",
                if last.report.converged { "converged".to_string() } else { format!("STOP {}", last.report.stop) },
                last.phi,
                foam.contacts().len(),
                b.pairs,
                b.grid_mismatch,
                b.worst_overlap
            ),
        });
    }
    rows
}

/// Radius ratios above 10, built by hand.
pub fn case_ratio(scale: usize, verbose: bool, problems: &mut Problems) -> Vec<Row> {
    let params = SolverParams::default();
    let mut rows = Vec::new();
    // Four large bubbles each, so that the box stays above 4 R_max down to φ = 0.12.
    let mixes: Vec<(String, Vec<Real>)> = vec![
        (
            "bidisperse 10.5 : 1".into(),
            [vec![10.5; 4], vec![1.0; 60 * scale]].concat(),
        ),
        (
            "tridisperse 10.5 : 2 : 0.7".into(),
            [vec![10.5; 4], vec![2.0; 10 * scale], vec![0.7; 60 * scale]].concat(),
        ),
        (
            "bidisperse 6 : 0.5 (ratio 12)".into(),
            [vec![6.0; 4], vec![0.5; 100 * scale]].concat(),
        ),
    ];
    for (name, radii) in mixes {
        let n = radii.len();
        let label = format!("{name}, N = {n}");
        if verbose {
            println!("  {label}");
        }
        let Some(mut foam) = rsa(&radii, 0.45, 3) else {
            problems.push(format!(
                "{label}: random sequential addition failed (no room, or a bubble too large for the box)"
            ));
            continue;
        };
        let phis: Vec<Real> = [0.4, 0.35, 0.3]
            .into_iter()
            .chain((0..=13).map(|k| 0.25 - 0.01 * k as Real))
            .collect();
        let steps = compress(&mut foam, &phis, &params, problems, verbose);
        let b = judge_brute(&label, &foam, &params, problems);
        let last = steps.last().unwrap();
        rows.push(Row {
            label,
            outcome: format!(
                "{} at φ = {:.3} ({} contacts, Z {:.2}; brute force: {} pairs, grid differs on {}, worst eq. 17 overlap {:.1e})",
                if last.report.converged { "converged".to_string() } else { format!("STOP {}", last.report.stop) },
                last.phi,
                foam.contacts().len(),
                last.z,
                b.pairs,
                b.grid_mismatch,
                b.worst_overlap
            ),
        });
    }
    rows
}

/// N = 2 and 3.
pub fn case_small_n(problems: &mut Problems) -> Vec<Row> {
    let params = SolverParams::default();
    let mut rows = Vec::new();
    // The minimum image needs every diameter below half the box: side > 4 R_max.
    let cases: Vec<(&str, Foam)> = vec![
        (
            "N = 2, apart",
            tiny(&[(1.0, 1.0), (3.0, 3.0)], &[1.0, 1.0], 5.0),
        ),
        (
            "N = 2, touching (d = 2)",
            tiny(&[(1.0, 1.0), (3.0, 1.0)], &[1.0, 1.0], 5.0),
        ),
        (
            "N = 2, overlapping d = 1.9",
            tiny(&[(1.0, 1.0), (2.9, 1.0)], &[1.0, 1.0], 5.0),
        ),
        (
            "N = 2, deep overlap d = 0.5",
            tiny(&[(1.0, 1.0), (1.5, 1.0)], &[1.0, 1.0], 5.0),
        ),
        (
            "N = 2, across the edge, side 4.01",
            tiny(&[(0.1, 0.1), (3.9, 0.1)], &[1.0, 1.0], 4.01),
        ),
        (
            "N = 2, R 1 and 0.1, overlapping",
            tiny(&[(1.0, 1.0), (2.0, 1.0)], &[1.0, 0.1], 4.5),
        ),
        (
            "N = 3, apart",
            tiny(&[(1.0, 1.0), (4.0, 1.0), (2.5, 4.0)], &[1.0, 1.0, 1.0], 6.0),
        ),
        (
            "N = 3, all overlapping",
            tiny(
                &[(1.0, 1.0), (2.5, 1.0), (1.75, 2.2)],
                &[1.0, 1.0, 1.0],
                4.5,
            ),
        ),
        (
            "N = 3, collinear overlap",
            tiny(&[(1.0, 1.0), (2.5, 1.0), (4.0, 1.0)], &[1.0, 1.0, 1.0], 4.5),
        ),
        (
            "N = 3, mixed radii 1.1, 0.9, 0.5",
            tiny(&[(1.0, 1.0), (2.6, 1.2), (1.8, 2.0)], &[1.1, 0.9, 0.5], 4.5),
        ),
    ];
    for (name, mut foam) in cases {
        let phi = foam.liquid_fraction();
        let s = relax_step(&mut foam, phi, &params, problems);
        let b = judge_brute(name, &foam, &params, problems);
        rows.push(Row {
            label: name.into(),
            outcome: format!(
                "{} ({} contacts, {} iters, brute-force worst eq. 17 overlap {:.1e}, φ = {:.3})",
                if s.report.converged {
                    "converged".to_string()
                } else {
                    format!("STOP {}", s.report.stop)
                },
                foam.contacts().len(),
                s.report.iterations,
                b.worst_overlap,
                s.phi
            ),
        });
    }
    // Generated: random_unjammed with 2 and 3 bubbles, then as dense as the box allows.
    for n in [2usize, 3] {
        for cv in [0.0, 0.2] {
            let label = format!("random_unjammed({n}, {cv}, 0.7, 1), compress");
            match random_unjammed(n, cv, 0.7, 1) {
                Ok(mut foam) => {
                    let mut out = Vec::new();
                    for phi in [0.6, 0.5, 0.4, 0.3] {
                        match foam.set_liquid_fraction(phi) {
                            Ok(()) => {
                                let s = relax_step(&mut foam, phi, &params, problems);
                                out.push(format!(
                                    "φ {phi}: {}",
                                    if s.report.converged {
                                        format!("ok, {} contacts", foam.contacts().len())
                                    } else {
                                        format!("STOP {}", s.report.stop)
                                    }
                                ));
                            }
                            Err(e) => {
                                out.push(format!("φ {phi}: refused ({e})"));
                                break;
                            }
                        }
                    }
                    rows.push(Row {
                        label,
                        outcome: out.join("; "),
                    });
                }
                Err(e) => rows.push(Row {
                    label,
                    outcome: format!("refused: {e}"),
                }),
            }
        }
    }
    rows
}

/// A jammed foam kicked and re-relaxed `rounds` times.
pub fn case_kicks(n: usize, rounds: usize, verbose: bool, problems: &mut Problems) -> Vec<Row> {
    let params = SolverParams::default();
    let mut foam = random_unjammed(n, 0.2, 0.25, 11).expect("generator");
    let steps = compress(
        &mut foam,
        &[0.2, 0.17, 0.155, 0.145, 0.14],
        &params,
        problems,
        false,
    );
    let base = steps.last().unwrap().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let (mut converged, mut iters_max, mut stops) = (0usize, 0usize, Vec::new());
    let (mut e_min, mut e_max) = (Real::INFINITY, Real::NEG_INFINITY);
    let t = Instant::now();
    for k in 0..rounds {
        let kicked: Vec<Vec2> = foam
            .positions()
            .iter()
            .map(|p| {
                let a = rng.random::<Real>() * 2.0 * PI;
                *p + 1e-2 * Vec2::new(a.cos(), a.sin())
            })
            .collect();
        foam.set_positions(&kicked);
        let s = relax_step(&mut foam, 0.14, &params, problems);
        if verbose {
            println!("    kick {k}: {}", describe(&s));
        }
        iters_max = iters_max.max(s.report.iterations);
        if s.report.converged {
            converged += 1;
            e_min = e_min.min(s.energy);
            e_max = e_max.max(s.energy);
        } else {
            stops.push(format!("kick {k}: {}", s.report.stop));
        }
    }
    let label = format!("N = {n}, CV 0.2, φ = 0.14, {rounds} kicks of 1e-2 R0");
    let mut outcome = format!(
        "start {}; {converged}/{rounds} re-relaxations converged (max {iters_max} iters, {:.1} s), ε {:.4e} … {:.4e} (start {:.4e})",
        if base.report.converged { "converged" } else { "NOT converged" },
        t.elapsed().as_secs_f64(),
        e_min,
        e_max,
        base.energy
    );
    if !stops.is_empty() {
        outcome.push_str(&format!("; stops: {}", stops.join("; ")));
    }
    vec![Row { label, outcome }]
}

/// One foam of `n` bubbles compressed to φ = 0.14.
pub fn case_huge(n: usize, problems: &mut Problems) -> Vec<Row> {
    let params = SolverParams::default();
    let t = Instant::now();
    println!("  generating random_unjammed({n}, 0.2, 0.25, 1) ...");
    let mut foam = match random_unjammed(n, 0.2, 0.25, 1) {
        Ok(f) => f,
        Err(e) => {
            problems.push(format!("random_unjammed: {e}"));
            return vec![];
        }
    };
    let gen = t.elapsed().as_secs_f64();
    println!("  generated in {gen:.1} s");
    let steps = compress(
        &mut foam,
        &[0.2, 0.17, 0.155, 0.145, 0.14],
        &params,
        problems,
        true,
    );
    let total = t.elapsed().as_secs_f64();
    let last = steps.last().unwrap();
    let per_step: Vec<String> = steps
        .iter()
        .map(|s| {
            format!(
                "φ {}: {} iters {:.0} s{}",
                s.phi,
                s.report.iterations,
                s.seconds,
                if s.report.converged {
                    String::new()
                } else {
                    format!(" STOP {}", s.report.stop)
                }
            )
        })
        .collect();
    vec![Row {
        label: format!("N = {n}, CV 0.2"),
        outcome: format!(
            "{} at φ = {:.3} (ε {:.4e}, Z {:.3}); generation {gen:.0} s, total {total:.0} s; {}",
            if last.report.converged {
                "converged".to_string()
            } else {
                format!("STOP {}", last.report.stop)
            },
            last.phi,
            last.energy,
            last.z,
            per_step.join(", ")
        ),
    }]
}

fn arg_value(args: &[String], name: &str, default: usize) -> usize {
    args.iter()
        .position(|a| a == name)
        .and_then(|k| args.get(k + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let case = args.first().map(String::as_str).unwrap_or("help");
    let verbose = !args.iter().any(|a| a == "--quiet");
    let mut problems = Problems::new();
    let t = Instant::now();
    let run = |name: &str, problems: &mut Problems| {
        println!("== {name}");
        let rows = match name {
            "phi-down" => case_phi_down(
                &[30, 100],
                &[0.12, 0.2],
                &[1, 2, 3],
                0.08,
                true,
                verbose,
                problems,
            ),
            "polydisperse" => case_polydisperse(100, &[0.3, 0.4, 0.5], verbose, problems),
            "ratio" => case_ratio(4, verbose, problems),
            "small-n" => case_small_n(problems),
            "kicks" => case_kicks(100, arg_value(&args, "--rounds", 50), verbose, problems),
            "huge" => case_huge(arg_value(&args, "--n", 100_000), problems),
            other => {
                eprintln!("unknown case {other:?}: phi-down, polydisperse, ratio, small-n, kicks, huge, all");
                std::process::exit(2);
            }
        };
        print_rows(&rows);
    };
    if case == "help" || case == "--help" {
        println!("cases: phi-down, polydisperse, ratio, small-n, kicks [--rounds 50], huge [--n 100000], all");
        return;
    }
    if case == "all" {
        for name in ["small-n", "ratio", "polydisperse", "kicks", "phi-down"] {
            run(name, &mut problems);
        }
    } else {
        run(case, &mut problems);
    }
    println!("== {:.1} s", t.elapsed().as_secs_f64());
    if problems.is_empty() {
        println!("no problems: no panic, no NaN, a reason for every stop");
    } else {
        println!("PROBLEMS:");
        for p in &problems {
            println!("  {p}");
        }
        std::process::exit(1);
    }
}
