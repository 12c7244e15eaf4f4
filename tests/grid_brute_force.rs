//! The neighbour search against brute force (after jax-md's neighbour-list tests):
//! `brute_force_pairs` against a naive loop over images, `CellGrid` against
//! `brute_force_pairs` on random polydisperse foams, and `NeighbourList` against
//! `brute_force_pairs` under random moves.

use std::collections::HashSet;

use mwfoam::grid::*;
use mwfoam::math::*;
use mwfoam::space::PeriodicBox;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// `n` radii, log-uniform in `[r_min, r_max]`; bubble 0 has `r_max` and bubble 1 `r_min`,
/// so the radius ratio is exactly `r_max / r_min`.
fn random_radii(rng: &mut ChaCha8Rng, n: usize, r_min: Real, r_max: Real) -> Vec<Real> {
    let (a, b) = (r_min.ln(), r_max.ln());
    let mut radii: Vec<Real> = (0..n)
        .map(|_| {
            if a == b {
                r_min
            } else {
                rng.random_range(a..b).exp()
            }
        })
        .collect();
    if n >= 2 {
        radii[0] = r_max;
        radii[1] = r_min;
    }
    radii
}

/// A box of aspect ratio `lx / ly` holding the disks `radii` at area fraction `phi`.
fn box_for(radii: &[Real], phi: Real, aspect: Real) -> PeriodicBox {
    let area: Real = radii
        .iter()
        .map(|r| std::f64::consts::PI * r * r)
        .sum::<Real>()
        / phi;
    let lx = (area * aspect).sqrt();
    PeriodicBox::new(lx, area / lx).unwrap()
}

fn random_positions(rng: &mut ChaCha8Rng, bx: &PeriodicBox, n: usize) -> Vec<Vec2> {
    (0..n)
        .map(|_| {
            Vec2::new(
                rng.random_range(0.0..bx.lx()),
                rng.random_range(0.0..bx.ly()),
            )
        })
        .collect()
}

/// Move every position by a random lattice vector with components in `-k..=k`: the same
/// foam, described by coordinates outside the box.
fn unwrap_randomly(rng: &mut ChaCha8Rng, bx: &PeriodicBox, positions: &mut [Vec2], k: i32) {
    for p in positions {
        let s = IVec2::new(rng.random_range(-k..=k), rng.random_range(-k..=k));
        *p += bx.shift_vector(s);
    }
}

/// Put every third bubble on or across an edge of the box (including coordinates exactly
/// 0, exactly L, and a hair below 0).
fn straddle_edges(rng: &mut ChaCha8Rng, bx: &PeriodicBox, positions: &mut [Vec2], radii: &[Real]) {
    for (k, (p, &r)) in positions.iter_mut().zip(radii).enumerate().step_by(3) {
        let edge = |rng: &mut ChaCha8Rng, l: Real| match rng.random_range(0..6) {
            0 => 0.0,
            1 => l,
            2 => -1e-17,
            3 => l - 1e-13,
            _ => rng.random_range(-r..r).rem_euclid(l),
        };
        match k % 3 {
            0 => p.x = edge(rng, bx.lx()),
            1 => p.y = edge(rng, bx.ly()),
            _ => {
                p.x = edge(rng, bx.lx());
                p.y = edge(rng, bx.ly());
            }
        }
    }
}

/// Every pair is `i < j`, within its cutoff (checked with a square root, independently of
/// the crate's squared test), and the list is strictly sorted by `(i, j, shift.x, shift.y)`.
fn check_pairs(
    bx: &PeriodicBox,
    positions: &[Vec2],
    radii: &[Real],
    margin: Real,
    pairs: &[CandidatePair],
) {
    for p in pairs {
        let (i, j) = (p.i as usize, p.j as usize);
        assert!(i < j, "{p:?}");
        let d = positions[j] + bx.shift_vector(p.shift) - positions[i];
        assert!(
            d.length() < radii[i] + radii[j] + margin + 1e-12,
            "{p:?} |d| = {}",
            d.length()
        );
    }
    let key = |p: &CandidatePair| (p.i, p.j, p.shift.x, p.shift.y);
    for w in pairs.windows(2) {
        assert!(
            key(&w[0]) < key(&w[1]),
            "not sorted: {:?} then {:?}",
            w[0],
            w[1]
        );
    }
}

