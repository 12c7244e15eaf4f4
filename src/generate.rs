//! Starting configurations: the ordered hexagonal foam, random unjammed polydisperse foams,
//! soft-disk packings at a given φ and polydisperse packings at the jamming point.
//!
//! - [`hexagonal`]: monodisperse bubbles (R = 1) on a triangular lattice in a box of
//!   `cols × rows` sites, Lx = cols d, Ly = rows d √3/2 (rows even), spacing d set by the
//!   liquid fraction: φ = 1 − π / (d² √3/2). At φc = 1 − π/(2√3) the disks just touch.
//! - [`lognormal_radii`]: radii from a log-normal distribution, then shifted and scaled so the
//!   sample has mean exactly 1 and coefficient of variation exactly `cv` (the polydispersity
//!   users set; docs/physics.md, "Polydispersity"). Refused if that would make a radius ≤ 0.05.
//! - [`random_unjammed`] (square box) and [`random_unjammed_in`] (box of aspect ratio
//!   A = Lx/Ly, Lx = √(A·area), Ly = √(area/A), area = Σπr²/(1 − φ)): uniformly random
//!   centres at liquid fraction 0.5, compressed affinely to the target φ in ten steps, each
//!   followed by a soft-disk relaxation (harmonic overlap energy ½ Σ (R_i + R_j − d)²,
//!   minimised by FIRE) of disks inflated by 0.5 %, stopped once every pair of true disks is
//!   at least 1e-3 R0 apart (the inflation buys that gap without chasing the last overlaps
//!   of a floppy packing). This works for any φ comfortably above jamming (liquid fraction
//!   ≳ 0.17 for these distributions). Deterministic for a seed.
//! - [`soft_disk_packing_in`]: the jammed start at a given φ below that reach — the same
//!   radii and box, uniformly random centres at φ, the soft-disk energy ½ Σ (1 − d/σ)² of
//!   O'Hern et al. (below) minimised by FIRE to a largest net force of
//!   [`PACKING_FORCE_TOLERANCE`]; relaxed at φ it becomes a Morse–Witten foam.
//! - [`jammed_packing`]: soft disks at the jamming point by the protocol of O'Hern, Silbert,
//!   Liu & Nagel, PRE 68, 011306 (2003): pair energy V = ½ (1 − d/(R_i + R_j))², energy
//!   minimised by FIRE ([`soft_disk_minimise`]), compressed while unjammed and decompressed
//!   while jammed (V/N > 1e-16) with a step halved at every switch, down to 1e-6. Returns the
//!   barely jammed packing and its packing fraction φ_J = Σπr²/(Lx Ly) ([`JammingStats`]);
//!   its liquid fraction is 1 − φ_J. For CV 0.2, φ_J = 0.835 ± 0.007 (N = 64) and
//!   0.841 ± 0.003 (N = 256) (mean ± sample deviation, docs/generate.md), against 0.842 ±
//!   0.003 for large bidisperse packings (O'Hern et al.). Deterministic for a seed.

use crate::bubbles::Bubbles;
use crate::foam::{Foam, FoamError};
use crate::grid::{CandidatePair, CellGrid, NeighbourList};
use crate::math::{Real, Vec2};
use crate::solver::{stop_asked, Control, Progress};
use crate::space::PeriodicBox;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, LogNormal};
use std::f64::consts::PI;

/// Why a configuration could not be generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenerateError {
    /// The foam could not be built.
    #[error(transparent)]
    Foam(#[from] FoamError),
    /// A lattice that does not fill a periodic box.
    #[error("a hexagonal box needs at least 2 columns and an even number of rows ≥ 2, got {cols} × {rows}")]
    BadLattice {
        /// Columns asked for.
        cols: usize,
        /// Rows asked for.
        rows: usize,
    },
    /// More bubbles than 32-bit contact indices can name.
    #[error(
        "{requested} bubbles are more than a foam can index (at most {MAX_BUBBLES}: contacts \
         name their bubbles by 32-bit indices)"
    )]
    TooManyBubbles {
        /// Bubbles asked for.
        requested: u128,
    },
    /// A polydispersity outside [0, 1).
    #[error("polydispersity {0} is out of range: the coefficient of variation must lie in [0, 1)")]
    BadPolydispersity(Real),
    /// No unjammed start at this φ: the largest overlap left.
    #[error("the soft-disk relaxation left an overlap of {0:.3e}: liquid fraction too low for an unjammed start")]
    Jammed(Real),
    /// An aspect ratio outside [0.1, 10].
    #[error("box aspect ratio Lx/Ly = {0} is out of range: it must lie in [0.1, 10]")]
    BadAspect(Real),
    /// Settings of the jamming protocol that cannot work.
    #[error("jamming protocol: {0}")]
    BadJammingProtocol(&'static str),
    /// A soft-disk minimisation of the jamming protocol did not converge.
    #[error(
        "the soft-disk energy minimisation at packing fraction {packing:.8} did not converge in \
         {fire_steps} FIRE steps (energy per particle {energy_per_particle:.3e}, largest force \
         {max_force:.3e})"
    )]
    JammingStalled {
        /// The packing fraction.
        packing: Real,
        /// FIRE steps taken.
        fire_steps: usize,
        /// The soft-disk energy per particle reached.
        energy_per_particle: Real,
        /// The largest force reached.
        max_force: Real,
    },
    /// The bisection on the packing fraction did not close.
    #[error(
        "the jamming bisection did not close in {steps} compression steps (packing fraction \
         {packing:.8}, step {step:.3e})"
    )]
    JammingBisection {
        /// Compression steps taken.
        steps: usize,
        /// The packing fraction reached.
        packing: Real,
        /// The last step of the packing fraction.
        step: Real,
    },
    /// The centres to resume from ([`soft_disk_packing_resumed`]) are not those of the
    /// disks and box the settings draw.
    #[error("the packing to resume from {0}")]
    NotThisPacking(String),
    /// The observer stopped the minimisation.
    #[error(
        "the soft-disk minimisation was stopped by its observer after {fire_steps} FIRE steps"
    )]
    Interrupted {
        /// FIRE steps taken.
        fire_steps: usize,
    },
}

