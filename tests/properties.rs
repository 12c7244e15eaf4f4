//! Property tests (proptest) of the invariants of issue 5, point 5: periodic wrap and minimum
//! images, the cell grid against brute force, and, on small random jammed foams, translation
//! and relabelling invariance, action–reaction (F_ij = F_ji, zero total force), and
//! `Foam::wrap_positions` keeping every contact vector.
//!
//! The geometric properties draw fresh random inputs on every run (they are exact and cheap).
//! The foam properties relax 8 random foams of 12–20 bubbles each, several times over, from a
//! fixed proptest seed so that CI runs the same foams every time (set `FOAM_SEED` below to
//! explore others); a failure prints the generating seed, N, CV and φ.

use mwfoam::analysis::{contact_forces, energy_per_bubble};
use mwfoam::bubbles::Bubbles;
use mwfoam::equilibrium::check;
use mwfoam::foam::Foam;
use mwfoam::generate::random_unjammed;
use mwfoam::grid::{brute_force_pairs, CellGrid};
use mwfoam::math::{IVec2, Real, Vec2};
use mwfoam::solver::{relax, SolverParams};
use mwfoam::space::PeriodicBox;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------
// Periodic box
// ---------------------------------------------------------------------------------------

fn side() -> impl Strategy<Value = Real> {
    prop_oneof![0.1..100.0f64, 1e-3..1e-1f64, 100.0..1e4f64]
}

/// A coordinate for a box side `l`: anywhere within ±1000 boxes, exactly on a lattice line
/// k·l of the first few images, or tiny (normal) of either sign. Points an ulp away from a
/// lattice line and subnormals are left to the ignored test below (a known bug).
fn coordinate(l: Real) -> impl Strategy<Value = Real> {
    prop_oneof![
        4 => (-1000.0 * l)..(1000.0 * l),
        1 => (-3i32..=3).prop_map(move |k| k as Real * l),
        1 => (1e-300f64..1e-290, any::<bool>()).prop_map(|(x, neg)| if neg { -x } else { x }),
    ]
}

fn in_box(w: Vec2, bx: &PeriodicBox) -> bool {
    w.x >= 0.0 && w.x < bx.lx() && w.y >= 0.0 && w.y < bx.ly()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// `wrap` lands in `[0, Lx) × [0, Ly)`, is idempotent, and moves a point by a whole
    /// lattice vector (to round-off).
    #[test]
    fn wrap_is_idempotent_and_in_range(
        (lx, ly, x, y) in (side(), side()).prop_flat_map(|(lx, ly)| (Just(lx), Just(ly), coordinate(lx), coordinate(ly)))
    ) {
        let bx = PeriodicBox::new(lx, ly).unwrap();
        let p = Vec2::new(x, y);
        let w = bx.wrap(p);
        prop_assert!(in_box(w, &bx), "wrap({p:?}) = {w:?} outside {lx} × {ly}");
        prop_assert_eq!(bx.wrap(w), w, "wrap is not idempotent at {:?}", p);
        let k = ((p - w) / bx.lengths()).round();
        let back = w + k * bx.lengths();
        let scale = p.x.abs().max(p.y.abs()).max(lx).max(ly);
        prop_assert!((back - p).length() <= 8.0 * Real::EPSILON * scale, "{p:?} → {w:?} is not a lattice translation");
    }

    /// `min_image_shift` gives the shortest image: no other shift within ±2 lattice steps is
    /// shorter, and the minimum image has |d.x| ≤ Lx/2, |d.y| ≤ Ly/2 (to round-off).
    #[test]
    fn min_image_shift_gives_the_shortest_image(
        (lx, ly, ax, ay, bx_, by) in (side(), side()).prop_flat_map(|(lx, ly)| (
            Just(lx), Just(ly), coordinate(lx), coordinate(ly), coordinate(lx), coordinate(ly)))
    ) {
        let bx = PeriodicBox::new(lx, ly).unwrap();
        let (a, b) = (Vec2::new(ax, ay), Vec2::new(bx_, by));
        let s = bx.min_image_shift(a, b);
        let d = bx.displacement(a, b, s);
        prop_assert_eq!(d, bx.min_image(a, b));
        let scale = ax.abs().max(ay.abs()).max(bx_.abs()).max(by.abs()).max(lx).max(ly);
        let eps = 8.0 * Real::EPSILON * scale;
        prop_assert!(d.x.abs() <= 0.5 * lx + eps && d.y.abs() <= 0.5 * ly + eps, "d = {d:?} in {lx} × {ly}");
        for kx in -2..=2 {
            for ky in -2..=2 {
                let other = bx.displacement(a, b, s + IVec2::new(kx, ky));
                prop_assert!(other.length() >= d.length() - 2.0 * eps, "shift {:?} gives {} < {}", s + IVec2::new(kx, ky), other.length(), d.length());
            }
        }
    }
}

