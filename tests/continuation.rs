//! `solver::relax_at`: a relaxation at a liquid fraction far below the start's reaches an
//! equilibrium there by continuation in φ, where one affine step exceeds the validity limit
//! (eq. 10 has no solution for the overlaps it leaves).

use mwfoam::equilibrium::{check, Tolerances};
use mwfoam::generate::random_unjammed;
use mwfoam::solver::forces::ForceSolveWork;
use mwfoam::solver::{relax, relax_at, Control, SolverParams, StopReason, PHI_STEP};

#[test]
fn a_thousand_bubbles_relax_from_0_25_to_0_12() {
    let params = SolverParams::default();
    let start = random_unjammed(1000, 0.2, 0.25, 1).expect("unjammed start");

    // One affine step from 0.25 to 0.12 asks for more than eq. (10) can give ...
    let mut direct = start.clone();
    direct.set_liquid_fraction(0.12).unwrap();
    let report = relax(&mut direct, &params);
    assert!(
        matches!(report.stop, StopReason::ValidityExceeded { .. }),
        "the direct step was expected to exceed the validity limit, got {}",
        report.stop
    );

    // ... and the continuation gets there.
    let mut foam = start.clone();
    let mut seen = 0;
    let mut shown_phi = Vec::new();
    let mut separating = 0;
    let out = relax_at(&mut foam, 0.12, &params, &mut |p| {
        assert!(
            p.iterations >= seen,
            "iterations are counted across relaxations"
        );
        seen = p.iterations;
        let phi = p.phi.expect("a continuation shows the φ it relaxes at");
        // The direct attempt at the target only pushes overlapping disks apart: no forces
        // are solved, so its net force shows as infinite.
        if shown_phi.is_empty() && phi == 0.12 && p.max_net_force.is_infinite() {
            separating += 1;
            return Control::Continue;
        }
        if shown_phi.last() != Some(&phi) {
            shown_phi.push(phi);
        }
        Control::Continue
    })
    .unwrap();
    eprintln!(
        "0.25 → 0.12 by continuation: {} relaxations at φ = {:?}, {} iterations in all \
         (the direct attempt {}), {} force solves: {} Newton, {} CG iterations",
        out.path.len(),
        out.path,
        out.iterations,
        report.iterations,
        out.force_work.solves,
        out.force_work.newton_iterations,
        out.force_work.cg_iterations
    );
    assert!(out.report.converged, "stopped: {}", out.report.stop);
    assert_eq!(out.phi, 0.12);
    assert!((foam.liquid_fraction() - 0.12).abs() < 1e-12);
    // Every condition (A)–(D), checked independently of the report.
    let c = check(&foam);
    assert!(
        c.passes(&Tolerances::default()),
        "{:?}",
        c.failure(&Tolerances::default())
    );
    // The walk: in order, no step longer than PHI_STEP, ending at the target.
    assert_eq!(*out.path.last().unwrap(), 0.12);
    // The progress showed every φ of the walk, in order, after the direct attempt at the
    // target, which stopped in its 400 overlap-separating steps, before any FIRE step. A step
    // that exceeded the limit and was halved would show its φ too, and is not on the path;
    // this walk halves none, as the iteration check below confirms.
    assert_eq!(separating, report.iterations);
    assert_eq!(shown_phi, out.path);
    let mut previous = 0.25;
    for &phi in &out.path {
        assert!(
            phi < previous && previous - phi <= PHI_STEP + 1e-12,
            "{previous} → {phi}"
        );
        previous = phi;
    }
    assert!(out.iterations > out.report.iterations);

    // The force-solve work is summed over every relaxation, as the iterations are. The parts
    // redone one by one: the direct attempt, then each φ of the path from the equilibrium
    // before it. Their iterations add up to the walk's, so no step was halved and these are
    // all the relaxations it made.
    let mut parts = vec![report];
    let mut good = start;
    for &phi in &out.path {
        good.set_liquid_fraction(phi).unwrap();
        parts.push(relax(&mut good, &params));
    }
    assert_eq!(good.positions(), foam.positions());
    let sum = |count: fn(&ForceSolveWork) -> usize| -> usize {
        parts.iter().map(|r| count(&r.force_work)).sum()
    };
    assert_eq!(
        parts.iter().map(|r| r.iterations).sum::<usize>(),
        out.iterations
    );
    assert_eq!(
        out.force_work,
        ForceSolveWork {
            solves: sum(|w| w.solves),
            newton_iterations: sum(|w| w.newton_iterations),
            cg_iterations: sum(|w| w.cg_iterations),
        }
    );
    // At least one force solve per FIRE step of the relaxations on the path (the direct
    // attempt's steps separate overlaps no force solves, and count no solve).
    assert_eq!(parts[0].force_work.solves, 0, "{:?}", parts[0].force_work);
    let path_iterations: usize = parts[1..].iter().map(|r| r.iterations).sum();
    assert!(
        out.force_work.solves >= path_iterations,
        "{} force solves in {path_iterations} FIRE steps",
        out.force_work.solves
    );
    assert!(out.force_work.solves > out.report.force_work.solves);
}

#[test]
fn a_small_step_is_one_relaxation() {
    let params = SolverParams::default();
    let mut a = random_unjammed(100, 0.2, 0.25, 2).expect("unjammed start");
    let mut b = a.clone();
    let out = relax_at(&mut a, 0.2, &params, &mut |_| Control::Continue).unwrap();
    b.set_liquid_fraction(0.2).unwrap();
    let report = relax(&mut b, &params);
    assert!(out.path.is_empty());
    assert_eq!(out.report, report);
    assert_eq!(out.iterations, report.iterations);
    assert_eq!(a.positions(), b.positions());
}

