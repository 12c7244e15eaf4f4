//! The laws of 2D Morse–Witten theory as pure functions (Dunne, Winkelmann, Weaire,
//! Hutzler 2019, section 2). Units: line tension γ = 1, forces in γ, lengths in R0.
//!
//! - eq. (2): δR(θ) = (R F / 2πγ) g(θ), g(θ) = (π − |θ|) sin|θ| − cos(θ)/2 − 1;
//! - eq. (1): ρ(θ) = R + δR(θ), summed over all contacts of a bubble;
//! - eq. (3): −δR(0) = 3 R f / 4π;
//! - eq. (7): x(f) = 3 f R / 4π − f² R / (2 (2 + R1/R2 + R2/R1));
//! - eq. (9): 1 − Δ12/2R0 = 3f/4π − (f²/8)(1 − (ΔR/R0)²);
//! - eq. (10): x_ij = −(R_i/2πγ) Σ_k F_ik g(Δθ_jk) − R_i F_ij² / (2γ² (2 + R_i/R_j + R_j/R_i));
//! - eq. (17): x_ij = R_j/(R_i + R_j) [ρ_i(θ_ij) + ρ_j(θ_ji) − |c_j − c_i|], overlap if > 0.
//!
//! Conventions fixed in docs/physics.md: θ is wrapped to (−π, π] and g is even; a
//! contact force F ≥ 0 is repulsive.

use crate::math::{Real, Vec2};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// The largest |g(θ)| over a period, |g(0)| = 3/2; bounds how far a profile can bulge.
pub const G_ABS_MAX: Real = 1.5;

/// An upper bound of g(θ) (the largest value, 0.640759… at |θ| ≈ 1.305): with F ≥ 0 a
/// profile bulges outwards by at most R G_MAX Σ_k F_k / 2π.
pub const G_MAX: Real = 0.64076;

/// g(θ) of eq. (2), θ in radians (any value; wrapped to (−π, π]).
pub fn g(theta: Real) -> Real {
    let t = theta.rem_euclid(2.0 * PI);
    let t = if t > PI { 2.0 * PI - t } else { t };
    (PI - t) * t.sin() - 0.5 * t.cos() - 1.0
}

/// g(Δθ) of the angle between two unit vectors `u` and `v`, from their dot and cross
/// products (one `atan2`, no `sin`/`cos` calls). Equal to `g(angle(u) − angle(v))`.
#[inline]
pub fn g_between(u: Vec2, v: Vec2) -> Real {
    let cos = u.dot(v);
    let sin_abs = u.perp_dot(v).abs();
    let t = sin_abs.atan2(cos);
    (PI - t) * sin_abs - 0.5 * cos - 1.0
}

/// g(θ_u − θ_v) of eq. (2) for two unit vectors whose direction angles are known: |Δθ| from
/// `difference` = θ_u − θ_v (any value in (−2π, 2π)), |sin Δθ| and cos Δθ from the cross and
/// dot products. No transcendental call: the hot loops compute one `atan2` per contact and
/// take every angle between two contacts by subtraction.
#[inline]
pub fn g_from_angle(difference: Real, u: Vec2, v: Vec2) -> Real {
    let mut t = difference.abs();
    if t > PI {
        t = 2.0 * PI - t;
    }
    (PI - t) * u.perp_dot(v).abs() - 0.5 * u.dot(v) - 1.0
}

