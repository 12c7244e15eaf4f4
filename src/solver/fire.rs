//! The default scheme: exact contact forces at fixed centres, FIRE on the centres.
//!
//! Each step (1) finds the candidate pairs that can touch — a pair can only overlap by
//! eq. (17) if d < R_i + R_j + B_i + B_j, with B_i = R_i G_MAX Σ_k F_ik / 2π the largest
//! outward bulge of bubble i; (2) solves conditions (A)–(C) exactly for the forces of all
//! candidates as a complementarity problem ([`super::forces`]): eq. (10) on every bubble and
//! eq. (11) on every contact, F ≥ 0, and F = 0 exactly where the profiles do not overlap,
//! warm-started from the last step's forces extrapolated along their last change;
//! (3) moves the centres by FIRE (Bitzek et al. 2006) with the net force of eq. (13) as the
//! force, until the largest net force is below the tolerance (condition D). FIRE's power
//! test, time step and mixing are those of the whole foam, or of each region of
//! `FireParams::region_bubbles` bubbles (`--fire-regions`, [`super::regions`]).
//!
//! Departures from section 4 of the paper, and why (docs/physics.md, Reference 4): the split of
//! a deformation between the two bubbles of a contact follows from eq. (10) instead of the
//! fixed ratio of eqs. (15) and (17), which contradicts eq. (7); contacts appear and vanish
//! through the complementarity conditions, all at once and consistently, instead of by one
//! negative force per bubble per iteration, so they cannot flicker; the quadratic term of
//! eq. (10) is solved by Newton rather than lagged, so there is no turning-point divergence
//! of a lagged map, and the true validity limit (the Hessian losing definiteness) is
//! detected and reported; the fixed step b of eq. (16) becomes FIRE's adaptive inertial
//! step, whose iteration count grows far more slowly with N and near jamming.
//!
//! The `newton` scheme (`--scheme newton`) runs the same loop and, before a FIRE step, tries a
//! Newton step on the current contact network (`solver::newton`): accepted if it shrinks
//! |N|₂ by at least a fifth, within a trust region (no bubble moves more than 0.01 R0, and not
//! past the first new contact). In a jammed foam whose network the compression step did not
//! change, two to four Newton steps replace hundreds of FIRE steps; where Newton fails (a
//! rearrangement under way, a barely jammed foam with floppy bubbles), it is tried again only
//! after FIRE has reduced the largest net force tenfold.

mod descent;

use super::forces::{
    ForceSolveFailure, ForceSolveSettings, ForceSolveWork, ForceSolver, THREADS_MIN_BUBBLES,
};
use super::newton::NewtonStep;
use super::regions::{FireRegions, Regions};
use super::{stop_asked, Control, Progress, Scheme, SchemeOutcome, SolverParams, StopReason};
use crate::contacts::{ContactStore, Side};
use crate::foam::Foam;
use crate::grid::{CandidatePair, NeighbourList};
use crate::math::{Real, Vec2};
use crate::morse_witten::G_MAX;
use crate::space::PeriodicBox;
use std::cmp::Ordering;
use std::f64::consts::PI;
use std::ops::Range;

/// Extra distance beyond the bulge bound within which pairs stay candidates (R0).
const CANDIDATE_SKIN: Real = 0.02;

type Key = (u32, u32, i32, i32);

fn key(cs: &ContactStore, c: usize) -> Key {
    (cs.i[c], cs.j[c], cs.shift[c].x, cs.shift[c].y)
}