fn assert_same_pairs(got: &[CandidatePair], want: &[CandidatePair], what: &str) {
    if got != want {
        let first = got.iter().zip(want).position(|(a, b)| a != b);
        panic!(
            "{what}: {} pairs vs {} expected; first difference at {first:?}: {:?} vs {:?}",
            got.len(),
            want.len(),
            first.map(|k| got[k]),
            first.map(|k| want[k]),
        );
    }
}

/// Runs both searches, checks they agree, and returns the pairs.
fn grid_vs_brute(
    grid: &mut CellGrid,
    bx: &PeriodicBox,
    positions: &[Vec2],
    radii: &[Real],
    margin: Real,
    what: &str,
) -> Vec<CandidatePair> {
    let mut want = Vec::new();
    brute_force_pairs(bx, positions, radii, margin, &mut want);
    // A dirty output buffer: it must be cleared.
    let mut got = vec![
        CandidatePair {
            i: 7,
            j: 3,
            shift: IVec2::new(9, 9),
        };
        5
    ];
    grid.candidate_pairs(bx, positions, radii, margin, &mut got);
    check_pairs(bx, positions, radii, margin, &want);
    assert_same_pairs(&got, &want, what);
    got
}

/// With at least 3 cells per axis every pair is reported once, with its minimum image.
fn assert_minimum_images(bx: &PeriodicBox, positions: &[Vec2], pairs: &[CandidatePair]) {
    for p in pairs {
        let (i, j) = (p.i as usize, p.j as usize);
        assert_eq!(
            p.shift,
            bx.min_image_shift(positions[i], positions[j]),
            "{p:?}"
        );
    }
    let unique: HashSet<(u32, u32)> = pairs.iter().map(|p| (p.i, p.j)).collect();
    assert_eq!(unique.len(), pairs.len());
}

/// The naive reference: every i < j, every shift in -2..=2 × -2..=2, square roots.
fn naive_pairs(
    bx: &PeriodicBox,
    positions: &[Vec2],
    radii: &[Real],
    margin: Real,
) -> Vec<CandidatePair> {
    let mut out = Vec::new();
    for i in 0..positions.len() {
        for j in i + 1..positions.len() {
            for sx in -2..=2 {
                for sy in -2..=2 {
                    let d = positions[j] + Vec2::new(sx as Real * bx.lx(), sy as Real * bx.ly())
                        - positions[i];
                    if d.length() < radii[i] + radii[j] + margin {
                        out.push(CandidatePair {
                            i: i as u32,
                            j: j as u32,
                            shift: IVec2::new(sx, sy),
                        });
                    }
                }
            }
        }
    }
    out
}

#[test]
fn brute_force_matches_a_naive_loop_over_shifts_in_tiny_boxes() {
    let mut pairs_with_two_shifts = 0;
    let mut grid = CellGrid::new();
    for seed in 0..12 {
        let mut rng = rng(seed);
        let n = rng.random_range(3..14);
        let margin = 0.1;
        let radii = random_radii(&mut rng, n, 0.3, 1.0);
        // Cutoffs are at most 2.1 <= L, and positions are inside the box, so shifts in
        // -2..=2 reach every image within a cutoff.
        let bx = PeriodicBox::new(rng.random_range(2.2..5.0), rng.random_range(2.2..5.0)).unwrap();
        let positions = random_positions(&mut rng, &bx, n);
        let naive = naive_pairs(&bx, &positions, &radii, margin);
        let mut brute = Vec::new();
        brute_force_pairs(&bx, &positions, &radii, margin, &mut brute);
        assert_same_pairs(&brute, &naive, &format!("seed {seed}"));
        let unique: HashSet<(u32, u32)> = brute.iter().map(|p| (p.i, p.j)).collect();
        pairs_with_two_shifts += brute.len() - unique.len();
        // The grid falls back to brute force here.
        grid_vs_brute(
            &mut grid,
            &bx,
            &positions,
            &radii,
            margin,
            &format!("seed {seed}"),
        );
        assert_eq!(grid.cells(), None);
    }
    assert!(
        pairs_with_two_shifts > 0,
        "the test boxes should be small enough"
    );
}