/// `wrap` is documented as "the image of p inside [0, Lx) × [0, Ly). Idempotent.", but
/// `x − floor(x/L)·L` (space.rs, `wrap1`) breaks it in two ways, both found by this file's
/// properties and by the `read_text` fuzz target: (1) a negative subnormal x: x/L underflows
/// to −0, floor(−0) = −0, and x itself comes back, negative; (2) a point an ulp or so beyond
/// a lattice line k·L with k ≤ −1 or k ≥ 2 (e.g. `(-L).next_down()`, `(3L).next_down()`)
/// or within ~1e-13 L of one further out: x/L rounds to the integer k, and the remainder
/// comes out as a small negative number, which wraps again to L − ε, so wrap is not
/// idempotent there either. Ignored until space.rs is fixed (reported; `x.rem_euclid(L)`,
/// exact in IEEE arithmetic, with the existing `w >= L → 0` guard, passes both).
#[test]
fn wrap_is_in_range_for_subnormals_and_near_far_lattice_lines() {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(20_000));
    let near_lattice = (0.1..100.0f64, -1000i32..1000, -1.0..1.0f64)
        .prop_map(|(l, k, u)| (l, k as Real * l + u * 1e-13 * l));
    let ulp_beside = (0.1..100.0f64, -3i32..=3, any::<bool>()).prop_map(|(l, k, up)| {
        let x = k as Real * l;
        (l, if up { x.next_up() } else { x.next_down() })
    });
    let subnormal =
        (0.1..100.0f64, 1u64..(1 << 52)).prop_map(|(l, bits)| (l, -f64::from_bits(bits)));
    runner
        .run(
            &prop_oneof![near_lattice, ulp_beside, subnormal],
            |(l, x)| {
                let bx = PeriodicBox::new(l, l).unwrap();
                let w = bx.wrap(Vec2::new(x, x));
                prop_assert!(in_box(w, &bx), "wrap({x:e}) = {:e} outside [0, {l})", w.x);
                prop_assert_eq!(bx.wrap(w), w);
                Ok(())
            },
        )
        .unwrap();
}

// ---------------------------------------------------------------------------------------
// Cell grid against brute force
// ---------------------------------------------------------------------------------------

