//! Invariants of a converged random polydisperse foam (60 bubbles, CV 0.2, φ = 0.14):
//! action–reaction and force balance, translation (across the box edge) and relabelling
//! invariance, periodic images (a 2 × 1 supercell is the same foam), renumbering (a
//! 552-copy supercell, relaxed internally in cell order, comes back in the caller's numbering),
//! and bitwise determinism.

use mwfoam::analysis::{contact_forces, coordination, energy_per_bubble};
use mwfoam::bubbles::Bubbles;
use mwfoam::equilibrium::check;
use mwfoam::foam::Foam;
use mwfoam::generate::random_unjammed;
use mwfoam::math::Vec2;
use mwfoam::morse_witten::{g_between, quadratic_coefficient};
use mwfoam::solver::{relax, SolverParams, RENUMBER_MIN_BUBBLES};
use mwfoam::space::PeriodicBox;
use std::f64::consts::PI;

fn params() -> SolverParams {
    let mut p = SolverParams::default();
    // Tight, so that two runs that differ only by round-off agree to ~1e-8.
    p.tolerances.net_force = 1e-9;
    p
}

/// The protocol: from an unjammed start, compress in a few steps to φ = 0.14.
fn compress(mut foam: Foam) -> Foam {
    for phi in [0.2, 0.17, 0.155, 0.145, 0.14] {
        foam.set_liquid_fraction(phi).unwrap();
        let r = relax(&mut foam, &params());
        assert!(r.converged, "φ = {phi}: {}", r.stop);
    }
    foam
}

fn start() -> Foam {
    random_unjammed(60, 0.2, 0.25, 5).unwrap()
}

fn sorted_forces(foam: &Foam) -> Vec<f64> {
    let mut f: Vec<f64> = contact_forces(foam).iter().map(|c| c.2).collect();
    f.sort_by(f64::total_cmp);
    f
}

fn assert_same_foam(a: &Foam, b: &Foam, what: &str) {
    let (ea, eb) = (energy_per_bubble(a), energy_per_bubble(b));
    assert!(((ea - eb) / ea).abs() < 1e-6, "{what}: ε {ea} vs {eb}");
    assert_eq!(coordination(a).z, coordination(b).z, "{what}: Z");
    assert_eq!(
        coordination(a).z_nonrattler,
        coordination(b).z_nonrattler,
        "{what}: Z without rattlers"
    );
    let (fa, fb) = (sorted_forces(a), sorted_forces(b));
    assert_eq!(fa.len(), fb.len(), "{what}: number of contacts");
    for (x, y) in fa.iter().zip(&fb) {
        assert!((x - y).abs() < 1e-6, "{what}: force {x} vs {y}");
    }
}

fn rebuild(foam: &Foam, positions: Vec<Vec2>, radii: Vec<f64>) -> Foam {
    Foam::new(
        *foam.periodic_box(),
        Bubbles::new(positions, radii).unwrap(),
    )
    .unwrap()
}

#[test]
fn converged_foam_satisfies_action_reaction_and_force_balance() {
    let foam = compress(start());
    let c = check(&foam);
    assert!(
        c.passes(&params().tolerances),
        "{:?}",
        c.failure(&params().tolerances)
    );
    assert!(c.net_force.value < 1e-9);
    assert!(foam.contacts().len() > 60, "the foam must be jammed");
    // Action–reaction: the total force vanishes, and eq. (10) holds on both ends with the
    // one force F_ij = F_ji of each contact.
    let total: Vec2 = foam.net_forces().iter().copied().sum();
    assert!(total.length() < 1e-12);
    let cs = foam.contacts();
    let r = foam.radii();
    for b in 0..foam.len() {
        for s in cs.slots_of(b) {
            let sum: f64 = cs
                .slots_of(b)
                .map(|t| {
                    cs.force[cs.slot_contact(t)]
                        * g_between(cs.slot_direction(s), cs.slot_direction(t))
                })
                .sum();
            let c = cs.slot_contact(s);
            let p = cs.slot_partner(s);
            let x =
                -r[b] * sum / (2.0 * PI) - quadratic_coefficient(r[b], r[p]) * cs.force[c].powi(2);
            assert!((x - cs.slot_deformation(s)).abs() < 1e-12);
        }
    }
}

#[test]
fn translation_across_the_edge_changes_nothing() {
    let reference = compress(start());
    let s = start();
    let bx = *s.periodic_box();
    let t = Vec2::new(0.37 * bx.lx() + 0.123, -0.81 * bx.ly() - 2.5);
    let moved: Vec<Vec2> = s.positions().iter().map(|p| bx.wrap(*p + t)).collect();
    let translated = compress(rebuild(&s, moved, s.radii().to_vec()));
    assert!(
        (0..translated.contacts().len())
            .any(|c| translated.contacts().shift[c] != mwfoam::math::IVec2::ZERO),
        "some contacts must cross the box edge"
    );
    assert_same_foam(&reference, &translated, "translated");
}

#[test]
fn relabelling_changes_nothing() {
    let reference = compress(start());
    let s = start();
    let n = s.len();
    // A fixed permutation: reverse, then interleave.
    let perm: Vec<usize> = (0..n).map(|k| (k * 37 + 11) % n).collect();
    let mut seen = vec![false; n];
    perm.iter().for_each(|&p| seen[p] = true);
    assert!(seen.iter().all(|s| *s), "must be a permutation");
    let pos = perm.iter().map(|&p| s.positions()[p]).collect();
    let rad = perm.iter().map(|&p| s.radii()[p]).collect();
    let relabelled = compress(rebuild(&s, pos, rad));
    assert_same_foam(&reference, &relabelled, "relabelled");
}