#[test]
fn a_pair_touches_through_two_images_in_a_small_box() {
    let bx = PeriodicBox::new(2.5, 10.0).unwrap();
    let positions = [Vec2::new(0.0, 5.0), Vec2::new(1.25, 5.0)];
    let radii = [1.0, 1.0];
    let mut pairs = Vec::new();
    brute_force_pairs(&bx, &positions, &radii, 0.0, &mut pairs);
    let expected = [
        CandidatePair {
            i: 0,
            j: 1,
            shift: IVec2::new(-1, 0),
        },
        CandidatePair {
            i: 0,
            j: 1,
            shift: IVec2::new(0, 0),
        },
    ];
    assert_eq!(pairs, expected);
    let mut grid = CellGrid::new();
    assert_eq!(
        grid_vs_brute(&mut grid, &bx, &positions, &radii, 0.0, "two images"),
        expected
    );
    assert_eq!(grid.cells(), None);

    // The same foam described by coordinates far outside the box: shifts follow them.
    let far = [
        positions[0] + bx.shift_vector(IVec2::new(3, -2)),
        positions[1],
    ];
    brute_force_pairs(&bx, &far, &radii, 0.0, &mut pairs);
    let shifts: Vec<IVec2> = pairs.iter().map(|p| p.shift).collect();
    assert_eq!(shifts, [IVec2::new(2, -2), IVec2::new(3, -2)]);
}

#[test]
fn degenerate_inputs_give_no_pairs() {
    let bx = PeriodicBox::new(10.0, 10.0).unwrap();
    let mut grid = CellGrid::new();
    let mut out = Vec::new();
    grid.candidate_pairs(&bx, &[], &[], 0.1, &mut out);
    assert!(out.is_empty());
    grid.candidate_pairs(&bx, &[Vec2::new(1.0, 1.0)], &[1.0], 0.1, &mut out);
    assert!(out.is_empty());
    // A margin that makes every cutoff non-positive.
    let positions = [Vec2::new(1.0, 1.0), Vec2::new(1.0, 1.0)];
    let pairs = grid_vs_brute(
        &mut grid,
        &bx,
        &positions,
        &[1.0, 1.0],
        -2.0,
        "negative cutoff",
    );
    assert!(pairs.is_empty());
}

struct Config {
    n: usize,
    aspect: Real,
    phi: Real,
    r_min: Real,
    r_max: Real,
    margin: Real,
    /// Move positions by random lattice vectors in -k..=k.
    unwrap: i32,
    straddle: bool,
    /// Whether the cell grid (rather than the brute-force fallback) should run.
    grid: bool,
}

fn run_config(grid: &mut CellGrid, seed: u64, c: &Config) {
    let mut rng = rng(seed);
    let radii = random_radii(&mut rng, c.n, c.r_min, c.r_max);
    let bx = box_for(&radii, c.phi, c.aspect);
    let mut positions = random_positions(&mut rng, &bx, c.n);
    if c.straddle {
        straddle_edges(&mut rng, &bx, &mut positions, &radii);
    }
    unwrap_randomly(&mut rng, &bx, &mut positions, c.unwrap);
    let what = format!("seed {seed}, n {}, box {:?}", c.n, bx);
    let pairs = grid_vs_brute(grid, &bx, &positions, &radii, c.margin, &what);
    assert_eq!(
        grid.cells().is_some(),
        c.grid,
        "{what}: cells {:?}",
        grid.cells()
    );
    if c.grid {
        assert_minimum_images(&bx, &positions, &pairs);
    }
    assert!(!pairs.is_empty(), "{what}");
}

