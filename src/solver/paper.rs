//! The iterative scheme of section 4 of the paper, exactly as published: the reference that
//! users compare the default scheme with, not a solver to rely on (docs/physics.md,
//! Reference 4).
//!
//! # One iteration
//!
//! This is the only place the step order is written down. It follows the flowchart of
//! Figure 4 in the order of docs/physics.md, Reference 4 (B → overlaps → A → negative
//! forces → C → check → D), with a = `params.paper.damping` (0.9) and
//! b = `params.paper.step` (0.1 R0/γ):
//!
//! 1. **(B) deformation–displacement, eq. (15).** For every contact, with d_ij the centre
//!    distance at the current centres: δ = (R_i − x_ij + R_j − x_ji) − d_ij,
//!    x_ij += R_j/(R_i + R_j) δ, x_ji += R_i/(R_i + R_j) δ. Afterwards eq. (11) holds exactly.
//! 2. **New contacts from overlaps, eq. (17).** For every candidate pair that is not a contact,
//!    x_ij = R_j/(R_i + R_j) [ρ_i(θ_ij) + ρ_j(θ_ji) − d_ij] and x_ji the same with R_i/(R_i + R_j);
//!    the profiles ρ of eqs. (1)–(2) use the current (averaged) forces. If x_ij > 0 the contact
//!    is created with these deformations and zero force. Candidates come from a
//!    [`NeighbourList`] whose margin 2 max_i B_i covers the largest possible bulge
//!    B_i = R_i · 1.5 · Σ_k |F_ik| / 2π (|g| ≤ 3/2): a pair with d ≥ R_i + R_j + B_i + B_j
//!    cannot overlap.
//! 3. **(A) force–deformation, eq. (10), with damping eq. (14).** For each bubble i in turn,
//!    with the quadratic term lagged at the previous forces F⁽ⁿ⁾:
//!    Σ_t M\[s,t\] F_t = x_is + q_is (F_is⁽ⁿ⁾)², M\[s,t\] = −(R_i/2π) g(θ_s − θ_t), q_is from
//!    [`quadratic_coefficient`]; then F_is = a F_t + (1 − a) F_is⁽ⁿ⁾. Each bubble yields its own
//!    value of every one of its contact forces: F_ij from i's solve and F_ji from j's solve are
//!    kept apart (per-contact, per-side scratch) until step 5. M is −(R_i/2π) times a
//!    symmetric positive definite matrix, so each system is solved by LDLᵀ without pivoting
//!    (see `force_step`).
//! 4. **Negative forces (section 4.2).** Each bubble nominates the contact with the most
//!    negative of *its own* forces from step 3, if any is negative; every nominated contact is
//!    removed. When both ends nominate the same contact it is removed once and counts as one
//!    removal (and each end has used its one elimination). A bubble can therefore lose more
//!    than one contact in an iteration when its partners nominate contacts with it: "at most
//!    one negative force is eliminated for each bubble" is read as one nomination per bubble.
//! 5. **(C) action–reaction, eq. (12).** F_ij and F_ji are replaced by their average. The
//!    largest |F_ij − F_ji| before averaging is kept (it is
//!    `action_reaction_residual` of the report of the last iteration).
//! 6. **Check, section 4.3.** The largest net force of eq. (13) below
//!    `params.tolerances.net_force` stops the solve as [`StopReason::Converged`] (before any
//!    move). [`super::relax`] then runs the full check of every condition and downgrades this to
//!    [`StopReason::ConditionsFailed`] when eq. (10), eq. (11) or the overlap test fail: that is
//!    what the paper's criterion misses.
//! 7. **(D) equilibrium of forces, eq. (16).** c_i += b Σ_j F_ij (c_i − c_j)/|c_i − c_j|, the
//!    net force just computed. Centres are not wrapped during the solve.
//!
//! # Choices where the paper is silent
//!
//! - **Start.** The foam's contacts with their forces and deformations x_ij, x_ji (made
//!   i < j, sorted by (i, j, shift)); step 1 of the first iteration repairs stale deformations
//!   (e.g. after [`Foam::set_liquid_fraction`]). A fresh foam has no contacts: they come from
//!   step 2 of the first iteration.
//! - **Iterations** counts iterations begun; the check of step 6 is inside the iteration, so
//!   an unjammed foam without overlaps stops after 1.
//! - **Contact changes** count every creation (step 2) and every removal (step 4).
//! - **Cap.** The iteration that reaches `params.max_iterations` completes (step 7
//!   included) and the solve stops with [`StopReason::IterationCap`].
//! - **Non-finite values.** A per-bubble matrix whose LDLᵀ factorisation meets a pivot not
//!   above 1e-13 of its largest entry (two contacts in the same direction; rounding can make
//!   such a pivot zero or negative), a non-finite force, or two coinciding centres stop
//!   the solve with [`StopReason::NonFinite`] naming the bubble(s). Non-finite values never
//!   enter the state: forces from step 3 live in scratch until checked.
//! - **Divergence** ([`StopReason::Diverged`]): Σ_k |F_ik| on some bubble exceeds
//!   8π/3 ≈ 8.4 γ; the residual reported is that largest force sum. There the bulge bound
//!   1.5 R Σ|F|/2π exceeds 2R and the forces lie far past the turning point f* ≈ 1 of eq. (7);
//!   stopping there also keeps the margin of the neighbour search, and so the candidate list,
//!   bounded while a lagged solve runs away (Reference 4: growth by ≈ 2× per iteration, so the
//!   exact threshold moves the stop by a few iterations only). The net force is not used: it
//!   stays zero by symmetry while the forces of an ordered foam run away, and it is bounded by
//!   the force sum anyway. Sustained growth over a running minimum is not used either: the
//!   flicker of a jammed foam would be mislabelled as divergence, where it is a failure to
//!   settle ([`StopReason::IterationCap`]).
//! - **What the foam receives.** On [`StopReason::Converged`] the state the check of step 6
//!   passed (centres before any move, one averaged force per contact, x_ij and x_ji). On
//!   [`StopReason::IterationCap`] the state after the complete last iteration, i.e. exactly
//!   what the next iteration would start from: calling [`super::relax`] again continues the
//!   same sequence of iterates. On [`StopReason::NonFinite`] and [`StopReason::Diverged`] the
//!   step-6 state with the smallest largest net force met during this solve (finite by
//!   construction), or nothing at all if the failure came before the first check. Contacts
//!   with negative forces that step 4 did not remove stay in the network (the full check then
//!   reports them).
//!
//! # Cost
//!
//! Linear in N per iteration: the neighbour list is O(N) (and its check is skipped while
//! step 7's largest displacement keeps every centre within half its skin), each bubble's
//! LDLᵀ solve is O(deg³/6), four consecutive bubbles side by side in the lanes of one solve
//! (matrices and g-entries computed for the four at once, in reused buffers, by code
//! compiled for each degree up to ten, and for AVX2 where the processor has it), with one
//! angle per contact and iteration
//! ([`direction_angle`], within 2 ulp of `atan2`) and every angle between two contacts by
//! subtraction, each slot's eq. (10) coefficient q and each contact's eq. (15) shares
//! computed once per change of the network, step 4 done as step 3 stores each bubble's
//! forces, and contacts are kept sorted by merging (in place, from the back) so that no
//! search or hash is needed. Buffers are reused across iterations; the loop allocates only
//! when a buffer grows.
//!
//! [`direction_angle`]: crate::morse_witten::direction_angle

