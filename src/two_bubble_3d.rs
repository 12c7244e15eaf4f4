//! The 3D two-bubble test (the paper's section 6, the analogue of Figure 3), done by drawing
//! the two deformed bubbles and bringing them together, independently of eqs. (23)–(24).
//!
//! Two bubbles of radii R1 = R0 + ΔR and R2 = R0 − ΔR (R0 = 1, γ = 1) are pressed together by a
//! point force f. Each is the axisymmetric body r < ρ(θ) with the profile of eq. (21),
//!
//! ρ(θ) = R + c − f G(θ),  G of eq. (22),
//!
//! θ measured from the direction towards the other bubble. G keeps the volume and the centroid
//! only to linear order in f, so the constant c is chosen to keep the volume 4πR³/3 exactly,
//! and the bubbles are placed by their centroids, not by the points the profiles are drawn
//! from. They are then brought together along the axis until their profiles first touch; the
//! distance of the centroids there is Δ12, and 1 − Δ12/2R0 is compared with eq. (24).
//!
//! # Method
//! - Volume V = (2π/3) ∫ ρ³ sin θ dθ and centroid z_c = (π/2) ∫ ρ⁴ cos θ sin θ dθ / V, by the
//!   midpoint rule on θ = π t² (nodes dense near θ = 0, where ρ has the log of G), with
//!   [`QUADRATURE_NODES`] nodes; c by Newton's method on V(c) − 4πR³/3.
//! - The front of a body: at distance s from the axis, the surface point reaching furthest
//!   towards the other bubble, z(s) = ρ cos θ where ρ sin θ = s. On 0 < θ ≤ [`FRONT_ANGLE`]
//!   s grows with θ (checked), so z(s) is found by bisection in θ.
//! - Two bodies facing each other with their drawing points D apart first touch at
//!   D = max_s [z1(s) + z2(s)]; the maximum (a ring around the axis, since ρ dips at θ = 0)
//!   is bracketed on a grid of θ1 and refined by golden-section search.
//! - Δ12 = D − z_c1 − z_c2. Each bubble's own indentation is x_i = R_i − (z_i(s*) − z_ci),
//!   its radius less the distance from its centroid to the plane of the ring of contact, so
//!   that x1 + x2 = R1 + R2 − Δ12.

use crate::math::Real;
use crate::morse_witten_3d::{green_of_angle, two_bubble_separation_change};
use std::f64::consts::PI;

/// Midpoint nodes of the volume and centroid quadratures.
pub const QUADRATURE_NODES: usize = 200_000;

/// The largest polar angle searched for the front of a body. s = ρ sin θ grows with θ up
/// to here for the forces and radii of Reference 5 (f ≤ 0.5, R from 0.8 to 1.2);
/// [`geometric_two_bubbles`] checks it for each profile.
pub const FRONT_ANGLE: Real = 1.0;

/// A deformed bubble: ρ(θ) = R + c − f G(θ), θ from the contact direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    /// The undeformed radius R.
    pub radius: Real,
    /// The contact force f.
    pub force: Real,
    /// The constant radial shift c.
    pub shift: Real,
}

impl Profile {
    /// The profile of eq. (21) as drawn, c = 0.
    pub fn raw(radius: Real, force: Real) -> Profile {
        Profile {
            radius,
            force,
            shift: 0.0,
        }
    }

    /// The profile with c chosen so that its volume is 4πR³/3.
    pub fn with_volume(radius: Real, force: Real) -> Profile {
        let target = 4.0 * PI * radius.powi(3) / 3.0;
        let mut p = Profile::raw(radius, force);
        for _ in 0..50 {
            let (volume, dvolume) = p.volume_and_derivative();
            let step = (volume - target) / dvolume;
            p.shift -= step;
            if step.abs() < 1e-15 * radius {
                break;
            }
        }
        p
    }

    /// ρ(θ).
    pub fn rho(&self, theta: Real) -> Real {
        self.radius + self.shift - self.force * green_of_angle(theta)
    }

