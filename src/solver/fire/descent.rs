//! The `lbfgs` scheme's first phase: L-BFGS descent of the energy of the solved forces.
//!
//! At fixed centres the forces minimise E(F) = ½ FᵀAF − Σ_c Q_c F_c³/3 − bᵀF over F ≥ 0
//! (`solver::forces`: eqs. 7, 10 and 11). At the minimum (AF − QF² = b on every contact) its
//! negative is
//!
//!   U(x) = ½ Σ_c b_c F_c − Σ_c Q_c F_c³ / 6,  b_c = R_i + R_j − d_c,
//!
//! and by the envelope theorem its gradient is that of −E at fixed F:
//!
//!   ∇_b U = −N_b − a_b,
//!
//! N the net force of eq. (13) and a the change of ½ FᵀAF at fixed F as the contact
//! directions turn (A depends on them through g, eq. 2): for slot s of bubble b,
//! ∂(½ FᵀAF)/∂θ_s = −(R_b/2π) Σ_{t≠s} g′(θ_s − θ_t) F_s F_t, and θ_s turns by t_s/d_s per
//! unit displacement of the partner and by −t_s/d_s per unit displacement of b (t_s the unit
//! direction u_s turned by +90°). The Morse–Witten equilibrium N = 0 is therefore not the
//! minimum of U (the problem is not exactly variational: docs/physics.md, Reference 4), but
//! in a jammed foam |a| is about 1e-3 γ where |N| starts near 0.2 γ.
//!
//! The descent is L-BFGS (Nocedal 1980, memory [`MEMORY`]) with an Armijo backtracking line
//! search on U, no bubble moving more than [`MAX_MOVE`] in a step. An energy that must
//! decrease carries a rearrangement through its unstable stretch, where FIRE's power test
//! restarts the motion. It is skipped where the start already has |∇U| ≤ |a| (largest
//! values): a start near a Morse–Witten equilibrium, which FIRE finishes directly. Otherwise
//! it runs to the minimum of U (|∇U| ≤ [`DEEP`] |a|), until no backtracking step lowers U (U
//! is then known only to the accuracy of the force solves), or until the largest net force
//! is within FIRE's limit. FIRE then relaxes to N = 0, and the full check judges the result,
//! as for every scheme (BENCHMARKS.md, "The lbfgs scheme").

use super::{active_changes, active_changes_sorted, net_forces, ForceState, THREADS_MIN_BUBBLES};
use crate::contacts::ContactStore;
use crate::math::{Real, Vec2};
use crate::morse_witten::{direction_angle, quadratic_coefficient};
use crate::solver::{stop_asked, Control, Progress, SchemeOutcome};
use std::f64::consts::PI;

/// Correction pairs kept by L-BFGS.
const MEMORY: usize = 10;
/// Largest displacement of one bubble in one step (R0).
const MAX_MOVE: Real = 0.02;
/// Halvings of a step before the line search gives up.
const HALVINGS: usize = 8;
/// The descent ends once |∇U| is this share of |a| (largest values): the minimum of U,
/// beyond which descending further does not bring N = 0 closer.
const DEEP: Real = 0.1;
/// Bubbles per task of the turning term on the thread team.
const BUBBLES_PER_RUN: usize = 1024;
/// Armijo constant: a step must lower U by this share of its first-order prediction.
const ARMIJO: Real = 1e-4;

/// U of the module docs for the solved candidates `cs` (forces ≤ 0 are not contacts).
pub(super) fn energy(cs: &ContactStore, radii: &[Real]) -> Real {
    let mut u = 0.0;
    for c in 0..cs.len() {
        let f = cs.force[c];
        if f <= 0.0 {
            continue;
        }
        let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
        let q =
            quadratic_coefficient(radii[i], radii[j]) + quadratic_coefficient(radii[j], radii[i]);
        let b = radii[i] + radii[j] - cs.distance[c];
        u += 0.5 * b * f - q * f * f * f / 6.0;
    }
    u
}

