//! The geometric two-bubble test of Figure 3 against docs/physics.md, Reference 1,
//! eq. (9), an independent continuous-curve computation, and analytic overlap areas.

use mwfoam::math::{Real, Vec2};
use mwfoam::two_bubble::{
    geometric_separation_change, outline, overlap_area, profile, two_bubble_table, TwoBubbleResult,
};
use std::f64::consts::PI;

/// docs/physics.md, Reference 1: ΔR, f, geometric 1 − Δ12/2, eq. (9) rel. error,
/// linear-only rel. error.
const REFERENCE: [(Real, Real, Real, Real, Real); 9] = [
    (0.0, 0.1, 0.022627, -0.0002, 0.055),
    (0.0, 0.3, 0.060658, -0.0047, 0.181),
    (0.0, 0.5, 0.090103, -0.0221, 0.325),
    (0.2, 0.1, 0.022677, -0.0002, 0.053),
    (0.2, 0.3, 0.061092, -0.0045, 0.172),
    (0.2, 0.5, 0.091242, -0.0206, 0.308),
    (0.4, 0.1, 0.022826, -0.0001, 0.046),
    (0.4, 0.3, 0.062399, -0.0037, 0.148),
    (0.4, 0.5, 0.094674, -0.0165, 0.261),
];

// ---------------------------------------------------------------------------------------
// An independent, polygon-free computation of the same separation. Along each horizontal
// line y the facing side of bubble i reaches X_i(y) = ρ_i(θ) cos θ towards the other, with
// ρ_i(θ) sin θ = y; the overlap at separation d is ∫ (X1 + X2 − d)_+ dy and vanishes first
// at d = max_y (X1(y) + X2(y)).
// ---------------------------------------------------------------------------------------