use super::{stop_asked, Control, Progress, SchemeOutcome, SolverParams, StopReason};
use crate::contacts::ContactStore;
use crate::foam::Foam;
use crate::grid::NeighbourList;
use crate::math::{IVec2, Real, Vec2};
use crate::morse_witten::{
    direction_angle, g_from_angle, overlap_eq17, quadratic_coefficient, G_ABS_MAX,
};
use crate::space::PeriodicBox;
use std::f64::consts::PI;

/// A pivot of the LDLᵀ factorisation not above this fraction of the largest matrix entry
/// counts as singular.
const SINGULAR_PIVOT: Real = 1e-13;

/// Largest Σ_k |F_ik| (γ) on a bubble before the solve is declared diverged: the bulge bound
/// R · 1.5 · Σ|F| / 2π then exceeds 2R.
const DIVERGENCE_FORCE_SUM: Real = 8.0 * PI / 3.0;

type Key = (u32, u32, i32, i32);

/// A contact found by eq. (17) in step 2, not yet merged into the network.
#[derive(Debug, Clone, Copy)]
struct NewContact {
    i: u32,
    j: u32,
    shift: IVec2,
    normal: Vec2,
    distance: Real,
    x_ij: Real,
    x_ji: Real,
}

impl NewContact {
    fn key(&self) -> Key {
        (self.i, self.j, self.shift.x, self.shift.y)
    }
}

/// The contact network of the scheme: structure of arrays sorted by (i, j, shift), i < j,
/// with the per-side forces of step 3 and its own per-bubble (CSR) view, all reused.
#[derive(Debug, Default)]
struct Network {
    i: Vec<u32>,
    j: Vec<u32>,
    shift: Vec<IVec2>,
    /// Unit vector from c_i towards the image of c_j.
    normal: Vec<Vec2>,
    /// Its direction angle in (−π, π] ([`direction_angle`], once per contact and iteration).
    angle: Vec<Real>,
    distance: Vec<Real>,
    /// The single (averaged) force of step 5.
    force: Vec<Real>,
    x_ij: Vec<Real>,
    x_ji: Vec<Real>,
    /// F_ij from bubble i's solve (step 3).
    f_i: Vec<Real>,
    /// F_ji from bubble j's solve (step 3).
    f_j: Vec<Real>,
    /// Marked for removal in step 4.
    remove: Vec<bool>,
    // Per-bubble view: the slots of bubble b are offsets[b]..offsets[b + 1].
    offsets: Vec<u32>,
    slot_contact: Vec<u32>,
    /// True if the slot is the i end of its contact.
    slot_is_i: Vec<bool>,
    /// The bubble at the other end.
    slot_partner: Vec<u32>,
    /// The slots of each contact's i and j ends.
    contact_slots: Vec<[u32; 2]>,
    /// The shares R_j/(R_i + R_j) and R_i/(R_i + R_j) of eq. (15) of each contact.
    split: Vec<[Real; 2]>,
    /// q of the quadratic term of eq. (10) on the slot's bubble ([`quadratic_coefficient`]).
    slot_q: Vec<Real>,
    fill: Vec<u32>,
    indexed: bool,
}

/// Apply the same operation to every per-contact array of a [`Network`].
macro_rules! each_field {
    ($net:expr, $v:ident => $body:expr) => {{
        {
            let $v = &mut $net.i;
            $body;
        }
        {
            let $v = &mut $net.j;
            $body;
        }
        {
            let $v = &mut $net.shift;
            $body;
        }
        {
            let $v = &mut $net.normal;
            $body;
        }
        {
            let $v = &mut $net.angle;
            $body;
        }
        {
            let $v = &mut $net.distance;
            $body;
        }
        {
            let $v = &mut $net.force;
            $body;
        }
        {
            let $v = &mut $net.x_ij;
            $body;
        }
        {
            let $v = &mut $net.x_ji;
            $body;
        }
        {
            let $v = &mut $net.f_i;
            $body;
        }
        {
            let $v = &mut $net.f_j;
            $body;
        }
    }};
}

impl Network {
    /// The foam's contacts with i < j (image shift and deformations swapped where needed),
    /// sorted by (i, j, shift).
    fn from_store(cs: &ContactStore) -> Self {
        let mut order: Vec<(Key, usize, bool)> = (0..cs.len())
            .map(|c| (cs.key(c), c, cs.i[c] >= cs.j[c]))
            .collect();
        order.sort_by_key(|e| e.0);
        let mut net = Network::default();
        for ((i, j, sx, sy), c, swapped) in order {
            net.i.push(i);
            net.j.push(j);
            net.shift.push(IVec2::new(sx, sy));
            net.normal.push(Vec2::ZERO);
            net.angle.push(0.0);
            net.distance.push(0.0);
            net.force.push(cs.force[c]);
            let (a, b) = (cs.x_ij[c], cs.x_ji[c]);
            net.x_ij.push(if swapped { b } else { a });
            net.x_ji.push(if swapped { a } else { b });
            net.f_i.push(0.0);
            net.f_j.push(0.0);
        }
        net
    }

    fn len(&self) -> usize {
        self.i.len()
    }

    fn key(&self, c: usize) -> Key {
        (self.i[c], self.j[c], self.shift[c].x, self.shift[c].y)
    }