/// The direction angle θ of `v` in (−π, π], `v.y.atan2(v.x)` to within two units in the last
/// place (measured against `f64::atan2` over all directions and magnitudes: see the test
/// `direction_angle_matches_atan2`), in about 60 % of its time. The angles of eq. (2) in the
/// paper's scheme come from here, one per contact and iteration.
///
/// Method: with a = min(|x|, |y|) / max(|x|, |y|) ∈ [0, 1], atan a by the reduction and the
/// polynomial of fdlibm's `s_atan.c` (Sun Microsystems; also Rust's `libm`): a < 7/16 as is,
/// a < 11/16 as atan ½ + atan((2a − 1)/(2 + a)), else as π/4 + atan((a − 1)/(a + 1)), each
/// base angle in two parts; then π/2 ∓ · if |y| > |x| (x ≥ 0 or x < 0), π − · if x < 0
/// otherwise, and the sign of y. Both coordinates zero or both infinite (a = NaN) go to
/// `f64::atan2`.
#[inline]
pub fn direction_angle(v: Vec2) -> Real {
    const AT: [Real; 11] = [
        0.3333333333333293,
        -0.19999999999876483,
        0.14285714272503466,
        -0.11111110405462356,
        0.09090887133436507,
        -0.0769187620504483,
        0.06661073137387531,
        -0.058335701337905735,
        0.049768779946159324,
        -0.036531572744216916,
        0.016285820115365782,
    ];
    // atan ½ and atan 1 = π/4, π/2 and π, each as hi + lo.
    const ATAN_HALF: (Real, Real) = (0.4636476090008061, 2.2698777452961687e-17);
    const QUARTER_PI: (Real, Real) = (FRAC_PI_4, 3.061616997868383e-17);
    const HALF_PI: (Real, Real) = (FRAC_PI_2, 6.123233995736766e-17);
    const PI_PARTS: (Real, Real) = (PI, 1.2246467991473532e-16);
    let (ax, ay) = (v.x.abs(), v.y.abs());
    let swap = ay > ax;
    let a = if swap { ax / ay } else { ay / ax };
    if a.is_nan() {
        return v.y.atan2(v.x);
    }
    let (z, (hi, lo)) = if a < 0.4375 {
        (a, (0.0, 0.0))
    } else if a < 0.6875 {
        ((2.0 * a - 1.0) / (2.0 + a), ATAN_HALF)
    } else {
        ((a - 1.0) / (a + 1.0), QUARTER_PI)
    };
    let z2 = z * z;
    let w = z2 * z2;
    let s1 = z2 * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    // atan a ∈ [0, π/4] (for a < 7/16 this is z − z (s1 + s2) exactly).
    let t = hi - ((z * (s1 + s2) - lo) - z);
    // |θ| = base − sign · t in one rounding: t, π/2 − t, π/2 + t or π − t.
    let ((hi, lo), sign) = match (swap, v.x < 0.0) {
        (false, false) => ((0.0, 0.0), -1.0),
        (true, false) => (HALF_PI, 1.0),
        (true, true) => (HALF_PI, -1.0),
        (false, true) => (PI_PARTS, 1.0),
    };
    (hi - (sign * t - lo)).copysign(v.y)
}

/// dg/dθ of eq. (2) at θ = angle(u) − angle(v) (wrapped to (−π, π]), from the dot and cross
/// products: g'(θ) = sgn θ (π − |θ|) cos θ − ½ sin θ. g has a kink at θ = 0 (g'(0±) = ±π),
/// where this returns 0; the slots of one bubble never sit at the same angle.
#[inline]
pub fn g_derivative_between(u: Vec2, v: Vec2) -> Real {
    let cos = u.dot(v);
    let sin = v.perp_dot(u);
    let t = sin.abs().atan2(cos);
    let sign = if sin > 0.0 {
        1.0
    } else if sin < 0.0 {
        -1.0
    } else {
        0.0
    };
    sign * (PI - t) * cos - 0.5 * sin
}

/// The deformation δR_i(θ) of eq. (2), superposed over a bubble's contacts: each contact
/// given as (unit direction from the centre towards the contact, force F_ik).
pub fn delta_r(
    radius: Real,
    direction: Vec2,
    contacts: impl IntoIterator<Item = (Vec2, Real)>,
) -> Real {
    let sum: Real = contacts
        .into_iter()
        .map(|(u, f)| f * g_between(direction, u))
        .sum();
    radius * sum / (2.0 * PI)
}

/// The profile ρ_i(θ) = R_i + δR_i(θ) of eq. (1) in the direction `direction`.
pub fn rho(
    radius: Real,
    direction: Vec2,
    contacts: impl IntoIterator<Item = (Vec2, Real)>,
) -> Real {
    radius + delta_r(radius, direction, contacts)
}

