//! Contact forces at fixed centres: conditions (A)–(C) solved together, with the split of
//! every deformation following from eq. (10) instead of a fixed rule.
//!
//! For a candidate pair c = (i, j) with undeformed overlap b_c = R_i + R_j − d_c, eq. (10) on
//! both ends and eq. (11) give the residual
//!
//! s_c(F) = x_ij + x_ji − b_c = (A F)_c − Q_c F_c² − b_c,
//!
//! with A = Σ_i R_i G_i, G_i\[s,t\] = −g(θ_s − θ_t)/2π over the contacts s, t of bubble i, and
//! Q_c = q_ij + q_ji = R_i R_j / (2 (R_i + R_j)) (eq. 7). A contact has s_c = 0 and F_c ≥ 0; a
//! non-contact has F_c = 0 and s_c ≥ 0, since s_c < 0 is exactly the overlap of eq. (17). The
//! forces therefore solve the complementarity problem F ≥ 0, s(F) ≥ 0, F·s = 0, which is the
//! optimality condition of
//!
//! min E(F) = ½ Fᵀ A F − Σ_c Q_c F_c³ / 3 − bᵀF  subject to F ≥ 0.
//!
//! A is symmetric positive definite (g(θ) = −Σ_{n≥2} 2 cos nθ / (n² − 1)), so E is convex
//! while the Hessian H = A − 2 diag(Q F) stays positive definite. Where it does not, eq. (10)
//! asks for a deformation beyond the maximum of x(f) and has no solution: the Morse–Witten
//! validity limit. Solved by projected Newton (Bertsekas 1982): ε-binding set, conjugate
//! gradients on the free set, projected Armijo line search.
//!
//! A·v is computed in slot space: v gathered into each bubble's slots, the bubble's block
//! times them, the two slots of a contact added. From 8192 bubbles on, the blocks are built
//! and applied in parallel over runs of bubbles; every entry is computed the same way as on
//! one thread, so the bits do not depend on the thread count. Between the solves of a FIRE
//! relaxation a bubble keeps its block while its candidates are the same and their directions
//! have turned by less than δ_b = π β / ((π + ½) R_b Σ F), which bounds the block's error in
//! any residual by the budget β (from |g′| ≤ π + ½, eq. 2); see `Blocks::build`.

// The per-contact vectors are parallel structure-of-arrays, indexed together by contact.
#![allow(clippy::needless_range_loop)]

use crate::contacts::ContactStore;
use crate::math::Real;
use crate::math::Vec2;
use crate::morse_witten::{g_from_angle, quadratic_coefficient};
use std::f64::consts::PI;
use std::ops::Range;

/// g(0) = −3/2 (eq. 3).
const G_AT_ZERO: Real = -1.5;

/// Why the force solve at fixed centres failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceSolveFailure {
    /// No solution of eq. (10): the Hessian lost positive definiteness (a required deformation
    /// lies beyond the turning point of x(f)). `contact` is the candidate most involved.
    ValidityExceeded {
        /// Index of the candidate in the store that was solved.
        contact: usize,
    },
    /// A non-finite force or residual appeared at this candidate.
    NonFinite {
        /// Index of the candidate in the store that was solved.
        contact: usize,
    },
    /// The Newton iteration cap was reached; `residual` is the last KKT residual.
    NotConverged {
        /// The KKT residual of the last iterate (length units).
        residual: Real,
    },
}

/// Work done by one force solve.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ForceSolveStats {
    /// Newton iterations of the projected Newton method.
    pub newton_iterations: usize,
    /// Conjugate-gradient iterations over all Newton iterations.
    pub cg_iterations: usize,
    /// Largest violation of the complementarity conditions at the end (length units).
    pub residual: Real,
}

/// Work of many force solves, summed (what a relaxation reports, and state files write as
/// `force_solve_work`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ForceSolveWork {
    /// Successful force solves.
    pub solves: usize,
    /// Newton iterations, summed.
    pub newton_iterations: usize,
    /// Conjugate-gradient iterations, summed.
    pub cg_iterations: usize,
}

impl ForceSolveWork {
    /// Add the work of one successful solve.
    pub fn add(&mut self, stats: &ForceSolveStats) {
        self.solves += 1;
        self.newton_iterations += stats.newton_iterations;
        self.cg_iterations += stats.cg_iterations;
    }
}

impl std::ops::AddAssign<&ForceSolveWork> for ForceSolveWork {
    /// Add the work of other solves (another relaxation's, say).
    fn add_assign(&mut self, other: &ForceSolveWork) {
        self.solves += other.solves;
        self.newton_iterations += other.newton_iterations;
        self.cg_iterations += other.cg_iterations;
    }
}

/// The force solver; owns its scratch buffers so repeated solves do not allocate.
#[derive(Debug, Clone, Default)]
pub struct ForceSolver {
    blocks: Blocks,
    radius: Vec<Real>,
    q: Vec<Real>,
    b: Vec<Real>,
    diag_a: Vec<Real>,
    // scratch
    af: Vec<Real>,
    s: Vec<Real>,
    cg: Vec<CgEntry>,
    free: Vec<bool>,
    p: Vec<Real>,
    hp: Vec<Real>,
    trial: Vec<Real>,
    trial_af: Vec<Real>,
}

/// A contact's vectors of the CG iteration (the step d, the residual r and the
/// preconditioned residual z), side by side so that each element-wise loop writes one array.
#[derive(Debug, Clone, Copy, Default)]
struct CgEntry {
    step: Real,
    r: Real,
    z: Real,
}

/// Settings of the force solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSolveSettings {
    /// Stop when the KKT residual (length units) is below this.
    pub tolerance: Real,
    /// Largest number of projected Newton iterations.
    pub max_newton: usize,
    /// Largest number of conjugate-gradient iterations per Newton iteration.
    pub max_cg: usize,
}

impl Default for ForceSolveSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_newton: 60,
            max_cg: 500,
        }
    }
}

impl ForceSolver {
    /// A solver with empty work buffers (they grow to the first store solved).
    pub fn new() -> Self {
        Self::default()
    }

    /// Set up the problem for the candidate pairs `cs` (geometry refreshed and indexed).
    pub fn prepare(&mut self, cs: &ContactStore, radii: &[Real]) {
        self.prepare_reusing_blocks(cs, radii, 0.0);
    }