    /// Step 1: normals, distances and angles at `pos`, and the deformations of eq. (15)
    /// (indexed network); the contact whose centres coincide on failure (the deformations
    /// are then partly updated).
    fn deformation_displacement(
        &mut self,
        bx: &PeriodicBox,
        pos: &[Vec2],
        radii: &[Real],
    ) -> Result<(), usize> {
        debug_assert!(self.indexed);
        for c in 0..self.len() {
            let (i, j) = (self.i[c] as usize, self.j[c] as usize);
            let d = bx.displacement(pos[i], pos[j], self.shift[c]);
            let len = d.length();
            if !(len > 0.0 && len.is_finite()) {
                return Err(c);
            }
            self.distance[c] = len;
            self.normal[c] = d / len;
            // Eq. (15): the overlap δ split in the ratio R_j : R_i.
            let (ri, rj) = (radii[i], radii[j]);
            let delta = (ri - self.x_ij[c] + rj - self.x_ji[c]) - len;
            let [to_i, to_j] = self.split[c];
            self.x_ij[c] += to_i * delta;
            self.x_ji[c] += to_j * delta;
        }
        // A second pass: the angles' long chains of dependent operations overlap better
        // without the rest of the geometry in between.
        for c in 0..self.len() {
            self.angle[c] = direction_angle(self.normal[c]);
        }
        Ok(())
    }

    /// The direction angle in (−π, π] and the unit direction of slot s, from its bubble
    /// towards its partner: those of its contact, reversed (angle ± π, direction −u) at the
    /// j end.
    #[inline]
    fn slot_geometry(&self, s: usize) -> (Real, Vec2) {
        let c = self.slot_contact[s] as usize;
        let (a, u) = (self.angle[c], self.normal[c]);
        if self.slot_is_i[s] {
            (a, u)
        } else {
            (if a > 0.0 { a - PI } else { a + PI }, -u)
        }
    }

    /// Rebuild the per-bubble view (counting sort; slots in contact order), with the
    /// partner and the eq. (10) coefficient q of every slot and the eq. (15) shares of every
    /// contact.
    fn index(&mut self, radii: &[Real]) {
        let n = radii.len();
        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        for c in 0..self.len() {
            self.offsets[self.i[c] as usize + 1] += 1;
            self.offsets[self.j[c] as usize + 1] += 1;
        }
        for b in 0..n {
            self.offsets[b + 1] += self.offsets[b];
        }
        let total = 2 * self.len();
        self.slot_contact.resize(total, 0);
        self.slot_is_i.resize(total, false);
        self.slot_partner.resize(total, 0);
        self.slot_q.resize(total, 0.0);
        self.contact_slots.resize(self.len(), [0; 2]);
        self.split.resize(self.len(), [0.0; 2]);
        self.fill.clear();
        self.fill.extend_from_slice(&self.offsets[..n]);
        for c in 0..self.len() {
            let (i, j) = (self.i[c], self.j[c]);
            let (ri, rj) = (radii[i as usize], radii[j as usize]);
            self.split[c] = [rj / (ri + rj), ri / (ri + rj)];
            for (end, (b, partner, is_i)) in [(i, j, true), (j, i, false)].into_iter().enumerate() {
                let s = self.fill[b as usize] as usize;
                self.fill[b as usize] += 1;
                self.contact_slots[c][end] = s as u32;
                self.slot_contact[s] = c as u32;
                self.slot_is_i[s] = is_i;
                self.slot_partner[s] = partner;
                self.slot_q[s] = quadratic_coefficient(radii[b as usize], radii[partner as usize]);
            }
        }
        self.indexed = true;
    }

    fn slots(&self, b: usize) -> std::ops::Range<usize> {
        self.offsets[b] as usize..self.offsets[b + 1] as usize
    }

    /// ρ_b(u) of eqs. (1)–(2) with the current forces.
    fn rho(&self, b: usize, radius: Real, u: Vec2) -> Real {
        let theta = direction_angle(u);
        let sum: Real = self
            .slots(b)
            .map(|s| {
                let (angle, dir) = self.slot_geometry(s);
                let g = g_from_angle(theta - angle, u, dir);
                self.force[self.slot_contact[s] as usize] * g
            })
            .sum();
        radius + radius * sum / (2.0 * PI)
    }

    /// Merge the sorted `new` contacts (none of which is already a contact) into the sorted
    /// network, in place from the back. Zero force.
    fn merge(&mut self, new: &[NewContact]) {
        if new.is_empty() {
            return;
        }
        let old = self.len();
        let total = old + new.len();
        self.i.resize(total, 0);
        self.j.resize(total, 0);
        self.shift.resize(total, IVec2::ZERO);
        self.normal.resize(total, Vec2::ZERO);
        self.angle.resize(total, 0.0);
        self.distance.resize(total, 0.0);
        self.force.resize(total, 0.0);
        self.x_ij.resize(total, 0.0);
        self.x_ji.resize(total, 0.0);
        self.f_i.resize(total, 0.0);
        self.f_j.resize(total, 0.0);
        let (mut a, mut b) = (old, new.len());
        for w in (0..total).rev() {
            if a > 0 && self.key(a - 1) > new[b - 1].key() {
                a -= 1;
                if a != w {
                    each_field!(self, v => v[w] = v[a]);
                }
            } else {
                b -= 1;
                let nc = &new[b];
                self.i[w] = nc.i;
                self.j[w] = nc.j;
                self.shift[w] = nc.shift;
                self.normal[w] = nc.normal;
                self.angle[w] = direction_angle(nc.normal);
                self.distance[w] = nc.distance;
                self.force[w] = 0.0;
                self.x_ij[w] = nc.x_ij;
                self.x_ji[w] = nc.x_ji;
                self.f_i[w] = 0.0;
                self.f_j[w] = 0.0;
            }
            if b == 0 {
                break; // the rest of the old contacts are already in place
            }
        }
        self.indexed = false;
    }

    /// Drop the contacts marked in `remove`, preserving order; returns how many.
    fn compact(&mut self) -> usize {
        let m = self.len();
        let mut w = 0;
        for c in 0..m {
            if !self.remove[c] {
                if w != c {
                    each_field!(self, v => v[w] = v[c]);
                }
                w += 1;
            }
        }
        each_field!(self, v => v.truncate(w));
        if w != m {
            self.indexed = false;
        }
        m - w
    }
}