/// The coefficient of the quadratic term of eqs. (7) and (10) on bubble i at its contact
/// with j: q_ij = R_i / (2 (2 + R_i/R_j + R_j/R_i)), so that the term is −q_ij F_ij².
#[inline]
pub fn quadratic_coefficient(r_i: Real, r_j: Real) -> Real {
    r_i / (2.0 * (2.0 + r_i / r_j + r_j / r_i))
}

/// The deformation of bubble i in a single contact with bubble j, eq. (7).
pub fn x_single_contact(f: Real, r_i: Real, r_j: Real) -> Real {
    3.0 * f * r_i / (4.0 * PI) - quadratic_coefficient(r_i, r_j) * f * f
}

/// The force at the turning point of eq. (7), dx/df = 0: f* = (3R_i/4π) / (2 q_ij).
/// Past it no force produces a larger single-contact deformation.
pub fn single_contact_turning_force(r_i: Real, r_j: Real) -> Real {
    3.0 * r_i / (4.0 * PI) / (2.0 * quadratic_coefficient(r_i, r_j))
}

/// The dimensionless change of separation of two bubbles R0 ± ΔR, eq. (9), in units R0 = 1.
pub fn two_bubble_separation_change(f: Real, delta_r_over_r0: Real) -> Real {
    3.0 * f / (4.0 * PI) - f * f / 8.0 * (1.0 - delta_r_over_r0 * delta_r_over_r0)
}

/// The centre distance Δ12 of eq. (8) for two bubbles pressed with force f.
pub fn two_bubble_distance(f: Real, r1: Real, r2: Real) -> Real {
    (r1 - x_single_contact(f, r1, r2)) + (r2 - x_single_contact(f, r2, r1))
}

/// The deformation x_ij of eq. (10) given the linear sum Σ_k F_ik g(Δθ_jk) over all contacts
/// k of bubble i (including j) and the force F_ij itself.
#[inline]
pub fn x_multi_contact(r_i: Real, r_j: Real, linear_sum: Real, f_ij: Real) -> Real {
    -r_i * linear_sum / (2.0 * PI) - quadratic_coefficient(r_i, r_j) * f_ij * f_ij
}

