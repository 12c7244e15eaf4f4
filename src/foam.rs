//! A foam: bubbles in a periodic box with their contact network, the state every solver
//! reads and writes and every observable is computed from.
//!
//! Liquid fraction φ = 1 − Σ π R_i² / (Lx Ly) (docs/physics.md). [`Foam::set_liquid_fraction`]
//! rescales the box and the centres affinely at fixed radii and keeps the contacts and their
//! forces, so that a step of a sweep starts from the previous equilibrium.

use crate::bubbles::{BadBubbles, Bubbles};
use crate::contacts::ContactStore;
use crate::math::{Real, Vec2};
use crate::space::{BadBox, PeriodicBox};

/// A foam state: box, bubbles, contacts with forces F_ij and deformations x_ij, x_ji.
#[derive(Debug, Clone, PartialEq)]
pub struct Foam {
    bx: PeriodicBox,
    bubbles: Bubbles,
    /// The contact network: every contact with F > 0 after a converged solve. Changed only
    /// inside the crate (the solvers), which keep its per-bubble index current.
    pub(crate) contacts: ContactStore,
}

/// Why a foam could not be built or changed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FoamError {
    /// The box is not valid.
    #[error(transparent)]
    Box(#[from] BadBox),
    /// The bubbles are not valid.
    #[error(transparent)]
    Bubbles(#[from] BadBubbles),
    /// A bubble too large for the box.
    #[error(
        "bubble {index} has diameter {diameter} but the shorter box side is {side}: a bubble's \
         diameter must be below half of it ({}) for the minimum-image convention to hold",
        .side / 2.0
    )]
    BubbleTooLarge {
        /// The bubble.
        index: usize,
        /// Its diameter.
        diameter: Real,
        /// The shorter box side.
        side: Real,
    },
    /// A box whose area Lx·Ly overflows (sides beyond ~1e154 R0): its liquid fraction is 1
    /// to double precision, and scaling it to another would make the centres coincide.
    #[error(
        "the box {} × {} is too large to set a liquid fraction: its area Lx·Ly overflows \
         (the disks cover 0 of it to double precision); give a box of sides below 1e150",
        crate::io::number(*.lx),
        crate::io::number(*.ly)
    )]
    AreaOverflow {
        /// Box side along x.
        lx: Real,
        /// Box side along y.
        ly: Real,
    },
    /// A liquid fraction outside (0, 1).
    #[error("liquid fraction {0} is outside (0, 1)")]
    BadLiquidFraction(Real),
}

impl Foam {
    /// A foam without contacts. Every bubble must have a diameter below half the shorter
    /// box side (the minimum image of each pair must be unique).
    pub fn new(bx: PeriodicBox, bubbles: Bubbles) -> Result<Self, FoamError> {
        check_sizes(&bx, &bubbles)?;
        let mut contacts = ContactStore::new();
        contacts.index(bubbles.len());
        Ok(Self {
            bx,
            bubbles,
            contacts,
        })
    }

    /// A foam with a given contact network (geometry and per-bubble view refreshed here).
    pub fn with_contacts(
        bx: PeriodicBox,
        bubbles: Bubbles,
        mut contacts: ContactStore,
    ) -> Result<Self, FoamError> {
        check_sizes(&bx, &bubbles)?;
        contacts.refresh_geometry(&bx, bubbles.positions());
        contacts.index(bubbles.len());
        Ok(Self {
            bx,
            bubbles,
            contacts,
        })
    }

    /// The contact network (read-only: [`Foam::with_contacts`] builds a foam with given
    /// contacts, the solvers change them).
    pub fn contacts(&self) -> &ContactStore {
        &self.contacts
    }

    /// The periodic box.
    pub fn periodic_box(&self) -> &PeriodicBox {
        &self.bx
    }

    /// The bubbles (centres and radii).
    pub fn bubbles(&self) -> &Bubbles {
        &self.bubbles
    }

    /// Number of bubbles.
    pub fn len(&self) -> usize {
        self.bubbles.len()
    }

    /// Always false: a foam has at least two bubbles.
    pub fn is_empty(&self) -> bool {
        self.bubbles.is_empty()
    }

    /// The centres.
    pub fn positions(&self) -> &[Vec2] {
        self.bubbles.positions()
    }

    /// The radii.
    pub fn radii(&self) -> &[Real] {
        self.bubbles.radii()
    }

    /// Replace the centres (solvers' output); contact geometry is refreshed.
    pub fn set_positions(&mut self, positions: &[Vec2]) {
        self.bubbles.positions_mut().copy_from_slice(positions);
        self.contacts
            .refresh_geometry(&self.bx, self.bubbles.positions());
    }