    /// ∫ ρ² sin θ dθ, ∫ ρ³ sin θ dθ and ∫ ρ⁴ cos θ sin θ dθ over (0, π) in one pass, by the
    /// midpoint rule on θ = π t².
    fn moments(&self) -> [Real; 3] {
        let n = QUADRATURE_NODES;
        let dt = 1.0 / n as Real;
        let mut sums = [0.0; 3];
        for k in 0..n {
            let t = (k as Real + 0.5) * dt;
            let theta = PI * t * t;
            let r = self.rho(theta);
            let weight = theta.sin() * 2.0 * PI * t * dt;
            sums[0] += r * r * weight;
            sums[1] += r * r * r * weight;
            sums[2] += r.powi(4) * theta.cos() * weight;
        }
        sums
    }

    fn volume_and_derivative(&self) -> (Real, Real) {
        let [squares, cubes, _] = self.moments();
        (2.0 * PI / 3.0 * cubes, 2.0 * PI * squares)
    }

    /// The volume (2π/3) ∫ ρ³ sin θ dθ.
    pub fn volume(&self) -> Real {
        self.volume_and_derivative().0
    }

    /// The centroid's distance from the drawing point towards the contact.
    pub fn centroid(&self) -> Real {
        let [_, cubes, fourths] = self.moments();
        PI / 2.0 * fourths / (2.0 * PI / 3.0 * cubes)
    }

    /// The surface point at polar angle θ as (distance from the axis, height towards the
    /// contact).
    fn surface(&self, theta: Real) -> (Real, Real) {
        let r = self.rho(theta);
        (r * theta.sin(), r * theta.cos())
    }

    /// The front height z(s) at distance s from the axis (0 < s < s(FRONT_ANGLE)).
    fn front(&self, s: Real) -> Real {
        let (mut lo, mut hi) = (0.0, FRONT_ANGLE);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if self.surface(mid).0 < s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        self.surface(0.5 * (lo + hi)).1
    }

    /// Whether s = ρ sin θ grows with θ on (0, FRONT_ANGLE], on a fine grid.
    fn front_is_single_valued(&self) -> bool {
        let n = 20_000;
        let s = |k: usize| self.surface(FRONT_ANGLE * k as Real / n as Real).0;
        (1..n).all(|k| s(k + 1) > s(k))
    }
}

/// One row of the 3D two-bubble comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBubbles3d {
    /// ΔR/R0: the radii are R0 ± ΔR.
    pub delta_r: Real,
    /// The contact force f.
    pub force: Real,
    /// 1 − Δ12/2R0, measured geometrically.
    pub separation_change: Real,
    /// 1 − Δ12/2R0 from eq. (24).
    pub eq24: Real,
    /// The larger bubble's indentation, measured geometrically.
    pub x_larger: Real,
    /// The smaller bubble's indentation, measured geometrically.
    pub x_smaller: Real,
}