/// ∇U = −N − a of the module docs into `grad`, with `net` the net forces of eq. (13) of the
/// same store (indexed for `net.len()` bubbles). The turning term is computed per slot, then
/// gathered per bubble: each bubble's entries come from its own slots and their twins, in
/// slot order, on one thread or on the team alike, so the bits do not depend on the thread
/// count.
pub(super) fn gradient(cs: &ContactStore, radii: &[Real], net: &[Vec2], grad: &mut Vec<Vec2>) {
    let n = net.len();
    let parallel = n >= THREADS_MIN_BUBBLES;
    // w_s = (∂(½ FᵀAF)/∂θ_s) t_s / d_s for every slot s, so that a_b = Σ_s (w_twin − w_s) over
    // the slots s of b and their twins at the partners; computed for runs of BUBBLES_PER_RUN
    // bubbles, whose slots are contiguous.
    let turning_of = |run: usize| -> Vec<Vec2> {
        let bubbles = run * BUBBLES_PER_RUN..((run + 1) * BUBBLES_PER_RUN).min(n);
        let mut out = Vec::new();
        // The contacts (F > 0) among the bubble's slots: angle, direction, force.
        let mut active: Vec<(Real, Vec2, Real)> = Vec::new();
        let mut dtheta: Vec<Real> = Vec::new();
        for b in bubbles {
            let slots = cs.slots_of(b);
            let scale = radii[b] / (2.0 * PI);
            active.clear();
            active.extend(slots.clone().filter_map(|s| {
                let f = cs.force[cs.slot_contact(s)];
                let u = cs.slot_direction(s);
                (f > 0.0).then(|| (direction_angle(u), u, f))
            }));
            // D_k = ∂(½ FᵀAF)/∂θ_k = −(R_b/2π) Σ_l g′(θ_k − θ_l) F_k F_l; g′ is odd, so each
            // pair is computed once and enters its two slots with opposite signs.
            dtheta.clear();
            dtheta.resize(active.len(), 0.0);
            for k in 0..active.len() {
                let (theta, us, fs) = active[k];
                for l in k + 1..active.len() {
                    let (theta_t, ut, ft) = active[l];
                    // g′(Δ) = sign(sin Δ) (π − |Δ|) cos Δ − ½ sin Δ, |Δ| folded into [0, π].
                    let mut delta = (theta - theta_t).abs();
                    if delta > PI {
                        delta = 2.0 * PI - delta;
                    }
                    let (cos, sin) = (us.dot(ut), ut.perp_dot(us));
                    let term = scale * (sin.signum() * (PI - delta) * cos - 0.5 * sin) * fs * ft;
                    dtheta[k] -= term;
                    dtheta[l] += term;
                }
            }
            let mut k = 0;
            for s in slots {
                let c = cs.slot_contact(s);
                if cs.force[c] <= 0.0 {
                    out.push(Vec2::ZERO);
                    continue;
                }
                out.push(dtheta[k] * active[k].1.perp() / cs.distance[c]);
                k += 1;
            }
        }
        out
    };
    let runs = n.div_ceil(BUBBLES_PER_RUN);
    let per_run: Vec<Vec<Vec2>> = if parallel {
        crate::team::collect(runs, turning_of)
    } else {
        (0..runs).map(turning_of).collect()
    };
    let turning: Vec<Vec2> = per_run.concat();
    let gather = |b: usize, out: &mut Vec2| {
        let mut a = Vec2::ZERO;
        for s in cs.slots_of(b) {
            let [si, sj] = cs.slots_of_contact(cs.slot_contact(s));
            let twin = if si == s { sj } else { si };
            a += turning[twin] - turning[s];
        }
        *out = -net[b] - a;
    };
    grad.clear();
    grad.resize(n, Vec2::ZERO);
    if parallel {
        crate::team::for_each_mut(grad, gather);
    } else {
        for (b, out) in grad.iter_mut().enumerate() {
            gather(b, out);
        }
    }
}

/// Σ a_k · b_k, in four interleaved partial sums (independent additions, which a single
/// running sum would chain one after the other), added in a fixed order.
fn dot(a: &[Vec2], b: &[Vec2]) -> Real {
    let mut lanes = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (a4.remainder(), b4.remainder());
    for (x, y) in a4.zip(b4) {
        for k in 0..4 {
            lanes[k] += x[k].x * y[k].x + x[k].y * y[k].y;
        }
    }
    let tail: Real = ra.iter().zip(rb).map(|(x, y)| x.dot(*y)).sum();
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + tail
}