    /// Liquid fraction φ = 1 − Σ π R_i² / (Lx Ly).
    pub fn liquid_fraction(&self) -> Real {
        1.0 - self.bubbles.disk_area() / self.bx.area()
    }

    /// Set φ by rescaling the box and the centres affinely at fixed radii, keeping the
    /// contacts and their forces (deformations are stale until the next solve).
    pub fn set_liquid_fraction(&mut self, phi: Real) -> Result<(), FoamError> {
        if !(phi > 0.0 && phi < 1.0) {
            return Err(FoamError::BadLiquidFraction(phi));
        }
        if !self.bx.area().is_finite() {
            return Err(FoamError::AreaOverflow {
                lx: self.bx.lx(),
                ly: self.bx.ly(),
            });
        }
        let area = self.bubbles.disk_area() / (1.0 - phi);
        let s = (area / self.bx.area()).sqrt();
        let new_box = self.bx.scaled(s);
        check_sizes(&new_box, &self.bubbles)?;
        self.bx = new_box;
        for p in self.bubbles.positions_mut() {
            *p *= s;
        }
        self.contacts
            .refresh_geometry(&self.bx, self.bubbles.positions());
        Ok(())
    }

    /// Every centre mapped into the box; contact image shifts adjusted so that every
    /// contact joins the same two bubble images as before.
    pub fn wrap_positions(&mut self) {
        let before: Vec<Vec2> = self.bubbles.positions().to_vec();
        for p in self.bubbles.positions_mut() {
            *p = self.bx.wrap(*p);
        }
        let after = self.bubbles.positions();
        for c in 0..self.contacts.len() {
            let (i, j) = (self.contacts.i[c] as usize, self.contacts.j[c] as usize);
            let d = self
                .bx
                .displacement(before[i], before[j], self.contacts.shift[c]);
            // The shift that reproduces the same vector from the wrapped centres.
            self.contacts.shift[c] = self.bx.min_image_shift(after[i] + d, after[j]);
        }
        self.contacts.refresh_geometry(&self.bx, after);
    }

    /// The same foam with its bubbles in the order `order` (new bubble k is old bubble
    /// `order[k]`, a permutation of 0..N), contacts relabelled with it: nothing moves, so
    /// every observable is the same, bubble by bubble.
    pub fn renumbered(&self, order: &[u32]) -> Foam {
        assert_eq!(
            order.len(),
            self.len(),
            "a renumbering lists every bubble once"
        );
        let new_label = inverse_permutation(order);
        let pick = |b: &[Real]| order.iter().map(|&o| b[o as usize]).collect::<Vec<_>>();
        let positions = order
            .iter()
            .map(|&o| self.positions()[o as usize])
            .collect();
        let bubbles = Bubbles::new(positions, pick(self.radii()))
            .expect("a permutation of valid bubbles is valid");
        let mut contacts = self.contacts.relabelled(&new_label);
        contacts.index(self.len());
        Foam {
            bx: self.bx,
            bubbles,
            contacts,
        }
    }

    /// Net force on every bubble, eq. (13): Σ_j F_ij (c_i − c_j)/|c_i − c_j| (repulsive
    /// contact forces push bubble i away from j).
    pub fn net_forces(&self) -> Vec<Vec2> {
        let mut net = vec![Vec2::ZERO; self.len()];
        let cs = &self.contacts;
        for c in 0..cs.len() {
            let f = cs.force[c] * cs.normal[c];
            net[cs.i[c] as usize] -= f;
            net[cs.j[c] as usize] += f;
        }
        net
    }
}

fn check_sizes(bx: &PeriodicBox, bubbles: &Bubbles) -> Result<(), FoamError> {
    let side = bx.min_side();
    for (index, &r) in bubbles.radii().iter().enumerate() {
        if 2.0 * r >= 0.5 * side {
            return Err(FoamError::BubbleTooLarge {
                index,
                diameter: 2.0 * r,
                side,
            });
        }
    }
    Ok(())
}

/// The inverse of the permutation `order` (new index → old): for every old index its new
/// one. Panics if `order` lists an index twice (a programming error, not bad input).
pub(crate) fn inverse_permutation(order: &[u32]) -> Vec<u32> {
    let mut new_label = vec![u32::MAX; order.len()];
    for (k, &old) in order.iter().enumerate() {
        assert_eq!(
            new_label[old as usize],
            u32::MAX,
            "bubble {old} listed twice"
        );
        new_label[old as usize] = k as u32;
    }
    new_label
}