    /// [`Self::prepare`], keeping the block of a bubble from the previous call where its
    /// candidates are the same and their directions have turned so little that the block's
    /// error adds at most `residual_budget` (length units) to any residual s_c — given the
    /// warm-start forces in `cs.force`. A budget of 0 rebuilds every block that moved.
    pub fn prepare_reusing_blocks(
        &mut self,
        cs: &ContactStore,
        radii: &[Real],
        residual_budget: Real,
    ) {
        let m = cs.len();
        self.blocks.build(cs, radii, residual_budget);
        self.radius.clear();
        self.radius.extend_from_slice(radii);
        self.q.clear();
        self.b.clear();
        self.diag_a.clear();
        let pair_radii = |c: usize| (radii[cs.i[c] as usize], radii[cs.j[c] as usize]);
        let q = |c: usize| {
            let (ri, rj) = pair_radii(c);
            ri * rj / (2.0 * (ri + rj))
        };
        let b = |c: usize| {
            let (ri, rj) = pair_radii(c);
            ri + rj - cs.distance[c]
        };
        let diag_a = |c: usize| {
            let (ri, rj) = pair_radii(c);
            3.0 * (ri + rj) / (4.0 * PI)
        };
        if Split::for_bubbles(cs.n_bubbles_indexed()).threads {
            crate::team::fill(&mut self.q, m, q);
            crate::team::fill(&mut self.b, m, b);
            crate::team::fill(&mut self.diag_a, m, diag_a);
        } else {
            self.q.extend((0..m).map(q));
            self.b.extend((0..m).map(b));
            self.diag_a.extend((0..m).map(diag_a));
        }
        // Only sized: a solve writes every entry of these before it reads one.
        for v in [
            &mut self.af,
            &mut self.s,
            &mut self.p,
            &mut self.hp,
            &mut self.trial,
            &mut self.trial_af,
        ] {
            v.resize(m, 0.0);
        }
        self.free.resize(m, true);
        self.cg.resize(m, CgEntry::default());
    }

    /// Bubbles whose block the last prepare computed; the others kept theirs.
    pub fn blocks_rebuilt(&self) -> usize {
        self.blocks.rebuilt
    }

    /// E(F) of the module docs, and with `with_scale` the sum of the magnitudes of its terms
    /// (the scale of its rounding error; 0 without, as on the line search's trials, which
    /// need E only).
    fn energy(&self, f: &[Real], af: &[Real], par: Split, with_scale: bool) -> (Real, Real) {
        let (q, b) = (&self.q, &self.b);
        reduce_ranges(
            par,
            f.len(),
            |range| {
                let (mut e, mut scale) = (0.0, 0.0);
                for c in range {
                    let quadratic = 0.5 * f[c] * af[c];
                    let cubic = q[c] * f[c] * f[c] * f[c] / 3.0;
                    let linear = b[c] * f[c];
                    e += quadratic - cubic - linear;
                    if with_scale {
                        scale += quadratic.abs() + cubic.abs() + linear.abs();
                    }
                }
                (e, scale)
            },
            |x, y| (x.0 + y.0, x.1 + y.1),
        )
    }

