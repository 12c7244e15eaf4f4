//! The laws of 3D Morse–Witten theory as pure functions (Dunne, Winkelmann, Weaire,
//! Hutzler 2019, section 6, eqs. 21–25), in the sign convention of docs/physics-3d.md: x is
//! the indentation of a bubble at a contact, positive towards its centre, as in 2D. Units:
//! surface tension γ = 1, lengths in R0, forces in γR0.
//!
//! - eq. (21): δR(θ) = −F G(θ), a point force F at θ = 0 balanced by a body force;
//! - eq. (22): G(θ) = −(1/4π){½ + (4/3) cos θ + cos θ ln[sin²(θ/2)]};
//! - eq. (23): x_i = (F/4π)[ln(4π R_i (R_i + R_j) / (F R_j)) − 11/6 + 2R_j/(R_i + R_j)];
//! - eq. (24): 1 − Δ12/2R0 = (f/4π)[ln(8π/f) − 5/6];
//! - eq. (25): x_ij = eq. (23) + Σ_{k≠j} F_ik G(Δθ_jk);
//! - excess energy: ΔE_i = Σ_j [F_ij x_ij / 2 − F_ij² / 16π], ε = ΔE_i / 4π.
//!
//! The paper prints eqs. (23)–(25) divided by R_i (a relative deformation) and with the
//! contact's own term in the sign of the outward convention; here they are lengths, and that
//! term has the sign with which the equations have solutions (docs/physics-3d.md,
//! "Conventions").

use crate::math::{Mat3, Real, Vec3};
use std::f64::consts::PI;

/// G(θ) of eq. (22) from c = cos θ, for θ ≠ 0 (at θ = 0 it diverges as −ln(θ²)/4π; a
/// contact's own term is the log of eq. 23, never G).
pub fn green(cos_theta: Real) -> Real {
    let c = cos_theta.clamp(-1.0, 1.0);
    green_from(c, 0.5 * (1.0 - c))
}

/// G of the angle between two unit vectors, with sin²(θ/2) = |u − v|²/4 so that nearby
/// directions keep their digits.
pub fn green_between(u: Vec3, v: Vec3) -> Real {
    green_from(u.dot(v).clamp(-1.0, 1.0), 0.25 * (u - v).length_squared())
}

/// G of the angle θ itself (radians, in [0, π]), with sin²(θ/2) taken directly: the form
/// for profiles drawn near the contact, where 1 − cos θ would lose the log's digits.
pub fn green_of_angle(theta: Real) -> Real {
    let half_sin = (0.5 * theta).sin();
    green_from(theta.cos(), half_sin * half_sin)
}

fn green_from(c: Real, sin_half_squared: Real) -> Real {
    -(0.5 + 4.0 / 3.0 * c + c * sin_half_squared.ln()) / (4.0 * PI)
}

/// dG/d(cos θ): −(1/4π){4/3 + ln[sin²(θ/2)] − c / (2 sin²(θ/2))}, for θ ≠ 0.
pub fn green_derivative(cos_theta: Real) -> Real {
    let c = cos_theta.clamp(-1.0, 1.0);
    let s = 0.5 * (1.0 - c);
    -(4.0 / 3.0 + s.ln() - c / (2.0 * s)) / (4.0 * PI)
}

/// The deformation δR(θ) of eq. (21) in the direction `direction`, superposed over a
/// bubble's contacts, each given as (unit direction towards the contact, force F_k).
/// Meant for directions away from the contacts (G diverges at each).
pub fn delta_r(direction: Vec3, contacts: impl IntoIterator<Item = (Vec3, Real)>) -> Real {
    -contacts
        .into_iter()
        .map(|(u, f)| f * green_between(direction, u))
        .sum::<Real>()
}

/// The indentation of bubble i (radius `r_i`) by a single contact with bubble j, eq. (23);
/// 0 at F = 0.
pub fn self_deformation(f: Real, r_i: Real, r_j: Real) -> Real {
    if f == 0.0 {
        return 0.0;
    }
    f / (4.0 * PI) * (log_argument(f, r_i, r_j).ln() - 11.0 / 6.0 + 2.0 * r_j / (r_i + r_j))
}

/// d/dF of eq. (23): (1/4π)[ln(4π R_i (R_i + R_j) / (F R_j)) − 17/6 + 2R_j/(R_i + R_j)];
/// +∞ at F = 0.
pub fn self_deformation_derivative(f: Real, r_i: Real, r_j: Real) -> Real {
    (log_argument(f, r_i, r_j).ln() - 17.0 / 6.0 + 2.0 * r_j / (r_i + r_j)) / (4.0 * PI)
}

