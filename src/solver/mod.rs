//! Solvers that relax a foam to the equilibrium of conditions (A)–(D) (section 3.2), behind
//! one entry point, [`relax`].
//!
//! - [`Scheme::Fire`] (the default): the contact forces are the unknowns at fixed centres,
//!   solved exactly as a complementarity problem ([`forces`]); the centres move by FIRE on the
//!   net forces of eq. (13) (`solver/fire.rs`).
//! - [`Scheme::Paper`]: the iteration of section 4 exactly as published (`solver/paper.rs`), kept as
//!   the reference users compare with.
//!
//! [`relax_at`] relaxes at a requested liquid fraction, continuing in φ where one affine
//! compression step would exceed the validity limit (`solver/continuation.rs`).
//!
//! Every solve returns a [`SolveReport`]: converged or not and why, iterations, the largest
//! net force, contacts added and removed, and the residuals of all equilibrium conditions.
//! A solve never panics on bad physics and never leaves a non-finite value in the foam: on
//! failure the foam holds the last good state.

mod continuation;
mod fire;
pub mod forces;
mod newton;
mod paper;
mod regions;

pub use continuation::{relax_at, PhiRelaxation, PHI_STEP, PHI_STEP_MIN, WET_STEPS};

use crate::equilibrium::{EquilibriumCheck, Tolerances};
use crate::foam::Foam;
use crate::math::Real;
use forces::ForceSolveWork;
use std::fmt;
use std::str::FromStr;

/// Which iteration relaxes the foam.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scheme {
    /// The paper's fixed-step iteration (section 4), read literally.
    Paper,
    /// Exact contact forces at fixed centres + FIRE on the centres (default: the fastest at
    /// the default tolerance, BENCHMARKS.md).
    #[default]
    Fire,
    /// As [`Scheme::Fire`], with Newton steps on the current contact network
    /// (`solver::newton`) wherever they reduce the net force; FIRE only where they do not. Fewer
    /// iterations, and faster at tolerances of 1e-7 γ and below.
    Newton,
    /// As [`Scheme::Fire`], after an L-BFGS descent of the energy of the solved forces
    /// (`solver/fire/descent.rs`), whose gradient is minus the net force up to the turning
    /// of the contact directions: fewer iterations on jammed foams (BENCHMARKS.md, "The
    /// lbfgs scheme"), and possibly another equilibrium of the same packing.
    Lbfgs,
}

impl Scheme {
    /// Every scheme, in the order `--help` lists them.
    pub const ALL: [Scheme; 4] = [Scheme::Paper, Scheme::Fire, Scheme::Newton, Scheme::Lbfgs];

    /// The name `--scheme` takes and state files record.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Paper => "paper",
            Scheme::Fire => "fire",
            Scheme::Newton => "newton",
            Scheme::Lbfgs => "lbfgs",
        }
    }
}

impl fmt::Display for Scheme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scheme {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Scheme::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown scheme '{s}' (choose paper, fire, newton or lbfgs)"))
    }
}

/// Parameters of the paper's scheme (section 4.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperParams {
    /// Damping a of the force update, eq. (14). Paper: 0.9.
    pub damping: Real,
    /// Step b of the centre update, eq. (16), in R0/γ. Paper: 0.1 (linearly unstable for the
    /// hexagonal foam at Δφ ≤ 0.015 per docs/physics.md, Reference 4; 0.07 is stable).
    pub step: Real,
}

impl Default for PaperParams {
    fn default() -> Self {
        Self {
            damping: 0.9,
            step: 0.1,
        }
    }
}

