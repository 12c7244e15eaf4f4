//! `generate`: boxes of any aspect ratio, packings at the jamming point by the protocol of
//! O'Hern, Silbert, Liu & Nagel, PRE 68, 011306 (2003), and soft-disk packings at a given φ.
//!
//! The soft-disk energy, contacts and rattlers are recomputed here by brute force over all
//! pairs (minimum image), independently of the library's neighbour search.

use mwfoam::equilibrium::{check, Tolerances};
use mwfoam::foam::{Foam, FoamError};
use mwfoam::generate::{
    jammed_packing, random_unjammed, random_unjammed_in, soft_disk_minimise, soft_disk_packing_in,
    GenerateError, JammedPacking, JammingProtocol, SoftDiskStop, PACKING_FORCE_TOLERANCE,
};
use mwfoam::math::{Real, Vec2};
use mwfoam::solver::{relax, SolverParams, StopReason};
use mwfoam::space::PeriodicBox;
use std::f64::consts::PI;

use std::process::Command;

mod common;
use common::Scratch;

const BIN: &str = env!("CARGO_BIN_EXE_mwfoam");

/// The protocol's threshold: a minimised state with V/N above it is jammed (O'Hern et al.).
const THRESHOLD: Real = 1e-16;

/// Σ over pairs of ½ (1 − d/σ)² for d < σ = R_i + R_j, minimum image, divided by N
/// (O'Hern et al. 2003, eq. 1 with ε = 1), and the overlapping pairs.
fn brute_energy(bx: &PeriodicBox, pos: &[Vec2], radii: &[Real]) -> (Real, Vec<(usize, usize)>) {
    let mut e = 0.0;
    let mut contacts = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let d = bx.min_image(pos[i], pos[j]).length();
            let sigma = radii[i] + radii[j];
            if d < sigma {
                e += 0.5 * (1.0 - d / sigma).powi(2);
                contacts.push((i, j));
            }
        }
    }
    (e / pos.len() as Real, contacts)
}

/// Packing fraction Σπr²/(Lx Ly).
fn packing(f: &Foam) -> Real {
    f.radii().iter().map(|r| PI * r * r).sum::<Real>() / f.periodic_box().area()
}

/// The foam's box and centres scaled affinely to packing fraction `target`.
fn rescaled(f: &Foam, target: Real) -> (PeriodicBox, Vec<Vec2>) {
    let s = (packing(f) / target).sqrt();
    let bx = f.periodic_box().scaled(s);
    (bx, f.positions().iter().map(|p| *p * s).collect())
}

fn jammed(n: usize, aspect: Real, seed: u64) -> JammedPacking {
    jammed_packing(n, 0.2, aspect, seed, &JammingProtocol::default())
        .unwrap_or_else(|e| panic!("jammed_packing({n}, 0.2, {aspect}, {seed}): {e}"))
}

#[test]
fn aspect_ratio_sets_the_box_and_keeps_phi_exact_without_overlaps() {
    for (aspect, seed) in [(2.5, 1), (0.4, 2), (1.7, 3)] {
        let phi = 0.2;
        let f = random_unjammed_in(60, 0.2, phi, aspect, seed).unwrap();
        let bx = f.periodic_box();
        let area = f.bubbles().disk_area() / (1.0 - phi);
        // Lx = √(A·area), Ly = √(area/A).
        assert!(((bx.lx() / bx.ly()) / aspect - 1.0).abs() < 1e-12, "{bx:?}");
        assert!((bx.lx() - (aspect * area).sqrt()).abs() < 1e-12 * bx.lx());
        assert!((bx.ly() - (area / aspect).sqrt()).abs() < 1e-12 * bx.ly());
        assert!((f.liquid_fraction() - phi).abs() < 1e-12);
        let (e, contacts) = brute_energy(bx, f.positions(), f.radii());
        assert!(
            contacts.is_empty() && e == 0.0,
            "{} overlaps",
            contacts.len()
        );
        // Every centre inside the box, spread over all of it (not only a square corner).
        let p = f.positions();
        assert!(p
            .iter()
            .all(|p| p.x >= 0.0 && p.x < bx.lx() && p.y >= 0.0 && p.y < bx.ly()));
        let max_x = p.iter().map(|p| p.x).fold(0.0, Real::max);
        let max_y = p.iter().map(|p| p.y).fold(0.0, Real::max);
        assert!(
            max_x > 0.8 * bx.lx() && max_y > 0.8 * bx.ly(),
            "{max_x} {max_y} {bx:?}"
        );
    }
}

