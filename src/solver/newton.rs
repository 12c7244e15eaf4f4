//! Newton steps for the centres on the current contact network, globalised by
//! pseudo-transient continuation (Kelley & Keyes, SIAM J. Numer. Anal. 35, 508, 1998).
//!
//! After an exact force solve ([`super::forces`]) every contact c = (i, j) with F_c > 0 has
//! s_c(F, x) = (A F)_c − Q_c F_c² − (R_i + R_j − d_c) = 0 (eqs. 10 and 11), and equilibrium
//! asks in addition for eq. (13), N_b(F, x) = Σ_c ±F_c n_c = 0 at every bubble b. Linearised
//! in the contact forces and the centres together, with a backward-Euler step of size 1/μ
//! of the overdamped motion ẋ = N added to the centre rows,
//!
//! ```text
//!   H δF + B δx          = 0            H = ∂s/∂F = A − 2 diag(Q F),  B = ∂s/∂x
//!   C δF + (D − μ I) δx  = −N           C = ∂N/∂F,                    D = ∂N/∂x
//! ```
//!
//! (the right-hand side of the first row is 0 because the forces were just solved). μ → 0
//! is Newton's method on the frozen network; a larger μ is a short damped step, which keeps
//! the matrix regular for rattlers (no contacts: δx = 0) and the global translation.
//!
//! Derivatives, with n_c the unit vector from i to j, t_c = n_c⊥ and d_c the distance:
//! ∂d_c/∂x_j = n_c; ∂θ/∂x_j = t_c/d_c for the direction angle of either slot of c (the two
//! differ by π); ∂[−(R/2π) g(θ_s − θ_t)]/∂θ_s = −(R/2π) g'(θ_s − θ_t) (eq. 2, g' from
//! [`crate::morse_witten::g_derivative_between`]); ∂(F_c n_c)/∂x_j = F_c t_c t_cᵀ / d_c;
//! all derivatives in x_i are the negatives. The system is solved by sparse LU with COLAMD
//! ordering and partial pivoting (faer, sequential: the result does not depend on threads).

// The per-candidate vectors are parallel structure-of-arrays, indexed together by candidate.
#![allow(clippy::needless_range_loop)]

use crate::contacts::{ContactStore, Side};
use crate::math::{Real, Vec2};
use crate::morse_witten::{g_between, g_derivative_between, quadratic_coefficient};
use faer::prelude::Solve;
use faer::reborrow::Reborrow;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use std::f64::consts::PI;

/// The Newton–PTC linear system of one step, with reusable buffers.
#[derive(Debug, Default)]
pub(crate) struct NewtonStep {
    /// Row of each candidate's force unknown, or `usize::MAX` for a candidate with F = 0.
    row: Vec<usize>,
    triplets: Vec<Triplet<usize, usize, Real>>,
    /// The last symbolic LU with the pattern (column pointers, row indices) it was made for.
    symbolic: Option<(Vec<usize>, Vec<usize>, SymbolicLu<usize>)>,
}

/// The result of [`NewtonStep::direction`].
pub(crate) struct Direction {
    /// Centre displacements δx.
    pub dx: Vec<Vec2>,
    /// Largest fraction of δx before a pair that does not touch now is predicted to touch
    /// (linearised s_c reaching 0), or ∞.
    pub first_touch: Real,
}

/// Candidates with F = 0 closer than this (profile gap s_c, R0) enter the linearisation as
/// contacts, so that a step that just brought them into touch can continue.
const TOUCHING: Real = 1e-7;