/// A step-6 state: centres and the network with one force per contact.
#[derive(Debug, Default)]
struct Snapshot {
    taken: bool,
    pos: Vec<Vec2>,
    i: Vec<u32>,
    j: Vec<u32>,
    shift: Vec<IVec2>,
    force: Vec<Real>,
    x_ij: Vec<Real>,
    x_ji: Vec<Real>,
}

impl Snapshot {
    fn take(&mut self, pos: &[Vec2], net: &Network) {
        fn copy<T: Copy>(dst: &mut Vec<T>, src: &[T]) {
            dst.clear();
            dst.extend_from_slice(src);
        }
        copy(&mut self.pos, pos);
        copy(&mut self.i, &net.i);
        copy(&mut self.j, &net.j);
        copy(&mut self.shift, &net.shift);
        copy(&mut self.force, &net.force);
        copy(&mut self.x_ij, &net.x_ij);
        copy(&mut self.x_ji, &net.x_ji);
        self.taken = true;
    }

    /// Positions and contacts into the foam (i < j, the grid's image shifts), geometry
    /// refreshed and indexed.
    fn write_back(&self, foam: &mut Foam) {
        let mut cs = ContactStore::new();
        for c in 0..self.i.len() {
            cs.push(self.i[c], self.j[c], self.shift[c], self.force[c]);
        }
        cs.x_ij.copy_from_slice(&self.x_ij);
        cs.x_ji.copy_from_slice(&self.x_ji);
        foam.set_positions(&self.pos);
        cs.refresh_geometry(foam.periodic_box(), &self.pos);
        cs.index(foam.len());
        foam.contacts = cs;
    }
}

/// Bubbles whose eq. (10) systems [`solve_ldlt`] solves side by side, one per lane.
const LANES: usize = 4;

/// One entry of the [`LANES`] systems solved together.
type Lanes = [Real; LANES];

/// How the system of one lane of [`solve_ldlt`] ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LaneSolve {
    Solved,
    /// A pivot d_k was not above `tiny` (or NaN); the row of the first non-finite entry of
    /// the right-hand side at that point, if any.
    Singular(Option<usize>),
    /// The solution is not finite at this row.
    NonFinite(usize),
}

/// Solve [`LANES`] symmetric positive definite systems a x = rhs in place, lane by lane:
/// entry (r, c) of lane l's n × n matrix is `a[r * n + c][l]` (only the lower triangle is
/// read, and it is overwritten by the factors), `rhs[r][l]` becomes x_r. LDLᵀ factorisation
/// without pivoting and without square roots, then L z = rhs, D y = z, Lᵀ x = y.
/// `degree[l]` ≤ n is the size of lane l's own system: rows and columns from it on must
/// be those of the identity (right-hand side 0); they then change nothing in its first
/// `degree[l]` rows (every multiplier they meet is exactly 0), so each lane gets exactly the
/// numbers of solving its own system alone.
///
/// Why lanes: one ~6 × 6 factorisation is a chain of dependent divisions and updates; side
/// by side, each operation acts on the same entry of independent systems, which the
/// compiler vectorises and the processor overlaps.
#[inline(always)]
fn solve_ldlt(
    a: &mut [Lanes],
    rhs: &mut [Lanes],
    n: usize,
    degree: &[usize; LANES],
    tiny: Real,
) -> [LaneSolve; LANES] {
    let mut out = [LaneSolve::Solved; LANES];
    for k in 0..n {
        let d = a[k * n + k];
        for l in 0..LANES {
            if out[l] == LaneSolve::Solved && (d[l].is_nan() || d[l] <= tiny) {
                // The lane goes on with meaningless numbers, which are never read.
                let row = rhs[..degree[l]].iter().position(|v| !v[l].is_finite());
                out[l] = LaneSolve::Singular(row);
            }
        }
        let inv = d.map(|d| 1.0 / d);
        // Eliminate column k below the pivot: the trailing lower triangle loses
        // l_rk a_ck with a_ck still undivided, so the column is scaled to L only afterwards.
        for r in k + 1..n {
            let ark = a[r * n + k];
            let lrk: Lanes = std::array::from_fn(|l| ark[l] * inv[l]);
            for c in k + 1..=r {
                let ack = a[c * n + k];
                let e = &mut a[r * n + c];
                for l in 0..LANES {
                    e[l] -= lrk[l] * ack[l];
                }
            }
            let zk = rhs[k];
            for l in 0..LANES {
                rhs[r][l] -= lrk[l] * zk[l];
            }
        }
        for r in k + 1..n {
            for l in 0..LANES {
                a[r * n + k][l] *= inv[l];
            }
        }
    }
    for k in (0..n).rev() {
        let dk = a[k * n + k];
        let mut x: Lanes = std::array::from_fn(|l| rhs[k][l] / dk[l]);
        for r in k + 1..n {
            let lrk = a[r * n + k];
            for l in 0..LANES {
                x[l] -= lrk[l] * rhs[r][l];
            }
        }
        rhs[k] = x;
    }
    for l in 0..LANES {
        if out[l] == LaneSolve::Solved {
            if let Some(row) = rhs[..degree[l]].iter().position(|v| !v[l].is_finite()) {
                out[l] = LaneSolve::NonFinite(row);
            }
        }
    }
    out
}

/// Why step 3 failed on a bubble.
enum SolveFailure {
    Singular { bubble: usize, degree: usize },
    NonFinite { bubble: usize, partner: usize },
}

/// The [`LANES`] systems of one [`solve_ldlt`] and their inputs, lane-major, reused.
#[derive(Debug, Default)]
struct Systems {
    m: Vec<Lanes>,
    rhs: Vec<Lanes>,
    /// Slot angles and direction components, by row.
    angle: Vec<Lanes>,
    dir_x: Vec<Lanes>,
    dir_y: Vec<Lanes>,
}