#[test]
fn aspect_one_is_bit_for_bit_the_square_generator() {
    let a = random_unjammed(40, 0.2, 0.2, 9).unwrap();
    let b = random_unjammed_in(40, 0.2, 0.2, 1.0, 9).unwrap();
    assert_eq!(a, b);
}

#[test]
fn bad_aspect_ratios_and_boxes_too_narrow_are_refused() {
    for a in [0.05, 0.0999, 10.01, 50.0, Real::NAN, -1.0] {
        assert_eq!(
            random_unjammed_in(40, 0.2, 0.2, a, 1)
                .unwrap_err()
                .to_string(),
            GenerateError::BadAspect(a).to_string()
        );
        assert!(matches!(
            jammed_packing(40, 0.2, a, 1, &JammingProtocol::default()),
            Err(GenerateError::BadAspect(_))
        ));
    }
    // 12 bubbles in a box 10 times wider than high: Ly ≈ 2.2 R0, below two diameters.
    let e = random_unjammed_in(12, 0.2, 0.2, 10.0, 1).unwrap_err();
    assert!(
        matches!(e, GenerateError::Foam(FoamError::BubbleTooLarge { .. })),
        "{e}"
    );
    let e = jammed_packing(12, 0.2, 10.0, 1, &JammingProtocol::default()).unwrap_err();
    assert!(
        matches!(e, GenerateError::Foam(FoamError::BubbleTooLarge { .. })),
        "{e}"
    );
}

/// φ_J of small packings lies in a physical window.
///
/// O'Hern et al. (2003) find φ_J → 0.842 ± 0.003 for N → ∞ (2D, bidisperse 1:1.4, radius CV
/// ≈ 0.17, close to our 0.2); for finite N the distribution of φ_J is shifted slightly below
/// and broadened, with a width falling as a power of N that is of order 0.01 at N ≈ 64
/// (their figs. 9–10; 30 packings of ours at N = 64 have a sample deviation of 0.007,
/// docs/generate.md). 0.80–0.88 is ±0.04 around 0.84, several widths: a packing outside
/// it is not at the jamming point of a disordered disk packing (hexagonal order would push
/// it towards 0.907, a stuck minimiser or a loose state below 0.80).
#[test]
fn jammed_packing_fraction_is_physical() {
    for seed in 1..=3 {
        let j = jammed(64, 1.0, seed);
        let phi_j = packing(&j.foam);
        assert!((0.80..=0.88).contains(&phi_j), "seed {seed}: φ_J = {phi_j}");
        assert_eq!(j.stats.packing_fraction, phi_j);
        assert!((j.foam.liquid_fraction() - (1.0 - phi_j)).abs() < 1e-14);
        // The bracket: the last unjammed state lies just below, within the final step.
        let gap = j.stats.packing_fraction - j.stats.packing_unjammed;
        assert!(gap > 0.0 && gap < 2e-6, "seed {seed}: bracket {gap}");
        assert!((j.foam.bubbles().polydispersity_cv() - 0.2).abs() < 1e-12);
    }
}

/// Mechanically at the threshold: the packing itself is (barely) jammed, 1e-4 denser it is
/// jammed after minimisation, 1e-4 looser its energy vanishes.
#[test]
fn jammed_packing_is_at_the_jamming_threshold() {
    let protocol = JammingProtocol::default();
    for seed in [1, 2] {
        let j = jammed(64, 1.0, seed);
        let f = &j.foam;
        let phi_j = packing(f);
        let (e, contacts) = brute_energy(f.periodic_box(), f.positions(), f.radii());
        assert!(e > THRESHOLD, "seed {seed}: V/N = {e} at φ_J");
        assert!((e / j.stats.energy_per_particle - 1.0).abs() < 1e-9);
        assert_eq!(contacts.len(), j.stats.contacts);
        // Barely jammed: overlaps far below the 1e-3 R0 gap of the unjammed generator.
        assert!(j.stats.max_overlap > 0.0 && j.stats.max_overlap < 1e-5);

        let (bx, mut pos) = rescaled(f, phi_j + 1e-4);
        let m = soft_disk_minimise(&bx, &mut pos, f.radii(), &protocol).unwrap();
        let (e_up, c_up) = brute_energy(&bx, &pos, f.radii());
        assert!(m.jammed && m.stop == SoftDiskStop::ForceBalanced, "{m:?}");
        // V ∝ (φ − φ_J)² above jamming (O'Hern et al., eq. 5 with α = 2): 1e-4 is ~100 times
        // further from φ_J than the packing itself, so V/N grows by orders of magnitude.
        assert!(
            e_up > 100.0 * e && !c_up.is_empty(),
            "seed {seed}: V/N = {e_up}"
        );

        let (bx, mut pos) = rescaled(f, phi_j - 1e-4);
        let m = soft_disk_minimise(&bx, &mut pos, f.radii(), &protocol).unwrap();
        let (e_down, _) = brute_energy(&bx, &pos, f.radii());
        assert!(!m.jammed, "seed {seed}: {m:?}");
        assert!(e_down <= THRESHOLD, "seed {seed}: V/N = {e_down} below φ_J");
    }
}