impl NewtonStep {
    /// One step for the candidates `cs` (indexed, geometry refreshed, forces solved) of `n`
    /// bubbles with net forces `net`, and shift μ > 0. `None` when the factorisation fails
    /// or gives a non-finite step.
    pub(crate) fn direction(
        &mut self,
        cs: &ContactStore,
        radii: &[Real],
        net: &[Vec2],
        mu: Real,
    ) -> Option<Direction> {
        let n = net.len();
        self.row.clear();
        let mut gap = vec![0.0; cs.len()];
        let mut entries = Vec::new();
        for c in 0..cs.len() {
            if cs.force[c] <= 0.0 {
                entries.clear();
                gap[c] = self.row_of(cs, radii, c, usize::MAX, &mut entries);
            }
        }
        let mut excluded = vec![false; cs.len()];
        for _attempt in 0..4 {
            let active = |c: usize| cs.force[c] > 0.0 || (gap[c] <= TOUCHING && !excluded[c]);
            let (dx, solution) = self.solve(cs, radii, net, mu, &active)?;
            // A touching pair the step would pull apart (δF < 0) is not a contact.
            let opening: Vec<usize> = (0..cs.len())
                .filter(|&c| cs.force[c] <= 0.0 && active(c) && solution[self.row[c]] < 0.0)
                .collect();
            if !opening.is_empty() {
                for c in opening {
                    excluded[c] = true;
                }
                continue;
            }
            let mut first_touch = Real::INFINITY;
            for c in 0..cs.len() {
                if active(c) {
                    continue;
                }
                entries.clear();
                self.row_of(cs, radii, c, solution.len() - 2 * n, &mut entries);
                let ds: Real = entries.iter().map(|&(col, v)| v * solution[col]).sum();
                if ds < 0.0 {
                    first_touch = first_touch.min(gap[c].max(0.0) / -ds);
                }
            }
            return Some(Direction { dx, first_touch });
        }
        None
    }

    /// Linearised residual row of candidate `c`: appends (column, ∂s_c/∂unknown) to
    /// `entries` and returns the current s_c (with F_c's own terms omitted when F_c = 0).
    /// Columns: δF of the active candidates (`self.row`), then δx at `x0 + 2b + k`; with
    /// `x0 == usize::MAX` the row is only evaluated, the columns then mean nothing.
    fn row_of(
        &self,
        cs: &ContactStore,
        radii: &[Real],
        c: usize,
        x0: usize,
        entries: &mut Vec<(usize, Real)>,
    ) -> Real {
        let x_col = |b: usize| x0.wrapping_add(2 * b);
        let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
        let (nc, d, f) = (cs.normal[c], cs.distance[c], cs.force[c]);
        let tcd = nc.perp() / d;
        // −(R_i + R_j − d_c) and the quadratic term of eq. (10) (Q_c = q_ij + q_ji, eq. 7).
        let q =
            quadratic_coefficient(radii[i], radii[j]) + quadratic_coefficient(radii[j], radii[i]);
        let mut value = d - radii[i] - radii[j] - q * f * f;
        push_vec(entries, x_col(j), nc);
        push_vec(entries, x_col(i), -nc);
        let own = self.row.get(c).copied().unwrap_or(usize::MAX);
        if own != usize::MAX {
            entries.push((own, -2.0 * q * f));
        }
        for s in cs.slots_of_contact(c) {
            let b = match cs.slot_side(s) {
                Side::I => i,
                Side::J => j,
            };
            let scale = radii[b] / (2.0 * PI);
            let u = cs.slot_direction(s);
            value += scale * 1.5 * f; // −(R/2π) g(0) F_c, eq. (3)
            if own != usize::MAX {
                entries.push((own, scale * 1.5));
            }
            for st in cs.slots_of(b) {
                let e = cs.slot_contact(st);
                if st == s || cs.force[e] <= 0.0 && self.row.get(e).is_none_or(|r| *r == usize::MAX)
                {
                    continue;
                }
                let v = cs.slot_direction(st);
                let k_e = -scale * g_between(u, v);
                value += k_e * cs.force[e];
                if let Some(&re) = self.row.get(e).filter(|r| **r != usize::MAX) {
                    entries.push((re, k_e));
                }
                // −k on θ_s (the angle of contact c), +k on θ_t (the angle of contact e).
                let k = scale * g_derivative_between(u, v) * cs.force[e];
                let (ie, je) = (cs.i[e] as usize, cs.j[e] as usize);
                let te = cs.normal[e].perp() / cs.distance[e];
                push_vec(entries, x_col(j), -k * tcd);
                push_vec(entries, x_col(i), k * tcd);
                push_vec(entries, x_col(je), k * te);
                push_vec(entries, x_col(ie), -k * te);
            }
        }
        value
    }

