//! The equilibrium conditions (A)–(D) of section 3.2, checked on a foam state, independently
//! of the solver that produced it.
//!
//! - (A) eq. (10): the stored x_ij equals −(R_i/2π) Σ_k F_ik g(Δθ_jk) − q_ij F_ij² on every
//!   contact of every bubble;
//! - (B) eq. (11): R_i − x_ij + R_j − x_ji = |c_i − c_j| on every contact;
//! - (C) eq. (12): F_ij = F_ji — the contact store holds one force per contact, so this holds
//!   by construction of the state; solvers that keep two (the paper's) report it themselves;
//! - (D) eq. (13): the net force on every bubble vanishes;
//! - every contact force is ≥ 0, and no non-contacting pair overlaps by eq. (17).
//!
//! Net force alone is not enough: in an ordered foam it vanishes by symmetry for any set of
//! equal forces (docs/physics.md, "What equilibrium means").

use crate::contacts::canonical_key;
use crate::foam::Foam;
use crate::grid::{CandidatePair, CellGrid};
use crate::math::Real;
use crate::morse_witten::{g_between, overlap_eq17, quadratic_coefficient, rho, G_ABS_MAX};
use std::collections::HashSet;
use std::f64::consts::PI;

/// Tolerances of the equilibrium test. Defaults: net force 1e-4 γ (the paper's criterion;
/// an optional relative limit, off by default, also bounds it by a fraction of the mean
/// contact force — near jamming, where forces are ~1e-3 γ, that keeps them accurate, but
/// above jamming it makes FIRE chase vanishing overlaps for 10^5 steps);
/// eqs. (10) and (11) to 1e-8 R0 (deformations near jamming are ~1e-4 R0, so this is a
/// relative accuracy of 1e-4 there and far better deeper in); overlap by eq. (17) 1e-8 R0;
/// a force counts as negative below −1e-12 γ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Largest allowed net force (γ).
    pub net_force: Real,
    /// Largest allowed net force relative to the mean contact force (0: not used).
    pub relative_net_force: Real,
    /// Largest allowed residual of eqs. (10) and (11) (R0).
    pub deformation: Real,
    /// Largest allowed eq. (17) overlap of a non-contacting pair (R0).
    pub overlap: Real,
    /// Largest allowed negative contact force (γ).
    pub negative_force: Real,
}

impl Tolerances {
    /// The net-force limit for a state whose mean contact force is `mean_force`:
    /// min(net_force, relative_net_force × mean_force), or net_force alone if the relative
    /// limit is 0.
    pub fn net_force_limit(&self, mean_force: Real) -> Real {
        if self.relative_net_force > 0.0 {
            self.net_force.min(self.relative_net_force * mean_force)
        } else {
            self.net_force
        }
    }
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            net_force: 1e-4,
            relative_net_force: 0.0,
            deformation: 1e-8,
            overlap: 1e-8,
            negative_force: 1e-12,
        }
    }
}

/// A residual and where it is largest.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Worst {
    /// The largest residual.
    pub value: Real,
    /// Bubble (for net force) or contact index (for contact conditions).
    pub at: Option<usize>,
}

impl Worst {
    /// Where the worst residual is, as words: "contact 6" (or "bubble 6"), or "an unknown
    /// contact" when no entry had a comparable residual (a NaN).
    fn place(&self, what: &str) -> String {
        match self.at {
            Some(k) => format!("{what} {k}"),
            None => format!("an unknown {what}"),
        }
    }

    fn offer(&mut self, value: Real, at: usize) {
        if value > self.value || value.is_nan() {
            self.value = value;
            self.at = Some(at);
        }
    }
}

/// A non-contacting pair whose profiles overlap (eq. 17).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overlap {
    /// The pair.
    pub pair: CandidatePair,
    /// x_ij of eq. (17) (> 0 is an overlap).
    pub value: Real,
}

/// The residual of every condition on a foam state.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumCheck {
    /// max |x_ij − eq. (10)| over both ends of every contact (contact index).
    pub eq10: Worst,
    /// max |R_i − x_ij + R_j − x_ji − d_ij| (contact index).
    pub eq11: Worst,
    /// max |net force| of eq. (13) (bubble index).
    pub net_force: Worst,
    /// Mean contact force (0 without contacts), the scale of the relative net-force test.
    pub mean_force: Real,
    /// max (−F_ij), i.e. the most negative force, 0 if none (contact index).
    pub negative_force: Worst,
    /// The largest eq. (17) overlap of a non-contacting pair (None if none is positive).
    pub overlap: Option<Overlap>,
}

impl EquilibriumCheck {
    /// Which condition fails first at these tolerances, as a sentence; None if all hold.
    pub fn failure(&self, tol: &Tolerances) -> Option<String> {
        if exceeds(self.eq10.value, tol.deformation) {
            return Some(format!(
                "eq. (10) residual {:.3e} at {} exceeds {:.1e}",
                self.eq10.value,
                self.eq10.place("contact"),
                tol.deformation
            ));
        }
        if exceeds(self.eq11.value, tol.deformation) {
            return Some(format!(
                "eq. (11) residual {:.3e} at {} exceeds {:.1e}",
                self.eq11.value,
                self.eq11.place("contact"),
                tol.deformation
            ));
        }
        let limit = tol.net_force_limit(self.mean_force);
        if exceeds(self.net_force.value, limit) {
            return Some(format!(
                "net force {:.3e} on {} exceeds {:.1e} (min of {:.1e} γ and {:.1e} × mean force {:.3e})",
                self.net_force.value,
                self.net_force.place("bubble"),
                limit,
                tol.net_force,
                tol.relative_net_force,
                self.mean_force
            ));
        }
        if exceeds(self.negative_force.value, tol.negative_force) {
            return Some(format!(
                "negative force {:.3e} at {}",
                -self.negative_force.value,
                self.negative_force.place("contact")
            ));
        }
        if let Some(o) = self.overlap {
            if o.value > tol.overlap {
                return Some(format!(
                    "bubbles {} and {} overlap by {:.3e} (eq. 17) without a contact",
                    o.pair.i, o.pair.j, o.value
                ));
            }
        }
        None
    }