    /// Solve for the forces of the candidate pairs, starting from `cs.force` (warm start),
    /// and write forces and the deformations x_ij, x_ji of eq. (10) back into `cs`.
    pub fn solve(
        &mut self,
        cs: &mut ContactStore,
        settings: &ForceSolveSettings,
    ) -> Result<ForceSolveStats, ForceSolveFailure> {
        let m = cs.len();
        let par = Split::for_bubbles(cs.n_bubbles_indexed());
        let mut f: Vec<Real> = std::mem::take(&mut cs.force);
        for x in f.iter_mut() {
            *x = x.max(0.0);
        }
        let mut stats = ForceSolveStats::default();
        let mut af = std::mem::take(&mut self.af);
        let mut suspect: Option<usize> = None;
        // A·F is computed once here; every later iteration takes it from the accepted trial
        // of the line search.
        self.blocks.apply(cs, &f, &mut af);
        let result = loop {
            let (q, b) = (&self.q, &self.b);
            let (kkt, proj_norm, non_finite) = reduce_runs(
                par,
                &mut self.s,
                |first, run| {
                    let (mut kkt, mut proj_norm, mut non_finite): (Real, Real, usize) =
                        (0.0, 0.0, NONE_INDEX);
                    for (k, s_c) in run.iter_mut().enumerate() {
                        let c = first + k;
                        let s = af[c] - q[c] * f[c] * f[c] - b[c];
                        *s_c = s;
                        if !(s.is_finite() && f[c].is_finite()) {
                            non_finite = non_finite.min(c);
                            continue;
                        }
                        let viol = if f[c] > 0.0 { s.abs() } else { (-s).max(0.0) };
                        kkt = kkt.max(viol);
                        proj_norm = proj_norm.max((f[c] - (f[c] - s).max(0.0)).abs());
                    }
                    (kkt, proj_norm, non_finite)
                },
                |x, y| (x.0.max(y.0), x.1.max(y.1), x.2.min(y.2)),
            );
            if non_finite != NONE_INDEX {
                break Err(ForceSolveFailure::NonFinite {
                    contact: non_finite,
                });
            }
            stats.residual = kkt;
            if kkt <= settings.tolerance {
                break Ok(());
            }
            if stats.newton_iterations >= settings.max_newton {
                break Err(match suspect {
                    Some(contact) => ForceSolveFailure::ValidityExceeded { contact },
                    None => ForceSolveFailure::NotConverged { residual: kkt },
                });
            }
            stats.newton_iterations += 1;
            // ε-binding set: forces at (or within ε of) zero that the gradient pushes down.
            let eps = proj_norm.min(1e-3);
            let s = &self.s;
            reduce_runs(
                par,
                &mut self.free,
                |first, run| {
                    for (k, free) in run.iter_mut().enumerate() {
                        let c = first + k;
                        *free = !(f[c] <= eps && s[c] > 0.0);
                    }
                },
                |(), ()| (),
            );
            let newton_ok = self.newton_direction(cs, &f, settings, &mut stats, par);
            // Negative curvature: fall back to a scaled projected-gradient step everywhere;
            // otherwise on the binding set.
            let everywhere = newton_ok.is_err();
            if let Err(c) = newton_ok {
                suspect = Some(c);
            }
            let (s, diag_a, free) = (&self.s, &self.diag_a, &self.free);
            reduce_runs(
                par,
                &mut self.cg,
                |first, run| {
                    for (k, e) in run.iter_mut().enumerate() {
                        let c = first + k;
                        if everywhere || !free[c] {
                            e.step = -s[c] / diag_a[c];
                        }
                    }
                },
                |(), ()| (),
            );
            // Projected Armijo line search on E.
            let (e0, e_scale) = self.energy(&f, &af, par, true);
            // Changes of E below its rounding error (many contacts near the solution) say
            // nothing: the step is then taken whole, and the KKT residual judges it.
            let e_noise = ENERGY_ROUNDING * e_scale;
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..40 {
                let (cg, s) = (&self.cg, &self.s);
                let decrease = reduce_runs(
                    par,
                    &mut self.trial,
                    |first, run| {
                        let mut decrease = 0.0;
                        for (k, t) in run.iter_mut().enumerate() {
                            let c = first + k;
                            *t = (f[c] + alpha * cg[c].step).max(0.0);
                            decrease += s[c] * (*t - f[c]);
                        }
                        decrease
                    },
                    |x, y| x + y,
                );
                let mut trial_af = std::mem::take(&mut self.trial_af);
                self.blocks.apply(cs, &self.trial, &mut trial_af);
                let (e1, _) = self.energy(&self.trial, &trial_af, par, false);
                self.trial_af = trial_af;
                if e1 <= e0 + 1e-4 * decrease || (e1 - e0).abs() <= e_noise {
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                break Err(match suspect {
                    Some(contact) => ForceSolveFailure::ValidityExceeded { contact },
                    None => ForceSolveFailure::NotConverged { residual: kkt },
                });
            }
            f.copy_from_slice(&self.trial);
            // The line search's last A·trial is A·F for the next iteration.
            std::mem::swap(&mut af, &mut self.trial_af);
            // Past the single-contact turning point on some contact: no solution (eq. 7).
            let (q, diag_a) = (&self.q, &self.diag_a);
            let beyond = reduce_ranges(
                par,
                m,
                |range| {
                    range
                        .into_iter()
                        .find(|&c| 2.0 * q[c] * f[c] >= diag_a[c])
                        .unwrap_or(NONE_INDEX)
                },
                usize::min,
            );
            if beyond != NONE_INDEX {
                break Err(ForceSolveFailure::ValidityExceeded { contact: beyond });
            }
        };
        self.af = af;
        cs.force = f;
        if result.is_ok() {
            self.write_deformations(cs);
        }
        result.map(|()| stats)
    }

    /// Newton direction on the free set by preconditioned CG: H_ff d = −s_f. Returns the
    /// contact with the largest component of a negative-curvature direction if H_ff is
    /// not positive definite.
    fn newton_direction(
        &mut self,
        cs: &ContactStore,
        f: &[Real],
        settings: &ForceSolveSettings,
        stats: &mut ForceSolveStats,
        par: Split,
    ) -> Result<(), usize> {
        let m = f.len();
        let (s, q, diag_a, free) = (&self.s, &self.q, &self.diag_a, &self.free);
        let hessian_diagonal = |c: usize| diag_a[c] - 2.0 * q[c] * f[c];
        let (mut rz, r_norm0, not_positive) = reduce_runs(
            par,
            &mut self.cg,
            |first, run| {
                let (mut rz, mut r_norm0, mut not_positive): (Real, Real, usize) =
                    (0.0, 0.0, NONE_INDEX);
                for (k, e) in run.iter_mut().enumerate() {
                    let c = first + k;
                    *e = CgEntry::default();
                    if free[c] {
                        let h = hessian_diagonal(c);
                        if h <= 0.0 {
                            not_positive = not_positive.min(c);
                            continue;
                        }
                        e.r = -s[c];
                        e.z = e.r / h;
                        rz += e.r * e.z;
                        r_norm0 = r_norm0.max(e.r.abs());
                    }
                }
                (rz, r_norm0, not_positive)
            },
            |x, y| (x.0 + y.0, x.1.max(y.1), x.2.min(y.2)),
        );
        if not_positive != NONE_INDEX {
            return Err(not_positive);
        }
        self.next_direction(0.0, par);
        if r_norm0 == 0.0 {
            return Ok(());
        }
        let target = (r_norm0 * CG_FORCING)
            .max(CG_FLOOR * settings.tolerance)
            .max(1e-17);
        let mut hp = std::mem::take(&mut self.hp);
        let mut result = Ok(());
        for _ in 0..settings.max_cg {
            stats.cg_iterations += 1;
            self.blocks.apply(cs, &self.p, &mut hp);
            let (p, q, free) = (&self.p, &self.q, &self.free);
            let php = reduce_runs(
                par,
                &mut hp,
                |first, run| {
                    let mut php = 0.0;
                    for (k, hp) in run.iter_mut().enumerate() {
                        let c = first + k;
                        if free[c] {
                            *hp -= 2.0 * q[c] * f[c] * p[c];
                            php += p[c] * *hp;
                        } else {
                            *hp = 0.0;
                        }
                    }
                    php
                },
                |x, y| x + y,
            );
            if php <= 0.0 {
                let worst = (0..m)
                    .max_by(|&a, &b| p[a].abs().total_cmp(&p[b].abs()))
                    .unwrap_or(0);
                result = Err(worst);
                break;
            }
            let alpha = rz / php;
            let (diag_a, hp_ref) = (&self.diag_a, &hp);
            let hessian_diagonal = |c: usize| diag_a[c] - 2.0 * q[c] * f[c];
            let (rz_new, r_max) = reduce_runs(
                par,
                &mut self.cg,
                |first, run| {
                    let (mut rz_new, mut r_max): (Real, Real) = (0.0, 0.0);
                    for (k, e) in run.iter_mut().enumerate() {
                        let c = first + k;
                        if free[c] {
                            e.step += alpha * p[c];
                            e.r -= alpha * hp_ref[c];
                            e.z = e.r / hessian_diagonal(c);
                            rz_new += e.r * e.z;
                            r_max = r_max.max(e.r.abs());
                        }
                    }
                    (rz_new, r_max)
                },
                |x, y| (x.0 + y.0, x.1.max(y.1)),
            );
            if r_max <= target {
                break;
            }
            let beta = rz_new / rz;
            rz = rz_new;
            self.next_direction(beta, par);
        }
        self.hp = hp;
        result
    }

    /// The CG search direction p ← z + β p (β = 0: the first, p = z, whatever p held).
    fn next_direction(&mut self, beta: Real, par: Split) {
        let cg = &self.cg;
        reduce_runs(
            par,
            &mut self.p,
            |first, run| {
                for (k, p) in run.iter_mut().enumerate() {
                    let z = cg[first + k].z;
                    *p = if beta == 0.0 { z } else { z + beta * *p };
                }
            },
            |(), ()| (),
        );
    }

    /// x_ij and x_ji of eq. (10) from the current forces: each slot's row of its bubble's
    /// block times the forces, less the quadratic term, then copied to its contact.
    fn write_deformations(&mut self, cs: &mut ContactStore) {
        let parallel = Split::for_bubbles(cs.n_bubbles_indexed()).threads;
        let mut slot_x = std::mem::take(&mut self.blocks.slot_out);
        let (mut x_ij, mut x_ji) = (std::mem::take(&mut cs.x_ij), std::mem::take(&mut cs.x_ji));
        slot_x.resize(2 * cs.len(), 0.0);
        let (blocks, radius, store) = (&self.blocks, &self.radius, &*cs);
        let rows = |bubbles: Range<usize>, out: &mut [Real]| {
            let first = store.slots_of(bubbles.start).start;
            let mut forces = Vec::new();
            for bubble in bubbles {
                let slots = store.slots_of(bubble);
                forces.clear();
                forces.extend(slots.clone().map(|t| store.force[store.slot_contact(t)]));
                let linear = &mut out[slots.start - first..slots.end - first];
                block_times(blocks.of(bubble), &forces, linear);
                for (x, s) in linear.iter_mut().zip(slots) {
                    let r_partner = radius[store.slot_partner(s)];
                    let fc = store.force[store.slot_contact(s)];
                    *x -= quadratic_coefficient(radius[bubble], r_partner) * fc * fc;
                }
            }
        };
        for_bubble_chunks(&mut slot_x, &blocks.current.slot_offset, parallel, rows);
        let copy = |(c, (x_ij, x_ji)): (usize, (&mut Real, &mut Real))| {
            let [si, sj] = store.slots_of_contact(c);
            (*x_ij, *x_ji) = (slot_x[si], slot_x[sj]);
        };
        if parallel {
            crate::team::for_each_mut_pair(&mut x_ij, &mut x_ji, |c, a, b| copy((c, (a, b))));
        } else {
            x_ij.iter_mut()
                .zip(x_ji.iter_mut())
                .enumerate()
                .for_each(copy);
        }
        (cs.x_ij, cs.x_ji) = (x_ij, x_ji);
        self.blocks.slot_out = slot_x;
    }
}

/// Inexact Newton (Dembo, Eisenstat & Steihaug 1982): CG stops once its residual is below
/// CG_FORCING times the Newton residual it started from, or CG_FLOOR times the KKT tolerance
/// asked of the solve, whichever is larger. Only the path changes, not the answer (the outer
/// loop stops on the KKT residual). With these two, a force solve of a FIRE step takes 5.9–8.1
/// products A·v and 1.1–1.6 Newton iterations (BENCHMARKS.md, "Force-solve work per step").
const CG_FORCING: Real = 1e-2;
const CG_FLOOR: Real = 0.5;

/// Relative rounding error of E(F) summed over many contacts (√m ε for 10⁵ contacts is
/// 3.5e-14). With the earlier 1e-15 |E| the line search of a cold solve of 75 000
/// candidates to 1e-11 R0 halved the step down to nothing at a residual of 3.8e-9, where the
/// true decrease of E is below its rounding, and stalled.
const ENERGY_ROUNDING: Real = 1e-13;

/// Bubbles per parallel task. Each bubble's results are computed the same way whatever the
/// tasks, so the bits do not depend on the thread count.
const BUBBLES_PER_TASK: usize = 1024;
/// The smallest foam whose sums are taken over runs of [`ELEMENTS_PER_TASK`] elements
/// combined in run order ([`Split::runs`]): this fixes the rounding of foams this large,
/// whether or not the runs go to other threads.
const RUNS_MIN_BUBBLES: usize = 8 * BUBBLES_PER_TASK;
/// The smallest foam whose runs and bubble chunks go to the thread team ([`Split::threads`],
/// `crate::team`). Below it the loops of a force solve are a few µs to tens of µs long and a
/// second thread gains little (BENCHMARKS.md, "Threads").
pub(crate) const THREADS_MIN_BUBBLES: usize = 16 * BUBBLES_PER_TASK;
/// Slots or contacts per parallel task of the element-wise loops.
const ELEMENTS_PER_TASK: usize = 8192;

/// How the loops of a force solve are split. Decided by the foam's size alone, so that the
/// results do not depend on the number of threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Split {
    /// Sums over runs of [`ELEMENTS_PER_TASK`] elements, combined in run order (else one
    /// pass over all elements).
    runs: bool,
    /// The runs and the chunks of bubbles go to the thread team (else they run one after
    /// the other on this thread, with the same results).
    threads: bool,
}

