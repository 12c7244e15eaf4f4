//! The contact store: structure-of-arrays over contacts, with a per-bubble (CSR) view.
//!
//! A contact c joins bubble `i[c]` to the image `shift[c]` of bubble `j[c]` (see
//! [`crate::space::PeriodicBox::displacement`]). Per contact it keeps the unit normal
//! n_c from i towards j, the centre distance d_c, the force F_c = F_ij = F_ji (eq. 12) and
//! the two deformations x_ij, x_ji (eq. 10). Morse–Witten is many-body: the deformation of
//! a bubble depends on all its contacts, so each bubble also sees its contacts as a
//! contiguous run of *slots* (`slots_of(b)`), each slot carrying the direction from that
//! bubble towards the partner. `slot_of[c]` gives the two slots of a contact in O(1).

use crate::math::{IVec2, Real, Vec2};
use crate::space::PeriodicBox;
use std::ops::Range;

/// Which end of a contact a slot belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The slot belongs to bubble `i[c]`; its partner is `j[c]`.
    I,
    /// The slot belongs to bubble `j[c]`; its partner is `i[c]`.
    J,
}

/// A contact's identity whichever end is called i: (i, j, shift.x, shift.y) with i < j.
pub type ContactKey = (u32, u32, i32, i32);

/// The [`ContactKey`] of the pair (i, j) at image `shift`: the ends swapped, and the shift
/// negated, when i > j.
#[inline]
pub fn canonical_key(i: u32, j: u32, shift: IVec2) -> ContactKey {
    if i < j {
        (i, j, shift.x, shift.y)
    } else {
        (j, i, -shift.x, -shift.y)
    }
}

/// Contacts (or candidate pairs) of a foam.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactStore {
    /// The first bubble of each contact.
    pub i: Vec<u32>,
    /// The second bubble of each contact.
    pub j: Vec<u32>,
    /// The image of bubble j that touches bubble i (box periods).
    pub shift: Vec<IVec2>,
    /// Unit vector from c_i towards the image of c_j.
    pub normal: Vec<Vec2>,
    /// Centre distance |c_j + shift − c_i|.
    pub distance: Vec<Real>,
    /// F_ij = F_ji (γ units).
    pub force: Vec<Real>,
    /// Deformation of bubble i at this contact.
    pub x_ij: Vec<Real>,
    /// Deformation of bubble j at this contact.
    pub x_ji: Vec<Real>,
    // CSR per-bubble view, rebuilt by `index`.
    offsets: Vec<u32>,
    slot_contact: Vec<u32>,
    slot_side: Vec<Side>,
    slot_of: Vec<[u32; 2]>,
}

impl ContactStore {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// Whether there is no contact.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Remove every contact (keeps allocations).
    pub fn clear(&mut self) {
        self.i.clear();
        self.j.clear();
        self.shift.clear();
        self.normal.clear();
        self.distance.clear();
        self.force.clear();
        self.x_ij.clear();
        self.x_ji.clear();
        self.offsets.clear();
        self.slot_contact.clear();
        self.slot_side.clear();
        self.slot_of.clear();
    }

    /// The [`ContactKey`] of contact `c`.
    #[inline]
    pub fn key(&self, c: usize) -> ContactKey {
        canonical_key(self.i[c], self.j[c], self.shift[c])
    }

    /// A store of the contacts (i\[c\], j\[c\], shift\[c\]) with forces `force` and zero
    /// deformations: [`Self::push`] of each in turn, without the pushes. Geometry and the
    /// per-bubble view are stale until [`Self::refresh_geometry`] and [`Self::index`].
    pub fn from_columns(i: Vec<u32>, j: Vec<u32>, shift: Vec<IVec2>, force: Vec<Real>) -> Self {
        let m = i.len();
        assert!(
            j.len() == m && shift.len() == m && force.len() == m,
            "columns of one length"
        );
        // The zeros of the other columns come zeroed from the allocator; these are written,
        // on the team for the candidates of a foam that uses it.
        let normal = if m >= 2 * crate::solver::forces::THREADS_MIN_BUBBLES {
            crate::team::collect(m, |_| Vec2::ZERO)
        } else {
            vec![Vec2::ZERO; m]
        };
        Self {
            i,
            j,
            shift,
            normal,
            distance: vec![0.0; m],
            force,
            x_ij: vec![0.0; m],
            x_ji: vec![0.0; m],
            ..Self::default()
        }
    }