/// Parameters of the FIRE relaxation of the centres (Bitzek et al., PRL 97, 170201, 2006),
/// with unit masses and the net force of eq. (13) as the force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FireParams {
    /// First time step (R0 / sqrt(γ) units with unit mass). Default 0.05.
    pub dt_initial: Real,
    /// Largest time step. Default 0.3, by measurement: on the 100-bubble sweeps
    /// 0.18 → 0.12 by 0.001 (three foams) and 1000-bubble relaxations at φ = 0.14 and 0.13,
    /// 0.25–0.3 take 3–5× fewer steps than the earlier 0.5, and the count rises steeply
    /// above 0.35 (0.4: 2.1× the steps of 0.3) — the behaviour of an explicit stability
    /// limit of the stiffest modes near dt ≈ 0.35 (BENCHMARKS.md, "FIRE parameters").
    pub dt_max: Real,
    /// Steps with positive power before dt may grow (FIRE's N_min). Default 5.
    pub n_min: usize,
    /// dt growth factor. Default 1.1.
    pub f_inc: Real,
    /// dt shrink factor on negative power. Default 0.5.
    pub f_dec: Real,
    /// Initial mixing α. Default 0.25 (with dt_max = 0.3: 10–20 % fewer steps than 0.1 on
    /// the sweeps above, equal on the 1000-bubble relaxations).
    pub alpha_start: Real,
    /// α decay. Default 0.9 (FIRE's usual 0.99 took 1.6× / 1.2× more steps on 100- / 300-
    /// bubble foams compressed 0.25 → 0.14: `examples/fire_tuning.rs`).
    pub f_alpha: Real,
    /// Keep a bubble's g-matrix block (eq. 10) from one FIRE step to the next while its
    /// candidates are the same and their directions turn so little that the block's error
    /// stays below the step's force-solve tolerance (`solver::forces`). Default true; the
    /// state judged converged is always solved with every block rebuilt.
    pub reuse_blocks: bool,
    /// Bubbles per FIRE region (`solver/regions.rs`): each region has its own power test,
    /// time step, mixing and restarts. 0 makes the whole foam one region. Foams with fewer
    /// than two regions' worth of bubbles are one region whatever this is.
    pub region_bubbles: usize,
}

impl Default for FireParams {
    fn default() -> Self {
        Self {
            dt_initial: 0.05,
            dt_max: 0.3,
            n_min: 5,
            f_inc: 1.1,
            f_dec: 0.5,
            alpha_start: 0.25,
            f_alpha: 0.9,
            reuse_blocks: true,
            region_bubbles: 0,
        }
    }
}

/// Everything a solve needs, with documented defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverParams {
    /// Which iteration relaxes the foam (default [`Scheme::Fire`]).
    pub scheme: Scheme,
    /// Equilibrium tolerances; `tolerances.net_force` (default 1e-4 γ) is the paper's
    /// convergence criterion, the others are checked too.
    pub tolerances: Tolerances,
    /// Iteration cap (FIRE steps, or paper iterations). Default 200 000.
    pub max_iterations: usize,
    /// Neighbour-list skin in R0. Default 0.3.
    pub skin: Real,
    /// The paper scheme's damping and step (used only by [`Scheme::Paper`]).
    pub paper: PaperParams,
    /// FIRE's parameters (used by [`Scheme::Fire`] and [`Scheme::Newton`]).
    pub fire: FireParams,
}

impl Default for SolverParams {
    fn default() -> Self {
        Self {
            scheme: Scheme::Fire,
            tolerances: Tolerances::default(),
            max_iterations: 200_000,
            skin: 0.3,
            paper: PaperParams::default(),
            fire: FireParams::default(),
        }
    }
}

/// Why a solve stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// All equilibrium conditions hold within the tolerances.
    Converged,
    /// The iteration cap was reached.
    IterationCap,
    /// No force solves eq. (10) for the required deformation (beyond the maximum of x(f)):
    /// the Morse–Witten validity limit. Names the contact and its more deformed bubble.
    ValidityExceeded {
        /// The more deformed bubble of the contact.
        bubble: usize,
        /// The other bubble of the contact.
        partner: usize,
        /// The force of the contact when the solve failed (γ).
        force: Real,
    },
    /// A non-finite value appeared (named).
    NonFinite {
        /// What became non-finite, as a phrase.
        what: String,
    },
    /// The residual grew for a sustained run of iterations.
    Diverged {
        /// The residual when the run was stopped.
        residual: Real,
    },
    /// The scheme's own stopping test passed but another equilibrium condition fails
    /// (for the paper's scheme: eq. 10 or 11 residuals, overlaps).
    ConditionsFailed {
        /// The condition that fails, as a sentence.
        which: String,
    },
    /// The observer of [`relax_observed`] asked to stop; the foam holds the last iterate,
    /// from which a new relaxation continues.
    Interrupted,
}