    /// Whether every condition holds within `tol`.
    pub fn passes(&self, tol: &Tolerances) -> bool {
        self.failure(tol).is_none()
    }
}

/// A residual above its limit; NaN counts as above.
fn exceeds(value: Real, limit: Real) -> bool {
    value.is_nan() || value > limit
}

/// Evaluate every condition on `foam` (its contacts must be indexed and their geometry
/// current, as every solver leaves them).
pub fn check(foam: &Foam) -> EquilibriumCheck {
    let cs = &foam.contacts;
    let radii = foam.radii();
    let mut eq10 = Worst::default();
    let mut eq11 = Worst::default();
    let mut negative_force = Worst::default();
    for b in 0..foam.len() {
        let slots = cs.slots_of(b);
        for s in slots.clone() {
            let us = cs.slot_direction(s);
            let sum: Real = slots
                .clone()
                .map(|t| cs.force[cs.slot_contact(t)] * g_between(us, cs.slot_direction(t)))
                .sum();
            let c = cs.slot_contact(s);
            let partner = cs.slot_partner(s);
            let predicted = -radii[b] * sum / (2.0 * PI)
                - quadratic_coefficient(radii[b], radii[partner]) * cs.force[c] * cs.force[c];
            eq10.offer((cs.slot_deformation(s) - predicted).abs(), c);
        }
    }
    for c in 0..cs.len() {
        let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
        let lhs = radii[i] - cs.x_ij[c] + radii[j] - cs.x_ji[c];
        eq11.offer((lhs - cs.distance[c]).abs(), c);
        negative_force.offer(-cs.force[c], c);
    }
    let mut net_force = Worst::default();
    for (b, f) in foam.net_forces().iter().enumerate() {
        net_force.offer(f.length(), b);
    }
    let mean_force = if cs.is_empty() {
        0.0
    } else {
        cs.force.iter().sum::<Real>() / cs.len() as Real
    };
    EquilibriumCheck {
        eq10,
        eq11,
        net_force,
        mean_force,
        negative_force,
        overlap: worst_overlap(foam),
    }
}

/// The largest eq. (17) overlap among pairs that are not contacts.
fn worst_overlap(foam: &Foam) -> Option<Overlap> {
    let cs = &foam.contacts;
    let radii = foam.radii();
    let pos = foam.positions();
    let bx = foam.periodic_box();
    // Bound of each bubble's outward bulge, R max|g| Σ |F| / 2π (any sign of force).
    let bulge: Vec<Real> = (0..foam.len())
        .map(|b| {
            let sum: Real = cs
                .slots_of(b)
                .map(|s| cs.force[cs.slot_contact(s)].abs())
                .sum();
            radii[b] * G_ABS_MAX * sum / (2.0 * PI)
        })
        .collect();
    let margin = 2.0 * bulge.iter().copied().fold(0.0, Real::max);
    let mut pairs = Vec::new();
    CellGrid::new().candidate_pairs(bx, pos, radii, margin, &mut pairs);
    let contacts: HashSet<(u32, u32, i32, i32)> = (0..cs.len()).map(|c| cs.key(c)).collect();
    let mut worst: Option<Overlap> = None;
    for p in pairs {
        if contacts.contains(&canonical_key(p.i, p.j, p.shift)) {
            continue;
        }
        let (i, j) = (p.i as usize, p.j as usize);
        let d = bx.displacement(pos[i], pos[j], p.shift);
        let dist = d.length();
        if dist >= radii[i] + radii[j] + bulge[i] + bulge[j] {
            continue;
        }
        let u = d / dist;
        let profile = |b: usize, dir| {
            rho(
                radii[b],
                dir,
                cs.slots_of(b)
                    .map(|s| (cs.slot_direction(s), cs.force[cs.slot_contact(s)])),
            )
        };
        let value = overlap_eq17(radii[i], radii[j], profile(i, u), profile(j, -u), dist);
        if worst.is_none_or(|w| value > w.value) {
            worst = Some(Overlap { pair: p, value });
        }
    }
    worst.filter(|w| w.value > 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The failed condition names its contact or bubble by number ("contact 6"), never as
    /// `Some(6)`.
    #[test]
    fn a_failed_condition_names_its_contact_in_words() {
        let ok = Worst {
            value: 0.0,
            at: None,
        };
        let mut check = EquilibriumCheck {
            eq10: Worst {
                value: 1.0,
                at: Some(6),
            },
            eq11: ok,
            net_force: ok,
            mean_force: 1.0,
            negative_force: ok,
            overlap: None,
        };
        let tol = Tolerances::default();
        let text = check.failure(&tol).unwrap();
        assert!(text.contains("at contact 6 exceeds"), "{text}");
        check.eq10 = ok;
        check.net_force = Worst {
            value: 1.0,
            at: Some(3),
        };
        let text = check.failure(&tol).unwrap();
        assert!(
            text.starts_with("net force 1.000e0 on bubble 3 exceeds"),
            "{text}"
        );
        check.net_force = ok;
        check.negative_force = Worst {
            value: 1.0,
            at: None,
        };
        let text = check.failure(&tol).unwrap();
        assert!(text.contains("at an unknown contact"), "{text}");
        assert!(!text.contains("None"), "{text}");
    }
}