/// X_i(y) for 0 ≤ y small enough that ρ sin θ is increasing on [0, 1.2].
fn reach(radius: Real, force: Real, y: Real) -> Real {
    let (mut lo, mut hi) = (0.0, 1.2);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if profile(radius, force, mid) * Real::sin(mid) < y {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t = 0.5 * (lo + hi);
    profile(radius, force, t) * t.cos()
}

fn continuous_separation_change(force: Real, delta_r: Real) -> Real {
    let (r1, r2) = (1.0 + delta_r, 1.0 - delta_r);
    let sum = |y: Real| reach(r1, force, y) + reach(r2, force, y);
    let (n, y_max) = (2000, 0.4);
    let best = (0..=n)
        .map(|k| y_max * k as Real / n as Real)
        .max_by(|a, b| sum(*a).total_cmp(&sum(*b)))
        .unwrap();
    let (mut a, mut b) = (
        (best - y_max / n as Real).max(0.0),
        best + y_max / n as Real,
    );
    for _ in 0..100 {
        let (p, q) = (a + (b - a) / 3.0, b - (b - a) / 3.0);
        if sum(p) > sum(q) {
            b = q;
        } else {
            a = p;
        }
    }
    1.0 - sum(0.5 * (a + b)) / 2.0
}

fn print_table(rows: &[TwoBubbleResult]) {
    println!(
        "{:>5} {:>5} | {:>10} {:>10} {:>9} | {:>9} {:>8} | {:>7} {:>6}",
        "ΔR", "f", "geometric", "Ref. 1", "abs dev", "eq9 err", "Ref. 1", "lin err", "Ref. 1"
    );
    for (r, &(_, _, geo, e9, lin)) in rows.iter().zip(REFERENCE.iter()) {
        println!(
            "{:>5.1} {:>5.1} | {:>10.7} {:>10.6} {:>9.1e} | {:>+9.5} {:>+8.4} | {:>+7.4} {:>+6.3}",
            r.delta_r,
            r.force,
            r.separation_change,
            geo,
            r.separation_change - geo,
            r.eq9_relative_error,
            e9,
            r.linear_relative_error,
            lin
        );
    }
}

#[test]
fn reference_1_table_is_reproduced() {
    let rows = two_bubble_table(&[0.1, 0.3, 0.5], &[0.0, 0.2, 0.4]);
    print_table(&rows);
    assert_eq!(rows.len(), REFERENCE.len());
    let mut max_dev: Real = 0.0;
    for (r, &(dr, f, geo, e9, lin)) in rows.iter().zip(REFERENCE.iter()) {
        assert_eq!(
            (r.delta_r, r.force),
            (dr, f),
            "row order: ΔR outer, f inner"
        );
        let dev = (r.separation_change - geo).abs();
        max_dev = max_dev.max(dev);
        assert!(
            dev < 1e-4,
            "ΔR {dr} f {f}: geometric {} vs {geo}",
            r.separation_change
        );
        // The reference prints the error columns to 4 and 3 decimals.
        assert!(
            (r.eq9_relative_error - e9).abs() < 1e-4,
            "ΔR {dr} f {f}: eq. 9 rel. error {} vs {e9}",
            r.eq9_relative_error
        );
        assert!(
            (r.linear_relative_error - lin).abs() < 1e-3,
            "ΔR {dr} f {f}: linear rel. error {} vs {lin}",
            r.linear_relative_error
        );
        // The columns are consistent with eq. (9) and the (theory − geometric)/geometric rule.
        let eq9 = 3.0 * f / (4.0 * PI) - f * f / 8.0 * (1.0 - dr * dr);
        assert!((r.eq9 - eq9).abs() < 1e-15);
        let rel = (eq9 - r.separation_change) / r.separation_change;
        assert!((r.eq9_relative_error - rel).abs() < 1e-15);
    }
    println!("max |geometric − Ref. 1| = {max_dev:.2e}");
}

#[test]
fn eq9_is_within_2_5_percent_up_to_f_0_5() {
    let forces = [0.02, 0.05, 0.15, 0.25, 0.35, 0.45, 0.5];
    let rows = two_bubble_table(&forces, &[0.0, 0.2, 0.4]);
    println!(
        "{:>5} {:>5} {:>10} {:>10} {:>9} {:>8}",
        "ΔR", "f", "geometric", "eq. 9", "eq9 err", "lin err"
    );
    for r in &rows {
        println!(
            "{:>5.1} {:>5.2} {:>10.7} {:>10.7} {:>+9.5} {:>+8.4}",
            r.delta_r,
            r.force,
            r.separation_change,
            r.eq9,
            r.eq9_relative_error,
            r.linear_relative_error
        );
        assert!(
            r.eq9_relative_error.abs() < 0.025,
            "ΔR {} f {}: eq. 9 rel. error {}",
            r.delta_r,
            r.force,
            r.eq9_relative_error
        );
        // Eq. (3) alone overestimates the deformation (the paper's point, Figure 3) and the
        // f² term of eq. (9) removes most of that error.
        assert!(r.linear_relative_error > 0.0);
        assert!(r.eq9_relative_error.abs() < 0.2 * r.linear_relative_error);
    }
    // Ten times the force, far more than ten times the eq. (9) error: it is an O(f²) theory.
    let at = |dr: Real, f: Real| {
        rows.iter()
            .find(|r| r.delta_r == dr && r.force == f)
            .unwrap()
    };
    for dr in [0.0, 0.2, 0.4] {
        assert!(
            at(dr, 0.5).eq9_relative_error.abs() > 20.0 * at(dr, 0.05).eq9_relative_error.abs()
        );
    }
}

#[test]
fn polygon_test_matches_the_continuous_profiles() {
    for &(f, dr) in &[(0.1, 0.0), (0.3, 0.2), (0.5, 0.4), (0.5, 0.0), (0.2, 0.3)] {
        let poly = geometric_separation_change(f, dr);
        let cont = continuous_separation_change(f, dr);
        println!("f {f} ΔR {dr}: polygons {poly:.9}, continuous {cont:.9}");
        assert!(
            (poly - cont).abs() < 5e-7,
            "f {f} ΔR {dr}: {poly} vs {cont}"
        );
    }
}

#[test]
fn separation_is_symmetric_and_vanishes_without_force() {
    assert!(geometric_separation_change(0.0, 0.0).abs() < 1e-8);
    assert!(geometric_separation_change(0.0, 0.3).abs() < 1e-8);
    let a = geometric_separation_change(0.3, 0.25);
    let b = geometric_separation_change(0.3, -0.25);
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
}

// ---------------------------------------------------------------------------------------
// The overlap-area routine against hand-computable cases.
// ---------------------------------------------------------------------------------------

fn poly(points: &[(Real, Real)]) -> Vec<Vec2> {
    points.iter().map(|&(x, y)| Vec2::new(x, y)).collect()
}

fn square(x0: Real, y0: Real, side: Real) -> Vec<Vec2> {
    poly(&[
        (x0, y0),
        (x0 + side, y0),
        (x0 + side, y0 + side),
        (x0, y0 + side),
    ])
}

#[test]
fn overlap_area_of_polygons() {
    let area = |a: &[Vec2], b: &[Vec2]| overlap_area(a, b).unwrap();
    // Two squares: a unit square of overlap; disjoint; one inside the other.
    assert!((area(&square(0.0, 0.0, 2.0), &square(1.0, 1.0, 2.0)) - 1.0).abs() < 1e-14);
    assert_eq!(area(&square(0.0, 0.0, 1.0), &square(2.0, 0.0, 1.0)), 0.0);
    assert!((area(&square(0.0, 0.0, 3.0), &square(1.0, 0.5, 1.0)) - 1.0).abs() < 1e-14);
    // Non-convex: an L-shape and a square, [0.5,2.5]×[0.5,1] ∪ [0.5,1]×[1,2.5] = 1.75.
    let l_shape = poly(&[
        (0.0, 0.0),
        (3.0, 0.0),
        (3.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
    ]);
    assert!((area(&l_shape, &square(0.5, 0.5, 2.0)) - 1.75).abs() < 1e-14);
    // Non-convex with a two-piece overlap: a U and a bar across both arms, 2 × 0.5.
    let u_shape = poly(&[
        (0.0, 0.0),
        (3.0, 0.0),
        (3.0, 3.0),
        (2.0, 3.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
    ]);
    let bar = poly(&[(-1.0, 2.0), (4.0, 2.0), (4.0, 2.5), (-1.0, 2.5)]);
    assert!((area(&u_shape, &bar) - 1.0).abs() < 1e-14);
    assert!((area(&bar, &u_shape) - 1.0).abs() < 1e-14);
}

#[test]
fn overlap_area_of_two_circles_is_the_lens() {
    let (r1, r2) = (1.0, 0.7);
    let a = outline(r1, 0.0, Vec2::ZERO, Vec2::X, 4096);
    for d in [0.4, 1.0, 1.3, 1.55] {
        let b = outline(r2, 0.0, Vec2::new(d, 0.3 * d), Vec2::new(-1.0, 0.2), 4096);
        let d = d * Real::sqrt(1.09);
        let c1 = ((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1)).acos();
        let c2 = ((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2)).acos();
        let kite = 0.5 * ((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2)).sqrt();
        let lens = r1 * r1 * c1 + r2 * r2 * c2 - kite;
        let got = overlap_area(&a, &b).unwrap();
        println!("circles at d = {d:.4}: lens {lens:.9}, polygons {got:.9}");
        assert!((got - lens).abs() < 1e-5 * lens, "d {d}: {got} vs {lens}");
    }
}

#[test]
fn overlap_area_of_two_bubble_profiles() {
    // Deformed bubbles pushed together 0.01 past the first-contact separation: the polygon
    // overlap equals ∫ (X1(y) + X2(y) − d)_+ dy of the continuous profiles.
    for &(f, dr) in &[(0.3, 0.2), (0.5, 0.0)] {
        let (r1, r2) = (1.0 + dr, 1.0 - dr);
        let d = 2.0 * (1.0 - continuous_separation_change(f, dr)) - 0.01;
        let a = outline(r1, f, Vec2::ZERO, Vec2::X, 4096);
        let b = outline(r2, f, Vec2::new(d, 0.0), Vec2::NEG_X, 4096);
        let got = overlap_area(&a, &b).unwrap();
        let n = 20_000;
        let h = 0.5 / n as Real;
        let integral: Real = 2.0
            * (0..n)
                .map(|k| {
                    let y = (k as Real + 0.5) * h;
                    (reach(r1, f, y) + reach(r2, f, y) - d).max(0.0) * h
                })
                .sum::<Real>();
        println!("f {f} ΔR {dr}: ∫ overlap {integral:.9}, polygons {got:.9}");
        assert!(
            (got - integral).abs() < 1e-4 * integral,
            "{got} vs {integral}"
        );
    }
}

#[test]
fn outlines_are_counter_clockwise_with_the_cusp_facing() {
    let r = 1.3;
    let f = 0.4;
    let o = outline(r, f, Vec2::new(0.5, -0.2), Vec2::new(0.0, 2.0), 4000);
    assert_eq!(o.len(), 4000);
    // The θ = 0 vertex is on the facing direction at ρ(0) = R (1 − 3f/4π), eq. (3).
    let cusp = o[o.len() / 2 - 1];
    let expected = Vec2::new(0.5, -0.2 + r * (1.0 - 3.0 * f / (4.0 * PI)));
    assert!((cusp - expected).length() < 1e-14);
    // Counter-clockwise, and the area is πR² to first order in f (∫ g dθ = 0).
    let twice: Real = (0..o.len())
        .map(|k| o[k].perp_dot(o[(k + 1) % o.len()]))
        .sum();
    assert!((0.5 * twice / (PI * r * r) - 1.0).abs() < 0.01 * f);
}
