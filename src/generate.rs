//! Starting configurations: the ordered hexagonal foam and random unjammed polydisperse foams.
//!
//! - [`hexagonal`]: monodisperse bubbles (R = 1) on a triangular lattice in a box of
//!   `cols × rows` sites, Lx = cols d, Ly = rows d √3/2 (rows even), spacing d set by the
//!   liquid fraction: φ = 1 − π / (d² √3/2). At φc = 1 − π/(2√3) the disks just touch.
//! - [`lognormal_radii`]: radii from a log-normal distribution, then shifted and scaled so the
//!   sample has mean exactly 1 and coefficient of variation exactly `cv` (the polydispersity
//!   users set; see the physics notes). Refused if that would make a radius ≤ 0.05.
//! - [`random_unjammed`]: uniformly random centres in a square box at liquid fraction 0.5,
//!   compressed affinely to the target φ in ten steps, each followed by a soft-disk
//!   relaxation (harmonic overlap energy ½ Σ (R_i + R_j − d)², minimised by FIRE) of disks
//!   inflated by 0.5 %, stopped once every pair of true disks is at least 1e-3 R0 apart
//!   (the inflation buys that gap without chasing the last overlaps of a floppy packing).
//!   This works for any φ comfortably above jamming (liquid fraction ≳ 0.17 for these
//!   distributions). Deterministic for a seed.

use crate::bubbles::Bubbles;
use crate::foam::{Foam, FoamError};
use crate::grid::CellGrid;
use crate::math::{Real, Vec2};
use crate::space::PeriodicBox;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, LogNormal};
use std::f64::consts::PI;

/// Why a configuration could not be generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenerateError {
    #[error(transparent)]
    Foam(#[from] FoamError),
    #[error("a hexagonal box needs at least 2 columns and an even number of rows ≥ 2, got {cols} × {rows}")]
    BadLattice { cols: usize, rows: usize },
    #[error("polydispersity {0} is out of range: the coefficient of variation must lie in [0, 1)")]
    BadPolydispersity(Real),
    #[error("the soft-disk relaxation left an overlap of {0:.3e}: liquid fraction too low for an unjammed start")]
    Jammed(Real),
}

/// The hexagonal foam of `cols × rows` bubbles (R = 1) at liquid fraction `phi`.
pub fn hexagonal(cols: usize, rows: usize, phi: Real) -> Result<Foam, GenerateError> {
    if cols < 2 || rows < 2 || !rows.is_multiple_of(2) {
        return Err(GenerateError::BadLattice { cols, rows });
    }
    if !(phi > 0.0 && phi < 1.0) {
        return Err(FoamError::BadLiquidFraction(phi).into());
    }
    let d = (2.0 * PI / (3f64.sqrt() * (1.0 - phi))).sqrt();
    let h = d * 3f64.sqrt() / 2.0;
    let bx = PeriodicBox::new(cols as Real * d, rows as Real * h).map_err(FoamError::from)?;
    let mut positions = Vec::with_capacity(cols * rows);
    for r in 0..rows {
        for c in 0..cols {
            let x = (c as Real + 0.5 * (r % 2) as Real + 0.25) * d;
            positions.push(Vec2::new(x, (r as Real + 0.5) * h));
        }
    }
    let radii = vec![1.0; cols * rows];
    Ok(Foam::new(
        bx,
        Bubbles::new(positions, radii).map_err(FoamError::from)?,
    )?)
}

/// `n` radii with sample mean exactly 1 and coefficient of variation exactly `cv`.
pub fn lognormal_radii(n: usize, cv: Real, rng: &mut impl Rng) -> Result<Vec<Real>, GenerateError> {
    if !(0.0..1.0).contains(&cv) {
        return Err(GenerateError::BadPolydispersity(cv));
    }
    if cv == 0.0 || n < 2 {
        return Ok(vec![1.0; n]);
    }
    let sigma = (1.0 + cv * cv).ln().sqrt();
    let dist = LogNormal::new(0.0, sigma).map_err(|_| GenerateError::BadPolydispersity(cv))?;
    let raw: Vec<Real> = (0..n).map(|_| dist.sample(rng)).collect();
    let mean = raw.iter().sum::<Real>() / n as Real;
    let std = (raw.iter().map(|r| (r - mean).powi(2)).sum::<Real>() / n as Real).sqrt();
    let radii: Vec<Real> = raw.iter().map(|r| 1.0 + cv * (r - mean) / std).collect();
    if radii.iter().any(|&r| r <= 0.05) {
        return Err(GenerateError::BadPolydispersity(cv));
    }
    Ok(radii)
}