/// The most bubbles a generated foam may have: [`crate::contacts::ContactStore`] names
/// bubbles by `u32` indices. Checked before anything is allocated.
pub const MAX_BUBBLES: usize = u32::MAX as usize;

/// Refuse more than [`MAX_BUBBLES`] bubbles (`requested` may be a product that overflowed
/// `usize`, hence `u128`).
fn check_count(requested: u128) -> Result<usize, GenerateError> {
    if requested <= MAX_BUBBLES as u128 {
        Ok(requested as usize)
    } else {
        Err(GenerateError::TooManyBubbles { requested })
    }
}

/// The box aspect ratios Lx/Ly the generators accept.
pub const ASPECT_RANGE: std::ops::RangeInclusive<Real> = 0.1..=10.0;

/// The hexagonal foam of `cols × rows` bubbles (R = 1) at liquid fraction `phi`.
pub fn hexagonal(cols: usize, rows: usize, phi: Real) -> Result<Foam, GenerateError> {
    if cols < 2 || rows < 2 || !rows.is_multiple_of(2) {
        return Err(GenerateError::BadLattice { cols, rows });
    }
    let n = check_count(cols as u128 * rows as u128)?;
    if !(phi > 0.0 && phi < 1.0) {
        return Err(FoamError::BadLiquidFraction(phi).into());
    }
    let d = (2.0 * PI / (3f64.sqrt() * (1.0 - phi))).sqrt();
    let h = d * 3f64.sqrt() / 2.0;
    let bx = PeriodicBox::new(cols as Real * d, rows as Real * h).map_err(FoamError::from)?;
    let mut positions = Vec::with_capacity(n);
    for r in 0..rows {
        for c in 0..cols {
            let x = (c as Real + 0.5 * (r % 2) as Real + 0.25) * d;
            positions.push(Vec2::new(x, (r as Real + 0.5) * h));
        }
    }
    let radii = vec![1.0; n];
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
    check_count(n as u128)?;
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
/// square box (see the module docs for the protocol): [`random_unjammed_in`] with aspect 1.
pub fn random_unjammed(n: usize, cv: Real, phi: Real, seed: u64) -> Result<Foam, GenerateError> {
    random_unjammed_in(n, cv, phi, 1.0, seed)
}

/// The box of aspect ratio `aspect` = Lx/Ly and area `area`: Lx = √(A·area), Ly = √(area/A).
fn box_sides(area: Real, aspect: Real) -> (Real, Real) {
    ((aspect * area).sqrt(), (area / aspect).sqrt())
}

/// Refuse aspect ratios outside [`ASPECT_RANGE`].
fn check_aspect(aspect: Real) -> Result<(), GenerateError> {
    if ASPECT_RANGE.contains(&aspect) {
        Ok(())
    } else {
        Err(GenerateError::BadAspect(aspect))
    }
}

/// The error [`Foam::new`] would give if some bubble is too large for the box (diameter at
/// least half the shorter side), checked before any work is done.
fn check_fits(lx: Real, ly: Real, radii: &[Real]) -> Result<(), GenerateError> {
    let side = lx.min(ly);
    let (index, r) =
        radii.iter().copied().enumerate().fold(
            (0, 0.0),
            |best, (i, r)| if r > best.1 { (i, r) } else { best },
        );
    if 2.0 * r >= 0.5 * side {
        return Err(FoamError::BubbleTooLarge {
            index,
            diameter: 2.0 * r,
            side,
        }
        .into());
    }
    Ok(())
}

/// The start both random generators share: `phi` and `aspect` checked, the generator seeded
/// with `seed` (ChaCha8), the `n` radii drawn first ([`lognormal_radii`]), and the box at
/// `phi` checked to hold the largest bubble. Returns the generator (it goes on to the
/// centres), the radii and their disk area Σπr².
fn seeded_radii(
    n: usize,
    cv: Real,
    phi: Real,
    aspect: Real,
    seed: u64,
) -> Result<(ChaCha8Rng, Vec<Real>, Real), GenerateError> {
    if !(phi > 0.0 && phi < 1.0) {
        return Err(FoamError::BadLiquidFraction(phi).into());
    }
    check_aspect(aspect)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let radii = lognormal_radii(n, cv, &mut rng)?;
    let disk_area: Real = radii.iter().map(|r| PI * r * r).sum();
    let (lx, ly) = box_sides(disk_area / (1.0 - phi), aspect);
    check_fits(lx, ly, &radii)?;
    Ok((rng, radii, disk_area))
}

/// A random overlap-free polydisperse foam of `n` bubbles at liquid fraction `phi` in a box
/// of aspect ratio `aspect` = Lx/Ly (in [`ASPECT_RANGE`]): Lx = √(A·area), Ly = √(area/A)
/// with area = Σπr²/(1 − φ). The protocol is that of the module docs; with `aspect` = 1 the
/// result is bit for bit that of [`random_unjammed`].
pub fn random_unjammed_in(
    n: usize,
    cv: Real,
    phi: Real,
    aspect: Real,
    seed: u64,
) -> Result<Foam, GenerateError> {
    let (mut rng, radii, disk_area) = seeded_radii(n, cv, phi, aspect, seed)?;
    let sides_at = |liquid: Real| box_sides(disk_area / (1.0 - liquid), aspect);
    let phi_start = phi.max(0.5);
    let (lx0, ly0) = sides_at(phi_start);
    let mut pos: Vec<Vec2> = (0..n)
        .map(|_| Vec2::new(rng.random::<Real>() * lx0, rng.random::<Real>() * ly0))
        .collect();
    let steps = 10;
    let (mut lx, mut ly) = (lx0, ly0);
    let mut overlap = 0.0;
    for k in 1..=steps {
        let liquid = phi_start + (phi - phi_start) * k as Real / steps as Real;
        let (new_lx, new_ly) = sides_at(liquid);
        // Affine: both ratios are the same number up to rounding; scale each axis by its own.
        let scale = Vec2::new(new_lx / lx, new_ly / ly);
        for p in pos.iter_mut() {
            *p *= scale;
        }
        (lx, ly) = (new_lx, new_ly);
        let bx = PeriodicBox::new(lx, ly).map_err(FoamError::from)?;
        overlap = soft_disk_fire(&bx, &mut pos, &radii);
    }
    if overlap > 0.0 {
        return Err(GenerateError::Jammed(overlap));
    }
    let bx = PeriodicBox::new(lx, ly).map_err(FoamError::from)?;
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

/// Settings of the jamming protocol of [`jammed_packing`] (O'Hern, Silbert, Liu & Nagel,
/// PRE 68, 011306 (2003), section II). Packing fractions are φ = Σπr²/(Lx Ly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JammingProtocol {
    /// Packing fraction of the random start, well below jamming. Default 0.5.
    pub packing_start: Real,
    /// First compression step Δφ. Default 1e-2: the start is compressed in steps of 0.01
    /// until the first jammed state, then the bisection begins.
    pub step_start: Real,
    /// The protocol stops at the first jammed state after Δφ fell below this, so φ_J is
    /// bracketed to within about `step_min`. Default 1e-6. (O'Hern et al. go on until
    /// 1e-16 < V/N < 2e-16, which pins φ_J more finely than any use here needs; at 1e-6
    /// the returned V/N lies between 1e-16 and about 1e-13.)
    pub step_min: Real,
    /// A minimised state with energy per particle V/N above this is jammed. Default 1e-16,
    /// the threshold of O'Hern et al.
    pub energy_threshold: Real,
    /// FIRE has found a minimum when the largest net force on a disk is below this (units
    /// ε/R0). Default 1e-14: a jammed state at V/N = 1e-16 has contact forces of order
    /// √(2·1e-16)/σ ≈ 1e-8, so its forces are balanced to a part in 10^6.
    pub force_tolerance: Real,
    /// Cap on FIRE steps per minimisation; reaching it is [`GenerateError::JammingStalled`].
    /// Default 2 000 000.
    pub max_fire_steps: usize,
    /// Cap on compression/decompression steps; reaching it is
    /// [`GenerateError::JammingBisection`]. Default 400 (a run needs about 60).
    pub max_steps: usize,
}

impl Default for JammingProtocol {
    fn default() -> Self {
        Self {
            packing_start: 0.5,
            step_start: 1e-2,
            step_min: 1e-6,
            energy_threshold: 1e-16,
            force_tolerance: 1e-14,
            max_fire_steps: 2_000_000,
            max_steps: 400,
        }
    }
}

impl JammingProtocol {
    fn check(&self) -> Result<(), GenerateError> {
        let bad = |what: &'static str| Err(GenerateError::BadJammingProtocol(what));
        if !(self.packing_start > 0.0 && self.packing_start < 0.9) {
            return bad("packing_start must lie in (0, 0.9)");
        }
        if !(self.step_min > 0.0 && self.step_start > self.step_min && self.step_start < 0.1) {
            return bad("the steps must satisfy 0 < step_min < step_start < 0.1");
        }
        if !(self.energy_threshold > 0.0 && self.energy_threshold.is_finite()) {
            return bad("energy_threshold must be finite and > 0");
        }
        if !(self.force_tolerance > 0.0 && self.force_tolerance.is_finite()) {
            return bad("force_tolerance must be finite and > 0");
        }
        if self.max_fire_steps == 0 || self.max_steps == 0 {
            return bad("max_fire_steps and max_steps must be > 0");
        }
        Ok(())
    }
}

/// A packing at the jamming point and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct JammedPacking {
    /// The barely jammed packing: its box gives φ_J (liquid fraction 1 − φ_J); the disks
    /// overlap by tiny amounts (V/N just above the energy threshold).
    pub foam: Foam,
    /// What the protocol measured.
    pub stats: JammingStats,
}