impl StopReason {
    /// The machine-readable code of the reason (the `stop` of a state file).
    pub fn code(&self) -> &'static str {
        match self {
            StopReason::Converged => "converged",
            StopReason::IterationCap => "iteration_cap",
            StopReason::ValidityExceeded { .. } => "validity_exceeded",
            StopReason::NonFinite { .. } => "non_finite",
            StopReason::Diverged { .. } => "diverged",
            StopReason::ConditionsFailed { .. } => "conditions_failed",
            StopReason::Interrupted => "interrupted",
        }
    }
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopReason::Converged => write!(f, "converged"),
            StopReason::IterationCap => write!(f, "iteration cap reached"),
            StopReason::ValidityExceeded {
                bubble,
                partner,
                force,
            } => write!(
                f,
                "Morse-Witten validity exceeded: eq. (10) has no solution at bubble {bubble} \
                 (contact with bubble {partner}, force {force:.4}): the required deformation \
                 lies beyond the maximum of x(f)"
            ),
            StopReason::NonFinite { what } => write!(f, "non-finite value: {what}"),
            StopReason::Diverged { residual } => {
                write!(f, "diverged: residual grew to {residual:.3e}")
            }
            StopReason::ConditionsFailed { which } => {
                write!(f, "net force converged but {which}")
            }
            StopReason::Interrupted => write!(f, "interrupted"),
        }
    }
}

/// The outcome of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReport {
    /// The scheme that ran.
    pub scheme: Scheme,
    /// All equilibrium conditions hold within the tolerances ([`StopReason::Converged`]).
    pub converged: bool,
    /// Why the solve stopped.
    pub stop: StopReason,
    /// Iterations (FIRE steps or paper iterations).
    pub iterations: usize,
    /// Largest net force |eq. 13| at the end (γ).
    pub max_net_force: Real,
    /// Contacts in the final network that were not in the starting one.
    pub contacts_added: usize,
    /// Contacts of the starting network absent from the final one.
    pub contacts_removed: usize,
    /// Total contact creations plus removals over all iterations (flicker shows here).
    pub contact_changes: usize,
    /// Residuals of all equilibrium conditions of the final state.
    pub conditions: EquilibriumCheck,
    /// For the paper scheme: largest |F_ij − F_ji| before the averaging of step (C) in the
    /// last iteration. Zero for the default scheme, which has one force per contact.
    pub action_reaction_residual: Real,
    /// When the conditions other than net force fail at the end, which one (a sentence).
    pub failed_condition: Option<String>,
    /// The default schemes' force solves at fixed centres (successful ones), with their
    /// Newton and CG iterations: the cost of a relaxation that does not depend on the
    /// machine. Zero for the paper's scheme.
    pub force_work: ForceSolveWork,
    /// No iterate was accepted: the default schemes' first force solve failed and pushing
    /// the overlapping disks apart did not make it succeed, so the foam is the start (at the
    /// requested φ) and `conditions` describe that unsolved start, not a foam. Always false
    /// for the paper's scheme, whose iterates are always kept.
    pub kept_start: bool,
}

/// Where a relaxation stands, shown to the observer of [`relax_observed`] once per
/// iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Iterations so far (FIRE steps, or paper iterations).
    pub iterations: usize,
    /// Largest net force |eq. 13| of the current iterate (γ); infinite while the default
    /// schemes push the overlapping disks of a start beyond the validity limit apart (no
    /// contact forces exist yet, so there is no net force).
    pub max_net_force: Real,
    /// The liquid fraction being relaxed, where a continuation in φ
    /// ([`relax_at`]) walks through several; `None` for a single relaxation.
    pub phi: Option<Real>,
}

/// The observer's answer: go on, or stop with [`StopReason::Interrupted`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on iterating.
    Continue,
    /// Stop now: the relaxation returns [`StopReason::Interrupted`].
    Stop,
}

/// Show the observer where a scheme stands; true if it asks to stop.
pub(crate) fn stop_asked(
    observe: &mut dyn FnMut(&Progress) -> Control,
    iterations: usize,
    max_net_force: Real,
) -> bool {
    let progress = Progress {
        iterations,
        max_net_force,
        phi: None,
    };
    observe(&progress) == Control::Stop
}

/// Relax `foam` towards equilibrium with `params`. The foam is updated in place; on failure
/// it holds the last good state, and the report says why it stopped.
pub fn relax(foam: &mut Foam, params: &SolverParams) -> SolveReport {
    relax_observed(foam, params, &mut |_| Control::Continue)
}