    /// Append a contact with the given force and zero deformations. Geometry and the
    /// per-bubble view are stale until [`Self::refresh_geometry`] and [`Self::index`].
    pub fn push(&mut self, i: u32, j: u32, shift: IVec2, force: Real) {
        self.i.push(i);
        self.j.push(j);
        self.shift.push(shift);
        self.normal.push(Vec2::ZERO);
        self.distance.push(0.0);
        self.force.push(force);
        self.x_ij.push(0.0);
        self.x_ji.push(0.0);
    }

    /// Keep only the contacts for which `keep(c)` is true, preserving order. The
    /// per-bubble view must be rebuilt with [`Self::index`] afterwards.
    pub fn retain(&mut self, mut keep: impl FnMut(&Self, usize) -> bool) {
        let flags: Vec<bool> = (0..self.len()).map(|c| keep(self, c)).collect();
        macro_rules! filter {
            ($($v:ident),*) => {$(
                let mut it = flags.iter();
                self.$v.retain(|_| *it.next().unwrap());
            )*};
        }
        filter!(i, j, shift, normal, distance, force, x_ij, x_ji);
    }

    /// The same contacts with bubble b called `new_label[b]`: ends swapped (shift negated,
    /// x_ij and x_ji exchanged) where that keeps i < j, sorted by key. Geometry is kept (a
    /// relabelling moves nothing); the per-bubble view must be rebuilt with [`Self::index`].
    pub fn relabelled(&self, new_label: &[u32]) -> ContactStore {
        let mut order: Vec<(ContactKey, usize)> = (0..self.len())
            .map(|c| {
                let (i, j) = (new_label[self.i[c] as usize], new_label[self.j[c] as usize]);
                (canonical_key(i, j, self.shift[c]), c)
            })
            .collect();
        order.sort_unstable();
        let mut out = ContactStore::new();
        for ((i, j, sx, sy), c) in order {
            let swapped = new_label[self.i[c] as usize] != i;
            out.push(i, j, IVec2::new(sx, sy), self.force[c]);
            let last = out.len() - 1;
            out.distance[last] = self.distance[c];
            if swapped {
                out.normal[last] = -self.normal[c];
                out.x_ij[last] = self.x_ji[c];
                out.x_ji[last] = self.x_ij[c];
            } else {
                out.normal[last] = self.normal[c];
                out.x_ij[last] = self.x_ij[c];
                out.x_ji[last] = self.x_ji[c];
            }
        }
        out
    }

    /// Recompute normals and distances from the centres.
    pub fn refresh_geometry(&mut self, bx: &PeriodicBox, positions: &[Vec2]) {
        let (i, j, shift) = (&self.i, &self.j, &self.shift);
        let one = |c: usize, distance: &mut Real, normal: &mut Vec2| {
            let d = bx.displacement(positions[i[c] as usize], positions[j[c] as usize], shift[c]);
            let len = d.length();
            *distance = len;
            *normal = d / len;
        };
        // On the thread team for the foams whose force solves use it; each contact is computed
        // alone, so the bits are the same either way.
        if positions.len() >= crate::solver::forces::THREADS_MIN_BUBBLES {
            crate::team::for_each_mut_pair(&mut self.distance, &mut self.normal, one);
        } else {
            let geometry = self.distance.iter_mut().zip(self.normal.iter_mut());
            for (c, (distance, normal)) in geometry.enumerate() {
                one(c, distance, normal);
            }
        }
    }

    /// Rebuild the per-bubble view for `n_bubbles` bubbles (counting sort: slots of a
    /// bubble appear in contact order, so the view is deterministic).
    pub fn index(&mut self, n_bubbles: usize) {
        self.offsets.clear();
        self.offsets.resize(n_bubbles + 1, 0);
        for c in 0..self.len() {
            self.offsets[self.i[c] as usize + 1] += 1;
            self.offsets[self.j[c] as usize + 1] += 1;
        }
        for b in 0..n_bubbles {
            self.offsets[b + 1] += self.offsets[b];
        }
        let total = 2 * self.len();
        self.slot_contact.clear();
        self.slot_contact.resize(total, 0);
        self.slot_side.clear();
        self.slot_side.resize(total, Side::I);
        self.slot_of.clear();
        self.slot_of.resize(self.len(), [0, 0]);
        let mut fill: Vec<u32> = self.offsets[..n_bubbles].to_vec();
        for c in 0..self.len() {
            for (k, (b, side)) in [(self.i[c], Side::I), (self.j[c], Side::J)]
                .into_iter()
                .enumerate()
            {
                let s = fill[b as usize];
                fill[b as usize] += 1;
                self.slot_contact[s as usize] = c as u32;
                self.slot_side[s as usize] = side;
                self.slot_of[c][k] = s;
            }
        }
    }