/// What the jamming protocol measured and how much work it took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JammingStats {
    /// φ_J = Σπr²/(Lx Ly) of the returned (jammed) packing.
    pub packing_fraction: Real,
    /// The packing fraction of the last unjammed state, just below φ_J: the bracket.
    pub packing_unjammed: Real,
    /// Soft-disk energy per particle V/N of the returned packing (ε = 1).
    pub energy_per_particle: Real,
    /// Largest overlap 1 − d/(R_i + R_j) of the returned packing.
    pub max_overlap: Real,
    /// Overlapping pairs (contacts) of the returned packing.
    pub contacts: usize,
    /// Rattlers: disks left with fewer than 3 contacts when such disks are removed
    /// recursively.
    pub rattlers: usize,
    /// Contacts among the non-rattlers.
    pub contacts_nonrattler: usize,
    /// Compression and decompression steps after the start.
    pub steps: usize,
    /// FIRE steps over all minimisations.
    pub fire_steps: usize,
}

/// The outcome of one soft-disk energy minimisation ([`soft_disk_minimise`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoftDiskMinimum {
    /// Energy per particle V/N at the end (ε = 1).
    pub energy_per_particle: Real,
    /// Largest net force on a disk at the end.
    pub max_force: Real,
    /// Stopped at a minimum ([`SoftDiskStop::ForceBalanced`]) with V/N above the
    /// protocol's energy threshold.
    pub jammed: bool,
    /// Why the minimisation stopped.
    pub stop: SoftDiskStop,
    /// FIRE steps taken.
    pub fire_steps: usize,
}