/// The largest |v_k| (the square root of the largest |v_k|², the same number).
fn largest(v: &[Vec2]) -> Real {
    let mut lanes = [0.0 as Real; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for x in chunks {
        for k in 0..4 {
            lanes[k] = lanes[k].max(x[k].length_squared());
        }
    }
    let tail = rest.iter().map(|x| x.length_squared()).fold(0.0, Real::max);
    lanes.into_iter().fold(tail, Real::max).sqrt()
}

/// How [`descend`] ended.
pub(super) enum Descent {
    /// FIRE takes over from the state reached.
    Done,
    /// The observer asked to stop.
    Interrupted,
}

/// L-BFGS on U from `pos` with the solved candidates `cand` (module docs), advancing both
/// and counting each force solve as an iteration in `outcome`, within `max_iterations`.
/// `tight` is the force-solve tolerance wherever the state is judged, `limit` FIRE's net
/// force limit for the current mean force.
#[allow(clippy::too_many_arguments)]
pub(super) fn descend(
    state: &mut ForceState,
    pos: &mut Vec<Vec2>,
    cand: &mut ContactStore,
    outcome: &mut SchemeOutcome,
    max_iterations: usize,
    tight: Real,
    reuse_blocks: bool,
    limit: impl Fn(&ContactStore) -> Real,
    observe: &mut dyn FnMut(&Progress) -> Control,
) -> Descent {
    let n = pos.len();
    let parallel = n >= THREADS_MIN_BUBBLES;
    let mut net = Vec::with_capacity(n);
    let mut grad = Vec::with_capacity(n);
    net_forces(cand, n, &mut net);
    gradient(cand, &state.radii, &net, &mut grad);
    let mut u = energy(cand, &state.radii);
    // (s, y, 1/sᵀy) of the last MEMORY accepted steps, oldest first.
    let mut history: Vec<(Vec<Vec2>, Vec<Vec2>, Real)> = Vec::with_capacity(MEMORY);
    // Buffers kept from step to step: the next s and y (the oldest pair's once the history
    // is full), the direction and the trial centres.
    let (mut s, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let (mut d, mut trial) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut trial_net = Vec::with_capacity(n);
    let mut trial_grad = Vec::with_capacity(n);
    let start = outcome.iterations;
    while outcome.iterations < max_iterations {
        let fmax = largest(&net);
        if stop_asked(observe, outcome.iterations, fmax) {
            return Descent::Interrupted;
        }
        let gmax = largest(&grad);
        let amax = net
            .iter()
            .zip(&grad)
            .map(|(f, g)| (*f + *g).length_squared())
            .fold(0.0, Real::max)
            .sqrt();
        let close = if outcome.iterations == start {
            gmax <= amax
        } else {
            gmax <= DEEP * amax
        };
        if !gmax.is_finite() || close || fmax <= limit(cand) {
            return Descent::Done;
        }
        // The force error must stay far below the gradient that steers (as for FIRE's net
        // force, `super::relax`).
        state.settings.tolerance = (1e-2 * gmax).clamp(tight, 1e-4);
        state.block_budget = if reuse_blocks && state.settings.tolerance > tight {
            state.settings.tolerance
        } else {
            0.0
        };
        lbfgs_direction(&history, &grad, &mut d);
        let mut slope = dot(&d, &grad);
        if slope >= 0.0 || slope.is_nan() {
            history.clear();
            d.clear();
            d.extend(grad.iter().map(|g| -*g));
            slope = dot(&d, &grad);
        }
        let mut step = (MAX_MOVE / largest(&d)).min(1.0);
        let mut accepted = None;
        for _ in 0..HALVINGS {
            if outcome.iterations >= max_iterations {
                break;
            }
            trial.clear();
            trial.extend(pos.iter().zip(&d).map(|(p, v)| *p + step * *v));
            outcome.iterations += 1;
            // A failed solve (the step asks for more than eq. 10 can give) is a step too long.
            if let Ok(next) = state.evaluate(&trial, cand) {
                let u1 = energy(&next, &state.radii);
                if u1 <= u + ARMIJO * step * slope {
                    net_forces(&next, n, &mut trial_net);
                    gradient(&next, &state.radii, &trial_net, &mut trial_grad);
                    accepted = Some((next, u1));
                    break;
                }
            }
            step *= 0.5;
        }
        let Some((next, u1)) = accepted else {
            return Descent::Done;
        };
        s.clear();
        s.extend(trial.iter().zip(pos.iter()).map(|(a, b)| *a - *b));
        y.clear();
        y.extend(trial_grad.iter().zip(&grad).map(|(a, b)| *a - *b));
        let sy = dot(&s, &y);
        if sy > 0.0 {
            let spare = if history.len() == MEMORY {
                let (old_s, old_y, _) = history.remove(0);
                (old_s, old_y)
            } else {
                (Vec::with_capacity(n), Vec::with_capacity(n))
            };
            history.push((
                std::mem::replace(&mut s, spare.0),
                std::mem::replace(&mut y, spare.1),
                1.0 / sy,
            ));
        }
        outcome.contact_changes += if parallel {
            active_changes_sorted(cand, &next)
        } else {
            active_changes(cand, &next)
        };
        std::mem::swap(pos, &mut trial);
        *cand = next;
        u = u1;
        std::mem::swap(&mut net, &mut trial_net);
        std::mem::swap(&mut grad, &mut trial_grad);
    }
    Descent::Done
}

/// `d` = −H g by the two-loop recursion over `history`, H₀ = (sᵀy / yᵀy) I of the newest
/// pair (−g without history).
fn lbfgs_direction(history: &[(Vec<Vec2>, Vec<Vec2>, Real)], grad: &[Vec2], d: &mut Vec<Vec2>) {
    d.clear();
    d.extend_from_slice(grad);
    let mut alphas = [0.0; MEMORY];
    for ((s, y, rho), a) in history.iter().rev().zip(alphas.iter_mut()) {
        *a = rho * dot(s, d);
        for (qi, yi) in d.iter_mut().zip(y) {
            *qi -= *a * *yi;
        }
    }
    if let Some((s, y, _)) = history.last() {
        let gamma = dot(s, y) / dot(y, y);
        for qi in d.iter_mut() {
            *qi *= gamma;
        }
    }
    for ((s, y, rho), a) in history.iter().zip(alphas[..history.len()].iter().rev()) {
        let b = rho * dot(y, d);
        for (qi, si) in d.iter_mut().zip(s) {
            *qi += (a - b) * *si;
        }
    }
    for qi in d.iter_mut() {
        *qi = -*qi;
    }
}

#[cfg(test)]
mod tests {
    use super::super::initial_forces;
    use super::*;
    use crate::solver::SolverParams;

    /// A 200-bubble packing at φ = 0.14 with its forces solved to 1e-13, and its force state.
    fn solved_packing() -> (Vec<Vec2>, ContactStore, ForceState) {
        let foam = crate::generate::soft_disk_packing_in(200, 0.2, 0.14, 1.0, 1)
            .expect("packing")
            .foam;
        let mut state = ForceState::new(&foam, SolverParams::default().skin);
        state.settings.tolerance = 1e-13;
        let pos = foam.positions().to_vec();
        let cand = state
            .evaluate(&pos, &initial_forces(&foam))
            .expect("force solve");
        (pos, cand, state)
    }

    /// (U(x + h v) − U(x − h v)) / 2h equals ∇U · v for a fixed direction v to the accuracy
    /// of the difference quotient, while −N · v differs by the turning term a.
    #[test]
    fn the_gradient_of_u_is_its_finite_difference_and_not_minus_the_net_force() {
        let (pos, cand, mut state) = solved_packing();
        let n = pos.len();
        let mut net = Vec::new();
        let mut grad = Vec::new();
        net_forces(&cand, n, &mut net);
        gradient(&cand, &state.radii, &net, &mut grad);
        let v: Vec<Vec2> = (0..n)
            .map(|b| Vec2::new((b as Real * 1.3).sin(), (b as Real * 0.7).cos()))
            .collect();
        let h = 1e-6;
        let mut u_at = |sign: Real| {
            let p: Vec<Vec2> = pos
                .iter()
                .zip(&v)
                .map(|(x, d)| *x + sign * h * *d)
                .collect();
            let c = state.evaluate(&p, &cand).expect("force solve");
            energy(&c, &state.radii)
        };
        let difference = (u_at(1.0) - u_at(-1.0)) / (2.0 * h);
        let slope = dot(&grad, &v);
        let minus_net: Real = -dot(&net, &v);
        assert!(
            (difference - slope).abs() < 1e-6 * slope.abs(),
            "finite difference {difference:e}, ∇U · v {slope:e}"
        );
        assert!(
            (minus_net - slope).abs() > 1e-4 * slope.abs(),
            "−N · v {minus_net:e} is ∇U · v {slope:e}: the turning term is not exercised"
        );
    }

    /// The gradient on the thread team (a foam of at least `THREADS_MIN_BUBBLES`) has the
    /// bits of the one computed on one thread.
    #[test]
    fn the_gradient_on_the_team_has_the_bits_of_one_thread() {
        let foam = super::super::tests::perturbed_team_lattice();
        let pos = foam.positions().to_vec();
        let mut state = ForceState::new(&foam, SolverParams::default().skin);
        let cand = state
            .evaluate(&pos, &initial_forces(&foam))
            .expect("force solve");
        let mut net = Vec::new();
        net_forces(&cand, pos.len(), &mut net);
        let on = |threads: usize| {
            let mut grad = Vec::new();
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| gradient(&cand, &state.radii, &net, &mut grad));
            grad.iter()
                .flat_map(|g| [g.x.to_bits(), g.y.to_bits()])
                .collect::<Vec<u64>>()
        };
        let one = on(1);
        assert!(one.iter().any(|&b| b != 0));
        assert!(on(2) == one, "different bits on two threads");
    }
}