impl Systems {
    /// Lane l: G F = (2π/R)(x + q F⁽ⁿ⁾²) of eq. (10) of `members[l]` (see [`force_step`];
    /// lower triangle of G only), padded to n × n with the identity; an empty lane is the
    /// identity alone.
    #[inline(always)]
    fn build(&mut self, net: &Network, radii: &[Real], members: &[Option<usize>; LANES], n: usize) {
        // Grown only: a group of a smaller degree uses the first n (n × n) entries.
        if self.rhs.len() < n {
            for v in [
                &mut self.rhs,
                &mut self.angle,
                &mut self.dir_x,
                &mut self.dir_y,
            ] {
                v.resize(n, [0.0; LANES]);
            }
            self.m.resize(n * n, [0.0; LANES]);
        }
        let (rhs, angle) = (&mut self.rhs[..n], &mut self.angle[..n]);
        let (dir_x, dir_y) = (&mut self.dir_x[..n], &mut self.dir_y[..n]);
        let m = &mut self.m[..n * n];
        let mut degree = [0; LANES];
        for (lane, &bubble) in members.iter().enumerate() {
            let slots = bubble.map_or(0..0, |b| net.slots(b));
            let deg = slots.len();
            assert!(deg <= n);
            degree[lane] = deg;
            let to_unit = bubble.map_or(0.0, |b| 2.0 * PI / radii[b]);
            for (row, s) in slots.enumerate() {
                let (a, u) = net.slot_geometry(s);
                angle[row][lane] = a;
                dir_x[row][lane] = u.x;
                dir_y[row][lane] = u.y;
                let c = net.slot_contact[s] as usize;
                let x = if net.slot_is_i[s] {
                    net.x_ij[c]
                } else {
                    net.x_ji[c]
                };
                let f_old = net.force[c];
                rhs[row][lane] = (x + net.slot_q[s] * f_old * f_old) * to_unit;
            }
            for v in &mut rhs[deg..] {
                v[lane] = 0.0;
            }
        }
        // Every lane at once (padding rows get numbers that are overwritten below).
        for row in 0..n {
            let (ar, xr, yr) = (angle[row], dir_x[row], dir_y[row]);
            for col in 0..row {
                let (ac, xc, yc) = (angle[col], dir_x[col], dir_y[col]);
                let e = &mut m[row * n + col];
                for l in 0..LANES {
                    let (u, v) = (Vec2::new(xr[l], yr[l]), Vec2::new(xc[l], yc[l]));
                    e[l] = -g_from_angle(ar[l] - ac[l], u, v);
                }
            }
            m[row * n + row] = [G_ABS_MAX; LANES]; // −g(0) = 3/2
        }
        for (lane, &deg) in degree.iter().enumerate() {
            for row in deg..n {
                for col in 0..row {
                    m[row * n + col][lane] = 0.0;
                }
                m[row * n + row][lane] = 1.0;
            }
        }
    }
}

/// The damped forces of eq. (14) from lane `lane` of the solution of [`solve_ldlt`] into
/// `net.f_i` / `net.f_j`, and step 4's nomination of `bubble`: its contact with the most
/// negative of these forces (the first in slot order among equals), if any is negative. Or
/// the failure of `bubble`.
#[inline(always)]
fn store_forces(
    net: &mut Network,
    bubble: usize,
    solve: LaneSolve,
    f: &[Lanes],
    lane: usize,
    damping: Real,
) -> Result<Option<usize>, SolveFailure> {
    let slots = net.slots(bubble);
    let non_finite = |row: usize| SolveFailure::NonFinite {
        bubble,
        partner: net.slot_partner[slots.start + row] as usize,
    };
    match solve {
        LaneSolve::Solved => {}
        LaneSolve::Singular(None) => {
            return Err(SolveFailure::Singular {
                bubble,
                degree: slots.len(),
            })
        }
        LaneSolve::Singular(Some(row)) | LaneSolve::NonFinite(row) => return Err(non_finite(row)),
    }
    let mut worst: Option<(usize, Real)> = None;
    for (row, s) in slots.clone().enumerate() {
        let c = net.slot_contact[s] as usize;
        let f = damping * f[row][lane] + (1.0 - damping) * net.force[c];
        if !f.is_finite() {
            return Err(non_finite(row));
        }
        if net.slot_is_i[s] {
            net.f_i[c] = f;
        } else {
            net.f_j[c] = f;
        }
        if f < 0.0 && worst.is_none_or(|(_, w)| f < w) {
            worst = Some((c, f));
        }
    }
    Ok(worst.map(|(c, _)| c))
}

/// Step 3 for every bubble: forces into `net.f_i` / `net.f_j`, and step 4's nominations
/// into `net.remove` (cleared here); on failure that of the first failing bubble in index
/// order. Returns how many bubbles nominated a contact.
///
/// Eq. (10) with the lagged quadratic term, M F = x + q F⁽ⁿ⁾², is solved as
/// G F = (2π/R_i)(x + q F⁽ⁿ⁾²) with G\[s,t\] = −g(θ_s − θ_t) = −(2π/R_i) M\[s,t\]. G is symmetric
/// positive definite for distinct contact angles: −g(θ) = Σ_{n≥2} 2 cos(nθ)/(n² − 1) has
/// positive Fourier coefficients only, and a finite sum of point masses is never a
/// trigonometric polynomial of degree 1. So [`solve_ldlt`] needs no pivoting; a pivot not
/// above [`SINGULAR_PIVOT`] times the largest entry, G\[s,s\] = −g(0) = 3/2 (eq. 3), is the
/// singular case of two contacts in the same direction.
///
/// Consecutive bubbles with contacts go [`LANES`] at a time into the lanes of one
/// [`solve_ldlt`], padded to the largest degree among them. Up to ten contacts the group is
/// built and solved by a copy of the code compiled for that size (loops unrolled, no bounds
/// checks); the arithmetic is the same, in the same order.
fn force_step(
    net: &mut Network,
    radii: &[Real],
    damping: Real,
    sys: &mut Systems,
) -> Result<usize, SolveFailure> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked just above).
        return unsafe { force_step_avx2(net, radii, damping, sys) };
    }
    force_step_body(net, radii, damping, sys)
}

/// [`force_step`] compiled for AVX2, used where the processor has it: the four lanes of
/// [`solve_ldlt`] and of the g-entries in one register. The same operations (no fused
/// multiply–add), so the same numbers (test `avx2_step_3_gives_the_same_numbers`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn force_step_avx2(
    net: &mut Network,
    radii: &[Real],
    damping: Real,
    sys: &mut Systems,
) -> Result<usize, SolveFailure> {
    force_step_body(net, radii, damping, sys)
}

