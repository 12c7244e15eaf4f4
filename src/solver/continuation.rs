//! Relaxation at a requested liquid fraction, with continuation in φ where one affine step
//! asks for more than eq. (10) can give.
//!
//! [`relax_at`] first rescales the foam affinely to the target φ (at fixed radii, as
//! [`Foam::set_liquid_fraction`]) and relaxes it there. A large compression of a foam can
//! leave undeformed overlaps that no force satisfies — the deformation asked of a contact lies
//! beyond the maximum of x(f) (eq. 7, the Morse–Witten validity limit) — and the relaxation
//! then stops with [`StopReason::ValidityExceeded`]. That says nothing about the foam *at*
//! φ: the same foam compressed gradually, as a sweep does, may have an equilibrium there. So
//! in that case the relaxation starts again from the given foam and walks to the target
//! through intermediate liquid fractions, each relaxed to the same tolerances, exactly as
//! `mwfoam sweep --from φ0 --to φ --step 0.01` would: steps of [`PHI_STEP`] (of half the
//! distance when that is shorter, so as not to repeat the direct step), halved (down to
//! [`PHI_STEP_MIN`]) from the last equilibrium whenever a step exceeds the validity limit.
//! Only when even the smallest step fails is the limit reported, with the contact named:
//! the foam then has no Morse–Witten equilibrium on this path.
//!
//! A start can also exceed the limit at its own φ, with no step taken: a soft-disk packing
//! (`generate --packed`) below φ ≈ 0.13 holds overlaps that no force of eq. (10) satisfies,
//! while the same bubbles can have an equilibrium there (`tests/continuation.rs` finds one
//! for such a packing). Where no equilibrium has been reached yet
//! (the direct attempt at the start's own φ, or a walk that could not take even its smallest
//! first step), the start is first relaxed wetter, at φ0 + k [`PHI_STEP`] for k = 1, 2, 4, …
//! ([`WET_STEPS`]), affinely expanded as a sweep upwards would be, and the walk goes from the
//! first of these that has an equilibrium to the target.

use super::forces::ForceSolveWork;
use super::{relax_observed, Control, Progress, SolveReport, SolverParams, StopReason};
use crate::foam::{Foam, FoamError};
use crate::math::Real;

/// Largest φ step of the continuation: the step of a coarse sweep above jamming, and small
/// enough below it that a relaxed foam compressed by it stays within the validity limit in
/// the sweeps of `tests/disordered.rs`.
pub const PHI_STEP: Real = 0.01;

/// Smallest φ step before the validity limit is taken as the foam's own.
pub const PHI_STEP_MIN: Real = 1.0 / 1024.0 * PHI_STEP;

/// How many [`PHI_STEP`]s above its own φ a start that cannot be solved there is relaxed
/// first, in the order tried (module docs): up to 0.32 wetter. From φ0 = 0.1 that moves the
/// centres 1.25 times farther apart, far more than the few-per-cent overlaps of a packing.
pub const WET_STEPS: [Real; 6] = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];

/// The outcome of [`relax_at`].
#[derive(Debug, Clone, PartialEq)]
pub struct PhiRelaxation {
    /// The report of the last relaxation (at the target φ, unless a step on the way failed
    /// or was interrupted; `report.iterations` and `report.force_work` count that relaxation
    /// only).
    pub report: SolveReport,
    /// Iterations of every relaxation made, including the direct attempt that failed.
    pub iterations: usize,
    /// Force-solve work of every relaxation made, summed over the same relaxations as
    /// `iterations`.
    pub force_work: ForceSolveWork,
    /// The liquid fractions relaxed on the way to the target, in order (empty when the direct
    /// relaxation was enough), each to the full tolerances.
    pub path: Vec<Real>,
    /// The liquid fraction of the state in the foam: the target unless the walk stopped early.
    pub phi: Real,
    /// The wetter φ at which the start was relaxed first because it could not be solved at its
    /// own (module docs); the first entry of `path`. `None` when the start was solvable.
    pub wet_start: Option<Real>,
}

impl PhiRelaxation {
    /// The outcome of the direct relaxation at `phi` alone (no walk, or none that helped).
    fn direct(
        report: SolveReport,
        iterations: usize,
        force_work: ForceSolveWork,
        phi: Real,
    ) -> Self {
        Self {
            report,
            iterations,
            force_work,
            path: Vec::new(),
            phi,
            wet_start: None,
        }
    }
}