#[test]
fn a_phi_the_box_cannot_take_is_an_error_and_leaves_the_foam() {
    let mut foam = random_unjammed(50, 0.2, 0.25, 3).expect("unjammed start");
    let before = foam.clone();
    assert!(
        relax_at(&mut foam, 1.5, &SolverParams::default(), &mut |_| {
            Control::Continue
        })
        .is_err()
    );
    assert_eq!(foam, before);
}

/// Past the hexagonal foam's validity limit (Δφ ≈ 0.02937) no path helps: the walk from
/// Δφ = 0.025 to 0.03 starts halfway (a first step to the target would repeat the direct
/// attempt), halves its steps down to PHI_STEP_MIN and reports the limit where it stops.
#[test]
fn past_the_hexagonal_limit_the_walk_reports_the_limit() {
    use mwfoam::generate::hexagonal;
    use mwfoam::reference::hexagonal_wet_limit;
    let phi_c = hexagonal_wet_limit();
    let params = SolverParams::default();
    let mut foam = hexagonal(6, 6, phi_c - 0.025).unwrap();
    assert!(relax(&mut foam, &params).converged);
    let (phi0, target) = (foam.liquid_fraction(), phi_c - 0.03);
    let out = relax_at(&mut foam, target, &params, &mut |_| Control::Continue).unwrap();
    assert!(
        matches!(out.report.stop, StopReason::ValidityExceeded { .. }),
        "{}",
        out.report.stop
    );
    let halfway = ((phi0 - 0.0025) * 1e12).round() / 1e12;
    assert_eq!(out.path[0], halfway, "{:?}", out.path);
    assert!(
        out.path.iter().all(|&p| p < phi0 && p >= target),
        "{:?}",
        out.path
    );
    // It stopped between the last equilibrium and the target, within the smallest step of
    // the limit Δφ ≈ 0.02937, and the foam is the state the report describes.
    assert!(
        out.phi > target && phi_c - out.phi > 0.029,
        "stopped at Δφ = {}",
        phi_c - out.phi
    );
    assert!((foam.liquid_fraction() - out.phi).abs() < 1e-12);
}

/// A soft-disk packing at 0.12 whose overlaps eq. (10) cannot hold (seed 2 of 200 bubbles,
/// `tests/generate.rs`) has no solvable state at its own φ, yet the foam has an equilibrium
/// there: `relax_at` relaxes it wetter first (0.13, the first of φ0 + k PHI_STEP that has
/// one), then walks back. Asked for 0.11 instead, the walk from the packing cannot take even
/// its smallest first step, and goes the same way round.
#[test]
fn a_start_beyond_the_limit_at_its_own_phi_is_relaxed_wetter_first() {
    use mwfoam::generate::soft_disk_packing_in;
    let params = SolverParams::default();
    let packing = soft_disk_packing_in(200, 0.2, 0.12, 1.0, 2).unwrap().foam;
    let mut direct = packing.clone();
    assert!(matches!(
        relax(&mut direct, &params).stop,
        StopReason::ValidityExceeded { .. }
    ));
    for (target, path) in [(0.12, vec![0.13, 0.12]), (0.11, vec![0.13, 0.12, 0.11])] {
        let mut foam = packing.clone();
        let out = relax_at(&mut foam, target, &params, &mut |_| Control::Continue).unwrap();
        assert!(out.report.converged, "{target}: {}", out.report.stop);
        assert_eq!(out.wet_start, Some(0.13), "{target}");
        assert_eq!(out.path, path, "{target}");
        assert_eq!(out.phi, target);
        assert!((foam.liquid_fraction() - target).abs() < 1e-12);
        let c = check(&foam);
        assert!(
            c.passes(&Tolerances::default()),
            "{target}: {:?}",
            c.failure(&Tolerances::default())
        );
        if target == 0.12 {
            // The packing expanded to 0.13 and relaxed there, then compressed back to 0.12
            // and relaxed: the same state, bit for bit.
            let mut wet = packing.clone();
            wet.set_liquid_fraction(0.13).unwrap();
            assert!(relax(&mut wet, &params).converged);
            wet.set_liquid_fraction(0.12).unwrap();
            assert_eq!(out.report, relax(&mut wet, &params));
            assert_eq!(wet.positions(), foam.positions());
        }
    }
}

/// A hexagonal lattice past its validity limit at its own φ (Δφ = 0.045 > 0.02937): the
/// wetter start that has an equilibrium is Δφ = 0.025 (0.02 wetter; 0.01 wetter is still past
/// the limit), and the walk back stops within the smallest step of the limit, with the foam
/// holding the state it reports.
#[test]
fn a_lattice_past_the_limit_at_its_own_phi_is_reported_at_the_limit() {
    use mwfoam::generate::hexagonal;
    use mwfoam::reference::hexagonal_wet_limit;
    let phi_c = hexagonal_wet_limit();
    let params = SolverParams::default();
    let phi0 = phi_c - 0.045;
    let mut foam = hexagonal(6, 6, phi0).unwrap();
    let out = relax_at(&mut foam, phi0, &params, &mut |_| Control::Continue).unwrap();
    assert!(
        matches!(out.report.stop, StopReason::ValidityExceeded { .. }),
        "{}",
        out.report.stop
    );
    let wet = ((phi0 + 2.0 * PHI_STEP) * 1e12).round() / 1e12;
    assert_eq!(out.wet_start, Some(wet));
    assert_eq!(out.path[0], wet);
    assert!(
        out.phi < phi_c - 0.029 && phi_c - out.phi < 0.02937 + 2.0 * mwfoam::solver::PHI_STEP_MIN,
        "stopped at Δφ = {}",
        phi_c - out.phi
    );
    assert!((foam.liquid_fraction() - out.phi).abs() < 1e-12);
}