#[test]
fn grid_matches_brute_force_on_random_polydisperse_foams() {
    #[rustfmt::skip]
    let configs = [
        // Square box, moderate polydispersity.
        Config { n: 400, aspect: 1.0, phi: 0.85, r_min: 0.7, r_max: 1.3, margin: 0.1, unwrap: 0, straddle: false, grid: true },
        // Rectangular, margin 0.
        Config { n: 400, aspect: 3.0, phi: 0.85, r_min: 0.7, r_max: 1.3, margin: 0.0, unwrap: 0, straddle: false, grid: true },
        // Radius ratio 10, tall box.
        Config { n: 400, aspect: 0.25, phi: 0.9, r_min: 0.2, r_max: 2.0, margin: 0.05, unwrap: 0, straddle: false, grid: true },
        // Positions outside the box and straddling its edges.
        Config { n: 300, aspect: 1.0, phi: 0.85, r_min: 0.5, r_max: 1.5, margin: 0.1, unwrap: 3, straddle: true, grid: true },
        // All of it at once, rectangular, radius ratio 10, margin 0.
        Config { n: 300, aspect: 1.7, phi: 0.8, r_min: 0.25, r_max: 2.5, margin: 0.0, unwrap: 2, straddle: true, grid: true },
        // Dilute: few bubbles per cell, the cap on the number of cells matters little.
        Config { n: 200, aspect: 1.0, phi: 0.1, r_min: 0.5, r_max: 1.5, margin: 0.2, unwrap: 1, straddle: true, grid: true },
        // Tiny foams: fallback.
        Config { n: 6, aspect: 1.0, phi: 0.85, r_min: 0.8, r_max: 1.2, margin: 0.1, unwrap: 2, straddle: true, grid: false },
        Config { n: 30, aspect: 1.0, phi: 0.9, r_min: 0.2, r_max: 2.0, margin: 0.0, unwrap: 1, straddle: true, grid: false },
    ];
    let mut grid = CellGrid::new();
    for seed in 0..5 {
        for c in &configs {
            run_config(&mut grid, 100 + seed, c);
        }
    }
}

#[test]
fn grid_matches_brute_force_for_2000_bubbles() {
    let mut grid = CellGrid::new();
    #[rustfmt::skip]
    let configs = [
        Config { n: 2000, aspect: 1.0, phi: 0.9, r_min: 0.6, r_max: 1.4, margin: 0.05, unwrap: 0, straddle: false, grid: true },
        Config { n: 2000, aspect: 2.0, phi: 0.85, r_min: 0.2, r_max: 2.0, margin: 0.1, unwrap: 4, straddle: true, grid: true },
    ];
    for (seed, c) in configs.iter().enumerate() {
        run_config(&mut grid, 7 + seed as u64, c);
        let (nx, ny) = grid.cells().unwrap();
        assert!(nx * ny >= 100, "{nx} x {ny}");
    }
}

#[test]
fn grid_falls_back_below_three_cells_and_still_matches() {
    let mut grid = CellGrid::new();
    for seed in 0..6 {
        let mut rng = rng(200 + seed);
        let n = rng.random_range(10..60);
        let margin = 0.1;
        let radii = random_radii(&mut rng, n, 0.3, 1.0);
        let cutoff = 2.0 * 1.0 + margin;
        // 2 cells wide along one axis (or just short of 3), many along the other.
        let short = if seed % 2 == 0 {
            2.0 * cutoff
        } else {
            2.99 * cutoff
        };
        let long = 8.0 * cutoff;
        let bx = if seed % 3 == 0 {
            PeriodicBox::new(short, long).unwrap()
        } else {
            PeriodicBox::new(long, short).unwrap()
        };
        let mut positions = random_positions(&mut rng, &bx, n);
        straddle_edges(&mut rng, &bx, &mut positions, &radii);
        unwrap_randomly(&mut rng, &bx, &mut positions, 2);
        grid_vs_brute(
            &mut grid,
            &bx,
            &positions,
            &radii,
            margin,
            &format!("seed {seed}"),
        );
        assert_eq!(grid.cells(), None);
    }
}