/// Relax `foam` at liquid fraction `phi`, continuing in φ where one affine step exceeds the
/// validity limit (module docs). `observe` sees the progress of every relaxation made, with
/// the iterations counted from the first; when it stops a relaxation, the foam holds the
/// iterate reached at the φ of [`PhiRelaxation::phi`], from which a new call continues.
///
/// An error only for a φ the box cannot take (out of (0, 1), or a bubble too large for
/// the box); the foam is then unchanged.
pub fn relax_at(
    foam: &mut Foam,
    phi: Real,
    params: &SolverParams,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> Result<PhiRelaxation, FoamError> {
    let start = foam.clone();
    let phi0 = foam.liquid_fraction();
    foam.set_liquid_fraction(phi)?;
    let mut done = 0;
    let mut counted = |p: &Progress, done: usize, at: Real| {
        observe(&Progress {
            iterations: done + p.iterations,
            max_net_force: p.max_net_force,
            phi: Some(at),
        })
    };
    let direct = relax_observed(foam, params, &mut |p| counted(p, 0, phi));
    done += direct.iterations;
    let mut work = direct.force_work;
    if !matches!(direct.stop, StopReason::ValidityExceeded { .. }) {
        return Ok(PhiRelaxation::direct(direct, done, work, phi));
    }
    // One relaxation of the walk, counted with the others.
    let mut attempt = |mut trial: Foam, at: Real, done: &mut usize, work: &mut ForceSolveWork| {
        let report = relax_observed(&mut trial, params, &mut |p| counted(p, *done, at));
        *done += report.iterations;
        *work += &report.force_work;
        (trial, report)
    };
    let exceeded = |r: &SolveReport| matches!(r.stop, StopReason::ValidityExceeded { .. });
    let on_grid = |phi: Real| (phi * 1e12).round() / 1e12;
    // The walk: `good` is the last equilibrium (the start, before the first step).
    let mut good = start.clone();
    let mut good_phi = phi0;
    // A first step to the target itself would repeat the direct attempt that just failed.
    let mut step = PHI_STEP.min(0.5 * (phi - phi0).abs());
    let mut path = Vec::new();
    let mut wet_start = None;
    // The direct attempt was at the start's own φ: the start itself is what cannot be
    // solved, so the walk begins wetter.
    let mut unsolvable_start = (phi0 - phi).abs() <= PHI_STEP_MIN;
    loop {
        let (next, trial, report) = if unsolvable_start {
            unsolvable_start = false;
            let mut found = None;
            for k in WET_STEPS {
                let wet = on_grid(phi0 + k * PHI_STEP);
                let mut trial = start.clone();
                if trial.set_liquid_fraction(wet).is_err() {
                    break;
                }
                let (trial, report) = attempt(trial, wet, &mut done, &mut work);
                if !exceeded(&report) {
                    found = Some((wet, trial, report));
                    break;
                }
            }
            let Some(found) = found else {
                // No wetter φ has an equilibrium either: the foam holds the direct attempt
                // at the target, which is reported.
                return Ok(PhiRelaxation::direct(direct, done, work, phi));
            };
            wet_start = Some(found.0);
            // The walk down from there starts with full steps.
            step = PHI_STEP;
            found
        } else {
            let towards = (phi - good_phi).signum();
            let next = if (phi - good_phi).abs() <= step {
                phi
            } else {
                // On a grid of 1e-12, so that the path prints as the sweep's φ do.
                on_grid(good_phi + towards * step)
            };
            let mut trial = good.clone();
            trial.set_liquid_fraction(next)?;
            let (trial, report) = attempt(trial, next, &mut done, &mut work);
            if exceeded(&report) && step > PHI_STEP_MIN {
                step *= 0.5;
                continue;
            }
            if exceeded(&report) && path.is_empty() && wet_start.is_none() {
                // Not even the smallest step from the start has an equilibrium: the start is
                // beyond the limit at its own φ.
                unsolvable_start = true;
                continue;
            }
            (next, trial, report)
        };
        path.push(next);
        let finished = next == phi || !report.converged;
        *foam = trial;
        if finished {
            return Ok(PhiRelaxation {
                report,
                iterations: done,
                force_work: work,
                path,
                phi: next,
                wet_start,
            });
        }
        good = foam.clone();
        good_phi = next;
        // After a halving, lengthen again while the steps succeed.
        step = (2.0 * step).min(PHI_STEP);
    }
}