/// At the jamming threshold a packing is isostatic plus one: N_c = d(N' − 1) + 1 contacts
/// among the N' non-rattlers in a periodic box (Goodrich, Liu & Nagel, PRL 109, 095704
/// (2012)); O'Hern et al. (2003) find Z → 2d at φ_J. Rattlers (fewer than d + 1 = 3
/// contacts) are removed recursively. All 30 packings of N = 64 measured for
/// docs/generate.md are isostatic plus one; at N = 1024, where a contact more often closes
/// within the last 1e-6 of φ, one of three had one contact more.
#[test]
fn jammed_packing_is_isostatic_plus_one() {
    for seed in 1..=3 {
        let j = jammed(64, 1.0, seed);
        let f = &j.foam;
        let (_, contacts) = brute_energy(f.periodic_box(), f.positions(), f.radii());
        let n = f.len();
        let mut alive = vec![true; n];
        loop {
            let mut degree = vec![0; n];
            for &(a, b) in &contacts {
                if alive[a] && alive[b] {
                    degree[a] += 1;
                    degree[b] += 1;
                }
            }
            let drop: Vec<usize> = (0..n).filter(|&k| alive[k] && degree[k] < 3).collect();
            if drop.is_empty() {
                break;
            }
            drop.into_iter().for_each(|k| alive[k] = false);
        }
        let live = alive.iter().filter(|a| **a).count();
        let nc = contacts
            .iter()
            .filter(|(a, b)| alive[*a] && alive[*b])
            .count();
        assert!(live > n / 2, "seed {seed}: {live} non-rattlers of {n}");
        assert_eq!(nc, 2 * (live - 1) + 1, "seed {seed}: {live} non-rattlers");
        assert_eq!(
            (n - live, nc),
            (j.stats.rattlers, j.stats.contacts_nonrattler)
        );
    }
}

#[test]
fn jammed_packing_is_deterministic_and_depends_on_the_seed() {
    let a = jammed(40, 1.0, 5);
    let b = jammed(40, 1.0, 5);
    assert_eq!(a, b);
    let c = jammed(40, 1.0, 6);
    assert_ne!(a.foam.radii(), c.foam.radii());
    assert_ne!(a.stats.packing_fraction, c.stats.packing_fraction);
}

#[test]
fn jammed_packing_in_a_rectangular_box() {
    let j = jammed(60, 2.0, 4);
    let bx = j.foam.periodic_box();
    assert!(((bx.lx() / bx.ly()) / 2.0 - 1.0).abs() < 1e-12, "{bx:?}");
    let phi_j = packing(&j.foam);
    // The window of `jammed_packing_fraction_is_physical`.
    assert!((0.80..=0.88).contains(&phi_j), "φ_J = {phi_j}");
    let (e, _) = brute_energy(bx, j.foam.positions(), j.foam.radii());
    assert!(e > THRESHOLD);
}

#[test]
fn bad_protocols_and_stalls_are_errors() {
    let bad = JammingProtocol {
        step_min: 0.1,
        ..JammingProtocol::default()
    };
    assert!(matches!(
        jammed_packing(30, 0.2, 1.0, 1, &bad),
        Err(GenerateError::BadJammingProtocol(_))
    ));
    // A cap of 10 FIRE steps cannot remove the overlaps of a random start: reported.
    let capped = JammingProtocol {
        max_fire_steps: 10,
        ..JammingProtocol::default()
    };
    let e = jammed_packing(30, 0.2, 1.0, 1, &capped).unwrap_err();
    assert!(
        matches!(e, GenerateError::JammingStalled { fire_steps: 10, .. }),
        "{e}"
    );
    assert!(
        e.to_string().contains("did not converge in 10 FIRE steps"),
        "{e}"
    );
    let few = JammingProtocol {
        max_steps: 5,
        ..JammingProtocol::default()
    };
    let e = jammed_packing(30, 0.2, 1.0, 1, &few).unwrap_err();
    assert!(
        matches!(e, GenerateError::JammingBisection { steps: 5, .. }),
        "{e}"
    );
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().expect("run mwfoam")
}