/// The first candidate of `cs` (sorted by key) whose key is not below `k`: a binary search.
fn first_not_below(cs: &ContactStore, k: Key) -> usize {
    let (mut lo, mut hi) = (0, cs.len());
    while lo < hi {
        let mid = (lo + hi) / 2;
        if key(cs, mid) < k {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The forces of a set of candidate pairs at given centres, and how to find them again.
struct ForceState {
    bx: PeriodicBox,
    radii: Vec<Real>,
    list: NeighbourList,
    solver: ForceSolver,
    settings: ForceSolveSettings,
    /// Error a kept g-matrix block may add to a residual (0: rebuild every block).
    block_budget: Real,
    /// For each candidate of the last solved store: its force minus the warm-start force it
    /// was matched to (its own force if new), the change of one step.
    change: Vec<Real>,
    /// Scratch: each candidate's index in `previous` (u32::MAX if new).
    matched: Vec<u32>,
    /// The work of the successful force solves so far.
    work: ForceSolveWork,
}

impl ForceState {
    /// No forces solved yet for `foam`'s bubbles; neighbour lists with `skin` (R0).
    fn new(foam: &Foam, skin: Real) -> Self {
        ForceState {
            bx: *foam.periodic_box(),
            radii: foam.radii().to_vec(),
            list: NeighbourList::new(skin),
            solver: ForceSolver::new(),
            settings: ForceSolveSettings::default(),
            block_budget: 0.0,
            change: Vec::new(),
            matched: Vec::new(),
            work: ForceSolveWork::default(),
        }
    }

    /// Candidates at `pos`, forces warm-started from `previous` (sorted by key), solved.
    fn evaluate(
        &mut self,
        pos: &[Vec2],
        previous: &ContactStore,
    ) -> Result<ContactStore, Box<(ContactStore, ForceSolveFailure)>> {
        self.evaluate_predicted(pos, previous, None)
    }

    /// [`Self::evaluate`] with the warm start of a matched candidate extrapolated along
    /// its last change: F = F_previous + scale · change (`trend` aligned with `previous`).
    fn evaluate_predicted(
        &mut self,
        pos: &[Vec2],
        previous: &ContactStore,
        trend: Option<(&[Real], Real)>,
    ) -> Result<ContactStore, Box<(ContactStore, ForceSolveFailure)>> {
        let n = pos.len();
        let mut bulge = bulges(previous, &self.radii, n);
        for _attempt in 0..8 {
            let margin = 2.0 * bulge.iter().copied().fold(0.0, Real::max) + CANDIDATE_SKIN;
            self.list.update(&self.bx, pos, &self.radii, margin);
            let select = |pairs: &[CandidatePair]| {
                select_candidates(&self.bx, pos, &self.radii, &bulge, pairs, previous, trend)
            };
            let pairs = self.list.pairs();
            let parallel = n >= THREADS_MIN_BUBBLES;
            let picked: Vec<Vec<Picked>> = if parallel {
                crate::team::collect(pairs.len().div_ceil(PAIRS_PER_TASK), |k| {
                    select(&pairs[k * PAIRS_PER_TASK..((k + 1) * PAIRS_PER_TASK).min(pairs.len())])
                })
            } else {
                vec![select(pairs)]
            };
            let mut cand = ContactStore::from_columns(
                picked_column(&picked, parallel, |p| p.pair.i),
                picked_column(&picked, parallel, |p| p.pair.j),
                picked_column(&picked, parallel, |p| p.pair.shift),
                picked_column(&picked, parallel, |p| p.force),
            );
            self.matched = picked_column(&picked, parallel, |p| p.matched);
            cand.refresh_geometry(&self.bx, pos);
            cand.index(n);
            self.solver
                .prepare_reusing_blocks(&cand, &self.radii, self.block_budget);
            match self.solver.solve(&mut cand, &self.settings) {
                Ok(stats) => self.work.add(&stats),
                Err(failure) => return Err(Box::new((cand, failure))),
            }
            // The solved forces may bulge further than the bound used to pick candidates.
            let new_bulge = bulges(&cand, &self.radii, n);
            if new_bulge
                .iter()
                .zip(&bulge)
                .all(|(new, old)| *new <= *old + 0.5 * CANDIDATE_SKIN)
            {
                self.change.clear();
                self.change
                    .extend(self.matched.iter().zip(&cand.force).map(|(&k, f)| {
                        if k == u32::MAX {
                            *f
                        } else {
                            f - previous.force[k as usize]
                        }
                    }));
                return Ok(cand);
            }
            bulge = new_bulge
                .iter()
                .zip(&bulge)
                .map(|(a, b)| a.max(*b))
                .collect();
        }
        let failure = ForceSolveFailure::NotConverged {
            residual: Real::INFINITY,
        };
        Err(Box::new((previous.clone(), failure)))
    }
}

/// Neighbour pairs per parallel task of the candidate selection (foams whose force solves use
/// the team): each pair is judged alone, so the candidates do not depend on the split.
const PAIRS_PER_TASK: usize = 8192;

/// A candidate pair, its warm-start force, and its index in the previous store (or
/// `u32::MAX`).
struct Picked {
    pair: CandidatePair,
    force: Real,
    matched: u32,
}

/// One field of every picked candidate, in order (the chunks one after the other).
fn picked_column<T: Send>(picked: &[Vec<Picked>], parallel: bool, of: fn(&Picked) -> T) -> Vec<T> {
    if parallel {
        crate::team::concat_map(picked, of)
    } else {
        picked.iter().flatten().map(of).collect()
    }
}

/// The pairs of `pairs` (sorted by key) close enough to touch given the bulge bounds, each
/// warm-started from the candidate of `previous` (sorted by key) with the same key, with
/// its force extrapolated along `trend` if given (F = F_previous + scale · change).
fn select_candidates(
    bx: &PeriodicBox,
    pos: &[Vec2],
    radii: &[Real],
    bulge: &[Real],
    pairs: &[CandidatePair],
    previous: &ContactStore,
    trend: Option<(&[Real], Real)>,
) -> Vec<Picked> {
    let mut out = Vec::with_capacity(pairs.len() / 2);
    let Some(first) = pairs.first() else {
        return out;
    };
    let mut k = first_not_below(previous, (first.i, first.j, first.shift.x, first.shift.y));
    for p in pairs {
        let (i, j) = (p.i as usize, p.j as usize);
        let d2 = bx.displacement(pos[i], pos[j], p.shift).length_squared();
        let reach = radii[i] + radii[j] + bulge[i] + bulge[j] + CANDIDATE_SKIN;
        if d2 >= reach * reach {
            continue;
        }
        let pk = (p.i, p.j, p.shift.x, p.shift.y);
        while k < previous.len() && key(previous, k).cmp(&pk) == Ordering::Less {
            k += 1;
        }
        let (force, matched) = if k < previous.len() && key(previous, k) == pk {
            let f = match trend {
                Some((change, scale)) => (previous.force[k] + scale * change[k]).max(0.0),
                None => previous.force[k],
            };
            (f, k as u32)
        } else {
            (0.0, u32::MAX)
        };
        out.push(Picked {
            pair: *p,
            force,
            matched,
        });
    }
    out
}

/// Outward bulge bound B_b = R_b G_MAX Σ F⁺ / 2π of every bubble.
fn bulges(cs: &ContactStore, radii: &[Real], n: usize) -> Vec<Real> {
    let mut sum = vec![0.0; n];
    per_bubble_sums(cs, &mut sum, |c, _| cs.force[c].max(0.0));
    sum.iter()
        .zip(radii)
        .map(|(s, r)| r * G_MAX * s / (2.0 * PI))
        .collect()
}

/// The net force of eq. (13) on every bubble: Σ ∓F_c n_c over its contacts.
fn net_forces(cs: &ContactStore, n: usize, out: &mut Vec<Vec2>) {
    out.clear();
    out.resize(n, Vec2::ZERO);
    per_bubble_sums(cs, out, |c, side| {
        let f = cs.force[c] * cs.normal[c];
        match side {
            Side::I => -f,
            Side::J => f,
        }
    });
}

/// out\[b\] += Σ term(c, side) over the contacts c of every bubble b (`side`: b is c's i or
/// j), added in contact order. By bubbles on the thread team where the store is indexed for
/// `out.len()` bubbles and the foam is large enough for the team ([`THREADS_MIN_BUBBLES`]):
/// a bubble's slots list its contacts in contact order, so both ways add the same terms in
/// the same order, and the bits are the same.
fn per_bubble_sums<T>(cs: &ContactStore, out: &mut [T], term: impl Fn(usize, Side) -> T + Sync)
where
    T: Copy + std::ops::AddAssign + Send,
{
    let n = out.len();
    if n >= THREADS_MIN_BUBBLES && cs.n_bubbles_indexed() == n {
        crate::team::for_each_mut(out, |b, acc| {
            for s in cs.slots_of(b) {
                *acc += term(cs.slot_contact(s), cs.slot_side(s));
            }
        });
    } else {
        for c in 0..cs.len() {
            out[cs.i[c] as usize] += term(c, Side::I);
            out[cs.j[c] as usize] += term(c, Side::J);
        }
    }
}

/// Number of contacts (F > 0) that appear in one state and not the other.
fn active_changes(a: &ContactStore, b: &ContactStore) -> usize {
    changes_between(a, 0..a.len(), b, 0..b.len())
}

/// [`active_changes`] of two stores sorted by key, on the team: `b` in runs of
/// [`PAIRS_PER_TASK`], each merged with the part of `a` from its first key on. The count is
/// the same; only unsorted stores need the serial merge.
fn active_changes_sorted(a: &ContactStore, b: &ContactStore) -> usize {
    let runs = b.len().div_ceil(PAIRS_PER_TASK).max(1);
    // Where each run of `b` starts in `a` (one binary search per run boundary).
    let start_in_a: Vec<usize> = (0..=runs)
        .map(|r| match r {
            0 => 0,
            r if r >= runs => a.len(),
            r => first_not_below(a, key(b, r * PAIRS_PER_TASK)),
        })
        .collect();
    let run = |r: usize| {
        let in_b = r * PAIRS_PER_TASK..((r + 1) * PAIRS_PER_TASK).min(b.len());
        changes_between(a, start_in_a[r]..start_in_a[r + 1], b, in_b)
    };
    crate::team::collect(runs, run).into_iter().sum()
}

/// The contacts (F > 0) of `a[xs]` and `b[ys]` that are not contacts of the other part.
fn changes_between(
    a: &ContactStore,
    xs: Range<usize>,
    b: &ContactStore,
    ys: Range<usize>,
) -> usize {
    let (mut x, mut y, mut changes) = (xs.start, ys.start, 0);
    let active = |cs: &ContactStore, c: usize| cs.force[c] > 0.0;
    while x < xs.end || y < ys.end {
        let order = match (x < xs.end, y < ys.end) {
            (true, true) => key(a, x).cmp(&key(b, y)),
            (true, false) => Ordering::Less,
            _ => Ordering::Greater,
        };
        match order {
            Ordering::Less => {
                changes += active(a, x) as usize;
                x += 1;
            }
            Ordering::Greater => {
                changes += active(b, y) as usize;
                y += 1;
            }
            Ordering::Equal => {
                changes += (active(a, x) != active(b, y)) as usize;
                x += 1;
                y += 1;
            }
        }
    }
    changes
}

fn stop_from_failure(cs: &ContactStore, failure: ForceSolveFailure) -> StopReason {
    match failure {
        ForceSolveFailure::ValidityExceeded { contact } => StopReason::ValidityExceeded {
            bubble: cs.i[contact] as usize,
            partner: cs.j[contact] as usize,
            force: cs.force[contact],
        },
        ForceSolveFailure::NonFinite { contact } => StopReason::NonFinite {
            what: format!(
                "force of the contact between bubbles {} and {}",
                cs.i[contact], cs.j[contact]
            ),
        },
        ForceSolveFailure::NotConverged { residual } => StopReason::NonFinite {
            what: format!("force solve did not converge (residual {residual:.3e})"),
        },
    }
}

/// The starting forces: the foam's contacts, as candidates sorted by key with i < j.
fn initial_forces(foam: &Foam) -> ContactStore {
    let cs = &foam.contacts;
    let mut entries: Vec<(Key, Real)> = (0..cs.len())
        .map(|c| (cs.key(c), cs.force[c].max(0.0)))
        .collect();
    entries.sort_by_key(|e| e.0);
    let mut out = ContactStore::new();
    for ((i, j, sx, sy), f) in entries {
        out.push(i, j, crate::math::IVec2::new(sx, sy), f);
    }
    out
}

/// Largest number of overlap-separating steps tried when the starting state asks for more
/// than eq. (10) can give.
const SEPARATION_STEPS: usize = 400;

/// A start beyond the validity limit (typically a large affine compression step): push
/// overlapping undeformed disks apart, c_i −= ¼ (R_i + R_j − d) n_ij, until the force solve
/// succeeds, then let FIRE take over. Counted as iterations, so at most `cap` of them. A
/// state whose overlaps cannot be relieved this way (a symmetric lattice) stays unsolvable
/// and is reported as such. The observer sees every step, with an infinite largest net force
/// (no forces are solved yet), and may stop the separation like any iteration.
fn separate_overlaps(
    state: &mut ForceState,
    pos: &mut [Vec2],
    start: &ContactStore,
    outcome: &mut SchemeOutcome,
    cap: usize,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> Separation {
    let n = pos.len();
    let mut push = vec![Vec2::ZERO; n];
    for step in 0..SEPARATION_STEPS.min(cap) {
        if stop_asked(observe, outcome.iterations, Real::INFINITY) {
            return Separation::Interrupted;
        }
        state.list.update(&state.bx, pos, &state.radii, 0.0);
        push.fill(Vec2::ZERO);
        for p in state.list.pairs() {
            let (i, j) = (p.i as usize, p.j as usize);
            let d = state.bx.displacement(pos[i], pos[j], p.shift);
            let dist = d.length();
            let overlap = state.radii[i] + state.radii[j] - dist;
            if overlap > 0.0 {
                let shove = 0.25 * overlap * d / dist;
                push[i] -= shove;
                push[j] += shove;
            }
        }
        if push.iter().all(|v| v.length_squared() < 1e-30) {
            return Separation::Failed;
        }
        for (p, v) in pos.iter_mut().zip(&push) {
            *p += *v;
        }
        outcome.iterations += 1;
        if step % 5 == 4 {
            if let Ok(c) = state.evaluate(pos, start) {
                return Separation::Solved(Box::new(c));
            }
        }
    }
    Separation::Failed
}

/// How [`separate_overlaps`] ended.
enum Separation {
    /// The force solve succeeded: the candidates with their forces.
    Solved(Box<ContactStore>),
    /// The steps ran out, or the overlaps stopped moving, with the solve still failing.
    Failed,
    /// The observer asked to stop.
    Interrupted,
}

fn write_back(foam: &mut Foam, pos: &[Vec2], cand: &ContactStore) {
    let mut contacts = cand.clone();
    contacts.retain(|cs, c| cs.force[c] > 0.0);
    contacts.index(foam.len());
    foam.set_positions(pos);
    foam.contacts = contacts;
}

/// Shift μ of the first Newton step (γ/R0, the scale of a contact stiffness is ~1): a
/// backward-Euler step of size 100 of the overdamped motion.
const NEWTON_MU_START: Real = 1e-2;
/// Smallest shift: keeps rattlers and the global translation regular.
const NEWTON_MU_MIN: Real = 1e-10;
/// A shift above this means Newton is not getting anywhere: the try has failed.
const NEWTON_MU_MAX: Real = 1e2;
/// Largest displacement of one bubble in one Newton step (R0).
const NEWTON_MAX_DISPLACEMENT: Real = 0.01;
/// A Newton step must shrink the residual |N|₂ at least by this factor (a working Newton
/// step does far better; a step that barely helps is FIRE's job).
const NEWTON_MIN_PROGRESS: Real = 0.8;
/// After a failed Newton step, the next is tried once FIRE has reduced the largest net
/// force by this factor: at most a few tries per decade of net force, so a foam Newton cannot
/// help (rearranging, or barely jammed) costs little more than FIRE alone.
const NEWTON_RETRY_DROP: Real = 0.1;

/// Driver state of the Newton steps (pseudo-transient continuation, [`super::newton`]).
struct NewtonDriver {
    step: NewtonStep,
    mu: Real,
    /// Largest net force when Newton last failed (∞ before any failure).
    failed_at: Real,
}

impl NewtonDriver {
    /// Try one Newton step from `pos`: on success `pos` and `cand` advance and the number of
    /// force evaluations is returned as `Ok`; on failure nothing moves and the evaluations
    /// spent are returned as `Err`.
    fn try_step(
        &mut self,
        state: &mut ForceState,
        pos: &mut Vec<Vec2>,
        cand: &mut ContactStore,
        net: &[Vec2],
    ) -> Result<usize, usize> {
        let merit0: Real = net.iter().map(|f| f.length_squared()).sum::<Real>().sqrt();
        let mut evaluations = 0;
        let mut trial_net = Vec::with_capacity(net.len());
        while self.mu <= NEWTON_MU_MAX {
            let Some(direction) = self.step.direction(cand, &state.radii, net, self.mu) else {
                self.mu *= 10.0;
                continue;
            };
            let dx = direction.dx;
            // A trust region: no bubble moves further than NEWTON_MAX_DISPLACEMENT, and
            // the step ends where the first new contact would form (beyond it the frozen
            // network is wrong; the next step sees the contact).
            let largest = dx.iter().map(|d| d.length()).fold(0.0, Real::max);
            let touch = direction.first_touch;
            let mut alpha = touch.min(1.0).min(NEWTON_MAX_DISPLACEMENT / largest);
            for _ in 0..3 {
                let trial: Vec<Vec2> = pos.iter().zip(&dx).map(|(p, d)| *p + alpha * *d).collect();
                evaluations += 1;
                if let Ok(next) = state.evaluate(&trial, cand) {
                    net_forces(&next, net.len(), &mut trial_net);
                    let merit1: Real = trial_net
                        .iter()
                        .map(|f| f.length_squared())
                        .sum::<Real>()
                        .sqrt();
                    if merit1 <= NEWTON_MIN_PROGRESS * merit0 {
                        // μ shrinks at least tenfold per success (switched evolution relaxation would
                        // shrink it with the residual only, far too slowly near jamming).
                        self.mu = (self.mu * (merit1 / merit0).min(0.1)).max(NEWTON_MU_MIN);
                        *pos = trial;
                        *cand = next;
                        return Ok(evaluations);
                    }
                }
                alpha *= 0.5;
            }
            self.mu *= 10.0;
        }
        self.mu = NEWTON_MU_START;
        self.failed_at = net.iter().map(|f| f.length()).fold(0.0, Real::max);
        Err(evaluations)
    }
}

/// The mean force of the contacts (F > 0) of `cs`, 0 if there are none.
fn mean_contact_force(cs: &ContactStore) -> Real {
    let (sum, count) = cs
        .force
        .iter()
        .filter(|f| **f > 0.0)
        .fold((0.0, 0usize), |(s, k), f| (s + f, k + 1));
    if count > 0 {
        sum / count as Real
    } else {
        0.0
    }
}

/// The `fire`, `newton` and `lbfgs` schemes (module docs; `lbfgs`: [`descent`] first).
pub(crate) fn relax(
    foam: &mut Foam,
    params: &SolverParams,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> (SchemeOutcome, ForceSolveWork) {
    let n = foam.len();
    let fp = params.fire;
    let mut state = ForceState::new(foam, params.skin);
    // The force solve is exact to this KKT residual (length units) wherever the state is
    // judged; while FIRE is far from equilibrium a looser, force-proportional one suffices.
    let tight = 1e-3 * params.tolerances.deformation;
    state.settings.tolerance = tight;
    let mut pos = foam.positions().to_vec();
    let mut outcome = SchemeOutcome {
        stop: StopReason::IterationCap,
        iterations: 0,
        contact_changes: 0,
        action_reaction_residual: 0.0,
        kept_start: false,
    };
    let start = initial_forces(foam);
    let mut cand = match state.evaluate(&pos, &start) {
        Ok(c) => c,
        Err(failed) => match separate_overlaps(
            &mut state,
            &mut pos,
            &start,
            &mut outcome,
            params.max_iterations,
            observe,
        ) {
            Separation::Solved(c) => *c,
            Separation::Interrupted => {
                outcome.stop = StopReason::Interrupted;
                outcome.kept_start = true;
                return (outcome, state.work);
            }
            Separation::Failed => {
                // The separation ran into the iteration cap before it ran out of steps.
                outcome.stop = if outcome.iterations >= params.max_iterations
                    && params.max_iterations < SEPARATION_STEPS
                {
                    StopReason::IterationCap
                } else {
                    stop_from_failure(&failed.0, failed.1)
                };
                outcome.kept_start = true;
                return (outcome, state.work);
            }
        },
    };
    outcome.contact_changes += active_changes(&start, &cand);
    if params.scheme == Scheme::Lbfgs {
        let descent = descent::descend(
            &mut state,
            &mut pos,
            &mut cand,
            &mut outcome,
            params.max_iterations,
            tight,
            fp.reuse_blocks,
            |cs| params.tolerances.net_force_limit(mean_contact_force(cs)),
            observe,
        );
        if let descent::Descent::Interrupted = descent {
            outcome.stop = StopReason::Interrupted;
            write_back(foam, &pos, &cand);
            return (outcome, state.work);
        }
    }
    let mut velocity = vec![Vec2::ZERO; n];
    let mut net = Vec::with_capacity(n);
    let regions = Regions::new(&state.bx, &pos, fp.region_bubbles);
    let mut fire = FireRegions::new(regions, &fp);
    let mut trial = pos.clone();
    let mut trend: Vec<Real> = Vec::new();
    let mut scaled_trend: Vec<Real> = Vec::new();
    let mut failures_in_a_row = 0usize;
    let mut last_failure: Option<Box<(ContactStore, ForceSolveFailure)>> = None;
    let mut newton = (params.scheme == Scheme::Newton).then(|| NewtonDriver {
        step: NewtonStep::default(),
        mu: NEWTON_MU_START,
        failed_at: Real::INFINITY,
    });
    // FIRE's element-wise updates go to the team for the foams whose force solves do.
    let parallel = n >= THREADS_MIN_BUBBLES;
    while outcome.iterations < params.max_iterations {
        net_forces(&cand, n, &mut net);
        let fmax = net.iter().map(|f| f.length()).fold(0.0, Real::max);
        if !fmax.is_finite() {
            outcome.stop = StopReason::NonFinite {
                what: "net force".into(),
            };
            break;
        }
        if stop_asked(observe, outcome.iterations, fmax) {
            outcome.stop = StopReason::Interrupted;
            break;
        }
        if fmax <= params.tolerances.net_force_limit(mean_contact_force(&cand)) {
            if state.settings.tolerance > tight {
                // Judge the state only with exact forces: re-solve tightly with every block
                // rebuilt, check again.
                state.settings.tolerance = tight;
                state.block_budget = 0.0;
                match state.evaluate(&pos, &cand) {
                    Ok(next) => {
                        cand = next;
                        trend.clear();
                        continue;
                    }
                    Err(failed) => {
                        outcome.stop = stop_from_failure(&failed.0, failed.1);
                        break;
                    }
                }
            }
            outcome.stop = StopReason::Converged;
            break;
        }
        // A force error δF ≈ 2 × residual per contact must stay far below the net force:
        // residual ≤ 1e-2 fmax keeps the error of a net force below ~0.1 fmax; 1e-1 fmax
        // stalls FIRE (BENCHMARKS.md, "Force-solve accuracy during FIRE").
        state.settings.tolerance = (1e-2 * fmax).clamp(tight, 1e-4);
        state.block_budget = if fp.reuse_blocks && state.settings.tolerance > tight {
            state.settings.tolerance
        } else {
            0.0
        };
        if let Some(driver) = newton.as_mut() {
            if fmax <= NEWTON_RETRY_DROP * driver.failed_at {
                let before = cand.clone();
                let result = driver.try_step(&mut state, &mut pos, &mut cand, &net);
                let (Ok(evaluations) | Err(evaluations)) = result;
                outcome.iterations += evaluations;
                if result.is_ok() {
                    outcome.contact_changes += active_changes(&before, &cand);
                    velocity.fill(Vec2::ZERO);
                    trend.clear();
                    continue;
                }
            }
        }
        outcome.iterations += 1;
        // FIRE in every region (`solver::regions`): mix the velocity towards the force while
        // the region's power is positive, restart the region's motion where it is not.
        let all_restarted = fire.mix(&fp, &net, &mut velocity, parallel);
        if all_restarted {
            trend.clear();
        }
        fire.advance(&pos, &net, &mut velocity, &mut trial, parallel);
        // Warm start along the last step's change of every force, scaled to this step's dt
        // (none where the motion restarted or the forces were solved otherwise). With
        // several regions each contact takes the dt of its first bubble's region.
        let predictor = if trend.len() != cand.len() {
            None
        } else if fire.regions().count() == 1 {
            Some((&trend[..], fire.dt[0] / fire.dt_last[0]))
        } else {
            let regions = fire.regions();
            scaled_trend.clear();
            scaled_trend.extend(trend.iter().zip(&cand.i).map(|(t, &i)| {
                let r = regions.of(i as usize);
                if fire.restarted(r) {
                    0.0
                } else {
                    t * (fire.dt[r] / fire.dt_last[r])
                }
            }));
            Some((&scaled_trend[..], 1.0))
        };
        match state.evaluate_predicted(&trial, &cand, predictor) {
            Ok(next) => {
                // Both sorted by key, as evaluate makes every store.
                outcome.contact_changes += if parallel {
                    active_changes_sorted(&cand, &next)
                } else {
                    active_changes(&cand, &next)
                };
                cand = next;
                std::mem::swap(&mut trend, &mut state.change);
                fire.step_accepted();
                std::mem::swap(&mut pos, &mut trial);
                failures_in_a_row = 0;
            }
            Err(failed) => {
                // The step asked for more than eq. (10) can give: step back, halve dt.
                failures_in_a_row += 1;
                last_failure = Some(failed);
                velocity.fill(Vec2::ZERO);
                trend.clear();
                fire.step_refused(&fp);
                if failures_in_a_row >= 30 {
                    break;
                }
            }
        }
    }
    if failures_in_a_row >= 30 {
        if let Some(failed) = last_failure {
            outcome.stop = stop_from_failure(&failed.0, failed.1);
        }
    }
    write_back(foam, &pos, &cand);
    (outcome, state.work)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::IVec2;

    /// A store over `n` bubbles on a line of unit spacing, each joined to its next four
    /// bubbles, with forces (some zero) and directions varying from contact to contact.
    fn chain_store(n: usize) -> ContactStore {
        let (mut i, mut j, mut shift, mut force) = (vec![], vec![], vec![], vec![]);
        for a in 0..n {
            for k in 1..=4 {
                let b = (a + k) % n;
                let (lo, hi) = (a.min(b), a.max(b));
                i.push(lo as u32);
                j.push(hi as u32);
                shift.push(IVec2::ZERO);
                force.push(((a * 7 + k * 13) % 11) as Real * 0.0173 - 0.03);
            }
        }
        let mut order: Vec<usize> = (0..i.len()).collect();
        order.sort_by_key(|&c| (i[c], j[c]));
        let pick = |v: &Vec<u32>| order.iter().map(|&c| v[c]).collect::<Vec<_>>();
        let mut cs = ContactStore::from_columns(
            pick(&i),
            pick(&j),
            order.iter().map(|&c| shift[c]).collect(),
            order.iter().map(|&c| force[c]).collect(),
        );
        for c in 0..cs.len() {
            let t = 0.37 * c as Real;
            cs.normal[c] = Vec2::new(t.cos(), t.sin());
        }
        cs.index(n);
        cs
    }

    /// The contact-change count in runs on the team is the serial merge's, for stores whose
    /// keys only partly overlap and whose runs start at keys missing from the other store.
    #[test]
    fn contact_changes_in_runs_count_what_the_merge_counts() {
        let n = THREADS_MIN_BUBBLES + 3;
        let a = chain_store(n);
        // b: every third candidate of a dropped, some forces switched on or off, and new keys
        // (image shifts a does not have) inserted in key order.
        let (mut i, mut j, mut shift, mut force) = (vec![], vec![], vec![], vec![]);
        for c in 0..a.len() {
            if c % 3 != 0 {
                i.push(a.i[c]);
                j.push(a.j[c]);
                shift.push(a.shift[c]);
                force.push(if c % 7 == 0 {
                    0.5 - a.force[c]
                } else {
                    a.force[c]
                });
            }
            if c % 5 == 0 {
                i.push(a.i[c]);
                j.push(a.j[c]);
                shift.push(a.shift[c] + IVec2::new(0, 1));
                force.push((c % 2) as Real);
            }
        }
        let mut order: Vec<usize> = (0..i.len()).collect();
        order.sort_by_key(|&c| (i[c], j[c], shift[c].x, shift[c].y));
        let pick = |v: &Vec<u32>| order.iter().map(|&c| v[c]).collect::<Vec<_>>();
        let b = ContactStore::from_columns(
            pick(&i),
            pick(&j),
            order.iter().map(|&c| shift[c]).collect(),
            order.iter().map(|&c| force[c]).collect(),
        );
        assert!(b.len() > 3 * PAIRS_PER_TASK);
        let expected = active_changes(&a, &b);
        assert!(expected > 1000);
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            assert_eq!(pool.install(|| active_changes_sorted(&a, &b)), expected);
            assert_eq!(pool.install(|| active_changes_sorted(&b, &a)), expected);
        }
    }

    #[test]
    fn per_bubble_sums_on_the_team_have_the_bits_of_the_contact_loop() {
        let n = THREADS_MIN_BUBBLES + 3;
        let cs = chain_store(n);
        let radii: Vec<Real> = (0..n).map(|b| 0.8 + 0.01 * (b % 40) as Real).collect();
        let mut net = Vec::new();
        net_forces(&cs, n, &mut net);
        let bulge = bulges(&cs, &radii, n);
        let (mut net_loop, mut sum_loop) = (vec![Vec2::ZERO; n], vec![0.0; n]);
        for c in 0..cs.len() {
            let f = cs.force[c] * cs.normal[c];
            net_loop[cs.i[c] as usize] -= f;
            net_loop[cs.j[c] as usize] += f;
            sum_loop[cs.i[c] as usize] += cs.force[c].max(0.0);
            sum_loop[cs.j[c] as usize] += cs.force[c].max(0.0);
        }
        for b in 0..n {
            assert_eq!(net[b].x.to_bits(), net_loop[b].x.to_bits(), "bubble {b}");
            assert_eq!(net[b].y.to_bits(), net_loop[b].y.to_bits(), "bubble {b}");
            let expected = radii[b] * G_MAX * sum_loop[b] / (2.0 * PI);
            assert_eq!(bulge[b].to_bits(), expected.to_bits(), "bubble {b}");
        }
    }

    /// A 130 × 130 hexagonal foam at Δφ = 0.08 (above [`THREADS_MIN_BUBBLES`], so every loop
    /// of a step goes to the team), each centre moved by up to 2e-3 R0.
    pub(super) fn perturbed_team_lattice() -> crate::foam::Foam {
        let mut foam = crate::generate::hexagonal(130, 130, 0.08).expect("lattice");
        assert!(foam.len() >= THREADS_MIN_BUBBLES);
        let pos: Vec<Vec2> = foam
            .positions()
            .iter()
            .enumerate()
            .map(|(b, p)| *p + 2e-3 * Vec2::new((b as Real * 1.7).sin(), (b as Real * 0.9).cos()))
            .collect();
        foam.set_positions(&pos);
        foam
    }

    /// A whole FIRE relaxation above the team's size (every loop of a step on the team) gives
    /// the same bits on 1, 2 and 3 threads: positions, forces, deformations, iterations and
    /// the contact changes counted on the team.
    #[test]
    fn a_relaxation_on_the_team_has_the_same_bits_on_any_thread_count() {
        let start = perturbed_team_lattice();
        let one_region = crate::solver::SolverParams {
            max_iterations: 25,
            ..Default::default()
        };
        // The same with 16 FIRE regions of about 1000 bubbles (`solver::regions`), and
        // with the `lbfgs` scheme's descent first.
        let mut regions = one_region;
        regions.fire.region_bubbles = 1000;
        // (It converges in 24 iterations: 12 stop it halfway.)
        let lbfgs = SolverParams {
            scheme: Scheme::Lbfgs,
            max_iterations: 12,
            ..one_region
        };
        for params in [one_region, regions, lbfgs] {
            same_bits_on_any_thread_count(&start, &params);
        }
    }

    fn same_bits_on_any_thread_count(start: &crate::foam::Foam, params: &SolverParams) {
        let run = |threads: usize| {
            let mut foam = start.clone();
            let report = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| crate::solver::relax(&mut foam, params));
            (foam, report.iterations, report.contact_changes)
        };
        let (one, iterations, changes) = run(1);
        assert_eq!(iterations, params.max_iterations);
        assert!(
            changes > 0,
            "no contact changed: the count on the team is not exercised"
        );
        for threads in [2, 3] {
            let (other, it, ch) = run(threads);
            assert_eq!((it, ch), (iterations, changes), "{threads} threads");
            let bits = |f: &crate::foam::Foam| {
                let cs = f.contacts();
                let mut v: Vec<u64> = f
                    .positions()
                    .iter()
                    .flat_map(|p| [p.x.to_bits(), p.y.to_bits()])
                    .collect();
                v.extend(
                    cs.force
                        .iter()
                        .chain(&cs.x_ij)
                        .chain(&cs.x_ji)
                        .map(|x| x.to_bits()),
                );
                v
            };
            assert!(
                bits(&one) == bits(&other),
                "{threads} threads: different bits"
            );
        }
    }

    /// A packed 1000-bubble foam relaxed by the `lbfgs` scheme reaches an equilibrium that
    /// passes every condition (A)–(D), with the energy and the contacts of FIRE's; started
    /// there it stops at once, and after a compression step that creates and removes
    /// contacts it converges again.
    #[test]
    fn an_lbfgs_relaxation_reaches_a_checked_equilibrium_with_fire_s_energy() {
        let start = crate::generate::soft_disk_packing_in(1000, 0.2, 0.14, 1.0, 1)
            .expect("packing")
            .foam;
        let mut fire = start.clone();
        let by_fire = crate::solver::relax(&mut fire, &SolverParams::default());
        let params = SolverParams {
            scheme: Scheme::Lbfgs,
            ..Default::default()
        };
        let mut foam = start.clone();
        let report = crate::solver::relax(&mut foam, &params);
        assert!(by_fire.converged && report.converged, "{}", report.stop);
        let tol = crate::equilibrium::Tolerances::default();
        let c = crate::equilibrium::check(&foam);
        assert!(c.passes(&tol), "{:?}", c.failure(&tol));
        let (e_fire, e) = (
            crate::analysis::energy_per_bubble(&fire),
            crate::analysis::energy_per_bubble(&foam),
        );
        let (z_fire, z) = (fire.contacts().len(), foam.contacts().len());
        eprintln!(
            "lbfgs: {} iterations, ε {e:e}, {z} contacts; fire: {} iterations, ε {e_fire:e}, {z_fire} contacts",
            report.iterations, by_fire.iterations
        );
        assert!(
            (e - e_fire).abs() < 1e-3 * e_fire,
            "energy per bubble {e} against FIRE's {e_fire}"
        );
        assert!(
            z.abs_diff(z_fire) * 100 <= z_fire,
            "{z} contacts against {z_fire}"
        );
        // From its own equilibrium: no iteration.
        let again = crate::solver::relax(&mut foam, &params);
        assert!(again.converged);
        assert_eq!(again.iterations, 0);
        // A compression step.
        foam.set_liquid_fraction(0.135).expect("φ");
        let step = crate::solver::relax(&mut foam, &params);
        assert!(step.converged, "{}", step.stop);
        assert!(crate::equilibrium::check(&foam).passes(&tol));
        assert!(
            step.contacts_added > 0 && step.contacts_removed > 0,
            "added {}, removed {}",
            step.contacts_added,
            step.contacts_removed
        );
    }

    /// A packed 1000-bubble foam relaxed in four FIRE regions reaches an equilibrium that
    /// passes every condition (A)–(D), as one region does; the regions take their own path
    /// (another step count) to it.
    #[test]
    fn a_relaxation_in_regions_reaches_a_checked_equilibrium() {
        let start = crate::generate::soft_disk_packing_in(1000, 0.2, 0.14, 1.0, 1)
            .expect("packing")
            .foam;
        let mut params = SolverParams::default();
        let mut whole = start.clone();
        let one = crate::solver::relax(&mut whole, &params);
        params.fire.region_bubbles = 250;
        let mut foam = start.clone();
        let report = crate::solver::relax(&mut foam, &params);
        assert!(one.converged && report.converged, "{}", report.stop);
        assert_ne!(report.iterations, one.iterations);
        let tol = crate::equilibrium::Tolerances::default();
        let c = crate::equilibrium::check(&foam);
        assert!(c.passes(&tol), "{:?}", c.failure(&tol));
        let (e1, e) = (
            crate::analysis::energy_per_bubble(&whole),
            crate::analysis::energy_per_bubble(&foam),
        );
        assert!(
            (e - e1).abs() < 1e-2 * e1,
            "energy per bubble {e} against {e1}"
        );
    }
}