/// Why [`soft_disk_minimise`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SoftDiskStop {
    /// No pair overlaps: V = 0 (unjammed).
    NoOverlap,
    /// (V + K)/N fell to the energy threshold (unjammed: FIRE does not let V + K grow, so
    /// the minimum it is heading for lies below the threshold too).
    EnergyVanishes,
    /// The largest net force fell below the force tolerance (a minimum).
    ForceBalanced,
    /// The observer asked to stop ([`soft_disk_packing_resumed`]): the centres are those
    /// reached, not yet a minimum.
    Interrupted,
}

/// The pair energy of soft harmonic disks, V_ij = ½ (1 − d/σ)² for d < σ = R_i + R_j and 0
/// otherwise (O'Hern et al. 2003, eq. 1 with ε = 1, α = 2). Returns the pair energy and the
/// force magnitude −dV/dd = (1 − d/σ)/σ, both 0 without overlap.
pub fn soft_disk_pair(d: Real, sigma: Real) -> (Real, Real) {
    if d < sigma {
        let x = 1.0 - d / sigma;
        (0.5 * x * x, x / sigma)
    } else {
        (0.0, 0.0)
    }
}

/// Total soft-disk energy V = Σ_pairs V_ij ([`soft_disk_pair`]) and forces (into `force`)
/// over the candidate pairs; returns (V, overlapping pairs).
fn soft_disk_forces(
    bx: &PeriodicBox,
    pos: &[Vec2],
    radii: &[Real],
    pairs: &[CandidatePair],
    force: &mut [Vec2],
) -> (Real, usize) {
    force.fill(Vec2::ZERO);
    let mut energy = 0.0;
    let mut overlapping = 0;
    for p in pairs {
        let (i, j) = (p.i as usize, p.j as usize);
        let sigma = radii[i] + radii[j];
        let d = bx.displacement(pos[i], pos[j], p.shift);
        let d2 = d.length_squared();
        if d2 >= sigma * sigma {
            continue;
        }
        let dist = d2.sqrt();
        let (e, f) = soft_disk_pair(dist, sigma);
        // Coincident centres (measure zero for random starts): push apart along x.
        let unit = if dist > 0.0 { d / dist } else { Vec2::X };
        energy += e;
        overlapping += 1;
        force[i] -= f * unit;
        force[j] += f * unit;
    }
    (energy, overlapping)
}

/// Skin of the neighbour list of the soft-disk minimisation (R0 units).
const SOFT_DISK_SKIN: Real = 0.3;

/// Minimise the soft-disk energy ([`soft_disk_pair`]) of `pos` in `bx` at fixed radii by
/// FIRE 2.0 (Bitzek et al., PRL 97, 170201 (2006); Guénolé et al., Comput. Mater. Sci. 175,
/// 109584 (2020), algorithm 2 with the semi-implicit Euler integrator and its parameters
/// N_delay = 20, f_inc = 1.1, f_dec = 0.5, α0 = 0.25, f_α = 0.99, Δt_max = 10 Δt0,
/// Δt_min = Δt0/50), unit masses, Δt_max = R_min. That is below the stability limit of the
/// Euler step, Δt < 2/ω_max: a disk with z ≤ 6 contacts of stiffness V'' = 1/σ² ≤
/// 1/(2 R_min)² has ω_max² ≤ 2 z /(2 R_min)², so 2/ω_max ≥ 1.15 R_min. A Δt_max above the
/// limit (2 R_min was tried) makes FIRE restart every few steps and was 10–20 times slower
/// near jamming.
///
/// Stops ([`SoftDiskStop`]) when no pair overlaps or (V + K)/N ≤ `energy_threshold`
/// (unjammed: the mechanical energy V + K, K = ½ Σ v², does not grow under FIRE up to the
/// integration error, so the minimum it heads for lies below the threshold too); when the
/// largest net force is below `force_tolerance` (a minimum: jammed if V/N >
/// `energy_threshold`). Neighbours: a [`NeighbourList`] with skin 0.3 R0. Reaching
/// `max_fire_steps` is [`GenerateError::JammingStalled`]; a bad `protocol` is
/// [`GenerateError::BadJammingProtocol`].
///
/// # Panics
/// If `pos` and `radii` differ in length (as [`NeighbourList::update`]).
pub fn soft_disk_minimise(
    bx: &PeriodicBox,
    pos: &mut [Vec2],
    radii: &[Real],
    protocol: &JammingProtocol,
) -> Result<SoftDiskMinimum, GenerateError> {
    protocol.check()?;
    let mut list = NeighbourList::new(SOFT_DISK_SKIN);
    minimise_with(bx, pos, radii, protocol, &mut list, &mut |_| {
        Control::Continue
    })
}