#[test]
fn cli_generate_jammed_writes_a_file_that_relax_reads() {
    let dir = Scratch::new("jammed");
    let xyz = dir.0.join("jammed.xyz");
    let o = run(&[
        "generate",
        "--n",
        "30",
        "--polydispersity",
        "0.2",
        "--jammed",
        "--seed",
        "3",
        "-o",
        xyz.to_str().unwrap(),
    ]);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{log}");
    assert!(
        log.contains("φ_J = ") && log.contains("liquid fraction 1 − φ_J"),
        "{log}"
    );
    // The file is the library's packing, and says how it was made.
    let lib = jammed(30, 1.0, 3);
    let text = std::fs::read_to_string(&xyz).unwrap();
    let comment = text.lines().nth(1).unwrap();
    assert!(comment.contains("generator=jammed_ohern2003"), "{comment}");
    let key = format!(
        "packing_fraction={}",
        mwfoam::io::fmt_real(lib.stats.packing_fraction)
    );
    assert!(comment.contains(&key), "{comment}");
    let read = mwfoam::io::read_xyz(&xyz).unwrap().foam;
    assert!((read.liquid_fraction() - lib.foam.liquid_fraction()).abs() < 1e-14);
    assert_eq!(read.radii(), lib.foam.radii());

    let relaxed = dir.0.join("relaxed.json");
    let o = run(&[
        "relax",
        xyz.to_str().unwrap(),
        "--phi",
        "0.15",
        "-o",
        relaxed.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&relaxed).unwrap()).unwrap();
    assert!(
        (state["phi"].as_f64().unwrap() - 0.15).abs() < 1e-12,
        "{state}"
    );
    assert!(state["converged"].is_boolean());

    // --phi is set by the jamming point: giving it too is a usage error (clap: code 2).
    let o = run(&[
        "generate",
        "--n",
        "30",
        "--polydispersity",
        "0.2",
        "--jammed",
        "--phi",
        "0.2",
        "--seed",
        "3",
        "-o",
        dir.0.join("x.xyz").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--phi"));
}

#[test]
fn cli_generate_honours_the_aspect_ratio() {
    let dir = Scratch::new("aspect");
    let xyz = dir.0.join("wide.xyz");
    let o = run(&[
        "generate",
        "--n",
        "40",
        "--polydispersity",
        "0.2",
        "--phi",
        "0.2",
        "--aspect",
        "2",
        "--seed",
        "1",
        "-o",
        xyz.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let f = mwfoam::io::read_xyz(&xyz).unwrap().foam;
    assert_eq!(f, random_unjammed_in(40, 0.2, 0.2, 2.0, 1).unwrap());
    let o = run(&[
        "generate",
        "--n",
        "40",
        "--polydispersity",
        "0.2",
        "--phi",
        "0.2",
        "--aspect",
        "20",
        "--seed",
        "1",
        "-o",
        dir.0.join("bad.xyz").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("aspect ratio Lx/Ly = 20") && err.contains("[0.1, 10]"),
        "{err}"
    );
}

/// The ensemble check (slow; run with `cargo test --release --test generate -- --ignored`):
/// the mean φ_J of 20 packings of N = 256 disks with CV 0.2 lies within 0.01 of 0.842, the
/// N → ∞ value of O'Hern et al. (2003) for bidisperse disks (0.842 ± 0.003) and of the
/// paper's foams (Dunne et al. 2019: φc ≈ 0.843 ± 0.003 with a polydispersity of 0.21). The
/// margin covers the finite-size shift at N = 256 and the different size distribution;
/// the standard error of 20 packings is about 0.0005.
#[test]
#[ignore]
fn ensemble_mean_packing_fraction_is_near_0_84() {
    let phis: Vec<Real> = (1..=20)
        .map(|s| jammed(256, 1.0, s).stats.packing_fraction)
        .collect();
    let mean = phis.iter().sum::<Real>() / phis.len() as Real;
    assert!((mean - 0.842).abs() < 0.01, "mean φ_J = {mean}: {phis:?}");
}

/// Largest soft-disk net force on a disk, by brute force over all pairs (minimum image):
/// F_i = Σ_j (1 − d/σ)/σ · (x_i − x_j)/d over overlapping pairs (O'Hern et al. eq. 1).
fn brute_max_force(bx: &PeriodicBox, pos: &[Vec2], radii: &[Real]) -> Real {
    let mut force = vec![Vec2::ZERO; pos.len()];
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let d = bx.min_image(pos[i], pos[j]);
            let dist = d.length();
            let sigma = radii[i] + radii[j];
            if dist < sigma {
                let f = (1.0 - dist / sigma) / sigma * d / dist;
                force[i] -= f;
                force[j] += f;
            }
        }
    }
    force.iter().map(|f| f.length()).fold(0.0, Real::max)
}

/// A packing at φ = 0.14, far below the unjammed generator's reach: the bubbles of the
/// unjammed generator for the seed, the box at exactly φ, a soft-disk force balance checked
/// by brute force, jammed (its V/N is ~10¹¹ times the jamming threshold), deterministic.
#[test]
fn soft_disk_packing_is_a_jammed_force_balance_at_the_given_phi() {
    let p = soft_disk_packing_in(300, 0.2, 0.14, 1.0, 5).unwrap();
    let f = &p.foam;
    assert!((f.liquid_fraction() - 0.14).abs() < 1e-12);
    assert_eq!(
        f.radii(),
        random_unjammed(300, 0.2, 0.2, 5).unwrap().radii()
    );
    let force = brute_max_force(f.periodic_box(), f.positions(), f.radii());
    assert!(force <= PACKING_FORCE_TOLERANCE, "largest force {force:e}");
    assert!(
        (force / p.minimum.max_force - 1.0).abs() < 1e-6,
        "{force} vs {:?}",
        p.minimum
    );
    let (e, contacts) = brute_energy(f.periodic_box(), f.positions(), f.radii());
    assert_eq!(contacts.len(), p.contacts);
    assert!(p.minimum.jammed && p.minimum.stop == SoftDiskStop::ForceBalanced);
    assert!(
        e > 1e-6 && (e / p.minimum.energy_per_particle - 1.0).abs() < 1e-9,
        "V/N {e}"
    );
    // Z ≈ 4.4 for disks this far above jamming (O'Hern et al. 2003, fig. 8); rattlers few.
    let z = 2.0 * p.contacts as Real / (300 - p.rattlers) as Real;
    assert!(
        z > 4.0 && z < 5.0 && p.rattlers < 30,
        "Z = {z}, {} rattlers",
        p.rattlers
    );
    assert!(
        p.max_overlap > 0.0 && p.max_overlap < 0.1,
        "{}",
        p.max_overlap
    );

    let again = soft_disk_packing_in(300, 0.2, 0.14, 1.0, 5).unwrap();
    assert_eq!(again.foam.positions(), f.positions());
    let other = soft_disk_packing_in(300, 0.2, 0.14, 1.0, 6).unwrap();
    assert_ne!(other.foam.positions(), f.positions());

    let wide = soft_disk_packing_in(300, 0.2, 0.14, 2.0, 5).unwrap();
    let bx = wide.foam.periodic_box();
    assert!((bx.lx() / bx.ly() - 2.0).abs() < 1e-12);
    assert!((wide.foam.liquid_fraction() - 0.14).abs() < 1e-12);

    // Above jamming the disks all but separate: FIRE stops at the force tolerance, where a
    // pair overlaps by at most ~σ² · 1e-5 ≈ 4e-5 of σ per unbalanced contact.
    let loose = soft_disk_packing_in(100, 0.2, 0.25, 1.0, 5).unwrap();
    let lf = &loose.foam;
    let (e, _) = brute_energy(lf.periodic_box(), lf.positions(), lf.radii());
    assert!(e < 1e-9 && loose.max_overlap < 1e-4, "V/N {e}, {loose:?}");
    assert!(matches!(
        soft_disk_packing_in(100, 0.2, 1.2, 1.0, 5),
        Err(GenerateError::Foam(FoamError::BadLiquidFraction(_)))
    ));
}

/// BENCHMARKS.md ("What to expect") gives the soft-disk steps of the packings it relaxes
/// (`mwfoam generate --n N --polydispersity 0.2 --phi 0.14 --packed --seed 1`): a change of
/// the minimiser's arithmetic (the order of a sum, a fused loop) would change them, and with
/// them every figure measured on those packings.
#[test]
fn the_documented_packings_take_their_documented_soft_disk_steps() {
    for (n, steps) in [(100, 1110), (1000, 6523)] {
        let p = soft_disk_packing_in(n, 0.2, 0.14, 1.0, 1).unwrap();
        assert_eq!(p.minimum.fire_steps, steps, "{n} disks");
        assert_eq!(p.minimum.stop, SoftDiskStop::ForceBalanced);
    }
}

/// The point of the packing: the default solver relaxes it at the same φ to a Morse–Witten
/// equilibrium that passes conditions (A)–(D), re-checked independently; and drier foams are
/// made from the packing at 0.14 in steps of 0.01. Straight from a packing at 0.12 this seed
/// exceeds the validity limit of eq. (10) (a soft-disk overlap Morse–Witten cannot hold;
/// 1 of 3 seeds at N = 200), which is why `relax_at` then relaxes it wetter first
/// (`tests/continuation.rs`).
#[test]
fn soft_disk_packing_relaxes_to_a_checked_equilibrium_at_its_phi() {
    let params = SolverParams::default();
    let relaxed = |foam: &mut Foam, what: &str| {
        let report = relax(foam, &params);
        assert!(report.converged, "{what}: {:?}", report.stop);
        let c = check(foam);
        let tol = Tolerances::default();
        assert!(c.passes(&tol), "{what}: {:?}", c.failure(&tol));
        let contacts = foam.contacts().force.iter().filter(|f| **f > 0.0).count();
        let z = 2.0 * contacts as Real / foam.len() as Real;
        assert!(z > 4.0, "{what}: Z = {z}");
    };
    for phi in [0.14, 0.13] {
        let mut foam = soft_disk_packing_in(200, 0.2, phi, 1.0, 1).unwrap().foam;
        relaxed(&mut foam, &format!("φ = {phi}"));
    }
    let mut foam = soft_disk_packing_in(200, 0.2, 0.12, 1.0, 2).unwrap().foam;
    let report = relax(&mut foam, &params);
    assert!(
        matches!(report.stop, StopReason::ValidityExceeded { .. }),
        "{:?}",
        report.stop
    );
    let mut foam = soft_disk_packing_in(200, 0.2, 0.14, 1.0, 2).unwrap().foam;
    relaxed(&mut foam, "seed 2 at 0.14");
    for phi in [0.13, 0.12] {
        foam.set_liquid_fraction(phi).unwrap();
        relaxed(&mut foam, &format!("seed 2 stepped to {phi}"));
    }
}

#[test]
fn cli_generate_packed_writes_the_library_packing_and_needs_phi() {
    let dir = Scratch::new("packed");
    let xyz = dir.0.join("packed.xyz");
    let args = [
        "generate",
        "--n",
        "120",
        "--polydispersity",
        "0.2",
        "--phi",
        "0.13",
        "--packed",
        "--seed",
        "4",
        "-o",
        xyz.to_str().unwrap(),
    ];
    let o = run(&args);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{log}");
    assert!(
        log.contains("soft disks minimised") && log.contains("relax it"),
        "{log}"
    );
    let lib = soft_disk_packing_in(120, 0.2, 0.13, 1.0, 4).unwrap();
    let text = std::fs::read_to_string(&xyz).unwrap();
    let comment = text.lines().nth(1).unwrap();
    assert!(comment.contains("generator=soft_disk_packing"), "{comment}");
    let key = format!("soft_disk_contacts={}", lib.contacts);
    assert!(comment.contains(&key), "{comment}");
    let read = mwfoam::io::read_xyz(&xyz).unwrap().foam;
    assert_eq!(read.radii(), lib.foam.radii());
    for (a, b) in read.positions().iter().zip(lib.foam.positions()) {
        assert!((*a - *b).length() < 1e-12);
    }
    // --packed needs --phi and excludes --jammed (clap usage errors: code 2).
    let no_phi: Vec<&str> = args
        .iter()
        .copied()
        .filter(|a| *a != "--phi" && *a != "0.13")
        .collect();
    let o = run(&no_phi);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut both = no_phi.clone();
    both.push("--jammed");
    assert_eq!(run(&both).status.code(), Some(2));
    // Without --packed, φ = 0.13 is out of the unjammed generator's reach: the error says
    // so and names --packed.
    let unjammed: Vec<&str> = args.iter().copied().filter(|a| *a != "--packed").collect();
    let o = run(&unjammed);
    let log = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{log}");
    assert!(
        log.contains("too low for an unjammed start") && log.contains("--packed"),
        "{log}"
    );
    assert_eq!(
        std::fs::read_to_string(&xyz).unwrap(),
        text,
        "a failed run kept the file"
    );
}
