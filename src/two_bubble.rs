//! The geometric two-bubble test of Figure 3 (Dunne et al. 2019, section 2.2), done by
//! drawing and overlapping polygons, independently of any foam solver.
//!
//! Two bubbles of radii R1 = R0 + ΔR and R2 = R0 − ΔR (R0 = 1, γ = 1) are pressed together
//! by a single point force f. Each is drawn with the profile of eqs. (1)–(2),
//!
//! ρ_i(θ) = R_i (1 + f g(θ) / 2π),  g(θ) = (π − |θ|) sin|θ| − cos(θ)/2 − 1,
//!
//! with θ measured from the direction towards the other bubble, so that the two inward
//! cusps (at θ = 0) face each other along the centre line. The centres are then moved apart
//! until the two outlines no longer overlap; that centre distance is Δ12, and
//! 1 − Δ12/2R0 is compared with eq. (9),
//!
//! 1 − Δ12/2R0 = 3f/4π − (f²/8) (1 − (ΔR/R0)²),
//!
//! and with its linear part 3f/4π alone. Relative errors are (theory − geometric)/geometric.
//!
//! # Method
//! - Each outline is a polygon of [`DEFAULT_VERTICES`] vertices, in counter-clockwise order,
//!   at angles graded to be about four times denser near the contact (θ = 0) than at the
//!   back, with the cusp vertex θ = 0 included exactly (see [`outline`]).
//! - The overlap area of the two polygons is computed with
//!   [`parry2d_f64::transformation::polygons_intersection_points`], which handles
//!   non-convex simple polygons (the outlines are not convex at the cusp, and for equal
//!   bubbles the overlap near first contact consists of two separate pieces, one on each
//!   side of the cusps); see [`overlap_area`].
//! - For speed (parry's edge-intersection search is O(n1 n2)) each outline is cut down to
//!   the fan of its centre and the vertices that reach far enough towards the other bubble
//!   to meet its polygon (bounded by how far that polygon reaches back). The fan contains
//!   every such point of the polygon and lies inside it, so the overlap of the two fans
//!   equals the overlap of the full polygons exactly, not approximately.
//! - Δ12 is found by bisection on the predicate "the overlap area exceeds
//!   [`OVERLAP_AREA_TOLERANCE`] · πR0²". The overlap area is a non-increasing function of
//!   the separation that vanishes at the first-contact separation, so the bisection finds
//!   the separation at which the overlap first vanishes. The threshold only guards
//!   against zero-area round-off slivers at a vertex touch: an overlap area of 1e-14
//!   corresponds to a depth of order 1e-9, far below the 1e-6 of the reference numbers.
//!   The bisection stops when the bracket is narrower than 1e-10 and reports its upper end,
//!   the smallest separation found without overlap.
//!
//! The paper reports a relative error of eq. (9) below 2 % for f < 0.5 (Figure 3); the
//! reference numbers of docs/physics.md (Reference 1) give at most 2.2 % (ΔR = 0, f = 0.5).

use crate::math::{Real, Vec2};
use crate::morse_witten::{g, two_bubble_separation_change};
use parry2d_f64::transformation::{polygons_intersection_points, PolygonsIntersectionError};
use std::f64::consts::PI;

/// Number of vertices of each bubble outline used by [`geometric_separation_change`].
pub const DEFAULT_VERTICES: usize = 4096;

/// Overlap areas at or below this fraction of πR0² count as no overlap.
pub const OVERLAP_AREA_TOLERANCE: Real = 1e-14;

/// Width of the final bisection bracket on the centre distance Δ12, in units of R0.
const SEPARATION_TOLERANCE: Real = 1e-10;

/// Fraction of the angular vertex density at the back (θ = π) that is used at θ = 0:
/// θ(u) = π u (κ + (1 − κ) u²), u ∈ (−1, 1]; κ = 0.25 makes the contact region 4× denser
/// than uniform and the back 2.5× coarser.
const GRADING: Real = 0.25;

/// Largest force for which every profile radius stays positive: 1 + f g/2π > 0 with
/// min g = g(0) = −3/2.
pub const MAX_FORCE: Real = 2.0 * PI / 1.5;

/// One row of the Figure 3 comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBubbleResult {
    /// ΔR/R0: the radii are R0 ± ΔR.
    pub delta_r: Real,
    /// The contact force f = F/γ.
    pub force: Real,
    /// 1 − Δ12/2R0 measured geometrically (polygon overlap).
    pub separation_change: Real,
    /// 1 − Δ12/2R0 from eq. (9).
    pub eq9: Real,
    /// (eq. 9 − geometric)/geometric.
    pub eq9_relative_error: Real,
    /// (3f/4π − geometric)/geometric: the linear part of eq. (9) alone.
    pub linear_relative_error: Real,
}