/// A random overlap-free polydisperse foam of `n` bubbles at liquid fraction `phi` in a
/// square box (see the module docs for the protocol).
pub fn random_unjammed(n: usize, cv: Real, phi: Real, seed: u64) -> Result<Foam, GenerateError> {
    if !(phi > 0.0 && phi < 1.0) {
        return Err(FoamError::BadLiquidFraction(phi).into());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let radii = lognormal_radii(n, cv, &mut rng)?;
    let disk_area: Real = radii.iter().map(|r| PI * r * r).sum();
    let side_at = |liquid: Real| (disk_area / (1.0 - liquid)).sqrt();
    let phi_start = phi.max(0.5);
    let side0 = side_at(phi_start);
    let mut pos: Vec<Vec2> = (0..n)
        .map(|_| Vec2::new(rng.random::<Real>() * side0, rng.random::<Real>() * side0))
        .collect();
    let steps = 10;
    let mut side = side0;
    let mut overlap = 0.0;
    for k in 1..=steps {
        let liquid = phi_start + (phi - phi_start) * k as Real / steps as Real;
        let new_side = side_at(liquid);
        for p in pos.iter_mut() {
            *p *= new_side / side;
        }
        side = new_side;
        let bx = PeriodicBox::new(side, side).map_err(FoamError::from)?;
        overlap = soft_disk_fire(&bx, &mut pos, &radii);
    }
    if overlap > 0.0 {
        return Err(GenerateError::Jammed(overlap));
    }
    let bx = PeriodicBox::new(side, side).map_err(FoamError::from)?;
    let pos: Vec<Vec2> = pos.iter().map(|p| bx.wrap(*p)).collect();
    Ok(Foam::new(
        bx,
        Bubbles::new(pos, radii).map_err(FoamError::from)?,
    )?)
}

/// Minimise ½ Σ (R'_i + R'_j − d)² over overlapping pairs of disks inflated by 0.5 % with
/// FIRE, until every pair of true disks is 1e-3 apart; returns the largest remaining
/// overlap R_i + R_j − d of the true disks (negative: a gap).
fn soft_disk_fire(bx: &PeriodicBox, pos: &mut [Vec2], true_radii: &[Real]) -> Real {
    const INFLATION: Real = 1.005;
    const GAP: Real = 1e-3;
    let radii: Vec<Real> = true_radii.iter().map(|r| r * INFLATION).collect();
    let n = pos.len();
    let mut grid = CellGrid::new();
    let mut pairs = Vec::new();
    let mut force = vec![Vec2::ZERO; n];
    let mut vel = vec![Vec2::ZERO; n];
    let (mut dt, mut alpha, mut positive) = (0.05, 0.1, 0usize);
    let mut worst = Real::INFINITY;
    for step in 0..200_000 {
        if step % 10 == 0 {
            for p in pos.iter_mut() {
                *p = bx.wrap(*p);
            }
            grid.candidate_pairs(bx, pos, &radii, 0.5, &mut pairs);
        }
        force.fill(Vec2::ZERO);
        worst = -Real::INFINITY;
        for p in &pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            let d = bx.displacement(pos[i], pos[j], p.shift);
            let dist = d.length();
            worst = worst.max(true_radii[i] + true_radii[j] - dist);
            let overlap = radii[i] + radii[j] - dist;
            if overlap > 0.0 {
                let f = overlap * d / dist;
                force[i] -= f;
                force[j] += f;
            }
        }
        if worst < -GAP {
            break;
        }
        let power: Real = force.iter().zip(&vel).map(|(f, v)| f.dot(*v)).sum();
        if power > 0.0 {
            let vn = vel.iter().map(|v| v.length_squared()).sum::<Real>().sqrt();
            let fn_ = force
                .iter()
                .map(|f| f.length_squared())
                .sum::<Real>()
                .sqrt();
            for (v, f) in vel.iter_mut().zip(&force) {
                *v = (1.0 - alpha) * *v + alpha * vn / fn_ * *f;
            }
            positive += 1;
            if positive > 5 {
                dt = (dt * 1.1_f64).min(0.3);
                alpha *= 0.99;
            }
        } else {
            positive = 0;
            dt *= 0.5;
            alpha = 0.1;
            vel.fill(Vec2::ZERO);
        }
        for ((p, v), f) in pos.iter_mut().zip(vel.iter_mut()).zip(&force) {
            *v += dt * *f;
            *p += dt * *v;
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lognormal_radii_hit_mean_and_cv_exactly() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let r = lognormal_radii(500, 0.2, &mut rng).unwrap();
        let b = Bubbles::new(vec![Vec2::ZERO; 500], r).unwrap();
        assert!((b.mean_radius() - 1.0).abs() < 1e-12);
        assert!((b.polydispersity_cv() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn hexagonal_box_has_requested_liquid_fraction() {
        let f = hexagonal(4, 6, 0.05).unwrap();
        assert!((f.liquid_fraction() - 0.05).abs() < 1e-13);
        let phi_c = 1.0 - PI / (2.0 * 3f64.sqrt());
        let f = hexagonal(4, 6, phi_c).unwrap();
        // Nearest neighbours exactly touch at the wet limit.
        let p = f.positions();
        let d = f.periodic_box().min_image(p[0], p[1]).length();
        assert!((d - 2.0).abs() < 1e-12);
    }

    #[test]
    fn random_unjammed_is_overlap_free() {
        let f = random_unjammed(60, 0.2, 0.18, 7).unwrap();
        let mut pairs = Vec::new();
        crate::grid::brute_force_pairs(f.periodic_box(), f.positions(), f.radii(), 0.0, &mut pairs);
        assert!(pairs.is_empty(), "{} overlapping pairs", pairs.len());
        assert!((f.liquid_fraction() - 0.18).abs() < 1e-12);
    }
}