impl Split {
    fn for_bubbles(n: usize) -> Self {
        Self {
            runs: n >= RUNS_MIN_BUBBLES,
            threads: n >= THREADS_MIN_BUBBLES,
        }
    }
}

/// Largest turn of a slot direction (radians) over which a block is kept, whatever the
/// forces: bounds the error of a block whose bubble carries no force yet.
const MAX_TURN: Real = 1e-3;

/// The per-bubble blocks K_b\[s,t\] = −(R_b/2π) g(θ_s − θ_t) of A = Σ_b R_b G_b (eq. 10),
/// row-major, and the slot-space buffers of the product A·v.
#[derive(Debug, Clone, Default)]
struct Blocks {
    current: BlockLayout,
    /// The layout of the build before, whose blocks the next build may keep.
    previous: BlockLayout,
    /// Bubbles whose block the last build computed (the others were kept).
    rebuilt: usize,
    /// Scratch: each contact's index in the previous build, or [`NONE`].
    earlier: Vec<u32>,
    /// v gathered into slot order, and the rows of the blocks times it.
    slot_in: Vec<Real>,
    slot_out: Vec<Real>,
}

/// The blocks of one build, and what they were computed for.
#[derive(Debug, Clone, Default)]
struct BlockLayout {
    /// Start of bubble b's block in `value`, and of its slots.
    offset: Vec<usize>,
    slot_offset: Vec<usize>,
    value: Vec<Real>,
    /// The contacts' keys (order-preserving packing of [`crate::contacts::ContactKey`]),
    /// each slot's contact, and the direction each slot's block was computed at.
    key: Vec<u128>,
    slot_contact: Vec<u32>,
    reference: Vec<Vec2>,
}