/// [`soft_disk_minimise`] with a neighbour list to reuse and an observer, shown the FIRE
/// steps and the largest net force before every step; [`Control::Stop`] ends the
/// minimisation with [`GenerateError::Interrupted`].
fn minimise_with(
    bx: &PeriodicBox,
    pos: &mut [Vec2],
    radii: &[Real],
    protocol: &JammingProtocol,
    list: &mut NeighbourList,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> Result<SoftDiskMinimum, GenerateError> {
    const N_DELAY: usize = 20;
    const F_INC: Real = 1.1;
    const F_DEC: Real = 0.5;
    const ALPHA0: Real = 0.25;
    const F_ALPHA: Real = 0.99;
    let n = pos.len();
    let nf = n as Real;
    let r_min = radii.iter().copied().fold(Real::INFINITY, Real::min);
    let dt_max = r_min;
    let (dt0, dt_min) = (dt_max / 10.0, dt_max / 500.0);
    let mut force = vec![Vec2::ZERO; n];
    let mut vel = vec![Vec2::ZERO; n];
    let (mut dt, mut alpha) = (dt0, ALPHA0);
    let mut positive = 0usize;
    let mut step = 0usize;
    loop {
        list.update(bx, pos, radii, 0.0);
        let (energy, overlapping) = soft_disk_forces(bx, pos, radii, list.pairs(), &mut force);
        let max_f2 = force
            .iter()
            .map(|f| f.length_squared())
            .fold(0.0, Real::max);
        let kinetic = 0.5 * vel.iter().map(|v| v.length_squared()).sum::<Real>();
        let e = energy / nf;
        let m = (energy + kinetic) / nf;
        let stop = if overlapping == 0 {
            Some(SoftDiskStop::NoOverlap)
        } else if m <= protocol.energy_threshold {
            Some(SoftDiskStop::EnergyVanishes)
        } else if max_f2 < protocol.force_tolerance * protocol.force_tolerance {
            Some(SoftDiskStop::ForceBalanced)
        } else {
            None
        };
        if let Some(stop) = stop {
            let jammed = stop == SoftDiskStop::ForceBalanced && e > protocol.energy_threshold;
            return Ok(SoftDiskMinimum {
                energy_per_particle: e,
                max_force: max_f2.sqrt(),
                jammed,
                stop,
                fire_steps: step,
            });
        }
        if stop_asked(observe, step, max_f2.sqrt()) {
            return Err(GenerateError::Interrupted { fire_steps: step });
        }
        if step >= protocol.max_fire_steps {
            return Err(GenerateError::JammingStalled {
                packing: radii.iter().map(|r| PI * r * r).sum::<Real>() / bx.area(),
                fire_steps: step,
                energy_per_particle: e,
                max_force: max_f2.sqrt(),
            });
        }
        step += 1;
        let power: Real = force.iter().zip(&vel).map(|(f, v)| f.dot(*v)).sum();
        if power > 0.0 {
            positive += 1;
            if positive > N_DELAY {
                dt = (dt * F_INC).min(dt_max);
                alpha *= F_ALPHA;
            }
        } else {
            positive = 0;
            // FIRE 2.0: no Δt decrease during the first N_delay steps ("initial delay").
            if step > N_DELAY {
                dt = (dt * F_DEC).max(dt_min);
            }
            alpha = ALPHA0;
            for (p, v) in pos.iter_mut().zip(vel.iter_mut()) {
                *p -= 0.5 * dt * *v;
                *v = Vec2::ZERO;
            }
        }
        for (v, f) in vel.iter_mut().zip(&force) {
            *v += dt * *f;
        }
        let vn = vel.iter().map(|v| v.length_squared()).sum::<Real>().sqrt();
        let fnorm = force
            .iter()
            .map(|f| f.length_squared())
            .sum::<Real>()
            .sqrt();
        if fnorm > 0.0 {
            for (v, f) in vel.iter_mut().zip(&force) {
                *v = (1.0 - alpha) * *v + alpha * vn / fnorm * *f;
            }
        }
        for (p, v) in pos.iter_mut().zip(&vel) {
            *p += dt * *v;
        }
    }
}

/// Contacts (overlapping pairs), rattlers and contacts among non-rattlers of a soft-disk
/// configuration, and its largest relative overlap 1 − d/σ. Rattlers: disks with fewer than
/// d + 1 = 3 contacts, removed recursively (a disk needs 3 contacts not in one half plane to
/// be held; O'Hern et al. 2003, section III).
fn contact_census(bx: &PeriodicBox, pos: &[Vec2], radii: &[Real]) -> (usize, usize, usize, Real) {
    let mut pairs = Vec::new();
    CellGrid::new().candidate_pairs(bx, pos, radii, 0.0, &mut pairs);
    let mut max_overlap: Real = 0.0;
    for p in &pairs {
        let (i, j) = (p.i as usize, p.j as usize);
        let d = bx.displacement(pos[i], pos[j], p.shift).length();
        max_overlap = max_overlap.max(1.0 - d / (radii[i] + radii[j]));
    }
    let n = pos.len();
    let mut alive = vec![true; n];
    let mut degree = vec![0usize; n];
    loop {
        degree.fill(0);
        for p in &pairs {
            let (i, j) = (p.i as usize, p.j as usize);
            if alive[i] && alive[j] {
                degree[i] += 1;
                degree[j] += 1;
            }
        }
        let mut removed = false;
        for k in 0..n {
            if alive[k] && degree[k] < 3 {
                alive[k] = false;
                removed = true;
            }
        }
        if !removed {
            break;
        }
    }
    let rattlers = alive.iter().filter(|a| !**a).count();
    let kept = pairs
        .iter()
        .filter(|p| alive[p.i as usize] && alive[p.j as usize])
        .count();
    (pairs.len(), rattlers, kept, max_overlap)
}

/// A packing of `n` soft disks (radii from [`lognormal_radii`], mean 1, CV `cv`) at the
/// jamming point, in a box of aspect ratio `aspect` = Lx/Ly, by the protocol of O'Hern et
/// al. (PRE 68, 011306 (2003), section II):
///
/// 1. uniformly random centres at packing fraction `packing_start`;
/// 2. minimise the soft-disk energy V = Σ ½ (1 − d/σ)² ([`soft_disk_minimise`]); a state is
///    jammed if V/N > `energy_threshold` after minimisation;
/// 3. compress (unjammed) or decompress (jammed) affinely by Δφ, starting at
///    `step_start`, and minimise again; halve Δφ each time the state switches between
///    jammed and unjammed;
/// 4. stop at the first jammed state once Δφ < `step_min`.
///
/// The returned packing is that barely jammed state: φ_J is its packing fraction, known to
/// within about `step_min` (the last unjammed state is `stats.packing_unjammed`).
/// Deterministic for a seed (ChaCha8). Errors: bad settings, a box too small for the
/// largest disk, a minimisation that stalls, or too many steps — never a hang.
pub fn jammed_packing(
    n: usize,
    cv: Real,
    aspect: Real,
    seed: u64,
    protocol: &JammingProtocol,
) -> Result<JammedPacking, GenerateError> {
    protocol.check()?;
    check_aspect(aspect)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let radii = lognormal_radii(n, cv, &mut rng)?;
    Bubbles::new(vec![Vec2::ZERO; n], radii.clone()).map_err(FoamError::from)?;
    let disk_area: Real = radii.iter().map(|r| PI * r * r).sum();
    let sides_at = |packing: Real| box_sides(disk_area / packing, aspect);
    // No disordered packing of these disks reaches the hexagonal π/(2√3) ≈ 0.907: check the
    // box there once, so that every box of the protocol holds the disks.
    let (lx_dense, ly_dense) = sides_at(PI / (2.0 * 3f64.sqrt()));
    check_fits(lx_dense, ly_dense, &radii)?;

    let mut packing = protocol.packing_start;
    let (mut lx, mut ly) = sides_at(packing);
    let mut pos: Vec<Vec2> = (0..n)
        .map(|_| Vec2::new(rng.random::<Real>() * lx, rng.random::<Real>() * ly))
        .collect();
    let mut list = NeighbourList::new(SOFT_DISK_SKIN);
    let mut bx = PeriodicBox::new(lx, ly).map_err(FoamError::from)?;
    let mut go_on = |_: &Progress| Control::Continue;
    let first = minimise_with(&bx, &mut pos, &radii, protocol, &mut list, &mut go_on)?;
    let mut fire_steps = first.fire_steps;
    let mut jammed = first.jammed;
    let mut energy = first.energy_per_particle;
    let mut packing_unjammed = if jammed { Real::NAN } else { packing };
    let mut dphi = protocol.step_start;
    let mut steps = 0;
    while !(jammed && dphi < protocol.step_min) {
        if steps >= protocol.max_steps {
            return Err(GenerateError::JammingBisection {
                steps,
                packing,
                step: dphi,
            });
        }
        steps += 1;
        packing += if jammed { -dphi } else { dphi };
        if !(packing > 0.0 && packing < 1.0) {
            return Err(GenerateError::JammingBisection {
                steps,
                packing,
                step: dphi,
            });
        }
        let (new_lx, new_ly) = sides_at(packing);
        let scale = Vec2::new(new_lx / lx, new_ly / ly);
        for p in pos.iter_mut() {
            *p = bx.wrap(*p) * scale;
        }
        (lx, ly) = (new_lx, new_ly);
        bx = PeriodicBox::new(lx, ly).map_err(FoamError::from)?;
        let m = minimise_with(&bx, &mut pos, &radii, protocol, &mut list, &mut go_on)?;
        fire_steps += m.fire_steps;
        if m.jammed != jammed {
            dphi *= 0.5;
        }
        jammed = m.jammed;
        energy = m.energy_per_particle;
        if !jammed {
            packing_unjammed = packing;
        }
    }
    let pos: Vec<Vec2> = pos.iter().map(|p| bx.wrap(*p)).collect();
    let (contacts, rattlers, contacts_nonrattler, max_overlap) = contact_census(&bx, &pos, &radii);
    let foam = Foam::new(bx, Bubbles::new(pos, radii).map_err(FoamError::from)?)?;
    Ok(JammedPacking {
        stats: JammingStats {
            packing_fraction: disk_area / bx.area(),
            packing_unjammed,
            energy_per_particle: energy,
            max_overlap,
            contacts,
            rattlers,
            contacts_nonrattler,
            steps,
            fire_steps,
        },
        foam,
    })
}

/// Largest net force (ε/R0 with ε = 1) at which [`soft_disk_packing_in`] ends its soft-disk
/// minimisation. Measured on the 10⁴-bubble packing at φ = 0.14 (CV 0.2, seed 1) relaxed
/// from it by the default solver (BENCHMARKS.md, "Jammed starts"): 1e-4 → 3783 soft-disk
/// steps, then 13 182 FIRE steps of the Morse–Witten relaxation; 1e-5 → 11 088 and 5903;
/// 1e-6 → 39 088 and 6329. Below 1e-5 the soft disks cost more and the foam gains nothing.
pub const PACKING_FORCE_TOLERANCE: Real = 1e-5;

/// From this many disks on, [`soft_disk_packing_in`] minimises the disks renumbered in cell
/// order ([`crate::grid::cell_order`], cells of one largest diameter) and puts the centres
/// back in the drawn numbering. Drawn at random, neighbours sit anywhere in memory, and the
/// pair loop of every step misses the cache: in the first 90 s of a 10⁶-disk packing, 138
/// steps in the drawn order against 659 in cell order; at 10⁵ disks 5.8 against 3.6 ms per
/// step (BENCHMARKS.md, "Jammed starts"). Packings of fewer disks keep the drawn order and
/// its rounding, so that a 10⁵-disk packing is the one BENCHMARKS.md relaxes.
pub const PACKING_RENUMBER_MIN_DISKS: usize = 1 << 17;

/// A soft-disk packing at a given liquid fraction and what it is.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftPacking {
    /// The packing: the bubbles at the minimised soft-disk positions, box at the target φ.
    pub foam: Foam,
    /// How the minimisation ended.
    pub minimum: SoftDiskMinimum,
    /// Largest overlap 1 − d/(R_i + R_j).
    pub max_overlap: Real,
    /// Overlapping pairs.
    pub contacts: usize,
    /// Disks left with fewer than 3 contacts when such disks are removed recursively.
    pub rattlers: usize,
}