    /// Number of bubbles the per-bubble view was built for.
    pub fn n_bubbles_indexed(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The slots of bubble `b`: a contiguous range into the slot arrays.
    #[inline]
    pub fn slots_of(&self, b: usize) -> Range<usize> {
        self.offsets[b] as usize..self.offsets[b + 1] as usize
    }

    /// Number of contacts of bubble `b`.
    #[inline]
    pub fn degree(&self, b: usize) -> usize {
        (self.offsets[b + 1] - self.offsets[b]) as usize
    }

    /// The contact of slot `s` of the per-bubble view.
    #[inline]
    pub fn slot_contact(&self, s: usize) -> usize {
        self.slot_contact[s] as usize
    }

    /// Which side (i or j) of its contact slot `s` is.
    #[inline]
    pub fn slot_side(&self, s: usize) -> Side {
        self.slot_side[s]
    }

    /// The two slots of contact c: `[slot in i's run, slot in j's run]`.
    #[inline]
    pub fn slots_of_contact(&self, c: usize) -> [usize; 2] {
        [self.slot_of[c][0] as usize, self.slot_of[c][1] as usize]
    }

    /// The partner bubble seen from slot s.
    #[inline]
    pub fn slot_partner(&self, s: usize) -> usize {
        let c = self.slot_contact[s] as usize;
        match self.slot_side[s] {
            Side::I => self.j[c] as usize,
            Side::J => self.i[c] as usize,
        }
    }

    /// Unit direction from the slot's bubble towards its partner.
    #[inline]
    pub fn slot_direction(&self, s: usize) -> Vec2 {
        let c = self.slot_contact[s] as usize;
        match self.slot_side[s] {
            Side::I => self.normal[c],
            Side::J => -self.normal[c],
        }
    }

    /// The deformation of the slot's bubble at this contact (x_ij for side I, x_ji for J).
    #[inline]
    pub fn slot_deformation(&self, s: usize) -> Real {
        let c = self.slot_contact[s] as usize;
        match self.slot_side[s] {
            Side::I => self.x_ij[c],
            Side::J => self.x_ji[c],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_bubble_view_lists_every_contact_twice() {
        let bx = PeriodicBox::new(10.0, 10.0).unwrap();
        let pos = vec![
            Vec2::new(1.0, 1.0),
            Vec2::new(2.9, 1.0),
            Vec2::new(1.0, 2.9),
            Vec2::new(9.5, 1.0),
        ];
        let mut cs = ContactStore::new();
        cs.push(0, 1, IVec2::ZERO, 0.1);
        cs.push(0, 2, IVec2::ZERO, 0.2);
        cs.push(0, 3, IVec2::new(-1, 0), 0.3);
        cs.refresh_geometry(&bx, &pos);
        cs.index(4);
        assert_eq!(cs.degree(0), 3);
        assert_eq!(cs.degree(3), 1);
        assert!((cs.distance[2] - 1.5).abs() < 1e-12);
        for c in 0..cs.len() {
            let [si, sj] = cs.slots_of_contact(c);
            assert_eq!(cs.slot_contact(si), c);
            assert_eq!(cs.slot_contact(sj), c);
            assert!((cs.slot_direction(si) + cs.slot_direction(sj)).length() < 1e-15);
            assert_eq!(cs.slot_partner(si), cs.j[c] as usize);
            assert_eq!(cs.slot_partner(sj), cs.i[c] as usize);
        }
        cs.retain(|s, c| s.force[c] > 0.15);
        cs.index(4);
        assert_eq!(cs.len(), 2);
        assert_eq!(cs.degree(1), 0);
        assert_eq!(cs.degree(0), 2);
    }
}