/// The key of contact c packed into one integer with the same order.
fn packed_key(cs: &ContactStore, c: usize) -> u128 {
    let (i, j, sx, sy) = cs.key(c);
    let flip = |x: i32| (x as u32 ^ 0x8000_0000) as u128;
    (i as u128) << 96 | (j as u128) << 64 | flip(sx) << 32 | flip(sy)
}

/// No earlier contact.
const NONE: u32 = u32::MAX;

impl Blocks {
    fn of(&self, bubble: usize) -> &[Real] {
        let c = &self.current;
        &c.value[c.offset[bubble]..c.offset[bubble + 1]]
    }

    /// The blocks of the candidate pairs `cs`: one atan2 per slot; the angle between two
    /// slots follows by subtraction and its sine and cosine from the dot and cross products
    /// of the unit vectors. A block is symmetric (g is even): each pair is evaluated once.
    ///
    /// A bubble's previous block is kept if its slots join the same partners (and images)
    /// and no slot direction has moved by more than δ_b = π budget / ((π + ½) R_b ΣF_b)
    /// from the directions the block was computed at: with |g′| ≤ π + ½ (eq. 2) every entry
    /// is then off by at most (R_b/2π)(π + ½) 2δ_b, and a row times the forces by at most
    /// `budget`.
    fn build(&mut self, cs: &ContactStore, radii: &[Real], budget: Real) {
        let n = cs.n_bubbles_indexed();
        let n_slots = 2 * cs.len();
        std::mem::swap(&mut self.current, &mut self.previous);
        let (new, previous) = (&mut self.current, &self.previous);
        // Each contact's index in the previous build (a merge of the two sorted key lists;
        // an unsorted list only loses matches, and with them reuse).
        let parallel = Split::for_bubbles(n).threads;
        new.key.clear();
        new.slot_contact.clear();
        let slot_contact = |s: usize| cs.slot_contact(s) as u32;
        if parallel {
            crate::team::fill(&mut new.key, cs.len(), |c| packed_key(cs, c));
            crate::team::fill(&mut new.slot_contact, n_slots, slot_contact);
        } else {
            new.key.extend((0..cs.len()).map(|c| packed_key(cs, c)));
            new.slot_contact.extend((0..n_slots).map(slot_contact));
        }
        let earlier = &mut self.earlier;
        // Only sized: the merge writes every entry.
        earlier.resize(cs.len(), NONE);
        // A run of keys merged with the previous ones from the first not below its start.
        let merge = |(run, out): (usize, &mut [u32])| {
            let keys = &new.key[run * ELEMENTS_PER_TASK..][..out.len()];
            let mut k = previous.key.partition_point(|p| *p < keys[0]);
            for (key, e) in keys.iter().zip(out) {
                while k < previous.key.len() && previous.key[k] < *key {
                    k += 1;
                }
                *e = if k < previous.key.len() && previous.key[k] == *key {
                    k as u32
                } else {
                    NONE
                };
            }
        };
        if parallel {
            crate::team::map_chunks_mut(earlier, ELEMENTS_PER_TASK, |k, out| merge((k, out)));
        } else {
            earlier
                .chunks_mut(ELEMENTS_PER_TASK)
                .enumerate()
                .for_each(merge);
        }
        let same_bubbles = previous.slot_offset.len() == n + 1;
        new.offset.clear();
        new.offset.push(0);
        new.slot_offset.clear();
        new.slot_offset.push(0);
        let mut total = 0;
        for bubble in 0..n {
            let slots = cs.slots_of(bubble);
            total += slots.len() * slots.len();
            new.offset.push(total);
            new.slot_offset.push(slots.end);
        }
        let old_slots = |bubble: usize| {
            if same_bubbles {
                previous.slot_offset[bubble]..previous.slot_offset[bubble + 1]
            } else {
                0..0
            }
        };
        let slot_contact = &new.slot_contact;
        // Keep the block of the previous build? The same contacts in the same slots, none
        // turned by more than the budget allows.
        let kept = |bubble: usize| {
            let slots = cs.slots_of(bubble);
            let old = old_slots(bubble);
            let same = !slots.is_empty()
                && old.len() == slots.len()
                && slots
                    .clone()
                    .zip(old.clone())
                    .all(|(s, o)| earlier[slot_contact[s] as usize] == previous.slot_contact[o]);
            same && {
                let force_sum: Real = slots
                    .clone()
                    .map(|s| cs.force[cs.slot_contact(s)].max(0.0))
                    .sum();
                let turn = if budget > 0.0 {
                    (PI * budget / ((PI + 0.5) * radii[bubble] * force_sum)).min(MAX_TURN)
                } else {
                    0.0
                };
                slots.zip(old).all(|(s, o)| {
                    (cs.slot_direction(s) - previous.reference[o]).length_squared() <= turn * turn
                })
            }
        };
        let reuse: Vec<bool> = if parallel {
            crate::team::collect(n, kept)
        } else {
            (0..n).map(kept).collect()
        };
        // The directions each block is computed at: the kept blocks' old ones, else today's
        // (only sized: every slot is written).
        new.reference.resize(n_slots, Vec2::ZERO);
        let reference = |bubbles: Range<usize>, out: &mut [Vec2]| {
            let mut at = 0;
            for bubble in bubbles {
                let slots = cs.slots_of(bubble);
                let here = &mut out[at..at + slots.len()];
                at += slots.len();
                if reuse[bubble] {
                    here.copy_from_slice(&previous.reference[old_slots(bubble)]);
                } else {
                    for (r, s) in here.iter_mut().zip(slots) {
                        *r = cs.slot_direction(s);
                    }
                }
            }
        };
        for_bubble_chunks(&mut new.reference, &new.slot_offset, parallel, reference);
        self.rebuilt = reuse.iter().filter(|k| !**k).count();
        new.value.resize(total, 0.0);
        let (reuse, old) = (&reuse, previous);
        let fill = |bubbles: Range<usize>, values: &mut [Real]| {
            let mut at = 0;
            let mut angle = Vec::new();
            for bubble in bubbles {
                let slots = cs.slots_of(bubble);
                let deg = slots.len();
                let blk = &mut values[at..at + deg * deg];
                at += deg * deg;
                if reuse[bubble] {
                    blk.copy_from_slice(&old.value[old.offset[bubble]..old.offset[bubble + 1]]);
                    continue;
                }
                let scale = -radii[bubble] / (2.0 * PI);
                angle.clear();
                angle.extend(slots.clone().map(|s| {
                    let u = cs.slot_direction(s);
                    u.y.atan2(u.x)
                }));
                for a in 0..deg {
                    blk[a * deg + a] = scale * G_AT_ZERO;
                    let ua = cs.slot_direction(slots.start + a);
                    for b in a + 1..deg {
                        let ub = cs.slot_direction(slots.start + b);
                        let v = scale * g_from_angle(angle[a] - angle[b], ua, ub);
                        blk[a * deg + b] = v;
                        blk[b * deg + a] = v;
                    }
                }
            }
        };
        for_bubble_chunks(&mut new.value, &new.offset, parallel, fill);
    }