/// The profile of eqs. (1)–(2) for a single contact: ρ(θ) = R (1 + f g(θ)/2π), with θ
/// measured from the contact direction.
pub fn profile(radius: Real, force: Real, theta: Real) -> Real {
    radius * (1.0 + force * g(theta) / (2.0 * PI))
}

/// The angles (radians, increasing, in (−π, π]) of the outline vertices: `vertices` is
/// rounded up to an even number 2M ≥ 8; θ = 0 (index M − 1) and θ = π (the last) are
/// included exactly, and the grid is symmetric, θ_{M−1−k} = −θ_{M−1+k}.
pub fn vertex_angles(vertices: usize) -> Vec<Real> {
    let m = vertices.max(8).div_ceil(2) as i64;
    ((-m + 1)..=m)
        .map(|k| {
            let u = k as Real / m as Real;
            PI * u * (GRADING + (1.0 - GRADING) * u * u)
        })
        .collect()
}

/// The polygonised outline of a bubble of radius `radius` with one contact of force
/// `force` in the direction `facing` (any non-zero vector), centred at `centre`: the
/// points centre + ρ(θ) (facing rotated by θ) at the [`vertex_angles`], counter-clockwise.
pub fn outline(
    radius: Real,
    force: Real,
    centre: Vec2,
    facing: Vec2,
    vertices: usize,
) -> Vec<Vec2> {
    let facing = facing.normalize();
    vertex_angles(vertices)
        .into_iter()
        .map(|t| centre + profile(radius, force, t) * Vec2::from_angle(t).rotate(facing))
        .collect()
}

/// The area of the intersection of two simple polygons (possibly non-convex), both given
/// counter-clockwise, computed with parry's `polygons_intersection_points`.
///
/// # Errors
/// Parry's error when the polygons are ill-formed (self-intersecting, degenerate edges).
pub fn overlap_area(a: &[Vec2], b: &[Vec2]) -> Result<Real, PolygonsIntersectionError> {
    Ok(polygons_intersection_points(a, b)?
        .iter()
        .map(|component| polygon_area(component))
        .sum())
}

/// Signed (counter-clockwise positive) area of a polygon, by the shoelace formula taken
/// relative to its first vertex, which keeps the round-off of small far-off pieces small.
fn polygon_area(poly: &[Vec2]) -> Real {
    let Some(&origin) = poly.first() else {
        return 0.0;
    };
    let twice: Real = poly
        .windows(2)
        .map(|w| (w[0] - origin).perp_dot(w[1] - origin))
        .sum();
    0.5 * twice
}

/// The outline of one bubble, centred at the origin, ready to be cut into fans.
struct Bubble {
    facing: Vec2,
    points: Vec<Vec2>,
    /// How far the polygon reaches towards the other bubble: max p · facing.
    extent: Real,
}

impl Bubble {
    fn new(radius: Real, force: Real, facing: Vec2, vertices: usize) -> Self {
        let points = outline(radius, force, Vec2::ZERO, facing, vertices);
        let extent = points
            .iter()
            .map(|p| p.dot(facing))
            .fold(Real::MIN, Real::max);
        Bubble {
            facing,
            points,
            extent,
        }
    }

    /// The part of the polygon, translated to `centre`, that can lie at a distance ≥ `reach`
    /// along `facing` from the centre: the fan of the centre and the vertices from one
    /// before the first to one after the last vertex with p · facing ≥ `reach`. The polygon
    /// is star-shaped about its centre and is the union of the triangles (centre, v_k,
    /// v_k+1); along each ray the depth p · facing is largest on the boundary, and on an
    /// edge it is largest at an end, so every polygon point at depth ≥ `reach` > 0 lies in
    /// one of the fan's triangles, and the fan lies inside the polygon. `None` if no
    /// vertex reaches that far (then no point of the polygon does).
    fn fan(&self, centre: Vec2, reach: Real) -> Option<Vec<Vec2>> {
        let n = self.points.len();
        let translated = |range: std::ops::RangeInclusive<usize>| {
            self.points[range].iter().map(move |&p| centre + p)
        };
        if reach <= 0.0 {
            return Some(translated(0..=n - 1).collect());
        }
        let deep = |p: &Vec2| p.dot(self.facing) >= reach;
        let first = self.points.iter().position(deep)?;
        let last = self.points.iter().rposition(deep)?;
        let (first, last) = (first.saturating_sub(1), (last + 1).min(n - 1));
        if first == 0 && last == n - 1 {
            return Some(translated(0..=n - 1).collect());
        }
        Some(
            std::iter::once(centre)
                .chain(translated(first..=last))
                .collect(),
        )
    }
}

