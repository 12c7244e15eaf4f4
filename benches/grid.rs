//! Candidate-pair search: the cell list (`CellGrid::candidate_pairs`, binning included) against
//! the O(N²) reference (`brute_force_pairs`), and the skin check of `NeighbourList::update`
//! that lets a solver skip the rebuild.
//!
//! Workload: `common::random_configuration(N, SEED)`: log-normal radii (mean 1, CV 0.2),
//! uniformly random centres at packing fraction 0.85 in a square periodic box (overlapping,
//! not relaxed), cutoff R_i + R_j + 0.3 (the solvers' default skin). Throughput is N bubbles
//! per iteration, so criterion reports bubbles per second. Centres are numbered in random
//! spatial order, as generated foams are; `cell_grid_sorted` (N ≥ 1000) is the same search
//! after renumbering the bubbles in cell order, to show what memory locality is worth.
//!
//! `MWFOAM_BENCH_QUICK=1 cargo bench --bench grid` for the quick mode (N ≤ 10^4).

mod common;

use common::Clock;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use mwfoam::grid::{brute_force_pairs, CellGrid, NeighbourList};
use std::hint::black_box;

/// Margin added to R_i + R_j: the default neighbour-list skin.
const MARGIN: f64 = 0.3;

const GRID_SIZES: [usize; 9] = [10, 20, 30, 50, 100, 1_000, 10_000, 100_000, 1_000_000];
const BRUTE_SIZES: [usize; 7] = [10, 20, 30, 50, 100, 1_000, 10_000];
/// From this N on, the cell grid is also timed on the configuration renumbered in cell order.
const SORTED_FROM: usize = 1_000;

fn pair_search(c: &mut Criterion<Clock>) {
    let mut group = c.benchmark_group("pair_search");
    for n in common::sizes(&GRID_SIZES) {
        let (bx, positions, radii) = common::random_configuration(n, common::SEED);
        group.throughput(common::bubbles(n));

        let mut grid = CellGrid::new();
        let mut pairs = Vec::new();
        // Report the candidate count and the path taken once, outside the timed loop.
        let ((), t) =
            common::time_once(|| grid.candidate_pairs(&bx, &positions, &radii, MARGIN, &mut pairs));
        common::tune(&mut group, t);
        eprintln!(
            "[pair_search] N = {n}: {} candidate pairs, cells {:?}",
            pairs.len(),
            grid.cells()
        );
        group.bench_with_input(BenchmarkId::new("cell_grid", n), &n, |b, _| {
            b.iter(|| {
                grid.candidate_pairs(
                    black_box(&bx),
                    black_box(&positions),
                    black_box(&radii),
                    MARGIN,
                    &mut pairs,
                );
                black_box(pairs.len())
            })
        });

        if n >= SORTED_FROM {
            // The same configuration renumbered in cell order (spatial locality in memory).
            let r_max = radii.iter().copied().fold(0.0, f64::max);
            let (sorted_pos, sorted_radii) =
                common::sorted_by_cell(&bx, &positions, &radii, 2.0 * r_max + MARGIN);
            let mut sorted_pairs = Vec::new();
            let ((), t) = common::time_once(|| {
                grid.candidate_pairs(&bx, &sorted_pos, &sorted_radii, MARGIN, &mut sorted_pairs)
            });
            assert_eq!(sorted_pairs.len(), pairs.len());
            common::tune(&mut group, t);
            group.bench_with_input(BenchmarkId::new("cell_grid_sorted", n), &n, |b, _| {
                b.iter(|| {
                    grid.candidate_pairs(
                        black_box(&bx),
                        black_box(&sorted_pos),
                        black_box(&sorted_radii),
                        MARGIN,
                        &mut sorted_pairs,
                    );
                    black_box(sorted_pairs.len())
                })
            });
        }

        if BRUTE_SIZES.contains(&n) {
            let mut out = Vec::new();
            let ((), t) =
                common::time_once(|| brute_force_pairs(&bx, &positions, &radii, MARGIN, &mut out));
            assert_eq!(out, pairs, "brute force and cell grid disagree");
            common::tune(&mut group, t);
            group.bench_with_input(BenchmarkId::new("brute_force", n), &n, |b, _| {
                b.iter(|| {
                    brute_force_pairs(
                        black_box(&bx),
                        black_box(&positions),
                        black_box(&radii),
                        MARGIN,
                        &mut out,
                    );
                    black_box(out.len())
                })
            });
        }
    }
    group.finish();
}

/// The skip of a rebuild: `NeighbourList::update` on positions that moved by less than half
/// the skin only checks displacements (O(N), no search).
fn neighbour_list_reuse(c: &mut Criterion<Clock>) {
    let mut group = c.benchmark_group("neighbour_list");
    for n in common::sizes(&[100, 1_000, 10_000, 100_000, 1_000_000]) {
        let (bx, positions, radii) = common::random_configuration(n, common::SEED);
        group.throughput(common::bubbles(n));
        let mut list = NeighbourList::new(MARGIN);
        let (_, t) = common::time_once(|| list.update(&bx, &positions, &radii, 0.0));
        common::tune(&mut group, t);
        // Every centre moved by 0.01 R0 along x: inside the skin, so no rebuild.
        let moved: Vec<_> = positions
            .iter()
            .map(|p| *p + mwfoam::math::Vec2::new(0.01, 0.0))
            .collect();
        group.bench_with_input(BenchmarkId::new("reuse_check", n), &n, |b, _| {
            b.iter(|| black_box(list.update(black_box(&bx), black_box(&moved), &radii, 0.0)))
        });
        assert_eq!(list.rebuilds(), 1, "the reuse check rebuilt the list");
        group.bench_with_input(BenchmarkId::new("rebuild", n), &n, |b, _| {
            b.iter(|| {
                list.invalidate();
                black_box(list.update(black_box(&bx), black_box(&moved), &radii, 0.0))
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = pair_search, neighbour_list_reuse
}
criterion_main!(benches);
