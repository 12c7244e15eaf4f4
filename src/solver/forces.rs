//! Contact forces at fixed centres: conditions (A)–(C) solved together, with the split of
//! every deformation following from eq. (10) instead of a fixed rule.
//!
//! For a candidate pair c = (i, j) with undeformed overlap b_c = R_i + R_j − d_c, eq. (10) on
//! both ends and eq. (11) give the residual
//!
//! s_c(F) = x_ij + x_ji − b_c = (A F)_c − Q_c F_c² − b_c,
//!
//! with A = Σ_i R_i G_i, G_i[s,t] = −g(θ_s − θ_t)/2π over the contacts s, t of bubble i, and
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

// The per-contact vectors are parallel structure-of-arrays, indexed together by contact.
#![allow(clippy::needless_range_loop)]

use crate::contacts::{ContactStore, Side};
use crate::math::Real;
use crate::morse_witten::{g_from_angle, quadratic_coefficient};
use std::f64::consts::PI;

/// g(0) = −3/2 (eq. 3).
const G_AT_ZERO: Real = -1.5;

/// Why the force solve at fixed centres failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceSolveFailure {
    /// No solution of eq. (10): the Hessian lost positive definiteness (a required deformation
    /// lies beyond the turning point of x(f)). `contact` is the candidate most involved.
    ValidityExceeded { contact: usize },
    /// A non-finite force or residual appeared at this candidate.
    NonFinite { contact: usize },
    /// The Newton iteration cap was reached; `residual` is the last KKT residual.
    NotConverged { residual: Real },
}

/// Work done by one force solve.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ForceSolveStats {
    pub newton_iterations: usize,
    pub cg_iterations: usize,
    /// Largest violation of the complementarity conditions at the end (length units).
    pub residual: Real,
}

/// The force solver; owns its scratch buffers so repeated solves do not allocate.
#[derive(Debug, Clone, Default)]
pub struct ForceSolver {
    /// Per-bubble blocks K_b[s,t] = −(R_b/2π) g(θ_s − θ_t), row-major, at `block_offset[b]`.
    block_offset: Vec<usize>,
    block: Vec<Real>,
    /// Scratch: slot angles of one bubble.
    angle: Vec<Real>,
    radius: Vec<Real>,
    q: Vec<Real>,
    b: Vec<Real>,
    diag_a: Vec<Real>,
    // scratch
    af: Vec<Real>,
    s: Vec<Real>,
    step: Vec<Real>,
    free: Vec<bool>,
    r: Vec<Real>,
    z: Vec<Real>,
    p: Vec<Real>,
    hp: Vec<Real>,
    trial: Vec<Real>,
    trial_af: Vec<Real>,
}