/// The body of [`force_step`].
#[inline(always)]
fn force_step_body(
    net: &mut Network,
    radii: &[Real],
    damping: Real,
    sys: &mut Systems,
) -> Result<usize, SolveFailure> {
    let bubbles = radii.len();
    let tiny = SINGULAR_PIVOT * G_ABS_MAX;
    net.remove.clear();
    net.remove.resize(net.len(), false);
    let mut nominations = 0;
    let mut next = 0;
    while next < bubbles {
        // The next LANES bubbles with contacts (fewer at the end).
        let mut members = [None; LANES];
        let mut degree = [0; LANES];
        let mut count = 0;
        while next < bubbles && count < LANES {
            let deg = net.slots(next).len();
            if deg > 0 {
                members[count] = Some(next);
                degree[count] = deg;
                count += 1;
            }
            next += 1;
        }
        let n = degree.iter().copied().max().unwrap_or(0);
        macro_rules! sized {
            ($($k:literal)*) => {
                match n {
                    0 => 0,
                    $($k => solve_group(net, radii, &members, &degree, $k, damping, tiny, sys)?,)*
                    _ => solve_group(net, radii, &members, &degree, n, damping, tiny, sys)?,
                }
            };
        }
        nominations += sized!(1 2 3 4 5 6 7 8 9 10);
    }
    Ok(nominations)
}

/// Steps 3 and 4 for one group of [`force_step`] (n × n systems); how many of its bubbles
/// nominated a contact.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn solve_group(
    net: &mut Network,
    radii: &[Real],
    members: &[Option<usize>; LANES],
    degree: &[usize; LANES],
    n: usize,
    damping: Real,
    tiny: Real,
    sys: &mut Systems,
) -> Result<usize, SolveFailure> {
    sys.build(net, radii, members, n);
    let solves = solve_ldlt(&mut sys.m[..n * n], &mut sys.rhs[..n], n, degree, tiny);
    let mut nominations = 0;
    for (lane, &bubble) in members.iter().enumerate() {
        if let Some(bubble) = bubble {
            let rhs = &sys.rhs[..n];
            if let Some(c) = store_forces(net, bubble, solves[lane], rhs, lane, damping)? {
                net.remove[c] = true;
                nominations += 1;
            }
        }
    }
    Ok(nominations)
}