#[test]
fn grid_exactly_three_and_four_cells_wide() {
    let mut grid = CellGrid::new();
    let margin = 0.05;
    let (r_min, r_max) = (0.3, 1.0);
    let cutoff = 2.0 * r_max + margin;
    for (seed, &(kx, ky)) in [(3, 3), (4, 4), (3, 4), (4, 3), (3, 9), (11, 3)]
        .iter()
        .enumerate()
    {
        let mut rng = rng(300 + seed as u64);
        // Just above k cutoffs (the cell side keeps a 1e-9 relative slack).
        let bx = PeriodicBox::new(
            kx as Real * cutoff * (1.0 + 1e-6),
            ky as Real * cutoff * (1.0 + 1e-6),
        )
        .unwrap();
        let n = 12 * kx * ky;
        let radii = random_radii(&mut rng, n, r_min, r_max);
        let mut positions = random_positions(&mut rng, &bx, n);
        straddle_edges(&mut rng, &bx, &mut positions, &radii);
        unwrap_randomly(&mut rng, &bx, &mut positions, 1);
        let what = format!("{kx} x {ky} cells");
        let pairs = grid_vs_brute(&mut grid, &bx, &positions, &radii, margin, &what);
        assert_eq!(grid.cells(), Some((kx, ky)), "{what}");
        assert_minimum_images(&bx, &positions, &pairs);

        // Exactly k cutoffs: whichever path the slack picks, the answer is the same.
        let exact = PeriodicBox::new(kx as Real * cutoff, ky as Real * cutoff).unwrap();
        grid_vs_brute(&mut grid, &exact, &positions, &radii, margin, &what);
    }
}

#[test]
fn one_grid_reused_across_different_foams() {
    #[rustfmt::skip]
    let configs = [
        Config { n: 800, aspect: 1.0, phi: 0.85, r_min: 0.7, r_max: 1.3, margin: 0.1, unwrap: 1, straddle: true, grid: true },
        Config { n: 8, aspect: 1.0, phi: 0.85, r_min: 0.7, r_max: 1.3, margin: 0.1, unwrap: 1, straddle: true, grid: false },
        Config { n: 300, aspect: 4.0, phi: 0.85, r_min: 0.2, r_max: 2.0, margin: 0.0, unwrap: 0, straddle: false, grid: true },
        Config { n: 100, aspect: 1.0, phi: 0.5, r_min: 0.9, r_max: 1.1, margin: 0.3, unwrap: 2, straddle: true, grid: true },
    ];
    let mut grid = CellGrid::new();
    for (seed, c) in configs.iter().enumerate() {
        run_config(&mut grid, 400 + seed as u64, c);
    }
    // A fresh grid and a used one agree.
    run_config(&mut CellGrid::new(), 400, &configs[0]);
}

#[test]
fn lattice_translations_of_positions_only_relabel_shifts() {
    let mut rng = rng(500);
    let n = 500;
    let radii = random_radii(&mut rng, n, 0.5, 1.5);
    let bx = box_for(&radii, 0.85, 1.3);
    let positions = random_positions(&mut rng, &bx, n);
    let ks: Vec<IVec2> = (0..n)
        .map(|_| IVec2::new(rng.random_range(-3..=3), rng.random_range(-3..=3)))
        .collect();
    let moved: Vec<Vec2> = positions
        .iter()
        .zip(&ks)
        .map(|(&p, &k)| p + bx.shift_vector(k))
        .collect();
    let mut grid = CellGrid::new();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    grid.candidate_pairs(&bx, &positions, &radii, 0.1, &mut a);
    grid.candidate_pairs(&bx, &moved, &radii, 0.1, &mut b);
    assert_eq!(a.len(), b.len());
    for (p, q) in a.iter().zip(&b) {
        assert_eq!((p.i, p.j), (q.i, q.j));
        // p_j + k_j L + s' L − p_i − k_i L = p_j + s L − p_i.
        assert_eq!(
            q.shift,
            p.shift - ks[p.j as usize] + ks[p.i as usize],
            "{p:?}"
        );
    }
}

// ---------------------------------------------------------------- neighbour list

/// Every pair within `R_i + R_j + margin` at `positions` is in the list.
fn assert_list_covers(
    list: &NeighbourList,
    bx: &PeriodicBox,
    positions: &[Vec2],
    radii: &[Real],
    margin: Real,
    what: &str,
) {
    let mut want = Vec::new();
    brute_force_pairs(bx, positions, radii, margin, &mut want);
    let have: HashSet<CandidatePair> = list.pairs().iter().copied().collect();
    assert_eq!(have.len(), list.pairs().len(), "{what}: duplicates");
    for p in &want {
        assert!(have.contains(p), "{what}: missing {p:?}");
    }
    for p in list.pairs() {
        assert!(
            p.i < p.j && (p.j as usize) < positions.len(),
            "{what}: {p:?}"
        );
    }
}