    /// out = A v: v gathered into slot order, each bubble's block times its slots, and the
    /// two slots of every contact added (i's first, as the sum of eq. 11 reads).
    fn apply(&mut self, cs: &ContactStore, v: &[Real], out: &mut [Real]) {
        let n = cs.n_bubbles_indexed();
        let parallel = Split::for_bubbles(n).threads;
        let n_slots = 2 * cs.len();
        self.slot_in.resize(n_slots, 0.0);
        self.slot_out.resize(n_slots, 0.0);
        let gather = |(s, x): (usize, &mut Real)| *x = v[cs.slot_contact(s)];
        if parallel {
            crate::team::for_each_mut(&mut self.slot_in, |s, x| gather((s, x)));
        } else {
            self.slot_in.iter_mut().enumerate().for_each(gather);
        }
        let (value, offset) = (&self.current.value, &self.current.offset);
        let slot_in = &self.slot_in;
        let product = |bubbles: Range<usize>, rows: &mut [Real]| {
            let first = cs.slots_of(bubbles.start).start;
            for bubble in bubbles {
                let slots = cs.slots_of(bubble);
                let blk = &value[offset[bubble]..offset[bubble + 1]];
                block_times(
                    blk,
                    &slot_in[slots.clone()],
                    &mut rows[slots.start - first..slots.end - first],
                );
            }
        };
        // The slot bounds of the bubbles are those of the blocks' build (slot_offset).
        debug_assert_eq!(self.current.slot_offset.len(), n + 1);
        for_bubble_chunks(
            &mut self.slot_out,
            &self.current.slot_offset,
            parallel,
            product,
        );
        let slot_out = &self.slot_out;
        let scatter = |(c, y): (usize, &mut Real)| {
            let [si, sj] = cs.slots_of_contact(c);
            *y = slot_out[si] + slot_out[sj];
        };
        if parallel {
            crate::team::for_each_mut(out, |c, y| scatter((c, y)));
        } else {
            out.iter_mut().enumerate().for_each(scatter);
        }
    }
}

/// y = K x for one bubble's row-major block K (deg × deg, deg = `x.len()`), four rows at a
/// time so that four independent sums are in flight instead of one chain of dependent
/// additions. Each row is still summed in column order from 0, so every y\[r\] has the bits
/// of the one-row loop.
fn block_times(blk: &[Real], x: &[Real], y: &mut [Real]) {
    let deg = x.len();
    debug_assert_eq!(blk.len(), deg * deg);
    debug_assert_eq!(y.len(), deg);
    let row = |r: usize| &blk[r * deg..(r + 1) * deg];
    let mut r = 0;
    while r + 4 <= deg {
        let (k0, k1, k2, k3) = (row(r), row(r + 1), row(r + 2), row(r + 3));
        let (mut a0, mut a1, mut a2, mut a3) = (0.0, 0.0, 0.0, 0.0);
        for c in 0..deg {
            let xc = x[c];
            a0 += k0[c] * xc;
            a1 += k1[c] * xc;
            a2 += k2[c] * xc;
            a3 += k3[c] * xc;
        }
        y[r..r + 4].copy_from_slice(&[a0, a1, a2, a3]);
        r += 4;
    }
    for r in r..deg {
        let mut acc = 0.0;
        for (k, xk) in row(r).iter().zip(x) {
            acc += k * xk;
        }
        y[r] = acc;
    }
}

/// "No index": the identity of the minimum-index reductions.
const NONE_INDEX: usize = usize::MAX;

/// With `split.runs`, `f(first, run)` on consecutive runs of `ELEMENTS_PER_TASK` elements of
/// `data` (`first` the index of a run's first element), on the team if `split.threads`, the
/// results combined in run order — so a sum does not depend on the thread count; else
/// `f(0, data)` once.
fn reduce_runs<T: Send, R: Send>(
    split: Split,
    data: &mut [T],
    f: impl Fn(usize, &mut [T]) -> R + Sync,
    combine: impl Fn(R, R) -> R,
) -> R {
    if !split.runs || data.len() <= ELEMENTS_PER_TASK {
        return f(0, data);
    }
    let run = |(k, run): (usize, &mut [T])| f(k * ELEMENTS_PER_TASK, run);
    let parts: Vec<R> = if split.threads {
        crate::team::map_chunks_mut(data, ELEMENTS_PER_TASK, |k, chunk| run((k, chunk)))
    } else {
        data.chunks_mut(ELEMENTS_PER_TASK)
            .enumerate()
            .map(run)
            .collect()
    };
    parts
        .into_iter()
        .reduce(combine)
        .expect("at least two runs")
}

/// [`reduce_runs`] for read-only work over the indices 0..m.
fn reduce_ranges<R: Send>(
    split: Split,
    m: usize,
    f: impl Fn(Range<usize>) -> R + Sync,
    combine: impl Fn(R, R) -> R,
) -> R {
    if !split.runs || m <= ELEMENTS_PER_TASK {
        return f(0..m);
    }
    let run = |k: usize| f(k * ELEMENTS_PER_TASK..((k + 1) * ELEMENTS_PER_TASK).min(m));
    let runs = 0..m.div_ceil(ELEMENTS_PER_TASK);
    let parts: Vec<R> = if split.threads {
        crate::team::collect(runs.len(), |k| run(runs.start + k))
    } else {
        runs.map(run).collect()
    };
    parts
        .into_iter()
        .reduce(combine)
        .expect("at least two runs")
}