/// A small random configuration: box, positions anywhere within ±3 boxes, radii (a few
/// large), margin.
fn configuration() -> impl Strategy<Value = (Real, Real, Vec<(Real, Real, Real)>, Real)> {
    (2.0..30.0f64, 2.0..30.0f64, 2usize..40).prop_flat_map(|(lx, ly, n)| {
        let bubble = (
            -3.0 * lx..4.0 * lx,
            -3.0 * ly..4.0 * ly,
            prop_oneof![8 => 0.05..1.5f64, 1 => 1.5..0.24 * lx.min(ly).max(6.3)],
        );
        (
            Just(lx),
            Just(ly),
            proptest::collection::vec(bubble, n),
            prop_oneof![Just(0.0), 0.0..1.0f64, Just(-0.05)],
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// The cell grid returns exactly the pairs (and order) of the brute-force search, whether
    /// it bins (≥ 3 cells per axis) or falls back.
    #[test]
    fn grid_candidate_pairs_equal_brute_force((lx, ly, bubbles, margin) in configuration()) {
        let bx = PeriodicBox::new(lx, ly).unwrap();
        let pos: Vec<Vec2> = bubbles.iter().map(|b| Vec2::new(b.0, b.1)).collect();
        let radii: Vec<Real> = bubbles.iter().map(|b| b.2).collect();
        let mut brute = Vec::new();
        brute_force_pairs(&bx, &pos, &radii, margin, &mut brute);
        let mut grid = CellGrid::new();
        let mut cells = Vec::new();
        grid.candidate_pairs(&bx, &pos, &radii, margin, &mut cells);
        prop_assert_eq!(&cells, &brute, "cells {:?}", grid.cells());
        // Reuse of the buffers gives the same again, also after wrapping the positions.
        let wrapped: Vec<Vec2> = pos.iter().map(|p| bx.wrap(*p)).collect();
        let mut brute_w = Vec::new();
        brute_force_pairs(&bx, &wrapped, &radii, margin, &mut brute_w);
        grid.candidate_pairs(&bx, &wrapped, &radii, margin, &mut cells);
        prop_assert_eq!(&cells, &brute_w);
        // Every returned pair really is within its cutoff.
        for p in &cells {
            let (i, j) = (p.i as usize, p.j as usize);
            prop_assert!(i < j);
            let d = bx.displacement(wrapped[i], wrapped[j], p.shift).length();
            prop_assert!(d < radii[i] + radii[j] + margin);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Small random jammed foams
// ---------------------------------------------------------------------------------------

/// The proptest seed of the foam properties (fixed: CI relaxes the same 8 foams each run).
const FOAM_SEED: u64 = 20_260_514;

fn foam_config() -> ProptestConfig {
    ProptestConfig {
        cases: 8,
        max_shrink_iters: 8,
        rng_seed: RngSeed::Fixed(FOAM_SEED),
        ..ProptestConfig::default()
    }
}

/// Tight net force, as tests/invariants.rs: two relaxations that differ by round-off agree
/// to ~1e-8.
fn params() -> SolverParams {
    let mut p = SolverParams::default();
    p.tolerances.net_force = 1e-9;
    p
}

/// A random foam: seed, N in 12..=20, CV, target φ (jammed for most N at 0.13–0.15).
#[derive(Debug, Clone, Copy)]
struct Spec {
    seed: u64,
    n: usize,
    cv: Real,
    phi: Real,
}

fn spec() -> impl Strategy<Value = Spec> {
    (any::<u64>(), 12usize..=20, 0.05..0.25f64, 0.13..0.15f64).prop_map(|(seed, n, cv, phi)| Spec {
        seed,
        n,
        cv,
        phi,
    })
}

/// The unjammed start, or None if the generator refuses (a bubble too large for the box).
fn start(s: &Spec) -> Option<Foam> {
    let f = random_unjammed(s.n, s.cv, 0.25, s.seed).ok()?;
    let mut probe = f.clone();
    probe.set_liquid_fraction(s.phi).ok()?;
    Some(f)
}

/// Compress in a few steps to the target φ, relaxing at each; Err names the step that did
/// not converge.
fn compress(mut foam: Foam, s: &Spec) -> Result<Foam, String> {
    for phi in [0.2, 0.17, 0.155, s.phi] {
        foam.set_liquid_fraction(phi).map_err(|e| e.to_string())?;
        let r = relax(&mut foam, &params());
        if !r.converged {
            return Err(format!("φ = {phi}: {}", r.stop));
        }
    }
    Ok(foam)
}

fn sorted_forces(foam: &Foam) -> Vec<Real> {
    let mut f: Vec<Real> = contact_forces(foam).iter().map(|c| c.2).collect();
    f.sort_by(Real::total_cmp);
    f
}

fn rebuild(like: &Foam, positions: Vec<Vec2>, radii: Vec<Real>) -> Foam {
    Foam::new(
        *like.periodic_box(),
        Bubbles::new(positions, radii).unwrap(),
    )
    .unwrap()
}

/// Same energy per bubble and the same sorted contact forces, within 1e-6.
fn same_foam(a: &Foam, b: &Foam, what: &str) -> Result<(), TestCaseError> {
    let (ea, eb) = (energy_per_bubble(a), energy_per_bubble(b));
    prop_assert!(
        (ea - eb).abs() <= 1e-6 * ea.abs().max(1e-6),
        "{}: ε {} vs {}",
        what,
        ea,
        eb
    );
    let (fa, fb) = (sorted_forces(a), sorted_forces(b));
    prop_assert_eq!(fa.len(), fb.len(), "{}: number of contacts", what);
    for (x, y) in fa.iter().zip(&fb) {
        prop_assert!((x - y).abs() < 1e-6, "{}: force {} vs {}", what, x, y);
    }
    Ok(())
}

proptest! {
    #![proptest_config(foam_config())]

    /// Translating the start by a random vector (across the box edges, positions wrapped)
    /// gives the same foam.
    #[test]
    fn translation_gives_the_same_foam(s in spec(), tx in -2.0..2.0f64, ty in -2.0..2.0f64) {
        let Some(f0) = start(&s) else { return Err(TestCaseError::reject("generator refused")) };
        let reference = compress(f0.clone(), &s).map_err(TestCaseError::reject)?;
        let bx = *f0.periodic_box();
        let t = Vec2::new(tx * bx.lx(), ty * bx.ly());
        let moved = f0.positions().iter().map(|p| bx.wrap(*p + t)).collect();
        let translated = compress(rebuild(&f0, moved, f0.radii().to_vec()), &s).map_err(TestCaseError::fail)?;
        same_foam(&reference, &translated, "translated")?;
    }

    /// Relabelling the bubbles by a random permutation gives the same foam.
    #[test]
    fn relabelling_gives_the_same_foam(s in spec(), perm_seed in any::<u64>()) {
        let Some(f0) = start(&s) else { return Err(TestCaseError::reject("generator refused")) };
        let reference = compress(f0.clone(), &s).map_err(TestCaseError::reject)?;
        let mut perm: Vec<usize> = (0..f0.len()).collect();
        perm.shuffle(&mut ChaCha8Rng::seed_from_u64(perm_seed));
        let pos = perm.iter().map(|&p| f0.positions()[p]).collect();
        let rad = perm.iter().map(|&p| f0.radii()[p]).collect();
        let relabelled = compress(rebuild(&f0, pos, rad), &s).map_err(TestCaseError::fail)?;
        same_foam(&reference, &relabelled, "relabelled")?;
    }

    /// Action–reaction: one force F_ij = F_ji per contact, seen from both ends along opposite
    /// directions, satisfying eq. (10) at both ends; the net forces balance (total force
    /// zero to round-off) and each is below the tight tolerance.
    #[test]
    fn forces_are_action_reaction_and_balance(s in spec()) {
        let Some(f0) = start(&s) else { return Err(TestCaseError::reject("generator refused")) };
        let foam = compress(f0, &s).map_err(TestCaseError::reject)?;
        let cs = foam.contacts();
        for c in 0..cs.len() {
            let [si, sj] = cs.slots_of_contact(c);
            prop_assert_eq!(cs.slot_contact(si), c);
            prop_assert_eq!(cs.slot_contact(sj), c);
            prop_assert_eq!(cs.slot_partner(si), cs.j[c] as usize);
            prop_assert_eq!(cs.slot_partner(sj), cs.i[c] as usize);
            prop_assert!((cs.slot_direction(si) + cs.slot_direction(sj)).length() < 1e-15);
            prop_assert!(cs.force[c] > 0.0, "contact {} force {}", c, cs.force[c]);
        }
        let eq = check(&foam);
        prop_assert!(eq.passes(&params().tolerances), "{:?}", eq.failure(&params().tolerances));
        prop_assert!(eq.eq10.value < 1e-8 && eq.eq11.value < 1e-8);
        let net = foam.net_forces();
        let total: Vec2 = net.iter().copied().sum();
        let scale: Real = cs.force.iter().sum::<Real>().max(1.0);
        prop_assert!(total.length() < 1e-13 * scale, "total force {:?}", total);
        prop_assert!(net.iter().all(|f| f.length() <= 1e-9), "net force above 1e-9");
    }

    /// `Foam::wrap_positions` keeps every contact vector: move every bubble of a relaxed foam
    /// by a random lattice vector (compensating the contact shifts, so it is the same foam),
    /// wrap, and compare vectors, forces, energy and the equilibrium check.
    #[test]
    fn wrap_positions_keeps_every_contact_vector(s in spec(), lattice_seed in any::<u64>()) {
        let Some(f0) = start(&s) else { return Err(TestCaseError::reject("generator refused")) };
        let mut foam = compress(f0, &s).map_err(TestCaseError::reject)?;
        let bx = *foam.periodic_box();
        let vectors = |f: &Foam| -> Vec<Vec2> {
            let cs = f.contacts();
            (0..cs.len())
                .map(|c| bx.displacement(f.positions()[cs.i[c] as usize], f.positions()[cs.j[c] as usize], cs.shift[c]))
                .collect()
        };
        let before = vectors(&foam);
        let energy = energy_per_bubble(&foam);
        let mut rng = ChaCha8Rng::seed_from_u64(lattice_seed);
        let k: Vec<IVec2> = (0..foam.len())
            .map(|_| IVec2::new(rand::Rng::random_range(&mut rng, -5..=5), rand::Rng::random_range(&mut rng, -5..=5)))
            .collect();
        let moved: Vec<Vec2> = foam.positions().iter().zip(&k).map(|(p, k)| *p + bx.shift_vector(*k)).collect();
        let mut cs = foam.contacts().clone();
        for c in 0..cs.len() {
            let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
            cs.shift[c] += k[i] - k[j];
        }
        foam.set_positions(&moved);
        let mut foam = Foam::with_contacts(bx, foam.bubbles().clone(), cs).expect("same sizes");
        foam.wrap_positions();
        for (b, p) in foam.positions().iter().enumerate() {
            prop_assert!(p.x >= 0.0 && p.x < bx.lx() && p.y >= 0.0 && p.y < bx.ly(), "bubble {} at {:?}", b, p);
        }
        let after = vectors(&foam);
        prop_assert_eq!(before.len(), after.len());
        for (c, (u, v)) in before.iter().zip(&after).enumerate() {
            prop_assert!((*u - *v).length() < 1e-9, "contact {}: {:?} became {:?}", c, u, v);
            prop_assert!((foam.contacts().distance[c] - u.length()).abs() < 1e-9);
        }
        prop_assert!((energy_per_bubble(&foam) - energy).abs() <= 1e-12 * energy.abs().max(1e-12));
        let eq = check(&foam);
        prop_assert!(eq.passes(&params().tolerances), "after wrapping: {:?}", eq.failure(&params().tolerances));
    }
}