/// 4π R_i (R_i + R_j) / (F R_j), the inverse of eq. (23)'s log argument.
fn log_argument(f: Real, r_i: Real, r_j: Real) -> Real {
    4.0 * PI * r_i * (r_i + r_j) / (f * r_j)
}

/// The force at the turning point of eq. (23) alone, where its derivative vanishes:
/// F* = 4π R_i (R_i + R_j) / R_j · exp(2R_j/(R_i + R_j) − 17/6). The other contacts' terms
/// of eq. (25) move the turning point of a bubble in a foam far below it.
pub fn single_contact_turning_force(r_i: Real, r_j: Real) -> Real {
    4.0 * PI * r_i * (r_i + r_j) / r_j * (2.0 * r_j / (r_i + r_j) - 17.0 / 6.0).exp()
}

/// The indentation x_ij of eq. (25): eq. (23) of the contact's own force `f_ij` plus
/// `nonlocal_sum` = Σ_{k≠j} F_ik G(Δθ_jk) over the bubble's other contacts.
pub fn x_multi_contact(r_i: Real, r_j: Real, f_ij: Real, nonlocal_sum: Real) -> Real {
    self_deformation(f_ij, r_i, r_j) + nonlocal_sum
}

/// The dimensionless change of separation 1 − Δ12/2R0 of two bubbles R0 ± ΔR pressed with
/// force f, eq. (24) (the sum of the two eq. 23 indentations over 2R0; independent of ΔR).
pub fn two_bubble_separation_change(f: Real) -> Real {
    if f == 0.0 {
        return 0.0;
    }
    f / (4.0 * PI) * ((8.0 * PI / f).ln() - 5.0 / 6.0)
}

/// One contact's share of a bubble's excess energy, ∫ F dx along the law of eq. (25):
/// F x / 2 − F² / 16π (the second term comes from the log of eq. 23).
pub fn contact_energy(f: Real, x: Real) -> Real {
    0.5 * f * x - f * f / (16.0 * PI)
}

/// The excess energy per bubble ε = ΔE / (4π R0² γ) of a bubble's summed contact energies.
pub fn energy_per_bubble(excess_energy: Real) -> Real {
    excess_energy / (4.0 * PI)
}