/// Call `f(bubbles, data[bounds[first]..bounds[last + 1]])` on consecutive runs of
/// `BUBBLES_PER_TASK` bubbles, in parallel if `parallel`, else once over all bubbles.
/// `bounds[b]` is where bubble b's data starts (`bounds.len()` = bubbles + 1).
fn for_bubble_chunks<T: Send>(
    data: &mut [T],
    bounds: &[usize],
    parallel: bool,
    f: impl Fn(Range<usize>, &mut [T]) + Sync,
) {
    let n = bounds.len() - 1;
    if n == 0 {
        return;
    }
    if !parallel {
        f(0..n, &mut data[..bounds[n]]);
        return;
    }
    let mut chunks = Vec::with_capacity(n.div_ceil(BUBBLES_PER_TASK));
    let mut rest = &mut data[..bounds[n]];
    for first in (0..n).step_by(BUBBLES_PER_TASK) {
        let last = (first + BUBBLES_PER_TASK).min(n);
        let (chunk, tail) = rest.split_at_mut(bounds[last] - bounds[first]);
        chunks.push((first..last, chunk));
        rest = tail;
    }
    crate::team::for_each_mut(&mut chunks, |_, (bubbles, chunk)| f(bubbles.clone(), chunk));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contacts::Side;
    use crate::math::IVec2;
    use crate::morse_witten::g;
    use crate::space::PeriodicBox;

    struct Lattice {
        cs: ContactStore,
        radii: Vec<Real>,
        v: Vec<Real>,
        bx: PeriodicBox,
        pos: Vec<Vec2>,
    }

    /// A jittered square lattice of `side`² bubbles with random radii, every bubble paired
    /// with its right and upper neighbours (four slots each), and a random vector.
    fn lattice(side: usize) -> Lattice {
        let bx = PeriodicBox::new(2.0 * side as Real, 2.0 * side as Real).unwrap();
        let mut state: u64 = 12345;
        let mut uniform = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as Real / (1u64 << 53) as Real
        };
        let n = side * side;
        let mut pos = Vec::with_capacity(n);
        let mut radii = Vec::with_capacity(n);
        for y in 0..side {
            for x in 0..side {
                let jitter = Vec2::new(uniform() - 0.5, uniform() - 0.5) * 0.2;
                pos.push(Vec2::new(2.0 * x as Real + 1.0, 2.0 * y as Real + 1.0) + jitter);
                radii.push(0.9 + 0.2 * uniform());
            }
        }
        let mut keys = Vec::new();
        for y in 0..side {
            for x in 0..side {
                let b = (y * side + x) as u32;
                let right = (y * side + (x + 1) % side) as u32;
                let up = (((y + 1) % side) * side + x) as u32;
                let sx = IVec2::new(((x + 1) / side) as i32, 0);
                let sy = IVec2::new(0, ((y + 1) / side) as i32);
                for (partner, shift) in [(right, sx), (up, sy)] {
                    keys.push(crate::contacts::canonical_key(b, partner, shift));
                }
            }
        }
        // Sorted by key, as the default scheme's candidates are.
        keys.sort_unstable();
        let mut cs = ContactStore::new();
        for (i, j, sx, sy) in keys {
            cs.push(i, j, IVec2::new(sx, sy), 0.0);
        }
        cs.refresh_geometry(&bx, &pos);
        cs.index(n);
        let v = (0..cs.len()).map(|_| uniform()).collect();
        Lattice {
            cs,
            radii,
            v,
            bx,
            pos,
        }
    }

    /// (A v)_c of eq. (11) straight from the definition: for each end b of c, the sum over
    /// the contacts t of b of −(R_b/2π) g(θ_c − θ_t) v_t, θ from atan2 of the directions.
    fn a_times_v_by_definition(cs: &ContactStore, radii: &[Real], v: &[Real]) -> Vec<Real> {
        let angle = |s: usize| {
            let u = cs.slot_direction(s);
            u.y.atan2(u.x)
        };
        (0..cs.len())
            .map(|c| {
                let mut sum = 0.0;
                for s in cs.slots_of_contact(c) {
                    let bubble = match cs.slot_side(s) {
                        Side::I => cs.i[c] as usize,
                        Side::J => cs.j[c] as usize,
                    };
                    for t in cs.slots_of(bubble) {
                        let k = -radii[bubble] / (2.0 * PI) * g(angle(s) - angle(t));
                        sum += k * v[cs.slot_contact(t)];
                    }
                }
                sum
            })
            .collect()
    }

    #[test]
    fn block_times_has_the_bits_of_one_row_at_a_time() {
        let mut seed = 1u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as Real / (1u64 << 53) as Real - 0.5
        };
        for deg in 0..=11 {
            let blk: Vec<Real> = (0..deg * deg).map(|_| next()).collect();
            let x: Vec<Real> = (0..deg).map(|_| next()).collect();
            let mut y = vec![0.0; deg];
            block_times(&blk, &x, &mut y);
            for r in 0..deg {
                let mut acc = 0.0;
                for c in 0..deg {
                    acc += blk[r * deg + c] * x[c];
                }
                assert_eq!(y[r].to_bits(), acc.to_bits(), "deg {deg}, row {r}");
            }
        }
    }

    #[test]
    fn product_with_a_matches_its_definition() {
        let Lattice { cs, radii, v, .. } = lattice(12);
        let mut blocks = Blocks::default();
        blocks.build(&cs, &radii, 0.0);
        let mut out = vec![0.0; cs.len()];
        blocks.apply(&cs, &v, &mut out);
        let reference = a_times_v_by_definition(&cs, &radii, &v);
        for (a, b) in out.iter().zip(&reference) {
            assert!((a - b).abs() < 1e-13, "{a} vs {b}");
        }
    }

    #[test]
    fn parallel_blocks_give_the_same_bits_on_any_thread_count() {
        // 131² bubbles: above THREADS_MIN_BUBBLES, so blocks and products go to the team.
        let side = 131;
        assert!(side * side >= THREADS_MIN_BUBBLES);
        let Lattice { cs, radii, v, .. } = lattice(side);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut blocks = Blocks::default();
                blocks.build(&cs, &radii, 0.0);
                let mut out = vec![0.0; cs.len()];
                blocks.apply(&cs, &v, &mut out);
                (blocks.current.value.clone(), out)
            })
        };
        let (one, three) = (run(1), run(3));
        assert!(one
            .0
            .iter()
            .zip(&three.0)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(one
            .1
            .iter()
            .zip(&three.1)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        let reference = a_times_v_by_definition(&cs, &radii, &v);
        for (a, b) in one.1.iter().zip(&reference) {
            assert!((a - b).abs() < 1e-13, "{a} vs {b}");
        }
    }

    #[test]
    fn parallel_solves_give_the_same_bits_on_any_thread_count() {
        // 131² bubbles: the element-wise loops of the solve run over parallel runs whose
        // partial sums are added in run order.
        let side = 131;
        assert!(side * side >= THREADS_MIN_BUBBLES);
        let Lattice { cs, radii, .. } = lattice(side);
        // Shrunk so that the overlaps stay within what eq. (10) allows.
        let radii: Vec<Real> = radii.iter().map(|r| 0.9 * r).collect();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut cs = cs.clone();
                let mut solver = ForceSolver::new();
                solver.prepare(&cs, &radii);
                let stats = solver
                    .solve(&mut cs, &ForceSolveSettings::default())
                    .unwrap();
                (cs, stats)
            })
        };
        let ((one, stats), (three, _)) = (run(1), run(3));
        let bits = |v: &[Real]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&one.force), bits(&three.force));
        assert_eq!(bits(&one.x_ij), bits(&three.x_ij));
        assert_eq!(bits(&one.x_ji), bits(&three.x_ji));
        // A real solve: contacts with and without force, conditions (A)–(C) met.
        let active = one.force.iter().filter(|f| **f > 0.0).count();
        assert!(
            active > 100 && active < one.len(),
            "{active} of {}",
            one.len()
        );
        assert!(
            stats.newton_iterations > 1 && stats.residual <= 1e-12,
            "{stats:?}"
        );
    }

    /// Between RUNS_MIN_BUBBLES and THREADS_MIN_BUBBLES the runs are summed on this thread:
    /// the same bits as on the pool, so the size that switches threads on changes no result.
    #[test]
    fn runs_give_the_same_bits_on_this_thread_and_on_the_pool() {
        assert_eq!(
            Split::for_bubbles(10_000),
            Split {
                runs: true,
                threads: false
            }
        );
        let pooled = Split::for_bubbles(THREADS_MIN_BUBBLES);
        assert!(pooled.runs && pooled.threads);
        let mut data: Vec<Real> = (0..5 * ELEMENTS_PER_TASK + 17)
            .map(|k| ((k as Real) * 0.618_033_988_7).sin() * 1e3)
            .collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let sums = |split: Split, data: &mut [Real]| {
            let by_runs = reduce_runs(
                split,
                data,
                |first, run| {
                    run.iter()
                        .enumerate()
                        .map(|(k, x)| x * (first + k) as Real)
                        .sum::<Real>()
                },
                |a, b| a + b,
            );
            let by_ranges = reduce_ranges(
                split,
                data.len(),
                |range| range.map(|c| data[c] * data[c]).sum::<Real>(),
                |a, b| a + b,
            );
            (by_runs.to_bits(), by_ranges.to_bits())
        };
        let here = sums(Split::for_bubbles(10_000), &mut data);
        let pooled = pool.install(|| sums(pooled, &mut data));
        assert_eq!(here, pooled);
        // The runs do change the rounding against one pass, which is why they are fixed by
        // the foam's size and not by the thread count.
        let whole = sums(Split::for_bubbles(100), &mut data);
        assert_ne!(whole, here);
    }

    /// (A·v) with the blocks built for `cs`, optionally after a build for `before`.
    fn product(
        before: Option<&ContactStore>,
        cs: &ContactStore,
        radii: &[Real],
        budget: Real,
        v: &[Real],
    ) -> (Vec<Real>, usize) {
        let mut blocks = Blocks::default();
        if let Some(b) = before {
            blocks.build(b, radii, 0.0);
        }
        blocks.build(cs, radii, budget);
        let mut out = vec![0.0; cs.len()];
        blocks.apply(cs, v, &mut out);
        (out, blocks.rebuilt)
    }

    #[test]
    fn kept_blocks_stay_within_the_residual_budget() {
        let Lattice {
            mut cs,
            radii,
            v,
            bx,
            pos,
        } = lattice(12);
        let n = pos.len();
        cs.force = v.iter().map(|x| 0.2 * x).collect();
        let before = cs.clone();
        let budget = 1e-6;
        // Moves of 1e-9 keep every block, 4e-6 some (turns near the bound), 1e-2 none.
        for (amplitude, kept_some, kept_all) in [
            (1e-9, true, true),
            (4e-6, true, false),
            (1e-2, false, false),
        ] {
            let moved: Vec<Vec2> = pos
                .iter()
                .enumerate()
                .map(|(k, p)| *p + amplitude * Vec2::new((k as Real).sin(), (k as Real).cos()))
                .collect();
            cs.refresh_geometry(&bx, &moved);
            let (kept, rebuilt) = product(Some(&before), &cs, &radii, budget, &cs.force);
            let (exact, _) = product(None, &cs, &radii, 0.0, &cs.force);
            assert_eq!(
                (rebuilt < n, rebuilt == 0),
                (kept_some, kept_all),
                "{rebuilt} of {n}"
            );
            // Each contact's entry of A·F is two block rows, each off by at most the budget.
            for (a, b) in kept.iter().zip(&exact) {
                assert!((a - b).abs() <= 2.0 * budget, "{a} vs {b}");
            }
            assert_eq!(kept_some, kept.iter().zip(&exact).any(|(a, b)| a != b));
        }
        // The same contacts listed in reverse order: no block may be kept for the wrong slots.
        let mut reversed = ContactStore::new();
        for c in (0..before.len()).rev() {
            reversed.push(before.i[c], before.j[c], before.shift[c], before.force[c]);
        }
        reversed.refresh_geometry(&bx, &pos);
        reversed.index(n);
        let (kept, _) = product(Some(&before), &reversed, &radii, budget, &reversed.force);
        let (exact, _) = product(None, &reversed, &radii, 0.0, &reversed.force);
        assert_eq!(kept, exact);
    }
}
