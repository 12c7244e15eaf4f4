//! FIRE's adaptive state (Bitzek et al., Phys. Rev. Lett. 97, 170201, 2006) kept per region
//! of the box.
//!
//! FIRE mixes every velocity towards its net force, v ← (1 − α) v + α |v| N̂, grows the time
//! step while the power P = Σ N·v stays positive, and on P ≤ 0 zeroes the velocities, halves
//! the step and resets α. With one region (the default, [`FireParams::region_bubbles`] = 0)
//! P, |v| and |N| are sums over the whole foam. In a large jammed foam that couples
//! bubbles that do not interact: a rearrangement anywhere restarts the motion everywhere, and
//! every restart starts all of the foam in phase again (BENCHMARKS.md, "Large jammed foams").
//! With regions — the cells of a coarse grid over the box, each holding about
//! `region_bubbles` bubbles of the start — each region has its own P, |v|, |N|, time step, α
//! and restarts. The sums run over each region's bubbles in bubble order, so the result does
//! not depend on the number of threads, and with one region it is FIRE over the whole foam,
//! bit for bit.
//!
//! [`FireParams::region_bubbles`]: super::FireParams::region_bubbles

use super::FireParams;
use crate::math::{Real, Vec2};
use crate::space::PeriodicBox;

/// The region of every bubble: a cell of a coarse grid over the box, by its starting centre.
#[derive(Debug, Clone)]
pub(crate) struct Regions {
    of: Vec<u32>,
    count: usize,
}

impl Regions {
    /// Cells as square as the box allows, each with about `bubbles` of the `pos.len()`
    /// bubbles; one region if `bubbles` is 0 or the foam has fewer than two regions' worth.
    pub(crate) fn new(bx: &PeriodicBox, pos: &[Vec2], bubbles: usize) -> Self {
        let n = pos.len();
        if bubbles == 0 || n < bubbles.saturating_mul(2) {
            return Self {
                of: vec![0; n],
                count: 1,
            };
        }
        let side = (bx.area() * bubbles as Real / n as Real).sqrt();
        let kx = ((bx.lx() / side).round() as usize).max(1);
        let ky = ((bx.ly() / side).round() as usize).max(1);
        let of = pos
            .iter()
            .map(|p| {
                let w = bx.wrap(*p);
                let cx = ((w.x / bx.lx() * kx as Real) as usize).min(kx - 1);
                let cy = ((w.y / bx.ly() * ky as Real) as usize).min(ky - 1);
                (cy * kx + cx) as u32
            })
            .collect();
        Self { of, count: kx * ky }
    }

    /// Number of regions.
    pub(crate) fn count(&self) -> usize {
        self.count
    }

    /// Region of bubble `b`.
    pub(crate) fn of(&self, b: usize) -> usize {
        self.of[b] as usize
    }
}

/// FIRE's time step, mixing and restart counter of every region.
#[derive(Debug, Clone)]
pub(crate) struct FireRegions {
    regions: Regions,
    /// Time step of each region.
    pub(crate) dt: Vec<Real>,
    /// The time step of each region at the last accepted step.
    pub(crate) dt_last: Vec<Real>,
    alpha: Vec<Real>,
    positive_steps: Vec<usize>,
    /// Whether the region's motion restarted (P ≤ 0) at the last [`Self::mix`].
    restarted: Vec<bool>,
    power: Vec<Real>,
    v_sq: Vec<Real>,
    f_sq: Vec<Real>,
}

impl FireRegions {
    pub(crate) fn new(regions: Regions, fp: &FireParams) -> Self {
        let k = regions.count();
        Self {
            regions,
            dt: vec![fp.dt_initial; k],
            dt_last: vec![fp.dt_initial; k],
            alpha: vec![fp.alpha_start; k],
            positive_steps: vec![0; k],
            restarted: vec![false; k],
            power: vec![0.0; k],
            v_sq: vec![0.0; k],
            f_sq: vec![0.0; k],
        }
    }

    pub(crate) fn regions(&self) -> &Regions {
        &self.regions
    }

    /// FIRE's mixing step: in each region with positive power, v ← (1 − α) v + α (|v|/|N|) N
    /// and, after `n_min` such steps in a row, dt grows by `f_inc` (to `dt_max`) and α decays
    /// by `f_alpha`; in each region without, its velocities are zeroed, dt shrinks by `f_dec`
    /// and α is reset. Returns whether every region restarted.
    pub(crate) fn mix(
        &mut self,
        fp: &FireParams,
        net: &[Vec2],
        velocity: &mut [Vec2],
        parallel: bool,
    ) -> bool {
        self.power.fill(0.0);
        self.v_sq.fill(0.0);
        self.f_sq.fill(0.0);
        // The three sums in one pass, each region's in bubble order.
        for (b, (f, v)) in net.iter().zip(velocity.iter()).enumerate() {
            let r = self.regions.of(b);
            self.power[r] += f.dot(*v);
            self.v_sq[r] += v.length_squared();
            self.f_sq[r] += f.length_squared();
        }
        for r in 0..self.regions.count() {
            self.restarted[r] = self.power[r] <= 0.0;
            if self.restarted[r] {
                self.positive_steps[r] = 0;
                self.dt[r] *= fp.f_dec;
            } else {
                // From here on v_sq and f_sq hold the norms.
                self.v_sq[r] = self.v_sq[r].sqrt();
                self.f_sq[r] = self.f_sq[r].sqrt();
            }
        }
        let (regions, restarted, alpha) = (&self.regions, &self.restarted, &self.alpha);
        let (v_norm, f_norm) = (&self.v_sq, &self.f_sq);
        let mix = |b: usize, v: &mut Vec2| {
            let r = regions.of(b);
            if restarted[r] {
                *v = Vec2::ZERO;
            } else {
                let a = alpha[r];
                *v = (1.0 - a) * *v + a * v_norm[r] / f_norm[r] * net[b];
            }
        };
        if parallel {
            crate::team::for_each_mut(velocity, mix);
        } else {
            velocity.iter_mut().enumerate().for_each(|(b, v)| mix(b, v));
        }
        for r in 0..self.regions.count() {
            if self.restarted[r] {
                self.alpha[r] = fp.alpha_start;
            } else {
                self.positive_steps[r] += 1;
                if self.positive_steps[r] > fp.n_min {
                    self.dt[r] = (self.dt[r] * fp.f_inc).min(fp.dt_max);
                    self.alpha[r] *= fp.f_alpha;
                }
            }
        }
        self.restarted.iter().all(|&r| r)
    }