/// The virial stress of contacts in a volume V: σ = (1/V) Σ_c F_c (d_c ⊗ d_c)/|d_c|, each
/// contact given as (the vector between the two centres, its force F ≥ 0, repulsive). The
/// osmotic pressure is tr σ / 3 = Σ_c F_c |d_c| / 3V.
pub fn virial_stress(contacts: impl IntoIterator<Item = (Vec3, Real)>, volume: Real) -> Mat3 {
    let sum = contacts.into_iter().fold(Mat3::ZERO, |acc, (d, f)| {
        acc + Mat3::from_cols(d * d.x, d * d.y, d * d.z) * (f / d.length())
    });
    sum * (1.0 / volume)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Σ_{l=2}^{n} (2l+1) P_l(c) / [4π (l−1)(l+2)], the linearised Young–Laplace response
    /// to a point force with the volume (l = 0) and body-force (l = 1) parts removed; the
    /// mean of the last two partial sums, which damps the alternation at c = −1.
    fn green_series(c: Real, n: usize) -> Real {
        let (mut p_prev, mut p) = (1.0, c);
        let (mut sum, mut last) = (0.0, 0.0);
        for l in 1..n {
            let lf = l as Real;
            let next = ((2.0 * lf + 1.0) * c * p - lf * p_prev) / (lf + 1.0);
            p_prev = p;
            p = next;
            let m = lf + 1.0;
            last = sum;
            sum += (2.0 * m + 1.0) * p / (4.0 * PI * (m - 1.0) * (m + 2.0));
        }
        0.5 * (sum + last)
    }

    #[test]
    fn green_is_the_legendre_series_of_the_linearised_young_laplace_law() {
        for deg in [20.0, 45.0, 60.0, 90.0, 109.47, 120.0, 150.0, 180.0] {
            let c = (deg as Real).to_radians().cos();
            let (closed, series) = (green(c), green_series(c, 40_000));
            assert!(
                (closed - series).abs() < 2e-5,
                "{deg}°: {closed} vs {series}"
            );
        }
        assert!((green(-1.0) - 5.0 / (24.0 * PI)).abs() < 1e-15);
    }

    #[test]
    fn green_solves_the_sphere_operator_away_from_the_force() {
        // (∇²_Ω + 2) G = (1 + 3 cos θ)/4π for θ ≠ 0: the point force minus its l = 0, 1 parts.
        // With c = cos θ, ∇²_Ω G = d/dc[(1 − c²) dG/dc], the outer derivative by central
        // differences.
        let h = 1e-5;
        for c in [-0.9, -0.5, 0.0, 0.3, 0.7, 0.9] {
            let flux = |c: Real| (1.0 - c * c) * green_derivative(c);
            let laplacian = (flux(c + h) - flux(c - h)) / (2.0 * h);
            let residual = laplacian + 2.0 * green(c) - (1.0 + 3.0 * c) / (4.0 * PI);
            assert!(residual.abs() < 1e-6, "c = {c}: {residual:e}");
        }
    }

    #[test]
    fn green_keeps_the_volume_and_the_centre() {
        // ∫ G dΩ = 0 and ∫ G cos θ dΩ = 0: a point force balanced by a body force changes
        // neither the volume nor the centroid, to linear order. Midpoint rule in c, whose
        // nodes avoid the log singularity at c = 1.
        let n = 2_000_000;
        let (mut volume, mut centre) = (0.0, 0.0);
        for k in 0..n {
            let c = -1.0 + 2.0 * (k as Real + 0.5) / n as Real;
            volume += green(c);
            centre += green(c) * c;
        }
        let dc = 2.0 / n as Real;
        assert!((2.0 * PI * volume * dc).abs() < 1e-5, "{}", volume * dc);
        assert!((2.0 * PI * centre * dc).abs() < 1e-5, "{}", centre * dc);
    }

    #[test]
    fn green_derivative_and_green_between_agree_with_green() {
        for c in [-0.95, -0.3, 0.2, 0.8, 0.99] {
            let h = 1e-6;
            let numeric = (green(c + h) - green(c - h)) / (2.0 * h);
            assert!((green_derivative(c) - numeric).abs() < 1e-6 * numeric.abs().max(1.0));
            let (u, theta) = (Vec3::Z, (c as Real).acos());
            let v = Vec3::new(theta.sin(), 0.0, theta.cos());
            assert!((green_between(u, v) - green(c)).abs() < 1e-12);
        }
        // Directions 1e-7 apart: the vector form keeps G's log, 1 − cos θ would lose it.
        let v = Vec3::new(1e-7, 0.0, 1.0).normalize();
        let exact =
            -(0.5 + 4.0 / 3.0 * (1e-7 as Real).atan().cos() + (0.25e-14 as Real).ln()) / (4.0 * PI);
        assert!((green_between(Vec3::Z, v) / exact - 1.0).abs() < 1e-9);
    }

    #[test]
    fn delta_r_superposes_eq21_over_the_contacts() {
        let (u, v) = (Vec3::Z, Vec3::new(0.6, 0.0, 0.8));
        let d = Vec3::new(0.0, 0.6, -0.8);
        let two = delta_r(d, [(u, 0.3), (v, 0.1)]);
        assert!((two + 0.3 * green(d.dot(u)) + 0.1 * green(d.dot(v))).abs() < 1e-15);
        // Pressed at both poles the bubble bulges at the equator: G(90°) < 0.
        let equator = delta_r(Vec3::X, [(Vec3::Z, 0.2), (-Vec3::Z, 0.2)]);
        assert!((equator - 0.4 / (8.0 * PI)).abs() < 1e-15 && equator > 0.0);
    }

    #[test]
    fn eq24_is_the_sum_of_the_two_eq23_indentations_at_any_size_ratio() {
        // Reference 5 of docs/physics-3d.md: eq. (24) at five forces, and eq. (23) for
        // R0 ± 0.1 at f = 0.5.
        let table = [
            (0.05, 0.02143),
            (0.10, 0.03735),
            (0.20, 0.06367),
            (0.30, 0.08582),
            (0.50, 0.12271),
        ];
        for (f, y) in table {
            assert!(
                (two_bubble_separation_change(f) - y).abs() < 5e-6,
                "f = {f}"
            );
            for dr in [0.0, 0.1, 0.2] {
                let (r1, r2) = (1.0 + dr, 1.0 - dr);
                let sum = self_deformation(f, r1, r2) + self_deformation(f, r2, r1);
                assert!((0.5 * sum - two_bubble_separation_change(f)).abs() < 1e-15);
            }
        }
        assert!((self_deformation(0.5, 1.1, 0.9) - 0.12671).abs() < 5e-6);
        assert!((self_deformation(0.5, 0.9, 1.1) - 0.11870).abs() < 5e-6);
    }

    #[test]
    fn a_bubble_between_two_plates_against_the_exact_young_laplace_solution() {
        // A bubble squeezed between two parallel plates at zero contact angle: the same as a
        // symmetric film with an equal bubble (R_j = R_i) on each side, at 180° to each other,
        // so eq. (25) gives x = (f/4π) ln(8π/f). Columns: f, the exact x (the axisymmetric
        // Young–Laplace solution, docs/physics-3d.md "A bubble between two plates"), the
        // Morse–Witten x and its relative error, each to the digits given. The forces are
        // given to 1e-5, so each comparison allows what half of that moves x.
        let table = [
            (0.00251, 0.001841, 0.001842, 0.0005),
            (0.01573, 0.009204, 0.009232, 0.0031),
            (0.06315, 0.029735, 0.030082, 0.0117),
            (0.25640, 0.089721, 0.093554, 0.0427),
        ];
        let mut last_error = Real::NEG_INFINITY;
        for (f, exact, morse_witten, error) in table {
            let x = x_multi_contact(1.0, 1.0, f, f * green(-1.0));
            assert!((x - f / (4.0 * PI) * (8.0 * PI / f).ln()).abs() < 1e-15);
            let force_rounding = 0.5e-5 * (self_deformation_derivative(f, 1.0, 1.0) + green(-1.0));
            assert!(
                (x - morse_witten).abs() < force_rounding + 0.5e-6,
                "f = {f}: {x}"
            );
            let band = (force_rounding + 0.5e-6) / exact + 0.5e-4;
            assert!(
                (x / exact - 1.0 - error).abs() < band,
                "f = {f}: {}",
                x / exact - 1.0
            );
            // The error grows with f (the first row's force rounding puts its error anywhere
            // within ±0.2 %); with the non-local term's sign flipped it is −17 % or worse.
            assert!(x / exact - 1.0 > last_error, "f = {f}");
            last_error = x / exact - 1.0;
            let flipped = self_deformation(f, 1.0, 1.0) - f * green(-1.0);
            assert!(
                flipped / exact - 1.0 < -0.17,
                "f = {f}: {}",
                flipped / exact - 1.0
            );
        }
    }

    #[test]
    fn the_single_contact_law_turns_where_its_derivative_vanishes() {
        for (r_i, r_j) in [(1.0, 1.0), (1.3, 0.7), (0.6, 1.5)] {
            let f_star = single_contact_turning_force(r_i, r_j);
            assert!(self_deformation_derivative(f_star, r_i, r_j).abs() < 1e-14);
            let x_star = self_deformation(f_star, r_i, r_j);
            for f in [0.5 * f_star, 0.9 * f_star, 1.1 * f_star, 2.0 * f_star] {
                assert!(self_deformation(f, r_i, r_j) < x_star);
            }
            let h = 1e-6 * f_star;
            let f = 0.3 * f_star;
            let numeric =
                (self_deformation(f + h, r_i, r_j) - self_deformation(f - h, r_i, r_j)) / (2.0 * h);
            assert!((self_deformation_derivative(f, r_i, r_j) - numeric).abs() < 1e-8);
        }
        assert!(
            (single_contact_turning_force(1.0, 1.0) - 8.0 * PI * (-11.0 / 6.0_f64).exp()).abs()
                < 1e-14
        );
    }

    #[test]
    fn the_contact_energy_is_the_work_along_the_law() {
        // ∫ F dx from F = 0 along x(F) = eq. (23) + F S, the law of a contact whose bubble's
        // other forces grow with it (S = Σ G of the other contacts; a lattice, where every
        // force is the same): F x / 2 − F² / 16π. Trapezoidal quadrature in F.
        for (r_i, r_j, s) in [(1.0, 1.0, 0.0), (1.2, 0.8, 0.0), (1.0, 1.0, -0.156723)] {
            let f_end = 0.3;
            let x = |f: Real| x_multi_contact(r_i, r_j, f, f * s);
            let n = 200_000;
            let mut work = 0.0;
            for k in 0..n {
                let (a, b) = (
                    f_end * k as Real / n as Real,
                    f_end * (k + 1) as Real / n as Real,
                );
                work += 0.5 * (a + b) * (x(b) - x(a));
            }
            let energy = contact_energy(f_end, x(f_end));
            assert!((energy / work - 1.0).abs() < 1e-6, "{energy} vs {work}");
        }
    }
}