/// Overlap area of bubble 1 (centre 0, facing +x) and bubble 2 (centre (d, 0), facing −x).
/// Any overlap point lies within bubble 2, so at most `b2.extent` short of c2 along −x, i.e.
/// at depth ≥ d − `b2.extent` into bubble 1 along +x, and symmetrically; so only the two
/// fans of [`Bubble::fan`] for those depths are intersected (parry's edge search is
/// O(n1 n2)), and their overlap is exactly that of the full polygons.
fn pair_overlap(b1: &Bubble, b2: &Bubble, d: Real) -> Real {
    let (Some(p1), Some(p2)) = (
        b1.fan(Vec2::ZERO, d - b2.extent),
        b2.fan(Vec2::new(d, 0.0), d - b1.extent),
    ) else {
        return 0.0;
    };
    overlap_area(&p1, &p2).expect("bubble outlines are simple star-shaped polygons")
}

/// 1 − Δ12/2R0 from the geometric test of Figure 3 with [`DEFAULT_VERTICES`] vertices per
/// outline: Δ12 is the smallest centre distance at which the two polygonised profiles
/// of eqs. (1)–(2), with facing cusps, no longer overlap.
///
/// # Panics
/// If `force` is not in [0, [`MAX_FORCE`]) or |`delta_r`| is not below 1 (R0 = 1).
pub fn geometric_separation_change(force: Real, delta_r: Real) -> Real {
    geometric_separation_change_with(force, delta_r, DEFAULT_VERTICES)
}

/// [`geometric_separation_change`] with `vertices` vertices per outline.
///
/// # Panics
/// As [`geometric_separation_change`].
pub fn geometric_separation_change_with(force: Real, delta_r: Real, vertices: usize) -> Real {
    assert!(
        (0.0..MAX_FORCE).contains(&force),
        "two-bubble test: force {force} outside [0, {MAX_FORCE})"
    );
    assert!(
        delta_r.abs() < 1.0,
        "two-bubble test: |ΔR/R0| = {} ≥ 1",
        delta_r.abs()
    );
    let (r1, r2) = (1.0 + delta_r, 1.0 - delta_r);
    let b1 = Bubble::new(r1, force, Vec2::X, vertices);
    let b2 = Bubble::new(r2, force, Vec2::NEG_X, vertices);
    let overlaps = |d: Real| pair_overlap(&b1, &b2, d) > OVERLAP_AREA_TOLERANCE * PI;

    // Bracket: overlap at `lo`, none at `hi`. With the cusps touching the bulges beside
    // them overlap (for f > 0); the undeformed tangent distance R1 + R2 has no overlap
    // because ρ < R near the contact. Both are checked and widened if needed.
    let step = 0.01 * (r1 + r2);
    let mut lo = profile(r1, force, 0.0) + profile(r2, force, 0.0);
    let mut hi = r1 + r2;
    for _ in 0..100 {
        if overlaps(lo) {
            break;
        }
        hi = hi.min(lo);
        lo -= step;
    }
    assert!(
        overlaps(lo),
        "two-bubble test: no overlapping bracket found"
    );
    for _ in 0..100 {
        if !overlaps(hi) {
            break;
        }
        lo = lo.max(hi);
        hi += step;
    }
    assert!(
        !overlaps(hi),
        "two-bubble test: no separating bracket found"
    );

    while hi - lo > SEPARATION_TOLERANCE {
        let mid = 0.5 * (lo + hi);
        if overlaps(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    1.0 - hi / 2.0
}

/// The Figure 3 comparison for every ΔR/R0 in `delta_rs` (outer loop) and force in
/// `forces` (inner loop), with relative errors (theory − geometric)/geometric of eq. (9)
/// and of its linear part 3f/4π.
///
/// # Panics
/// If a force is not in (0, [`MAX_FORCE`]) (the relative errors need f > 0) or
/// |ΔR/R0| ≥ 1.
pub fn two_bubble_table(forces: &[Real], delta_rs: &[Real]) -> Vec<TwoBubbleResult> {
    let mut rows = Vec::with_capacity(forces.len() * delta_rs.len());
    for &delta_r in delta_rs {
        for &force in forces {
            assert!(
                force > 0.0,
                "two-bubble table: force {force} must be positive"
            );
            let geometric = geometric_separation_change(force, delta_r);
            let eq9 = two_bubble_separation_change(force, delta_r);
            let linear = 3.0 * force / (4.0 * PI);
            rows.push(TwoBubbleResult {
                delta_r,
                force,
                separation_change: geometric,
                eq9,
                eq9_relative_error: (eq9 - geometric) / geometric,
                linear_relative_error: (linear - geometric) / geometric,
            });
        }
    }
    rows
}