fn random_step(rng: &mut ChaCha8Rng, max_len: Real) -> Vec2 {
    let angle = rng.random_range(0.0..std::f64::consts::TAU);
    let len = rng.random_range(0.0..max_len);
    Vec2::new(angle.cos(), angle.sin()) * len
}

#[test]
fn neighbour_list_keeps_every_pair_within_the_cutoff_under_random_moves() {
    let mut rng = rng(600);
    let n = 300;
    let radii = random_radii(&mut rng, n, 0.6, 1.4);
    let bx = box_for(&radii, 0.85, 1.0);
    let mut positions = random_positions(&mut rng, &bx, n);
    let mut list = NeighbourList::new(0.3);
    assert_eq!(list.skin(), 0.3);
    assert!(list.pairs().is_empty());
    let mut rebuilt = 0;
    let steps = 60;
    for step in 0..steps {
        // A margin that wobbles between 0 and 0.1.
        let margin = 0.05 + 0.05 * (step as Real * 0.7).sin();
        if list.update(&bx, &positions, &radii, margin) {
            rebuilt += 1;
        }
        assert_list_covers(
            &list,
            &bx,
            &positions,
            &radii,
            margin,
            &format!("step {step}"),
        );
        for p in &mut positions {
            *p += random_step(&mut rng, 0.03);
        }
    }
    assert_eq!(list.rebuilds(), rebuilt);
    assert!(rebuilt >= 2 && rebuilt <= steps / 3, "{rebuilt} rebuilds");
}

#[test]
fn neighbour_list_does_not_rebuild_while_moves_stay_inside_half_skin() {
    let mut rng = rng(700);
    let n = 400;
    let skin = 0.3;
    let margin = 0.05;
    let radii = random_radii(&mut rng, n, 0.2, 2.0);
    let bx = box_for(&radii, 0.88, 1.5);
    let built = random_positions(&mut rng, &bx, n);
    let mut list = NeighbourList::new(skin);
    assert!(list.update(&bx, &built, &radii, margin));
    assert_eq!(list.rebuilds(), 1);
    for trial in 0..15 {
        let moved: Vec<Vec2> = built
            .iter()
            .map(|&p| p + random_step(&mut rng, 0.49 * skin))
            .collect();
        assert!(!list.update(&bx, &moved, &radii, margin), "trial {trial}");
        assert_list_covers(
            &list,
            &bx,
            &moved,
            &radii,
            margin,
            &format!("trial {trial}"),
        );
    }
    assert_eq!(list.rebuilds(), 1);

    // One bubble moves just over half the skin: rebuild.
    let mut moved = built.clone();
    moved[17] += Vec2::new(0.6, 0.8) * (0.51 * skin);
    assert!(list.update(&bx, &moved, &radii, margin));
    assert_eq!(list.rebuilds(), 2);
    assert_list_covers(&list, &bx, &moved, &radii, margin, "after the big move");
    // The reference is now the new positions.
    assert!(!list.update(&bx, &moved, &radii, margin));
    moved[17] += Vec2::new(0.0, 0.4 * skin);
    assert!(!list.update(&bx, &moved, &radii, margin));
    assert_eq!(list.rebuilds(), 2);
}

