//! The ordered hexagonal monodisperse foam (Figure 6a; docs/physics.md, Reference 2): by symmetry
//! all six forces are equal and eq. (10) with the geometry give x/R = k f − f²/8 =
//! 1 − sqrt(φh / (φh + Δφ)), k = (6 − √3π)/(2π), ε = (3/2π)(x/R) f.

use mwfoam::analysis::energy_per_bubble;
use mwfoam::foam::Foam;
use mwfoam::generate::hexagonal;
use mwfoam::math::Vec2;
use mwfoam::reference::{hexagonal_force, hexagonal_wet_limit as phi_c, princen, HEXAGONAL_TABLE};
use mwfoam::solver::{relax, SolverParams, StopReason};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn tight() -> SolverParams {
    let mut p = SolverParams::default();
    // The forces must match to 1e-4 relative at f ≈ 0.006: the net force must be far smaller.
    p.tolerances.net_force = 1e-10;
    p
}

fn assert_analytic(foam: &Foam, dphi: f64, eps_mw: f64, label: &str) {
    let f = hexagonal_force(dphi);
    assert_eq!(
        foam.contacts().len(),
        3 * foam.len(),
        "{label}: six contacts per bubble"
    );
    for &fc in &foam.contacts().force {
        assert!(
            ((fc - f) / f).abs() < 1e-4,
            "{label} Δφ = {dphi}: force {fc} vs analytic {f}"
        );
    }
    let eps = energy_per_bubble(foam);
    assert!(
        ((eps - eps_mw) / eps_mw).abs() < 1e-4,
        "{label} Δφ = {dphi}: ε {eps} vs tabulated {eps_mw}"
    );
    println!(
        "{label:>10} Δφ = {dphi:.3}  f = {:.6} (analytic {f:.6})  ε = {eps:.6e}  MW table {eps_mw:.6e}  \
         Princen {:.6e} (table {:.6e})",
        foam.contacts().force[0],
        princen(phi_c() - dphi),
        HEXAGONAL_TABLE
            .iter()
            .find(|r| r.dphi == dphi)
            .unwrap()
            .energy_princen,
    );
}

#[test]
fn stepped_down_from_the_wet_limit_matches_the_analytic_solution() {
    let mut foam = hexagonal(6, 6, phi_c()).unwrap();
    let params = tight();
    for r in &HEXAGONAL_TABLE {
        let (dphi, eps_mw) = (r.dphi, r.energy_morse_witten);
        foam.set_liquid_fraction(phi_c() - dphi).unwrap();
        let report = relax(&mut foam, &params);
        assert!(report.converged, "Δφ = {dphi}: {}", report.stop);
        assert!(report.conditions.passes(&params.tolerances));
        assert_analytic(&foam, dphi, eps_mw, "stepped");
    }
}

#[test]
fn perturbed_lattice_relaxes_to_the_analytic_solution() {
    let params = tight();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for r in &HEXAGONAL_TABLE {
        let (dphi, eps_mw) = (r.dphi, r.energy_morse_witten);
        let mut foam = hexagonal(6, 6, phi_c() - dphi).unwrap();
        let moved: Vec<Vec2> = foam
            .positions()
            .iter()
            .map(|p| *p + 1e-3 * Vec2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5))
            .collect();
        foam.set_positions(&moved);
        let report = relax(&mut foam, &params);
        assert!(report.converged, "Δφ = {dphi}: {}", report.stop);
        assert!(
            report.iterations > 0,
            "a perturbed lattice is not in equilibrium"
        );
        assert_analytic(&foam, dphi, eps_mw, "perturbed");
    }
}

#[test]
fn beyond_the_validity_limit_the_solver_says_so() {
    // No solution past x/R = 2k², Δφ ≈ 0.02937.
    let mut foam = hexagonal(6, 6, phi_c() - 0.03).unwrap();
    let report = relax(&mut foam, &SolverParams::default());
    assert!(!report.converged);
    assert!(
        matches!(report.stop, StopReason::ValidityExceeded { .. }),
        "{}",
        report.stop
    );
    assert!(report.to_string_lossless().contains("validity"));
    for p in foam.positions() {
        assert!(p.is_finite());
    }
    for c in 0..foam.contacts().len() {
        assert!(foam.contacts().force[c].is_finite());
    }
}

trait Describe {
    fn to_string_lossless(&self) -> String;
}

impl Describe for mwfoam::solver::SolveReport {
    fn to_string_lossless(&self) -> String {
        self.stop.to_string()
    }
}

/// The study of `mwfoam hexagonal` from the library: to Δφ = 0.03 by 0.001, the 29 steps
/// within the validity limit are the analytic solution, and the step past it says so with
/// blank force and ε (it has no equilibrium), never the previous step's numbers.
#[test]
fn the_hexagonal_study_reports_a_step_past_the_limit_as_blank() {
    use mwfoam::study::hexagonal::{hexagonal_steps, HEXAGONAL_COLUMNS};
    use mwfoam::study::{HexagonalObserver, HexagonalRow, HexagonalSpec, Stop, StudyError};
    struct Count(usize);
    impl HexagonalObserver for Count {
        fn step(&mut self, _: &HexagonalRow) {
            self.0 += 1;
        }
    }
    let spec = HexagonalSpec::default();
    let mut seen = Count(0);
    let rows = hexagonal_steps(&spec, &Stop::new(), &mut seen).unwrap();
    assert_eq!((rows.len(), seen.0), (30, 30));
    let col = |name: &str| HEXAGONAL_COLUMNS.iter().position(|c| *c == name).unwrap();
    for r in &rows[..29] {
        assert!(r.converged, "Δφ = {}: {}", r.dphi, r.stop);
        let (f, fa) = (r.force.unwrap(), r.force_analytic.unwrap());
        assert!(((f - fa) / fa).abs() < 1e-4, "Δφ = {}: {f} vs {fa}", r.dphi);
        assert!(r.rel_dev_morse_witten().unwrap().abs() < 1e-4);
    }
    let last = &rows[29];
    assert_eq!(last.dphi, 0.03);
    assert!(matches!(last.stop, StopReason::ValidityExceeded { .. }));
    assert_eq!(
        (last.force, last.force_spread, last.energy_per_bubble),
        (None, None, None)
    );
    assert_eq!(last.force_analytic, None, "no analytic root past the limit");
    let fields = last.fields();
    for name in [
        "force",
        "force_spread",
        "energy_per_bubble",
        "rel_dev_princen",
    ] {
        assert_eq!(fields[col(name)], "", "{name}");
    }
    assert_eq!(fields[col("stop")], "validity_exceeded");
    assert!(fields.iter().all(|f| f != "NaN"), "{fields:?}");
    let princen_029: f64 = rows[28].fields()[col("energy_princen")].parse().unwrap();
    assert!((princen_029 - princen(phi_c() - 0.029)).abs() < 1e-15);

    let stopped = Stop::new();
    stopped.interrupt();
    assert!(matches!(
        hexagonal_steps(&spec, &stopped, &mut ()),
        Err(StudyError::Stopped(_))
    ));
    let past = HexagonalSpec {
        to: 0.1,
        ..HexagonalSpec::default()
    };
    assert!(matches!(past.check(), Err(StudyError::Invalid(m)) if m.contains("wet limit")));
}