pub(crate) fn relax(
    foam: &mut Foam,
    params: &SolverParams,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> SchemeOutcome {
    let n = foam.len();
    let bx = *foam.periodic_box();
    let radii = foam.radii().to_vec();
    let (damping, step) = (params.paper.damping, params.paper.step);
    let mut outcome = SchemeOutcome {
        stop: StopReason::IterationCap,
        iterations: 0,
        contact_changes: 0,
        action_reaction_residual: 0.0,
        kept_start: false,
    };
    if params.max_iterations == 0 {
        return outcome;
    }
    let mut pos = foam.positions().to_vec();
    let mut net = Network::from_store(&foam.contacts);
    let mut list = NeighbourList::new(params.skin);
    // The centres and the margin of the list's last build, whether no update since found a
    // centre re-imaged, and the largest squared displacement of a centre since that build.
    let mut list_reference: Vec<Vec2> = Vec::with_capacity(n);
    let mut list_margin = 0.0;
    let mut list_clean = false;
    let mut moved_sq: Real = 0.0;
    let mut bulge = vec![0.0; n];
    let mut net_force = vec![Vec2::ZERO; n];
    // Σ_k |F_ik| per bubble: of the starting forces, then of step 6.
    let mut force_sum = vec![0.0; n];
    for c in 0..net.len() {
        force_sum[net.i[c] as usize] += net.force[c].abs();
        force_sum[net.j[c] as usize] += net.force[c].abs();
    }
    let mut new_contacts: Vec<NewContact> = Vec::new();
    let mut systems = Systems::default();
    let mut best = Snapshot::default();
    let mut best_net_force = Real::INFINITY;
    let mut failed = false;

    loop {
        outcome.iterations += 1;

        // 1. (B) eq. (15).
        if !net.indexed {
            net.index(&radii);
        }
        if let Err(c) = net.deformation_displacement(&bx, &pos, &radii) {
            outcome.stop = StopReason::NonFinite {
                what: format!(
                    "centre distance of bubbles {} and {} (coinciding or non-finite centres)",
                    net.i[c], net.j[c]
                ),
            };
            failed = true;
            break;
        }

        // 2. New contacts from eq. (17). Σ_k |F_ik| is that of step 6 of the previous
        // iteration (the forces have not changed since).
        for ((b, sum), r) in bulge.iter_mut().zip(&force_sum).zip(&radii) {
            *b = sum * (r * G_ABS_MAX / (2.0 * PI));
        }
        let margin = 2.0 * bulge.iter().copied().fold(0.0, Real::max);
        if !margin.is_finite() {
            outcome.stop = StopReason::NonFinite {
                what: "contact forces of the starting state".into(),
            };
            failed = true;
            break;
        }
        // The list's own check (every centre's minimum-image displacement since its build,
        // with two divisions and two roundings per bubble) is skipped while the largest
        // displacement from step 7 shows that every centre is within half the skin:
        // 2 max|Δ| + (margin − margin at build) ≤ skin. The list would then keep its pairs,
        // and since centres are not wrapped and every |Δ| is below a quarter of the box, no
        // image shift would change either (`list_clean`: none did since the build).
        let budget = list.skin() - (margin - list_margin);
        let within = list_clean
            && budget >= 0.0
            && budget <= 0.5 * bx.min_side()
            && moved_sq <= 0.25 * budget * budget;
        if !within {
            list_clean = list.update(&bx, &pos, &radii, margin);
            if list_clean {
                list_reference.clear();
                list_reference.extend_from_slice(&pos);
                list_margin = margin;
            }
        }
        new_contacts.clear();
        let mut k = 0;
        for p in list.pairs() {
            let pk = (p.i, p.j, p.shift.x, p.shift.y);
            while k < net.len() && net.key(k) < pk {
                k += 1;
            }
            if k < net.len() && net.key(k) == pk {
                continue;
            }
            let (i, j) = (p.i as usize, p.j as usize);
            let d = bx.displacement(pos[i], pos[j], p.shift);
            let reach = radii[i] + radii[j] + bulge[i] + bulge[j];
            let d2 = d.length_squared();
            if !(d2 < reach * reach && d2 > 0.0) {
                continue;
            }
            let dist = d2.sqrt();
            let u = d / dist;
            let rho_i = net.rho(i, radii[i], u);
            let rho_j = net.rho(j, radii[j], -u);
            let x_ij = overlap_eq17(radii[i], radii[j], rho_i, rho_j, dist);
            if x_ij > 0.0 {
                new_contacts.push(NewContact {
                    i: p.i,
                    j: p.j,
                    shift: p.shift,
                    normal: u,
                    distance: dist,
                    x_ij,
                    x_ji: overlap_eq17(radii[j], radii[i], rho_j, rho_i, dist),
                });
            }
        }
        net.merge(&new_contacts);
        outcome.contact_changes += new_contacts.len();
        if !net.indexed {
            net.index(&radii);
        }

        // 3. (A) eq. (10) per bubble, lagged quadratic term, damping eq. (14); and 4.
        // Negative forces: each bubble nominates its most negative own force, as soon as
        // its solve has produced them.
        let nominations = match force_step(&mut net, &radii, damping, &mut systems) {
            Ok(nominations) => nominations,
            Err(failure) => {
                outcome.stop = StopReason::NonFinite {
                    what: match failure {
                        SolveFailure::Singular { bubble, degree } => format!(
                            "eq. (10) matrix of bubble {bubble} ({degree} contacts) is singular"
                        ),
                        SolveFailure::NonFinite { bubble, partner } => format!(
                            "force of bubble {bubble} at its contact with bubble {partner} (eq. 10)"
                        ),
                    },
                };
                failed = true;
                break;
            }
        };
        if nominations > 0 {
            outcome.contact_changes += net.compact();
        }

        // 5. (C) eq. (12), and the sums of step 6 (eq. 13) in the same pass.
        let mut residual: Real = 0.0;
        net_force.fill(Vec2::ZERO);
        force_sum.fill(0.0);
        for c in 0..net.len() {
            residual = residual.max((net.f_i[c] - net.f_j[c]).abs());
            net.force[c] = 0.5 * (net.f_i[c] + net.f_j[c]);
            let (i, j) = (net.i[c] as usize, net.j[c] as usize);
            let f = net.force[c] * net.normal[c];
            net_force[i] -= f;
            net_force[j] += f;
            force_sum[i] += net.force[c].abs();
            force_sum[j] += net.force[c].abs();
        }
        outcome.action_reaction_residual = residual;

        // 6. Check: largest net force, eq. (13).
        // The largest |N_i|² first: sqrt is monotonic, so this is the largest |N_i|.
        let fmax = net_force
            .iter()
            .map(|f| f.length_squared())
            .fold(0.0, Real::max)
            .sqrt();
        if !fmax.is_finite() {
            outcome.stop = StopReason::NonFinite {
                what: "net force (eq. 13)".into(),
            };
            failed = true;
            break;
        }
        let sum_max = force_sum.iter().copied().fold(0.0, Real::max);
        if sum_max > DIVERGENCE_FORCE_SUM {
            outcome.stop = StopReason::Diverged { residual: sum_max };
            failed = true;
            break;
        }
        if fmax < best_net_force {
            best_net_force = fmax;
            best.take(&pos, &net);
        }
        if fmax < params.tolerances.net_force {
            outcome.stop = StopReason::Converged;
            break;
        }
        if stop_asked(observe, outcome.iterations, fmax) {
            outcome.stop = StopReason::Interrupted;
            break;
        }

        // 7. (D) eq. (16), and the largest squared displacement since the neighbour list's
        // build.
        moved_sq = 0.0;
        for ((p, f), r) in pos.iter_mut().zip(&net_force).zip(&list_reference) {
            *p += step * *f;
            moved_sq = moved_sq.max((*p - *r).length_squared());
        }
        if outcome.iterations >= params.max_iterations {
            outcome.stop = StopReason::IterationCap;
            break;
        }
    }

    if failed {
        if best.taken {
            best.write_back(foam);
        }
    } else {
        best.take(&pos, &net);
        best.write_back(foam);
    }
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lane `lane` of an n × n lane system: `a` (row-major, full) padded with the identity;
    /// the upper triangle is poisoned with NaN (it must not be read).
    fn put(m: &mut [Lanes], rhs: &mut [Lanes], n: usize, lane: usize, a: &[Real], b: &[Real]) {
        let deg = b.len();
        for r in 0..n {
            for c in 0..n {
                m[r * n + c][lane] = match (r < deg && c < deg, r == c) {
                    _ if c > r => Real::NAN,
                    (true, _) => a[r * deg + c],
                    (false, true) => 1.0,
                    (false, false) => 0.0,
                };
            }
            rhs[r][lane] = if r < deg { b[r] } else { 0.0 };
        }
    }

    fn matvec(a: &[Real], x: &[Real]) -> Vec<Real> {
        let n = x.len();
        (0..n)
            .map(|r| (0..n).map(|c| a[r * n + c] * x[c]).sum())
            .collect()
    }

    /// The eq. (10) matrix −g(θ_s − θ_t) of contacts at these angles.
    fn g_matrix(angles: &[Real]) -> Vec<Real> {
        let dir = |t: Real| Vec2::new(t.cos(), t.sin());
        let n = angles.len();
        let mut m = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                m[r * n + c] = -crate::morse_witten::g(angles[r] - angles[c]);
                let fast = -g_from_angle(angles[r] - angles[c], dir(angles[r]), dir(angles[c]));
                assert!((m[r * n + c] - fast).abs() < 1e-14);
            }
        }
        m
    }

    #[test]
    fn ldlt_lanes_solve_each_system_as_if_alone() {
        let spd = vec![4.0, 2.0, -1.0, 2.0, 5.0, 0.5, -1.0, 0.5, 3.0];
        let x3 = [1.0, -2.0, 3.0];
        let g6 = g_matrix(&[0.1, 1.2, 2.0, 3.0, -2.2, -0.9]);
        let x6 = [0.3, 0.1, 0.25, 0.0, 0.4, 0.2];
        // Two contacts in the same direction: two equal rows.
        let singular = vec![1.5, 1.5, 1.5, 1.5];
        // Indefinite: the second pivot is 1 − 4 < 0.
        let indefinite = vec![1.0, 2.0, 2.0, 1.0];
        let systems: [(&[Real], Vec<Real>); LANES] = [
            (&spd, matvec(&spd, &x3)),
            (&g6, matvec(&g6, &x6)),
            (&singular, vec![1.0, 1.0]),
            (&indefinite, vec![1.0, 1.0]),
        ];
        let n = 6;
        let (mut m, mut rhs) = (vec![[0.0; LANES]; n * n], vec![[0.0; LANES]; n]);
        for (lane, (a, b)) in systems.iter().enumerate() {
            put(&mut m, &mut rhs, n, lane, a, b);
        }
        let out = solve_ldlt(&mut m, &mut rhs, n, &[3, 6, 2, 2], 1e-13);
        let expect = [
            LaneSolve::Solved,
            LaneSolve::Solved,
            LaneSolve::Singular(None),
            LaneSolve::Singular(None),
        ];
        assert_eq!(out, expect);
        for (lane, x) in [(0, &x3[..]), (1, &x6[..])] {
            for (k, xk) in x.iter().enumerate() {
                assert!((rhs[k][lane] - xk).abs() < 1e-12, "lane {lane} row {k}");
            }
            // Bit for bit the solution of the system alone, at its own size.
            let (a, b) = &systems[lane];
            let deg = b.len();
            let (mut m1, mut rhs1) = (vec![[0.0; LANES]; deg * deg], vec![[0.0; LANES]; deg]);
            put(&mut m1, &mut rhs1, deg, 0, a, b);
            for other in 1..LANES {
                put(&mut m1, &mut rhs1, deg, other, &[], &[]);
            }
            let alone = solve_ldlt(&mut m1, &mut rhs1, deg, &[deg, 0, 0, 0], 1e-13);
            assert_eq!(alone[0], LaneSolve::Solved);
            for k in 0..deg {
                assert_eq!(rhs[k][lane].to_bits(), rhs1[k][0].to_bits());
            }
        }
    }

    #[test]
    fn ldlt_reports_non_finite_input() {
        let (mut m, mut rhs) = (vec![[0.0; LANES]; 4], vec![[0.0; LANES]; 2]);
        put(
            &mut m,
            &mut rhs,
            2,
            0,
            &[1.5, 0.2, 0.2, 1.5],
            &[1.0, Real::NAN],
        );
        put(
            &mut m,
            &mut rhs,
            2,
            1,
            &[Real::NAN, 0.0, 0.0, 1.5],
            &[1.0, 1.0],
        );
        put(
            &mut m,
            &mut rhs,
            2,
            2,
            &[0.0, 0.0, 0.0, 1.5],
            &[1.0, Real::INFINITY],
        );
        put(&mut m, &mut rhs, 2, 3, &[], &[]);
        let out = solve_ldlt(&mut m, &mut rhs, 2, &[2, 2, 2, 0], 1e-13);
        assert_eq!(out[0], LaneSolve::NonFinite(0)); // the NaN reaches x_0 in Lᵀ x = y
        assert_eq!(out[1], LaneSolve::Singular(None));
        assert_eq!(out[2], LaneSolve::Singular(Some(1)));
        assert_eq!(out[3], LaneSolve::Solved);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_step_3_gives_the_same_numbers() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        // Eleven bubbles at scattered centres, most pairs in contact: degrees 6–8, so lanes
        // of degree 6 and 7 are padded in the 8 × 8 systems, and the last group has an
        // empty lane.
        let radii: Vec<Real> = (0..11).map(|k| 0.8 + 0.04 * k as Real).collect();
        let pos: Vec<Vec2> = (0..11)
            .map(|k| {
                let t = 2.3 * k as Real;
                (1.0 + 0.13 * k as Real) * Vec2::new(t.cos(), t.sin())
            })
            .collect();
        let network = || {
            let mut net = Network::default();
            for i in 0..11 {
                for j in i + 1..11 {
                    if (3 * i + 5 * j) % 7 < 5 {
                        let u = (pos[j] - pos[i]).normalize();
                        net.i.push(i as u32);
                        net.j.push(j as u32);
                        net.shift.push(IVec2::ZERO);
                        net.normal.push(u);
                        net.angle.push(direction_angle(u));
                        net.distance.push(pos[i].distance(pos[j]));
                        net.force.push(0.02 * (i + j) as Real - 0.1);
                        net.x_ij.push(0.01 * i as Real);
                        net.x_ji.push(0.003 * j as Real - 0.01);
                        net.f_i.push(0.0);
                        net.f_j.push(0.0);
                    }
                }
            }
            net.index(&radii);
            net
        };
        let (mut plain, mut avx2) = (network(), network());
        let (mut sys_plain, mut sys_avx2) = (Systems::default(), Systems::default());
        let nominated = force_step_body(&mut plain, &radii, 0.9, &mut sys_plain).ok();
        // SAFETY: the processor has AVX2 (checked above).
        let nominated_avx2 = unsafe { force_step_avx2(&mut avx2, &radii, 0.9, &mut sys_avx2) }.ok();
        assert!(nominated.is_some());
        assert_eq!(nominated, nominated_avx2);
        assert_eq!(plain.remove, avx2.remove);
        for (a, b) in [(&plain.f_i, &avx2.f_i), (&plain.f_j, &avx2.f_j)] {
            let bits = |v: &[Real]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(b));
        }
    }

    #[test]
    fn merge_and_compact_keep_the_order() {
        let mut net = Network::default();
        for (i, j) in [(0, 1), (0, 3), (2, 3)] {
            net.i.push(i);
            net.j.push(j);
            net.shift.push(IVec2::ZERO);
            net.normal.push(Vec2::X);
            net.distance.push(1.0);
            net.force.push(0.5);
            net.x_ij.push(0.1);
            net.x_ji.push(0.2);
            net.f_i.push(0.0);
            net.f_j.push(0.0);
        }
        let nc = |i, j| NewContact {
            i,
            j,
            shift: IVec2::ZERO,
            normal: Vec2::Y,
            distance: 2.0,
            x_ij: 0.3,
            x_ji: 0.4,
        };
        net.merge(&[nc(0, 2), nc(3, 4)]);
        let keys: Vec<(u32, u32)> = (0..net.len()).map(|c| (net.i[c], net.j[c])).collect();
        assert_eq!(keys, vec![(0, 1), (0, 2), (0, 3), (2, 3), (3, 4)]);
        assert_eq!(net.force, vec![0.5, 0.0, 0.5, 0.5, 0.0]);
        assert_eq!(net.x_ji, vec![0.2, 0.4, 0.2, 0.2, 0.4]);
        net.index(&[1.0; 5]);
        assert_eq!(net.slots(0).len(), 3);
        assert_eq!(net.slots(3).len(), 3);
        net.remove = vec![false, true, false, false, true];
        assert_eq!(net.compact(), 2);
        let keys: Vec<(u32, u32)> = (0..net.len()).map(|c| (net.i[c], net.j[c])).collect();
        assert_eq!(keys, vec![(0, 1), (0, 3), (2, 3)]);
        assert!(!net.indexed);
    }
}