/// Draw two bubbles R0 ± ΔR (0 ≤ ΔR < 1) pressed with force f ≥ 0 and bring them together
/// (module docs). `None` where a front is not single-valued on (0, FRONT_ANGLE].
pub fn geometric_two_bubbles(force: Real, delta_r: Real) -> Option<TwoBubbles3d> {
    let p1 = Profile::with_volume(1.0 + delta_r, force);
    let p2 = Profile::with_volume(1.0 - delta_r, force);
    if !(p1.front_is_single_valued() && p2.front_is_single_valued()) {
        return None;
    }
    let s_limit = p1.surface(FRONT_ANGLE).0.min(p2.surface(FRONT_ANGLE).0);
    let reach = |theta: Real| {
        let (s, z1) = p1.surface(theta);
        if s >= s_limit {
            Real::NEG_INFINITY
        } else {
            z1 + p2.front(s)
        }
    };
    // Bracket the maximum on a grid, then golden-section search.
    let n = 4000;
    let grid = |k: usize| FRONT_ANGLE * k as Real / n as Real;
    let best = (1..n)
        .max_by(|&a, &b| reach(grid(a)).total_cmp(&reach(grid(b))))
        .unwrap_or(1);
    let (mut a, mut b) = (grid(best - 1), grid(best + 1));
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        if b - a < 1e-15 {
            break;
        }
        let (c, d) = (b - ratio * (b - a), a + ratio * (b - a));
        if reach(c) > reach(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let theta = 0.5 * (a + b);
    let (s, z1) = p1.surface(theta);
    let z2 = p2.front(s);
    let (c1, c2) = (p1.centroid(), p2.centroid());
    let distance = z1 + z2 - c1 - c2;
    Some(TwoBubbles3d {
        delta_r,
        force,
        separation_change: 1.0 - distance / 2.0,
        eq24: two_bubble_separation_change(force),
        x_larger: p1.radius - (z1 - c1),
        x_smaller: p2.radius - (z2 - c2),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::morse_witten_3d::self_deformation;

    #[test]
    fn the_raw_profile_changes_volume_and_centroid_at_second_order() {
        // docs/physics-3d.md, Reference 5: the volume by 0.00862 f² of itself and the centroid
        // by 0.00713 f² R0 (R = 1); the linear part of G keeps both (eq. 22 removes l = 0
        // and l = 1). The volume change is f² ∫ G² dΩ to this order, Σ_l (2l+1)/[4π (l−1)²
        // (l+2)²] = 0.0361 f², over 4π/3.
        for f in [0.01, 0.02] {
            let raw = Profile::raw(1.0, f);
            let dv = raw.volume() / (4.0 * PI / 3.0) - 1.0;
            assert!(
                (dv / (f * f) - 0.00862).abs() < 5e-5,
                "f = {f}: {}",
                dv / (f * f)
            );
            let dz = raw.centroid().abs() / (f * f);
            assert!((dz - 0.00713).abs() < 5e-5, "f = {f}: {dz}");
        }
        let kept = Profile::with_volume(1.0, 0.5);
        assert!((kept.volume() / (4.0 * PI / 3.0) - 1.0).abs() < 1e-13);
    }

    #[test]
    fn eq24_against_the_drawn_bubbles_reproduces_reference_5() {
        // docs/physics-3d.md, Reference 5: f, then 1 − Δ12/2R0 at ΔR = 0, 0.1, 0.2, and
        // eq. (24)'s error at ΔR = 0 as the page rounds it.
        let table = [
            (0.05, [0.02131, 0.02131, 0.02131], 0.0058),
            (0.10, [0.03694, 0.03694, 0.03694], 0.011),
            (0.20, [0.06238, 0.06238, 0.06238], 0.021),
            (0.30, [0.08339, 0.08339, 0.08340], 0.029),
            (0.50, [0.11758, 0.11761, 0.11768], 0.044),
        ];
        for (f, row, error) in table {
            for (dr, y) in [0.0, 0.1, 0.2].into_iter().zip(row) {
                let r = geometric_two_bubbles(f, dr).expect("single-valued fronts");
                assert!(
                    (r.separation_change - y).abs() < 1e-5,
                    "f = {f}, ΔR = {dr}: {} vs {y}",
                    r.separation_change
                );
                if dr == 0.0 {
                    let e = r.eq24 / r.separation_change - 1.0;
                    assert!((e - error).abs() < 0.0005, "f = {f}: {e}");
                }
            }
        }
    }

    #[test]
    fn the_individual_indentations_against_eq23() {
        // Reference 5 at ΔR = 0.1, f = 0.5: 0.12181 (larger) and 0.11341 (smaller), which
        // eq. (23) puts 4.0 % and 4.7 % higher.
        let r = geometric_two_bubbles(0.5, 0.1).unwrap();
        assert!((r.x_larger - 0.12181).abs() < 1e-5, "{}", r.x_larger);
        assert!((r.x_smaller - 0.11341).abs() < 1e-5, "{}", r.x_smaller);
        assert!((r.x_larger + r.x_smaller - 2.0 * r.separation_change).abs() < 1e-12);
        assert!((self_deformation(0.5, 1.1, 0.9) / r.x_larger - 1.0 - 0.040).abs() < 2e-3);
        assert!((self_deformation(0.5, 0.9, 1.1) / r.x_smaller - 1.0 - 0.047).abs() < 2e-3);
    }
}