#[test]
fn a_supercell_of_periodic_images_is_the_same_foam() {
    let foam = compress(start());
    let bx = *foam.periodic_box();
    let big = PeriodicBox::new(2.0 * bx.lx(), bx.ly()).unwrap();
    let mut pos: Vec<Vec2> = foam.positions().iter().map(|p| bx.wrap(*p)).collect();
    pos.extend(
        foam.positions()
            .iter()
            .map(|p| bx.wrap(*p) + Vec2::new(bx.lx(), 0.0)),
    );
    let mut rad = foam.radii().to_vec();
    rad.extend_from_slice(foam.radii());
    let mut super_foam = Foam::new(big, Bubbles::new(pos, rad).unwrap()).unwrap();
    let report = relax(&mut super_foam, &params());
    assert!(report.converged, "{}", report.stop);
    let (e1, e2) = (energy_per_bubble(&foam), energy_per_bubble(&super_foam));
    assert!(((e1 - e2) / e1).abs() < 1e-6, "ε {e1} vs supercell {e2}");
    assert_eq!(super_foam.contacts().len(), 2 * foam.contacts().len());
    let single = sorted_forces(&foam);
    let double = sorted_forces(&super_foam);
    for (k, f) in single.iter().enumerate() {
        assert!((double[2 * k] - f).abs() < 1e-6 && (double[2 * k + 1] - f).abs() < 1e-6);
    }
}

#[test]
fn the_same_input_gives_the_same_bits() {
    let a = compress(start());
    let b = compress(start());
    assert_eq!(a, b);
    let bits = |f: &Foam| {
        f.positions()
            .iter()
            .map(|p| (p.x.to_bits(), p.y.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
}

/// Σ_c F_c and the degree of every bubble: what a contact network attached to the wrong
/// labels would change.
fn force_sums(foam: &Foam) -> Vec<(f64, usize)> {
    let cs = foam.contacts();
    (0..foam.len())
        .map(|b| {
            let slots = cs.slots_of(b);
            let sum = slots.clone().map(|s| cs.force[cs.slot_contact(s)]).sum();
            (sum, slots.len())
        })
        .collect()
}

#[test]
fn renumbering_moves_nothing_and_is_undone_by_its_inverse() {
    let foam = compress(start());
    let n = foam.len();
    let order: Vec<u32> = (0..n as u32).map(|k| (k * 37 + 11) % n as u32).collect();
    let renumbered = foam.renumbered(&order);
    let (net, net_r) = (foam.net_forces(), renumbered.net_forces());
    let (sums, sums_r) = (force_sums(&foam), force_sums(&renumbered));
    for (k, &old) in order.iter().enumerate() {
        let old = old as usize;
        assert_eq!(renumbered.positions()[k], foam.positions()[old]);
        assert_eq!(renumbered.radii()[k], foam.radii()[old]);
        assert_eq!(sums_r[k].1, sums[old].1, "degree of bubble {old}");
        assert!((sums_r[k].0 - sums[old].0).abs() < 1e-15);
        assert!((net_r[k] - net[old]).length() < 1e-15);
    }
    let mut back = vec![0u32; n];
    for (k, &old) in order.iter().enumerate() {
        back[old as usize] = k as u32;
    }
    // Contacts come back sorted by key, as the solver leaves them.
    assert_eq!(renumbered.renumbered(&back), foam);
}

#[test]
fn a_foam_relaxed_in_cell_order_comes_back_in_its_own_numbering() {
    // 24 × 23 copies of the converged foam, numbered copy after copy: above the size from
    // which the solver relaxes a renumbered copy, and already in equilibrium, so every
    // bubble must come back where it was, with the contacts of its original.
    let foam = compress(start());
    let bx = *foam.periodic_box();
    let (cx, cy) = (24, 23);
    let big = PeriodicBox::new(cx as f64 * bx.lx(), cy as f64 * bx.ly()).unwrap();
    let (mut pos, mut rad) = (Vec::new(), Vec::new());
    for a in 0..cx {
        for b in 0..cy {
            let offset = Vec2::new(a as f64 * bx.lx(), b as f64 * bx.ly());
            pos.extend(foam.positions().iter().map(|p| bx.wrap(*p) + offset));
            rad.extend_from_slice(foam.radii());
        }
    }
    let mut super_foam = Foam::new(big, Bubbles::new(pos.clone(), rad.clone()).unwrap()).unwrap();
    assert!(super_foam.len() >= RENUMBER_MIN_BUBBLES);
    // Judged at a hundredth of the original's precision, the copies are in equilibrium from
    // the first force solve on: the test is of the numbering, not of FIRE's path.
    let mut judged = params();
    judged.tolerances.net_force = 1e-7;
    let report = relax(&mut super_foam, &judged);
    assert!(report.converged, "{}", report.stop);
    assert_eq!(report.iterations, 0, "the copies start in equilibrium");
    assert_eq!(super_foam.radii(), &rad[..]);
    assert_eq!(super_foam.contacts().len(), cx * cy * foam.contacts().len());
    let (sums, sums_super) = (force_sums(&foam), force_sums(&super_foam));
    for (k, p) in super_foam.positions().iter().enumerate() {
        assert!(
            big.min_image(*p, pos[k]).length() < 1e-8,
            "bubble {k} moved"
        );
        let original = sums[k % foam.len()];
        assert_eq!(sums_super[k].1, original.1, "degree of bubble {k}");
        assert!(
            (sums_super[k].0 - original.0).abs() < 1e-8,
            "forces on bubble {k}"
        );
    }
}