/// A packing of `n` soft disks at liquid fraction `phi` — the start of a jammed foam below
/// the reach of [`random_unjammed_in`] (φ ≳ 0.17) (see below). Radii, box and seed use as in
/// [`random_unjammed_in`] (so the bubbles are the same for a seed); the centres are
/// uniformly random in the box at φ, and the soft-disk energy V = Σ ½ (1 − d/σ)² of
/// O'Hern et al. (PRE 68, 011306 (2003), eq. 1) is minimised by FIRE
/// ([`soft_disk_minimise`]) until the largest net force is below
/// [`PACKING_FORCE_TOLERANCE`] (above jamming, where the disks part, that leaves overlaps
/// of at most ~1e-4 of σ), no pair overlaps, or V/N ≤ 1e-16. This is their protocol at
/// fixed φ without the bisection for φ_J. Below jamming the disks overlap by up to a few
/// percent of σ, so the foam is not a Morse–Witten equilibrium; relaxing it at the same φ
/// makes one (tested at φ = 0.14 and 0.13; at 0.12 a soft-disk overlap can exceed the
/// validity limit of eq. (10), and [`crate::solver::relax_at`] then relaxes the packing
/// wetter first and steps back down). Deterministic
/// for a seed.
pub fn soft_disk_packing_in(
    n: usize,
    cv: Real,
    phi: Real,
    aspect: Real,
    seed: u64,
) -> Result<SoftPacking, GenerateError> {
    soft_disk_packing_observed(n, cv, phi, aspect, seed, &mut |_| Control::Continue)
}