/// [`relax`], calling `observe` once per iteration with the progress so far: for progress
/// reports, and to stop a long relaxation cleanly (the report then says
/// [`StopReason::Interrupted`], and the foam holds the iterate reached, with its conditions
/// checked like any other). The observer cannot change the result otherwise.
pub fn relax_observed(
    foam: &mut Foam,
    params: &SolverParams,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> SolveReport {
    sanitise_starting_forces(foam);
    let start = contact_keys(foam);
    let (mut outcome, force_work) = match params.scheme {
        Scheme::Fire | Scheme::Newton | Scheme::Lbfgs => {
            in_cell_order(foam, |work| fire::relax(work, params, observe))
        }
        Scheme::Paper => (
            paper::relax(foam, params, observe),
            ForceSolveWork::default(),
        ),
    };
    let end = contact_keys(foam);
    let conditions = crate::equilibrium::check(foam);
    let failed_condition = conditions.failure(&params.tolerances);
    // The scheme's own stop is honoured, but "converged" is decided by the full check.
    if let (StopReason::Converged, Some(which)) = (&outcome.stop, &failed_condition) {
        outcome.stop = StopReason::ConditionsFailed {
            which: which.clone(),
        };
    }
    SolveReport {
        scheme: params.scheme,
        converged: outcome.stop == StopReason::Converged,
        stop: outcome.stop,
        iterations: outcome.iterations,
        max_net_force: conditions.net_force.value,
        contacts_added: count_missing(&end, &start),
        contacts_removed: count_missing(&start, &end),
        contact_changes: outcome.contact_changes,
        conditions,
        action_reaction_residual: outcome.action_reaction_residual,
        failed_condition,
        force_work,
        kept_start: outcome.kept_start,
    }
}

/// From this many bubbles on, the default schemes relax a copy of the foam renumbered in
/// cell order ([`crate::grid::cell_order`]) and map the result back: in a foam numbered in
/// random spatial order (as generated) the per-contact and per-bubble loops miss the cache
/// once the foam outgrows it. Measured (BENCHMARKS.md, "Renumbering"): 60 FIRE steps of a
/// 10⁵-bubble foam 1.15× faster, no difference beyond the noise at 10⁴. Below, the foam is
/// relaxed in its own order: a renumbered relaxation reaches the same equilibrium but rounds
/// differently on the way.
pub const RENUMBER_MIN_BUBBLES: usize = 32_768;

/// Run `relax` on `foam` renumbered in cell order (from [`RENUMBER_MIN_BUBBLES`] on), then
/// put the result back in the caller's numbering.
fn in_cell_order<T>(foam: &mut Foam, relax: impl FnOnce(&mut Foam) -> T) -> T {
    if foam.len() < RENUMBER_MIN_BUBBLES {
        return relax(foam);
    }
    let side = 2.0 * foam.bubbles().max_radius();
    let order = crate::grid::cell_order(foam.periodic_box(), foam.positions(), side);
    let mut work = foam.renumbered(&order);
    let outcome = relax(&mut work);
    *foam = work.renumbered(&crate::foam::inverse_permutation(&order));
    outcome
}

/// Starting forces are only a warm start: a non-finite one becomes 0, and one above the
/// single-contact turning force of eq. (7) (no Morse–Witten state has more) is capped there
/// (negative ones are kept: the paper's scheme carries them between iterations), so that a
/// corrupt input cannot blow up the bulge bound and with it the neighbour search.
fn sanitise_starting_forces(foam: &mut Foam) {
    let radii = foam.radii().to_vec();
    let cs = &mut foam.contacts;
    for c in 0..cs.len() {
        let (ri, rj) = (radii[cs.i[c] as usize], radii[cs.j[c] as usize]);
        let cap = crate::morse_witten::single_contact_turning_force(ri, rj)
            .min(crate::morse_witten::single_contact_turning_force(rj, ri));
        let f = cs.force[c];
        cs.force[c] = if f.is_finite() { f.min(cap) } else { 0.0 };
    }
}

/// What a scheme reports back to [`relax`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SchemeOutcome {
    pub stop: StopReason,
    pub iterations: usize,
    pub contact_changes: usize,
    pub action_reaction_residual: Real,
    /// No iterate was accepted (see [`SolveReport::kept_start`]).
    pub kept_start: bool,
}

/// Contacts as (i, j, shift) keys with i < j, sorted (a sorted vector, not a hash set: at
/// 10⁶ bubbles the two sets of a call cost seconds to hash).
fn contact_keys(foam: &Foam) -> Vec<crate::contacts::ContactKey> {
    let cs = &foam.contacts;
    let mut keys: Vec<_> = (0..cs.len()).map(|c| cs.key(c)).collect();
    keys.sort_unstable();
    keys.dedup();
    keys
}