    /// Assemble and solve the system with the candidates for which `active` holds as
    /// contacts. Returns δx and the whole solution vector (δF at `self.row`, then δx).
    fn solve(
        &mut self,
        cs: &ContactStore,
        radii: &[Real],
        net: &[Vec2],
        mu: Real,
        active: &dyn Fn(usize) -> bool,
    ) -> Option<(Vec<Vec2>, Vec<Real>)> {
        let n = net.len();
        self.row.clear();
        let mut m = 0;
        for c in 0..cs.len() {
            if active(c) {
                self.row.push(m);
                m += 1;
            } else {
                self.row.push(usize::MAX);
            }
        }
        let x_col = |b: usize, k: usize| m + 2 * b + k;
        let mut triplets = std::mem::take(&mut self.triplets);
        triplets.clear();
        let mut entries = Vec::new();
        for c in 0..cs.len() {
            let rc = self.row[c];
            if rc == usize::MAX {
                continue;
            }
            entries.clear();
            self.row_of(cs, radii, c, m, &mut entries);
            triplets.extend(entries.iter().map(|&(col, v)| Triplet::new(rc, col, v)));
            // N_i = −F n + …, N_j = +F n + …
            let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
            let (nc, d, f) = (cs.normal[c], cs.distance[c], cs.force[c]);
            let tc = nc.perp();
            for k in 0..2 {
                triplets.push(Triplet::new(x_col(i, k), rc, -nc[k]));
                triplets.push(Triplet::new(x_col(j, k), rc, nc[k]));
                for l in 0..2 {
                    let p = f * tc[k] * tc[l] / d;
                    triplets.push(Triplet::new(x_col(i, k), x_col(j, l), -p));
                    triplets.push(Triplet::new(x_col(i, k), x_col(i, l), p));
                    triplets.push(Triplet::new(x_col(j, k), x_col(j, l), p));
                    triplets.push(Triplet::new(x_col(j, k), x_col(i, l), -p));
                }
            }
        }
        for b in 0..n {
            for k in 0..2 {
                triplets.push(Triplet::new(x_col(b, k), x_col(b, k), -mu));
            }
        }
        let size = m + 2 * n;
        let matrix = SparseColMat::<usize, Real>::try_new_from_triplets(size, size, &triplets);
        self.triplets = triplets;
        let matrix = matrix.ok()?;
        // The symbolic factorisation (COLAMD ordering, supernode structure) depends only on
        // the pattern, which repeats while the network does (and between shifts μ).
        let pattern = matrix.symbolic();
        let reuse = self.symbolic.as_ref().is_some_and(|(col_ptr, row_idx, _)| {
            col_ptr == pattern.col_ptr() && row_idx == pattern.row_idx()
        });
        if !reuse {
            let symbolic = SymbolicLu::try_new(pattern).ok()?;
            self.symbolic = Some((
                pattern.col_ptr().to_vec(),
                pattern.row_idx().to_vec(),
                symbolic,
            ));
        }
        let symbolic = self.symbolic.as_ref()?.2.clone();
        let lu = Lu::try_new_with_symbolic(symbolic, matrix.rb()).ok()?;
        let mut rhs = faer::Col::<Real>::zeros(size);
        for (b, f) in net.iter().enumerate() {
            rhs[x_col(b, 0)] = -f.x;
            rhs[x_col(b, 1)] = -f.y;
        }
        lu.solve_in_place(rhs.as_mut());
        let solution: Vec<Real> = (0..size).map(|r| rhs[r]).collect();
        if solution.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut dx: Vec<Vec2> = (0..n)
            .map(|b| Vec2::new(solution[x_col(b, 0)], solution[x_col(b, 1)]))
            .collect();
        // The global translation is a zero mode: remove it.
        let mean = dx.iter().copied().sum::<Vec2>() / n as Real;
        for v in &mut dx {
            *v -= mean;
        }
        Some((dx, solution))
    }
}