/// [`soft_disk_packing_in`] with an observer: before every FIRE step of the minimisation it
/// is shown the steps so far and the largest net force (soft-disk units, against
/// [`PACKING_FORCE_TOLERANCE`]); [`Control::Stop`] ends the minimisation with
/// [`GenerateError::Interrupted`]. For progress reports and clean stops of large packings
/// (10⁵ disks: 44 645 steps, 4 min).
pub fn soft_disk_packing_observed(
    n: usize,
    cv: Real,
    phi: Real,
    aspect: Real,
    seed: u64,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> Result<SoftPacking, GenerateError> {
    let packing = soft_disk_packing_resumed(n, cv, phi, aspect, seed, None, observe)?;
    match packing.minimum.stop {
        SoftDiskStop::Interrupted => Err(GenerateError::Interrupted {
            fire_steps: packing.minimum.fire_steps,
        }),
        _ => Ok(packing),
    }
}

/// [`soft_disk_packing_observed`], the minimisation started from the centres of `from`
/// instead of the drawn ones where it is given: a packing that an interrupted minimisation
/// left, whose radii and box must be, bit for bit, those the settings draw (else
/// [`GenerateError::NotThisPacking`]). FIRE starts at rest from there, so a resumed packing
/// is a minimum of the same disks, not the bits of the uninterrupted one. An observer's
/// [`Control::Stop`] returns the centres reached, with [`SoftDiskStop::Interrupted`] and the
/// FIRE steps of this call.
pub fn soft_disk_packing_resumed(
    n: usize,
    cv: Real,
    phi: Real,
    aspect: Real,
    seed: u64,
    from: Option<&Foam>,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> Result<SoftPacking, GenerateError> {
    let start = (n, cv, phi, aspect, seed);
    packing_renumbered_from(start, from, PACKING_RENUMBER_MIN_DISKS, observe)
}

/// [`soft_disk_packing_resumed`] for the start (n, cv, phi, aspect, seed), minimised in
/// cell order from `renumber_from` disks on.
fn packing_renumbered_from(
    (n, cv, phi, aspect, seed): (usize, Real, Real, Real, u64),
    from: Option<&Foam>,
    renumber_from: usize,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> Result<SoftPacking, GenerateError> {
    let (mut rng, radii, disk_area) = seeded_radii(n, cv, phi, aspect, seed)?;
    let (lx, ly) = box_sides(disk_area / (1.0 - phi), aspect);
    let bx = PeriodicBox::new(lx, ly).map_err(FoamError::from)?;
    let mut pos: Vec<Vec2> = match from {
        None => (0..n)
            .map(|_| Vec2::new(rng.random::<Real>() * lx, rng.random::<Real>() * ly))
            .collect(),
        Some(foam) => {
            let mismatch = if foam.len() != n {
                Some(format!("has {} disks, not {n}", foam.len()))
            } else if foam.radii() != radii.as_slice() {
                Some("has other radii than the settings draw".to_string())
            } else if foam.periodic_box() != &bx {
                Some(format!(
                    "has the box {} × {}, not {lx} × {ly}",
                    foam.periodic_box().lx(),
                    foam.periodic_box().ly()
                ))
            } else {
                None
            };
            if let Some(detail) = mismatch {
                return Err(GenerateError::NotThisPacking(detail));
            }
            foam.positions().to_vec()
        }
    };
    let protocol = JammingProtocol {
        force_tolerance: PACKING_FORCE_TOLERANCE,
        ..JammingProtocol::default()
    };
    protocol.check()?;
    let mut list = NeighbourList::new(SOFT_DISK_SKIN);
    // A copy numbered in cell order is minimised, and its centres put back in the drawn
    // numbering.
    let order = (n >= renumber_from).then(|| {
        let side = 2.0 * radii.iter().copied().fold(0.0, Real::max);
        crate::grid::cell_order(&bx, &pos, side)
    });
    let outcome = match &order {
        None => minimise_with(&bx, &mut pos, &radii, &protocol, &mut list, observe),
        Some(order) => {
            let mut work: Vec<Vec2> = order.iter().map(|&k| pos[k as usize]).collect();
            let work_radii: Vec<Real> = order.iter().map(|&k| radii[k as usize]).collect();
            let outcome = minimise_with(&bx, &mut work, &work_radii, &protocol, &mut list, observe);
            for (&k, p) in order.iter().zip(&work) {
                pos[k as usize] = *p;
            }
            outcome
        }
    };
    let pos: Vec<Vec2> = pos.iter().map(|p| bx.wrap(*p)).collect();
    let minimum = match outcome {
        Ok(minimum) => minimum,
        // The centres reached, with their energy and largest force.
        Err(GenerateError::Interrupted { fire_steps }) => {
            let mut pairs = Vec::new();
            CellGrid::new().candidate_pairs(&bx, &pos, &radii, 0.0, &mut pairs);
            let mut force = vec![Vec2::ZERO; n];
            let (energy, _) = soft_disk_forces(&bx, &pos, &radii, &pairs, &mut force);
            SoftDiskMinimum {
                energy_per_particle: energy / n as Real,
                max_force: force.iter().map(|f| f.length()).fold(0.0, Real::max),
                jammed: false,
                stop: SoftDiskStop::Interrupted,
                fire_steps,
            }
        }
        Err(e) => return Err(e),
    };
    let (contacts, rattlers, _, max_overlap) = contact_census(&bx, &pos, &radii);
    let foam = Foam::new(bx, Bubbles::new(pos, radii).map_err(FoamError::from)?)?;
    Ok(SoftPacking {
        foam,
        minimum,
        max_overlap,
        contacts,
        rattlers,
    })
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

    /// Minimised in cell order, a packing keeps the drawn numbering (the same radii in the
    /// same order, the same box) and is a soft-disk minimum as the drawn order's is: its
    /// largest net force, summed here over all pairs, is below the tolerance.
    #[test]
    fn a_packing_minimised_in_cell_order_keeps_the_drawn_numbering() {
        let start = (2000, 0.2, 0.14, 1.0, 5);
        let quiet = &mut |_: &Progress| Control::Continue;
        let drawn = packing_renumbered_from(start, None, usize::MAX, quiet).unwrap();
        let sorted = packing_renumbered_from(start, None, 0, quiet).unwrap();
        assert_eq!(sorted.foam.radii(), drawn.foam.radii());
        assert_eq!(sorted.foam.periodic_box(), drawn.foam.periodic_box());
        assert_ne!(sorted.foam.positions(), drawn.foam.positions());
        let f = &sorted.foam;
        let mut pairs = Vec::new();
        crate::grid::brute_force_pairs(f.periodic_box(), f.positions(), f.radii(), 0.0, &mut pairs);
        let mut force = vec![Vec2::ZERO; f.len()];
        let (energy, overlapping) = soft_disk_forces(
            f.periodic_box(),
            f.positions(),
            f.radii(),
            &pairs,
            &mut force,
        );
        let largest = force.iter().map(|v| v.length()).fold(0.0, Real::max);
        assert!(
            largest < PACKING_FORCE_TOLERANCE,
            "largest net force {largest:e}"
        );
        assert_eq!(overlapping, sorted.contacts);
        let e = energy / f.len() as Real;
        assert!(
            (e - sorted.minimum.energy_per_particle).abs() <= 1e-9 * e,
            "energy per disk {e:e} against {:e}",
            sorted.minimum.energy_per_particle
        );
    }

    /// Stopped after 300 FIRE steps, a packing comes back with the centres reached, and
    /// resumed from them it becomes a minimum of the same disks; a packing of other settings
    /// is not resumed.
    #[test]
    fn an_interrupted_packing_resumes_to_a_minimum_of_the_same_disks() {
        let mut stop_at_300 = |p: &Progress| {
            if p.iterations >= 300 {
                Control::Stop
            } else {
                Control::Continue
            }
        };
        let part =
            soft_disk_packing_resumed(500, 0.2, 0.14, 1.0, 3, None, &mut stop_at_300).unwrap();
        assert_eq!(part.minimum.stop, SoftDiskStop::Interrupted);
        assert_eq!(part.minimum.fire_steps, 300);
        assert!(part.minimum.max_force > PACKING_FORCE_TOLERANCE);
        let quiet = &mut |_: &Progress| Control::Continue;
        let done =
            soft_disk_packing_resumed(500, 0.2, 0.14, 1.0, 3, Some(&part.foam), quiet).unwrap();
        assert_eq!(done.minimum.stop, SoftDiskStop::ForceBalanced);
        assert!(done.minimum.max_force < PACKING_FORCE_TOLERANCE);
        assert_eq!(done.foam.radii(), part.foam.radii());
        let fresh = soft_disk_packing_in(500, 0.2, 0.14, 1.0, 3).unwrap();
        assert_eq!(done.foam.radii(), fresh.foam.radii());
        assert_eq!(done.foam.periodic_box(), fresh.foam.periodic_box());
        for (seed, aspect) in [(4, 1.0), (3, 1.5)] {
            let other =
                soft_disk_packing_resumed(500, 0.2, 0.14, aspect, seed, Some(&part.foam), quiet);
            assert!(
                matches!(other, Err(GenerateError::NotThisPacking(_))),
                "seed {seed}, aspect {aspect}: {other:?}"
            );
        }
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