/// How many keys of the sorted `a` are not in the sorted `b`.
fn count_missing<T: Ord>(a: &[T], b: &[T]) -> usize {
    let (mut k, mut missing) = (0, 0);
    for x in a {
        while k < b.len() && b[k] < *x {
            k += 1;
        }
        if k >= b.len() || b[k] != *x {
            missing += 1;
        }
    }
    missing
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_observer_sees_every_iteration_and_can_stop_each_scheme() {
        for scheme in Scheme::ALL {
            let mut foam = crate::generate::random_unjammed(30, 0.2, 0.25, 2).unwrap();
            foam.set_liquid_fraction(0.17).unwrap();
            let params = SolverParams {
                scheme,
                ..SolverParams::default()
            };
            let mut seen = Vec::new();
            let mut solved = false;
            let report = relax_observed(&mut foam, &params, &mut |p| {
                seen.push(p.iterations);
                // Overlap-separating steps (infinite net force) come first, if any.
                assert!(p.max_net_force > 0.0 && (p.max_net_force.is_finite() || !solved));
                solved |= p.max_net_force.is_finite();
                if p.iterations >= 5 && solved {
                    Control::Stop
                } else {
                    Control::Continue
                }
            });
            assert_eq!(report.stop, StopReason::Interrupted, "{scheme}");
            assert!(!report.converged);
            assert_eq!(report.iterations, *seen.last().unwrap(), "{scheme}");
            assert!(seen.windows(2).all(|w| w[0] < w[1]), "{scheme}: {seen:?}");
            // The iterate reached is a state like any other: relaxing it again converges
            // (the paper's scheme does not settle jammed foams; docs/physics.md, Reference 4).
            if scheme != Scheme::Paper {
                let again = relax(&mut foam, &params);
                assert!(again.converged, "{scheme}: {}", again.stop);
            }
        }
    }

    /// The 500-bubble unjammed foam of seed 1 compressed 0.2 → 0.14 in one affine step.
    fn start_past_the_validity_limit() -> Foam {
        let mut foam = crate::generate::random_unjammed(500, 0.2, 0.2, 1).unwrap();
        foam.set_liquid_fraction(0.14).unwrap();
        foam
    }

    /// That start has overlaps beyond eq. (10) that pushing apart does not relieve in time:
    /// no iterate is accepted, the foam is the start and the report says so; a foam that
    /// converges has `kept_start` false.
    #[test]
    fn a_start_that_cannot_be_solved_is_kept_and_reported_as_such() {
        let mut foam = start_past_the_validity_limit();
        let start = foam.positions().to_vec();
        for scheme in [Scheme::Fire, Scheme::Newton] {
            let params = SolverParams {
                scheme,
                ..SolverParams::default()
            };
            let report = relax(&mut foam, &params);
            assert!(report.kept_start, "{scheme}: {}", report.stop);
            assert!(
                matches!(report.stop, StopReason::ValidityExceeded { .. }),
                "{scheme}: {}",
                report.stop
            );
            assert_eq!(foam.positions(), &start[..], "{scheme}");
        }
        let mut fine = crate::generate::random_unjammed(30, 0.2, 0.25, 2).unwrap();
        fine.set_liquid_fraction(0.2).unwrap();
        let report = relax(&mut fine, &SolverParams::default());
        assert!(report.converged && !report.kept_start);
    }

    /// The same start: its overlap-separating steps are shown to the observer (infinite net
    /// force, no forces exist yet) and stop when asked, keeping the start.
    #[test]
    fn the_overlap_separating_steps_are_observed_and_can_be_stopped() {
        let mut foam = start_past_the_validity_limit();
        let start = foam.positions().to_vec();
        for scheme in [Scheme::Fire, Scheme::Newton] {
            let params = SolverParams {
                scheme,
                ..SolverParams::default()
            };
            let mut seen = Vec::new();
            let report = relax_observed(&mut foam, &params, &mut |p| {
                assert!(p.max_net_force.is_infinite(), "{scheme}: {p:?}");
                seen.push(p.iterations);
                if p.iterations >= 7 {
                    Control::Stop
                } else {
                    Control::Continue
                }
            });
            assert_eq!(report.stop, StopReason::Interrupted, "{scheme}");
            assert!(report.kept_start && !report.converged, "{scheme}");
            assert_eq!(seen, (0..=7).collect::<Vec<_>>(), "{scheme}");
            assert_eq!(report.iterations, 7, "{scheme}");
            assert_eq!(foam.positions(), &start[..], "{scheme}");
        }
    }

    #[test]
    fn count_missing_is_the_set_difference() {
        let a = [1, 3, 5, 7, 9];
        let b = [0, 3, 4, 9, 10];
        assert_eq!(count_missing(&a, &b), 3); // 1, 5, 7
        assert_eq!(count_missing(&b, &a), 3); // 0, 4, 10
        assert_eq!(count_missing(&a, &a), 0);
        assert_eq!(count_missing(&a, &[]), 5);
        assert_eq!(count_missing::<i32>(&[], &a), 0);
    }
}