fn push_vec(entries: &mut Vec<(usize, Real)>, col0: usize, v: Vec2) {
    entries.push((col0, v.x));
    entries.push((col0.wrapping_add(1), v.y));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::forces::{ForceSolveSettings, ForceSolver};
    use crate::solver::{relax, Scheme, SolverParams};

    fn solved(cs: &mut ContactStore, foam: &crate::foam::Foam, pos: &[Vec2]) -> Vec<Vec2> {
        cs.refresh_geometry(foam.periodic_box(), pos);
        cs.index(pos.len());
        let mut solver = ForceSolver::new();
        solver.prepare(cs, foam.radii());
        let settings = ForceSolveSettings {
            tolerance: 1e-14,
            ..ForceSolveSettings::default()
        };
        solver.solve(cs, &settings).expect("force solve");
        let mut net = vec![Vec2::ZERO; pos.len()];
        for c in 0..cs.len() {
            let f = cs.force[c] * cs.normal[c];
            net[cs.i[c] as usize] -= f;
            net[cs.j[c] as usize] += f;
        }
        net
    }

    /// The linearisation is the derivative: along the step, with forces re-solved exactly,
    /// N(x + h δx) − N(x) = h (μ δx − N) + O(h²), for a jammed disordered foam (every
    /// entry of B, C, D and H enters).
    #[test]
    fn step_satisfies_the_linearised_equations() {
        let mut foam = crate::generate::random_unjammed(40, 0.2, 0.25, 3).unwrap();
        let params = SolverParams {
            scheme: Scheme::Fire,
            ..SolverParams::default()
        };
        for phi in [0.2, 0.17, 0.15, 0.14] {
            foam.set_liquid_fraction(phi).unwrap();
            relax(&mut foam, &params);
        }
        // Move away from equilibrium so that N is not tiny.
        let mut pos = foam.positions().to_vec();
        for (b, p) in pos.iter_mut().enumerate() {
            *p += 2e-3 * Vec2::new((b as Real * 1.3).sin(), (b as Real * 0.7).cos());
        }
        let mut cs = foam.contacts.clone();
        let net = solved(&mut cs, &foam, &pos);
        let active: Vec<bool> = cs.force.iter().map(|f| *f > 0.0).collect();
        assert!(active.iter().filter(|a| **a).count() > 60);
        let mu = 1e-3;
        let mut step = NewtonStep::default();
        let dx = step
            .direction(&cs, foam.radii(), &net, mu)
            .expect("direction")
            .dx;
        let h = 1e-6;
        let moved: Vec<Vec2> = pos.iter().zip(&dx).map(|(p, d)| *p + h * *d).collect();
        let mut cs2 = cs.clone();
        let net2 = solved(&mut cs2, &foam, &moved);
        let same: Vec<bool> = cs2.force.iter().map(|f| *f > 0.0).collect();
        assert_eq!(active, same, "h too large: the network changed");
        let scale = net.iter().map(|f| f.length()).fold(0.0, Real::max);
        let mean = dx.iter().copied().sum::<Vec2>() / dx.len() as Real;
        for b in 0..pos.len() {
            let measured = (net2[b] - net[b]) / h;
            let predicted = mu * (dx[b] + mean) - net[b];
            assert!(
                (measured - predicted).length()
                    < 1e-4 * scale.max(1e-12) + 1e-3 * predicted.length(),
                "bubble {b}: dN/dh {measured:?} vs linearised {predicted:?}"
            );
        }
    }
}