    /// The explicit step of every bubble with its region's dt: v += dt N, trial = pos + dt v.
    pub(crate) fn advance(
        &self,
        pos: &[Vec2],
        net: &[Vec2],
        velocity: &mut [Vec2],
        trial: &mut [Vec2],
        parallel: bool,
    ) {
        let advance = |b: usize, t: &mut Vec2, v: &mut Vec2| {
            let dt = self.dt[self.regions.of(b)];
            *v += dt * net[b];
            *t = pos[b] + dt * *v;
        };
        if parallel {
            crate::team::for_each_mut_pair(trial, velocity, advance);
        } else {
            for (b, (t, v)) in trial.iter_mut().zip(velocity.iter_mut()).enumerate() {
                advance(b, t, v);
            }
        }
    }

    /// Whether region `r` restarted at the last [`Self::mix`].
    pub(crate) fn restarted(&self, r: usize) -> bool {
        self.restarted[r]
    }

    /// The step was refused (the force solve failed): every region restarts with half its dt.
    pub(crate) fn step_refused(&mut self, fp: &FireParams) {
        for r in 0..self.regions.count() {
            self.dt[r] *= 0.5;
            self.positive_steps[r] = 0;
            self.alpha[r] = fp.alpha_start;
        }
    }

    /// The step was accepted: its time steps become the last ones.
    pub(crate) fn step_accepted(&mut self) {
        self.dt_last.copy_from_slice(&self.dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_are_grid_cells_of_about_the_asked_size() {
        let bx = PeriodicBox::new(100.0, 50.0).unwrap();
        // 5000 centres on a regular 100 × 50 lattice.
        let pos: Vec<Vec2> = (0..5000)
            .map(|k| Vec2::new((k % 100) as Real + 0.5, (k / 100) as Real + 0.5))
            .collect();
        let regions = Regions::new(&bx, &pos, 625);
        // Cells of side 25: 4 × 2 of them, 625 centres each.
        assert_eq!(regions.count(), 8);
        let mut size = vec![0; 8];
        for b in 0..pos.len() {
            size[regions.of(b)] += 1;
        }
        assert_eq!(size, vec![625; 8]);
        assert_eq!(regions.of(0), 0);
        assert_eq!(regions.of(4999), 7);
        // A centre outside the box is placed by its periodic image.
        let shifted: Vec<Vec2> = pos.iter().map(|p| *p + Vec2::new(100.0, -50.0)).collect();
        let same = Regions::new(&bx, &shifted, 625);
        assert!((0..pos.len()).all(|b| same.of(b) == regions.of(b)));
        // Too few bubbles for two regions, or size 0: one region.
        assert_eq!(Regions::new(&bx, &pos, 2501).count(), 1);
        assert_eq!(Regions::new(&bx, &pos, 0).count(), 1);
        // Any size a caller can pass: twice it does not overflow.
        assert_eq!(Regions::new(&bx, &pos, usize::MAX).count(), 1);
    }

    /// Two regions whose bubbles do not see each other: the one whose power is negative
    /// restarts (velocities zero, dt shrunk, α reset), the other mixes and keeps going.
    #[test]
    fn a_restart_in_one_region_leaves_the_other_moving() {
        let bx = PeriodicBox::new(20.0, 10.0).unwrap();
        let pos = vec![Vec2::new(2.0, 5.0), Vec2::new(18.0, 5.0)];
        let regions = Regions::new(&bx, &pos, 1);
        assert_eq!(regions.count(), 2);
        let fp = FireParams::default();
        let mut fire = FireRegions::new(regions, &fp);
        let net = vec![Vec2::new(1.0, 0.0), Vec2::new(1.0, 0.0)];
        // Bubble 0 moves with its force, bubble 1 against it.
        let mut velocity = vec![Vec2::new(0.5, 0.5), Vec2::new(-0.5, 0.0)];
        let all = fire.mix(&fp, &net, &mut velocity, false);
        assert!(!all);
        assert!(!fire.restarted(0) && fire.restarted(1));
        let a = fp.alpha_start;
        let expected = (1.0 - a) * Vec2::new(0.5, 0.5) + a * (0.5 as Real).sqrt() * net[0];
        assert_eq!(velocity[0], expected);
        assert_eq!(velocity[1], Vec2::ZERO);
        assert_eq!(fire.dt, vec![fp.dt_initial, fp.dt_initial * fp.f_dec]);
        let mut trial = pos.clone();
        fire.advance(&pos, &net, &mut velocity, &mut trial, false);
        assert_eq!(trial[1], pos[1] + fire.dt[1] * (fire.dt[1] * net[1]));
    }
}