/// The overlap deformation of eq. (17): R_j/(R_i+R_j) [ρ_i(θ_ij) + ρ_j(θ_ji) − d].
/// Positive means the profiles of the two (nominally non-contacting) bubbles overlap.
pub fn overlap_eq17(r_i: Real, r_j: Real, rho_i: Real, rho_j: Real, distance: Real) -> Real {
    r_j / (r_i + r_j) * (rho_i + rho_j - distance)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate(f: impl Fn(Real) -> Real) -> Real {
        // Composite Simpson on (−π, π]; g has a kink at 0, so split there.
        let n = 20_000;
        let simpson = |a: Real, b: Real| {
            let h = (b - a) / n as Real;
            let mut s = f(a) + f(b);
            for k in 1..n {
                let w = if k % 2 == 1 { 4.0 } else { 2.0 };
                s += w * f(a + k as Real * h);
            }
            s * h / 3.0
        };
        simpson(-PI, 0.0) + simpson(0.0, PI)
    }

    #[test]
    fn g_keeps_area_and_centroid() {
        // ∫ g dθ = 0 (area) and ∫ g cos θ dθ = 0 (centroid), to linear order.
        assert!(integrate(g).abs() < 1e-12);
        assert!(integrate(|t| g(t) * t.cos()).abs() < 1e-12);
        assert!(integrate(|t| g(t) * t.sin()).abs() < 1e-12);
    }

    #[test]
    fn g_from_angle_equals_g() {
        let dir = |t: Real| Vec2::new(t.cos(), t.sin());
        for k in 0..500 {
            let a = -PI + 2.0 * PI * ((k * 37) % 500) as Real / 500.0 + 1e-3;
            let b = -PI + 2.0 * PI * ((k * 91) % 500) as Real / 500.0 + 2e-3;
            let (u, v) = (dir(a), dir(b));
            assert!((g_from_angle(a - b, u, v) - g(a - b)).abs() < 1e-12);
            assert!((g_from_angle(a - b, u, v) - g_between(u, v)).abs() < 1e-12);
        }
    }

    /// Distance in units in the last place between two finite numbers of the same sign (or
    /// zeros); `u64::MAX` otherwise.
    fn ulps(a: Real, b: Real) -> u64 {
        if a == b {
            return 0;
        }
        if a.is_sign_negative() != b.is_sign_negative() || !a.is_finite() || !b.is_finite() {
            return u64::MAX;
        }
        a.to_bits().abs_diff(b.to_bits())
    }

    #[test]
    fn direction_angle_matches_atan2() {
        let mut worst = (0, Vec2::ZERO);
        let (mut checked, mut differing) = (0, 0);
        let mut check = |v: Vec2| {
            checked += 1;
            let (fast, std) = (direction_angle(v), v.y.atan2(v.x));
            if std.is_nan() {
                assert!(fast.is_nan(), "{v:?}");
                return;
            }
            let e = ulps(fast, std);
            differing += usize::from(e > 0);
            assert!(e <= 2, "{v:?}: {fast:e} vs atan2 {std:e} ({e} ulp)");
            if e > worst.0 {
                worst = (e, v);
            }
        };
        // Every direction, on a fine grid and at its ends, at magnitudes from subnormal to
        // near overflow.
        let steps = 200_000;
        for k in 0..=steps {
            let theta = -PI + 2.0 * PI * k as Real / steps as Real;
            for scale in [1e-310, 1e-200, 1e-8, 1.0, 3.7, 1e10, 1e300] {
                check(scale * Vec2::new(theta.cos(), theta.sin()));
            }
        }
        // Random bit patterns: all exponents, subnormals, both signs (xorshift64*).
        let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            state.wrapping_mul(0x2545_f491_4f6c_dd1d)
        };
        for _ in 0..1_000_000 {
            let (x, y) = (Real::from_bits(next()), Real::from_bits(next()));
            if x.is_finite() && y.is_finite() {
                check(Vec2::new(x, y));
            }
        }
        // Nearby coordinates (ratios near 1, 7/16 and 11/16) and the special values.
        for k in 0..100_000 {
            let x = 1.0 + k as Real * 1e-6;
            for r in [
                1.0,
                0.4375,
                0.6875,
                1.0 - 1e-12,
                0.4375 + 1e-15,
                0.6875 - 1e-15,
            ] {
                check(Vec2::new(x, r * x));
                check(Vec2::new(-r * x, x));
            }
        }
        let special = [0.0, -0.0, 1.0, -1.0, Real::MIN_POSITIVE, 5e-324, Real::MAX];
        let special = special
            .into_iter()
            .chain([Real::INFINITY, Real::NEG_INFINITY, Real::NAN]);
        for x in special.clone() {
            for y in special.clone() {
                check(Vec2::new(x, y));
                // On the axes and at infinity exactly (signed zeros, ±π/2, ±π, ±π/4, ±3π/4).
                if [x, y].iter().any(|c| *c == 0.0 || c.is_infinite()) {
                    let (fast, std) = (direction_angle(Vec2::new(x, y)), y.atan2(x));
                    assert!(
                        fast.to_bits() == std.to_bits() || (fast.is_nan() && std.is_nan()),
                        "({x}, {y}): {fast} vs {std}"
                    );
                }
            }
        }
        eprintln!(
            "direction_angle: {differing} of {checked} differ from f64::atan2; largest \
             difference {} ulp, at {:?}",
            worst.0, worst.1
        );
    }

    #[test]
    fn g_derivative_matches_finite_differences() {
        let dir = |t: Real| Vec2::new(t.cos(), t.sin());
        for k in 0..200 {
            let a = -3.1 + 6.2 * k as Real / 199.0;
            let b = 0.37 * k as Real;
            let theta = a; // angle(u) − angle(v) with u at b + a, v at b
            if theta.abs() < 1e-3 {
                continue;
            }
            let h = 1e-6;
            let fd = (g(theta + h) - g(theta - h)) / (2.0 * h);
            let exact = g_derivative_between(dir(b + a), dir(b));
            assert!((fd - exact).abs() < 1e-7, "θ = {theta}: {exact} vs {fd}");
        }
    }

    #[test]
    fn g_values_and_symmetry() {
        assert!((g(0.0) + 1.5).abs() < 1e-15, "eq. 3: g(0) = −3/2");
        assert!((g(PI) + 0.5).abs() < 1e-15);
        for k in 0..100 {
            let t = -7.0 + 0.14 * k as Real;
            assert!((g(t) - g(-t)).abs() < 1e-13);
            assert!((g(t) - g(t + 2.0 * PI)).abs() < 1e-12);
            assert!(g(t).abs() <= G_ABS_MAX + 1e-15);
        }
        let largest = (0..=400_000)
            .map(|k| g(k as Real * PI / 400_000.0))
            .fold(Real::MIN, Real::max);
        assert!(largest <= G_MAX && largest > G_MAX - 1e-5, "{largest}");
        // g'(0+) = π: the inward cusp of a point contact.
        let h = 1e-7;
        assert!(((g(h) - g(0.0)) / h - PI).abs() < 1e-5);
    }

    #[test]
    fn g_between_matches_g_of_angles() {
        for k in 0..50 {
            let a = 0.37 * k as Real;
            let b = -1.1 * k as Real + 0.2;
            let u = Vec2::new(a.cos(), a.sin());
            let v = Vec2::new(b.cos(), b.sin());
            assert!((g_between(u, v) - g(a - b)).abs() < 1e-13);
        }
    }

    #[test]
    fn eq3_point_deformation() {
        let u = Vec2::X;
        let d = delta_r(1.3, u, [(u, 0.2)]);
        assert!((-d - 3.0 * 1.3 * 0.2 / (4.0 * PI)).abs() < 1e-15);
    }

    #[test]
    fn eq10_reduces_to_eq7_for_one_contact() {
        let (ri, rj, f) = (1.2, 0.7, 0.3);
        let x10 = x_multi_contact(ri, rj, f * g(0.0), f);
        assert!((x10 - x_single_contact(f, ri, rj)).abs() < 1e-15);
    }

    #[test]
    fn eq7_relative_deformation_is_equal_on_both_sides() {
        let (r1, r2, f) = (1.4, 0.6, 0.25);
        let a = x_single_contact(f, r1, r2) / r1;
        let b = x_single_contact(f, r2, r1) / r2;
        assert!((a - b).abs() < 1e-15);
    }

    #[test]
    fn eq8_gives_eq9() {
        for &dr in &[0.0, 0.2, 0.4] {
            for &f in &[0.1, 0.3, 0.5] {
                let d = two_bubble_distance(f, 1.0 + dr, 1.0 - dr);
                assert!((1.0 - d / 2.0 - two_bubble_separation_change(f, dr)).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn turning_point_is_the_maximum_of_eq7() {
        let (ri, rj) = (1.0, 1.0);
        let fs = single_contact_turning_force(ri, rj);
        let h = 1e-6;
        let slope =
            (x_single_contact(fs + h, ri, rj) - x_single_contact(fs - h, ri, rj)) / (2.0 * h);
        assert!(slope.abs() < 1e-9);
        assert!(x_single_contact(fs, ri, rj) > x_single_contact(fs * 0.9, ri, rj));
        assert!(x_single_contact(fs, ri, rj) > x_single_contact(fs * 1.1, ri, rj));
    }

    #[test]
    fn eq17_sign() {
        assert!(overlap_eq17(1.0, 1.0, 1.0, 1.0, 1.9) > 0.0);
        assert!(overlap_eq17(1.0, 1.0, 1.0, 1.0, 2.1) < 0.0);
        // The split R_j/(R_i+R_j) of the overlap.
        let a = overlap_eq17(2.0, 1.0, 2.0, 1.0, 2.9);
        let b = overlap_eq17(1.0, 2.0, 1.0, 2.0, 2.9);
        assert!((a + b - 0.1).abs() < 1e-14 && (a / b - 0.5).abs() < 1e-12);
    }
}