/// Settings of the force solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSolveSettings {
    /// Stop when the KKT residual (length units) is below this.
    pub tolerance: Real,
    pub max_newton: usize,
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
    pub fn new() -> Self {
        Self::default()
    }

    /// Set up the problem for the candidate pairs `cs` (geometry refreshed and indexed).
    pub fn prepare(&mut self, cs: &ContactStore, radii: &[Real]) {
        let n = cs.n_bubbles_indexed();
        let m = cs.len();
        self.block_offset.clear();
        self.block.clear();
        for bubble in 0..n {
            let start = self.block.len();
            self.block_offset.push(start);
            let slots = cs.slots_of(bubble);
            let deg = slots.len();
            let scale = -radii[bubble] / (2.0 * PI);
            // One atan2 per slot; the angle between two slots follows by subtraction and its
            // sine and cosine from the dot and cross products of the unit vectors. The block
            // is symmetric (g is even), so each pair is evaluated once.
            self.angle.clear();
            self.angle.extend(
                slots
                    .clone()
                    .map(|s| cs.slot_direction(s))
                    .map(|u| u.y.atan2(u.x)),
            );
            self.block.resize(start + deg * deg, 0.0);
            let blk = &mut self.block[start..];
            for a in 0..deg {
                blk[a * deg + a] = scale * G_AT_ZERO;
                let ua = cs.slot_direction(slots.start + a);
                for b in a + 1..deg {
                    let ub = cs.slot_direction(slots.start + b);
                    let v = scale * g_from_angle(self.angle[a] - self.angle[b], ua, ub);
                    blk[a * deg + b] = v;
                    blk[b * deg + a] = v;
                }
            }
        }
        self.block_offset.push(self.block.len());
        self.radius.clear();
        self.radius.extend_from_slice(radii);
        self.q.clear();
        self.b.clear();
        self.diag_a.clear();
        for c in 0..m {
            let (ri, rj) = (radii[cs.i[c] as usize], radii[cs.j[c] as usize]);
            self.q.push(ri * rj / (2.0 * (ri + rj)));
            self.b.push(ri + rj - cs.distance[c]);
            self.diag_a.push(3.0 * (ri + rj) / (4.0 * PI));
        }
        for v in [
            &mut self.af,
            &mut self.s,
            &mut self.step,
            &mut self.r,
            &mut self.z,
            &mut self.p,
            &mut self.hp,
            &mut self.trial,
            &mut self.trial_af,
        ] {
            v.clear();
            v.resize(m, 0.0);
        }
        self.free.clear();
        self.free.resize(m, true);
    }

    /// out = A v.
    fn apply_a(&self, cs: &ContactStore, v: &[Real], out: &mut [Real]) {
        out.fill(0.0);
        for bubble in 0..cs.n_bubbles_indexed() {
            let slots = cs.slots_of(bubble);
            let deg = slots.len();
            let blk = &self.block[self.block_offset[bubble]..self.block_offset[bubble + 1]];
            for (row, s) in slots.clone().enumerate() {
                let mut acc = 0.0;
                for (col, t) in slots.clone().enumerate() {
                    acc += blk[row * deg + col] * v[cs.slot_contact(t)];
                }
                out[cs.slot_contact(s)] += acc;
            }
        }
    }

    fn energy(&self, f: &[Real], af: &[Real]) -> Real {
        let mut e = 0.0;
        for c in 0..f.len() {
            e += 0.5 * f[c] * af[c] - self.q[c] * f[c] * f[c] * f[c] / 3.0 - self.b[c] * f[c];
        }
        e
    }

    /// Solve for the forces of the candidate pairs, starting from `cs.force` (warm start),
    /// and write forces and the deformations x_ij, x_ji of eq. (10) back into `cs`.
    pub fn solve(
        &mut self,
        cs: &mut ContactStore,
        settings: &ForceSolveSettings,
    ) -> Result<ForceSolveStats, ForceSolveFailure> {
        let m = cs.len();
        let mut f: Vec<Real> = std::mem::take(&mut cs.force);
        for x in f.iter_mut() {
            *x = x.max(0.0);
        }
        let mut stats = ForceSolveStats::default();
        let mut af = std::mem::take(&mut self.af);
        let mut suspect: Option<usize> = None;
        // A·F is computed once here; every later iteration takes it from the accepted trial
        // of the line search.
        self.apply_a(cs, &f, &mut af);
        let result = loop {
            let mut kkt: Real = 0.0;
            let mut proj_norm: Real = 0.0;
            for c in 0..m {
                let s = af[c] - self.q[c] * f[c] * f[c] - self.b[c];
                if !s.is_finite() {
                    break;
                }
                self.s[c] = s;
                let viol = if f[c] > 0.0 { s.abs() } else { (-s).max(0.0) };
                kkt = kkt.max(viol);
                proj_norm = proj_norm.max((f[c] - (f[c] - s).max(0.0)).abs());
            }
            if let Some(c) = (0..m).find(|&c| !self.s[c].is_finite() || !f[c].is_finite()) {
                break Err(ForceSolveFailure::NonFinite { contact: c });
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
            for c in 0..m {
                self.free[c] = !(f[c] <= eps && self.s[c] > 0.0);
            }
            let newton_ok = self.newton_direction(cs, &f, settings, &mut stats);
            if let Err(c) = newton_ok {
                suspect = Some(c);
                // Negative curvature: fall back to a scaled projected-gradient step.
                for c in 0..m {
                    self.step[c] = -self.s[c] / self.diag_a[c];
                }
            } else {
                for c in 0..m {
                    if !self.free[c] {
                        self.step[c] = -self.s[c] / self.diag_a[c];
                    }
                }
            }
            // Projected Armijo line search on E.
            let e0 = self.energy(&f, &af);
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..40 {
                for c in 0..m {
                    self.trial[c] = (f[c] + alpha * self.step[c]).max(0.0);
                }
                let mut trial_af = std::mem::take(&mut self.trial_af);
                self.apply_a(cs, &self.trial, &mut trial_af);
                let e1 = self.energy(&self.trial, &trial_af);
                self.trial_af = trial_af;
                let decrease: Real = (0..m).map(|c| self.s[c] * (self.trial[c] - f[c])).sum();
                if e1 <= e0 + 1e-4 * decrease || (e1 - e0).abs() <= 1e-15 * e0.abs().max(1e-300) {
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
            if let Some(c) = (0..m).find(|&c| 2.0 * self.q[c] * f[c] >= self.diag_a[c]) {
                break Err(ForceSolveFailure::ValidityExceeded { contact: c });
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
    ) -> Result<(), usize> {
        let m = f.len();
        let mut rz = 0.0;
        let mut r_norm0: Real = 0.0;
        for c in 0..m {
            self.step[c] = 0.0;
            if self.free[c] {
                let h = self.diag_a[c] - 2.0 * self.q[c] * f[c];
                if h <= 0.0 {
                    return Err(c);
                }
                self.r[c] = -self.s[c];
                self.z[c] = self.r[c] / h;
                rz += self.r[c] * self.z[c];
                r_norm0 = r_norm0.max(self.r[c].abs());
            } else {
                self.r[c] = 0.0;
                self.z[c] = 0.0;
            }
            self.p[c] = self.z[c];
        }
        if r_norm0 == 0.0 {
            return Ok(());
        }
        // Inexact Newton: a relative CG accuracy of 1e-3 keeps the outer convergence fast,
        // and nothing is gained below a tenth of the requested KKT tolerance.
        let target = (r_norm0 * 1e-3).max(0.1 * settings.tolerance).max(1e-17);
        let mut hp = std::mem::take(&mut self.hp);
        let mut result = Ok(());
        for _ in 0..settings.max_cg {
            stats.cg_iterations += 1;
            self.apply_a(cs, &self.p, &mut hp);
            let mut php = 0.0;
            for c in 0..m {
                if self.free[c] {
                    hp[c] -= 2.0 * self.q[c] * f[c] * self.p[c];
                    php += self.p[c] * hp[c];
                } else {
                    hp[c] = 0.0;
                }
            }
            if php <= 0.0 {
                let worst = (0..m)
                    .max_by(|&a, &b| self.p[a].abs().total_cmp(&self.p[b].abs()))
                    .unwrap_or(0);
                result = Err(worst);
                break;
            }
            let alpha = rz / php;
            let mut rz_new = 0.0;
            let mut r_max: Real = 0.0;
            for c in 0..m {
                if self.free[c] {
                    self.step[c] += alpha * self.p[c];
                    self.r[c] -= alpha * hp[c];
                    let h = self.diag_a[c] - 2.0 * self.q[c] * f[c];
                    self.z[c] = self.r[c] / h;
                    rz_new += self.r[c] * self.z[c];
                    r_max = r_max.max(self.r[c].abs());
                }
            }
            if r_max <= target {
                break;
            }
            let beta = rz_new / rz;
            rz = rz_new;
            for c in 0..m {
                self.p[c] = self.z[c] + beta * self.p[c];
            }
        }
        self.hp = hp;
        result
    }

    /// x_ij and x_ji of eq. (10) from the current forces.
    fn write_deformations(&self, cs: &mut ContactStore) {
        for bubble in 0..cs.n_bubbles_indexed() {
            let slots = cs.slots_of(bubble);
            let deg = slots.len();
            let blk = &self.block[self.block_offset[bubble]..self.block_offset[bubble + 1]];
            for (row, s) in slots.clone().enumerate() {
                let mut linear = 0.0;
                for (col, t) in slots.clone().enumerate() {
                    linear += blk[row * deg + col] * cs.force[cs.slot_contact(t)];
                }
                let c = cs.slot_contact(s);
                let r_self = self.radius[bubble];
                let r_partner = self.radius[cs.slot_partner(s)];
                let fc = cs.force[c];
                let x = linear - quadratic_coefficient(r_self, r_partner) * fc * fc;
                match cs.slot_side(s) {
                    Side::I => cs.x_ij[c] = x,
                    Side::J => cs.x_ji[c] = x,
                }
            }
        }
    }
}
