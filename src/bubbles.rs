//! Bubbles as structure-of-arrays: centre positions and undeformed radii R_i.
//!
//! Constructors check the invariants every solver relies on: at least two bubbles, finite
//! coordinates, finite positive radii. Positions are stored as given (they need not be
//! inside the box); [`crate::space::PeriodicBox::wrap`] maps them in.

use crate::math::{Real, Vec2};

/// Centres `c_i` and radii `R_i` of N bubbles (lengths in units of the mean radius R0).
#[derive(Debug, Clone, PartialEq)]
pub struct Bubbles {
    positions: Vec<Vec2>,
    radii: Vec<Real>,
}

/// Why a set of bubbles was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BadBubbles {
    /// Not one radius per centre.
    #[error("{positions} positions but {radii} radii")]
    LengthMismatch {
        /// Centres given.
        positions: usize,
        /// Radii given.
        radii: usize,
    },
    /// Fewer than two bubbles.
    #[error("a foam needs at least 2 bubbles, got {0}")]
    TooFew(usize),
    /// A radius that is not finite and positive.
    #[error("bubble {index}: radius {radius} is not finite and positive")]
    BadRadius {
        /// The bubble.
        index: usize,
        /// Its radius.
        radius: Real,
    },
    /// A centre that is not finite.
    #[error("bubble {index}: position ({x}, {y}) is not finite")]
    BadPosition {
        /// The bubble.
        index: usize,
        /// Its centre's x.
        x: Real,
        /// Its centre's y.
        y: Real,
    },
}

impl Bubbles {
    /// Bubbles with the given centres and radii.
    pub fn new(positions: Vec<Vec2>, radii: Vec<Real>) -> Result<Self, BadBubbles> {
        if positions.len() != radii.len() {
            return Err(BadBubbles::LengthMismatch {
                positions: positions.len(),
                radii: radii.len(),
            });
        }
        if radii.len() < 2 {
            return Err(BadBubbles::TooFew(radii.len()));
        }
        for (index, &radius) in radii.iter().enumerate() {
            if !(radius.is_finite() && radius > 0.0) {
                return Err(BadBubbles::BadRadius { index, radius });
            }
        }
        for (index, p) in positions.iter().enumerate() {
            if !p.is_finite() {
                return Err(BadBubbles::BadPosition {
                    index,
                    x: p.x,
                    y: p.y,
                });
            }
        }
        Ok(Self { positions, radii })
    }

    /// Number of bubbles.
    pub fn len(&self) -> usize {
        self.radii.len()
    }

    /// Always false: a foam has at least two bubbles.
    pub fn is_empty(&self) -> bool {
        self.radii.is_empty()
    }

    /// The centres.
    pub fn positions(&self) -> &[Vec2] {
        &self.positions
    }

    /// Mutable centres (the solvers move them; radii never change).
    pub fn positions_mut(&mut self) -> &mut [Vec2] {
        &mut self.positions
    }

    /// The radii (R0 units).
    pub fn radii(&self) -> &[Real] {
        &self.radii
    }

    /// The largest radius.
    pub fn max_radius(&self) -> Real {
        self.radii.iter().copied().fold(0.0, Real::max)
    }

    /// Mean radius ⟨R⟩, the length unit R0 of the normalised energy (eq. 18).
    pub fn mean_radius(&self) -> Real {
        self.radii.iter().sum::<Real>() / self.len() as Real
    }

    /// Total undeformed area Σ π R_i².
    pub fn disk_area(&self) -> Real {
        self.radii
            .iter()
            .map(|r| std::f64::consts::PI * r * r)
            .sum()
    }

    /// Polydispersity as the coefficient of variation std(R)/⟨R⟩ (population std):
    /// the number users set (see the physics notes).
    pub fn polydispersity_cv(&self) -> Real {
        let n = self.len() as Real;
        let mean = self.mean_radius();
        let var = self.radii.iter().map(|r| (r - mean).powi(2)).sum::<Real>() / n;
        var.sqrt() / mean
    }

    /// The paper's printed formula sqrt(⟨R²⟩/⟨R⟩²) − 1, reported beside the CV.
    pub fn polydispersity_paper(&self) -> Real {
        let n = self.len() as Real;
        let mean = self.mean_radius();
        let mean_sq = self.radii.iter().map(|r| r * r).sum::<Real>() / n;
        (mean_sq / (mean * mean)).sqrt() - 1.0
    }
}