#[test]
fn neighbour_list_rebuilds_when_margin_grows_or_the_box_or_bubbles_change() {
    let mut rng = rng(800);
    let n = 200;
    let skin = 0.3;
    let m0 = 0.05;
    let mut radii = random_radii(&mut rng, n, 0.5, 1.5);
    let bx = box_for(&radii, 0.85, 1.0);
    let mut positions = random_positions(&mut rng, &bx, n);
    let mut list = NeighbourList::new(skin);
    assert!(list.update(&bx, &positions, &radii, m0));

    // Margin growth within the skin is covered; beyond it is not.
    assert!(!list.update(&bx, &positions, &radii, m0 + 0.45 * skin));
    assert_list_covers(
        &list,
        &bx,
        &positions,
        &radii,
        m0 + 0.45 * skin,
        "margin +0.45 skin",
    );
    assert!(
        !list.update(&bx, &positions, &radii, 0.0),
        "a smaller margin is covered"
    );
    assert!(list.update(&bx, &positions, &radii, m0 + 1.01 * skin));
    assert_eq!(list.rebuilds(), 2);
    assert!(!list.update(&bx, &positions, &radii, m0 + 1.01 * skin));

    // Moves and margin growth add up: 2 · 0.3 skin + 0.45 skin > skin.
    let m1 = m0 + 1.01 * skin;
    positions[3] += Vec2::new(0.3 * skin, 0.0);
    assert!(!list.update(&bx, &positions, &radii, m1 + 0.35 * skin));
    assert!(list.update(&bx, &positions, &radii, m1 + 0.45 * skin));
    assert_eq!(list.rebuilds(), 3);

    let m = m1 + 0.45 * skin;
    // Box change.
    let bigger = bx.scaled(1.01);
    assert!(list.update(&bigger, &positions, &radii, m));
    assert_eq!(list.rebuilds(), 4);
    assert!(!list.update(&bigger, &positions, &radii, m));
    // Explicit invalidation.
    list.invalidate();
    assert!(list.update(&bigger, &positions, &radii, m));
    assert_eq!(list.rebuilds(), 5);
    // Fewer bubbles.
    assert!(list.update(&bigger, &positions[..n - 1], &radii[..n - 1], m));
    assert_eq!(list.rebuilds(), 6);
    assert_list_covers(
        &list,
        &bigger,
        &positions[..n - 1],
        &radii[..n - 1],
        m,
        "n - 1",
    );
    // Changed radii.
    assert!(!list.update(&bigger, &positions[..n - 1], &radii[..n - 1], m));
    radii[5] *= 1.5;
    assert!(list.update(&bigger, &positions[..n - 1], &radii[..n - 1], m));
    assert_eq!(list.rebuilds(), 7);
    assert_list_covers(
        &list,
        &bigger,
        &positions[..n - 1],
        &radii[..n - 1],
        m,
        "radii",
    );
}

#[test]
fn neighbour_list_follows_re_wrapped_positions_without_rebuilding() {
    let mut rng = rng(900);
    let n = 300;
    let skin = 0.3;
    let margin = 0.1;
    let radii = random_radii(&mut rng, n, 0.5, 1.5);
    let bx = box_for(&radii, 0.85, 0.7);
    let mut built = random_positions(&mut rng, &bx, n);
    straddle_edges(&mut rng, &bx, &mut built, &radii);
    unwrap_randomly(&mut rng, &bx, &mut built, 2);
    let mut list = NeighbourList::new(skin);
    assert!(list.update(&bx, &built, &radii, margin));
    for round in 0..6 {
        let mut moved: Vec<Vec2> = built
            .iter()
            .map(|&p| bx.wrap(p + random_step(&mut rng, 0.45 * skin)))
            .collect();
        if round % 2 == 1 {
            unwrap_randomly(&mut rng, &bx, &mut moved, 3);
        }
        assert!(!list.update(&bx, &moved, &radii, margin), "round {round}");
        assert_list_covers(
            &list,
            &bx,
            &moved,
            &radii,
            margin,
            &format!("round {round}"),
        );
        check_pairs(&bx, &moved, &radii, margin + 2.0 * skin, list.pairs());
    }
    assert_eq!(list.rebuilds(), 1);
}

#[test]
fn neighbour_list_in_a_tiny_box_keeps_pairs_with_two_shifts() {
    let mut rng = rng(1000);
    let n = 5;
    let skin = 0.3;
    let margin = 0.0;
    let radii = vec![1.0; n];
    let bx = PeriodicBox::new(2.6, 3.1).unwrap();
    let mut positions = random_positions(&mut rng, &bx, n);
    let mut list = NeighbourList::new(skin);
    let mut doubles = 0;
    for step in 0..40 {
        list.update(&bx, &positions, &radii, margin);
        assert_list_covers(
            &list,
            &bx,
            &positions,
            &radii,
            margin,
            &format!("step {step}"),
        );
        let unique: HashSet<(u32, u32)> = list.pairs().iter().map(|p| (p.i, p.j)).collect();
        doubles += list.pairs().len() - unique.len();
        for p in &mut positions {
            *p += random_step(&mut rng, 0.05);
        }
    }
    assert!(doubles > 0);
    assert!(list.rebuilds() > 1 && list.rebuilds() < 40);
}

#[test]
#[should_panic(expected = "skin")]
fn a_negative_skin_is_refused() {
    let _ = NeighbourList::new(-0.1);
}
