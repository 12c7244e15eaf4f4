//! Neighbour search: which pairs of bubbles, and which periodic images, can touch.
//!
//! Bubbles `i < j` form a *candidate pair* with image shift `s` when
//!
//! ```text
//! |d| < R_i + R_j + margin,    d = bx.displacement(c_i, c_j, s) = c_j + (s.x Lx, s.y Ly) − c_i
//! ```
//!
//! ([`PeriodicBox::displacement`]). The `margin` lets callers catch pairs that are about to
//! touch (eq. 17 creates contacts between nearby bubbles). Shifts always refer to the
//! positions *as given*: the solvers do not wrap centres during a solve, and any finite
//! coordinates are accepted. A bubble touching its own image (a box narrower than a
//! bubble) is never reported: pairs have `i < j`.
//!
//! Three tools, all returning pairs sorted by `(i, j, shift.x, shift.y)` so the output is
//! deterministic:
//!
//! * [`brute_force_pairs`] tries every pair and every image that can be within reach.
//!   O(N²): the reference the others are tested against, and the fallback for tiny foams.
//!   In a box smaller than about two cutoffs, a pair may appear with two (or more) shifts.
//! * [`CellGrid`], a cell list. Every centre is wrapped into the box
//!   ([`PeriodicBox::wrap`]) and binned (a counting sort) into an `nx × ny` grid of cells
//!   whose sides are at least the largest cutoff `2 R_max + margin`. A pair within its
//!   cutoff then sits in the same or in adjacent cells, counting across the periodic
//!   edges, so each bubble only looks at the 3 × 3 block of cells around its own. The
//!   shift `s_w` between the wrapped copies (±1 where the block crosses an edge) is turned
//!   back into the shift for the given positions, `s = s_w + o_i − o_j`, where
//!   `o = bx.min_image_shift(c, bx.wrap(c))` is the lattice offset that wrapping removed
//!   (so no coordinate is rounded here). The distance test itself is the one of
//!   [`brute_force_pairs`], on the given positions, so both return the same set bit for
//!   bit. Cost O(N) for a foam at fixed density; buffers are kept between calls.
//!   With at least 3 cells per axis the cutoff is below L/3, so a pair within its cutoff
//!   has exactly one such image, the minimum image, and appears once.
//! * [`NeighbourList`], a Verlet list with a *skin* (jax-md's `dr_threshold`, HOOMD's
//!   `r_buff`): the cell grid is run with cutoff `margin + skin`, and the list is reused
//!   until `2 · max displacement since the build + (margin − margin at build) > skin`.
//!   Two centres approach each other by at most the sum of their displacements, so until
//!   then every pair within `R_i + R_j + margin` is still in the list.
//!
//! [`cell_order`] lists the bubbles cell by cell (row-major cells of a given side): a foam
//! renumbered in that order keeps neighbours close in memory, which is what the solvers'
//! per-contact and per-bubble loops need at 10⁵ bubbles and more.
//!
//! # Fallback
//! If fewer than 3 cells of side ≥ cutoff fit along either axis (a box side below about
//! three cutoffs), the 3 × 3 block would visit a cell twice and a pair could touch through
//! two images, so [`CellGrid::candidate_pairs`] calls [`brute_force_pairs`] instead. That
//! only happens for tiny foams, where O(N²) is cheap. [`CellGrid::cells`] tells which
//! path the last call took.
//!
//! # Robustness
//! The cell side gets a small slack (relative `1e-9`, plus a few ulps of the largest
//! coordinate) so that rounding in the wrap cannot push a pair just inside its cutoff out
//! of the 3 × 3 block; and the number of cells is capped at `4 N + 16` (larger cells are
//! still correct) so that a dilute foam in a huge box does not allocate an empty grid.

use crate::math::{IVec2, Real, Vec2};
use crate::space::PeriodicBox;

/// The bubbles in cell order: wrapped centres binned into row-major cells of side at least
/// `side` (at least one cell per axis), and within a cell by index. Deterministic; a
/// permutation of 0..N for [`crate::foam::Foam::renumbered`].
pub fn cell_order(bx: &PeriodicBox, positions: &[Vec2], side: Real) -> Vec<u32> {
    let nx = (bx.lx() / side).floor().max(1.0) as usize;
    let ny = (bx.ly() / side).floor().max(1.0) as usize;
    // The grid's own binning: a counting sort by cell, stable in the index.
    let mut grid = CellGrid::new();
    grid.bin(bx, positions, nx, ny);
    grid.members
}

/// A pair that may interact: bubble `i` and the image `shift` of bubble `j`, `i < j`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CandidatePair {
    /// The first bubble.
    pub i: u32,
    /// The second bubble (i < j).
    pub j: u32,
    /// The image of bubble j (box periods).
    pub shift: IVec2,
}

/// The largest number of bubbles the neighbour search accepts (cell indices are `u32`).
pub const MAX_BUBBLES: usize = (u32::MAX / 8) as usize;

/// Relative slack on the cell side, see the module docs.
const CELL_SLACK: Real = 1e-9;

/// The sort key of the output order `(i, j, shift.x, shift.y)` (`IVec2` has no `Ord`).
fn pair_key(p: &CandidatePair) -> (u32, u32, i32, i32) {
    (p.i, p.j, p.shift.x, p.shift.y)
}

/// The one distance test used by every search: squared distance first, no square root.
#[inline]
fn within(bx: &PeriodicBox, a: Vec2, b: Vec2, s: IVec2, cutoff: Real) -> bool {
    cutoff > 0.0 && bx.displacement(a, b, s).length_squared() < cutoff * cutoff
}

fn check_inputs(positions: &[Vec2], radii: &[Real], margin: Real) {
    assert_eq!(
        positions.len(),
        radii.len(),
        "neighbour search: {} positions but {} radii",
        positions.len(),
        radii.len()
    );
    assert!(
        positions.len() <= MAX_BUBBLES,
        "neighbour search: {} bubbles, at most {MAX_BUBBLES} supported",
        positions.len()
    );
    assert!(
        margin.is_finite(),
        "neighbour search: margin {margin} is not finite"
    );
}

/// All pairs `(i < j, shift)` with `|bx.displacement(p_i, p_j, shift)| < R_i + R_j + margin`,
/// over **all** periodic images (in a small box a pair may appear with two different
/// shifts). The output is sorted by `(i, j, shift.x, shift.y)`; `out` is cleared first.
///
/// O(N²) (times the number of images within reach): the reference for [`CellGrid`] and
/// its fallback for tiny foams.
///
/// # Panics
/// If `positions` and `radii` differ in length, `margin` is not finite, or there are more
/// than [`MAX_BUBBLES`] bubbles.
pub fn brute_force_pairs(
    bx: &PeriodicBox,
    positions: &[Vec2],
    radii: &[Real],
    margin: Real,
    out: &mut Vec<CandidatePair>,
) {
    check_inputs(positions, radii, margin);
    out.clear();
    for (i, (&pi, &ri)) in positions.iter().zip(radii).enumerate() {
        for (j, (&pj, &rj)) in positions.iter().zip(radii).enumerate().skip(i + 1) {
            let cutoff = ri + rj + margin;
            if cutoff.is_nan() || cutoff <= 0.0 {
                continue;
            }
            // The minimum image has |d.x| <= Lx/2, so an image within the cutoff is at
            // most ceil(cutoff / Lx) lattice steps away from it (same along y).
            let s0 = bx.min_image_shift(pi, pj);
            let kx = (cutoff / bx.lx()).ceil() as i32;
            let ky = (cutoff / bx.ly()).ceil() as i32;
            // Ascending sx, then sy: the output comes out sorted.
            for sx in s0.x - kx..=s0.x + kx {
                for sy in s0.y - ky..=s0.y + ky {
                    let s = IVec2::new(sx, sy);
                    if within(bx, pi, pj, s, cutoff) {
                        out.push(CandidatePair {
                            i: i as u32,
                            j: j as u32,
                            shift: s,
                        });
                    }
                }
            }
        }
    }
}

/// Number of cells per axis for cells of side at least `side_min`, or `None` if fewer
/// than 3 fit along either axis. At most `cap` cells in all (halving the larger count).
fn grid_dims(lx: Real, ly: Real, side_min: Real, cap: usize) -> Option<(usize, usize)> {
    debug_assert!(cap >= 9);
    let count = |l: Real| -> usize {
        let c = (l / side_min).floor();
        if c >= cap as Real {
            cap
        } else if c >= 0.0 {
            c as usize
        } else {
            0 // NaN
        }
    };
    let (mut nx, mut ny) = (count(lx), count(ly));
    if nx < 3 || ny < 3 {
        return None;
    }
    while nx.saturating_mul(ny) > cap {
        if nx >= ny {
            nx = (nx / 2).max(3);
        } else {
            ny = (ny / 2).max(3);
        }
    }
    Some((nx, ny))
}

/// The cell `d ∈ {−1, 0, 1}` steps from cell `c` on an axis of `n` cells, and the image
/// shift along that axis when the step crosses the periodic edge.
#[inline]
fn neighbour_cell(c: usize, d: i32, n: usize) -> (usize, i32) {
    match d {
        -1 if c == 0 => (n - 1, -1),
        -1 => (c - 1, 0),
        1 if c + 1 == n => (0, 1),
        1 => (c + 1, 0),
        _ => (c, 0),
    }
}

/// A cell list with periodic wrap (see the module docs). Returns the same pairs, in the
/// same order, as [`brute_force_pairs`]. Keep one around: its buffers are reused.
///
/// ```
/// use mwfoam::grid::CellGrid;
/// use mwfoam::math::Vec2;
/// use mwfoam::space::PeriodicBox;
///
/// let bx = PeriodicBox::new(10.0, 10.0).unwrap();
/// let positions = [Vec2::new(0.5, 5.0), Vec2::new(9.8, 5.0), Vec2::new(5.0, 5.0)];
/// let radii = [1.0, 1.0, 1.0];
/// let mut grid = CellGrid::new();
/// let mut pairs = Vec::new();
/// grid.candidate_pairs(&bx, &positions, &radii, 0.1, &mut pairs);
/// // Bubbles 0 and 1 are 0.7 apart across the edge x = 0: bubble 1's image at x = -0.2.
/// assert_eq!(pairs.len(), 1);
/// assert_eq!((pairs[0].i, pairs[0].j, pairs[0].shift.x, pairs[0].shift.y), (0, 1, -1, 0));
/// assert_eq!(grid.cells(), Some((4, 4)));
/// ```
#[derive(Debug, Clone, Default)]
pub struct CellGrid {
    /// Cells per axis of the last call; `None` if it fell back to brute force.
    dims: Option<(usize, usize)>,
    /// `bx.wrap(p)` for every position.
    wrapped: Vec<Vec2>,
    /// `o` with `wrapped ≈ p − shift_vector(o)`: `bx.min_image_shift(p, wrapped)`.
    offsets: Vec<IVec2>,
    /// Cell index `cy · nx + cx` of every bubble.
    cell_of: Vec<u32>,
    /// CSR: the bubbles of cell `c` are `members[cell_start[c]..cell_start[c + 1]]`,
    /// in increasing index order.
    cell_start: Vec<u32>,
    members: Vec<u32>,
}

impl CellGrid {
    /// An empty grid (built by the first query).
    pub fn new() -> Self {
        Self::default()
    }

    /// Cells per axis `(nx, ny)` used by the last [`candidate_pairs`](Self::candidate_pairs)
    /// call, or `None` if it fell back to [`brute_force_pairs`] (or found nothing to search).
    pub fn cells(&self) -> Option<(usize, usize)> {
        self.dims
    }

    /// All pairs `(i < j, shift)` with `|bx.displacement(p_i, p_j, shift)| < R_i + R_j + margin`,
    /// sorted by `(i, j, shift.x, shift.y)`; `out` is cleared first. Same set and order as
    /// [`brute_force_pairs`].
    ///
    /// Reuses its allocations. The cell side is at least the largest cutoff
    /// `2 R_max + margin`; if that gives fewer than 3 cells along either axis, this
    /// **falls back to [`brute_force_pairs`]** (O(N²), tiny foams only). Otherwise every
    /// pair appears once, with its minimum-image shift. Positions may lie anywhere (finite).
    ///
    /// # Panics
    /// As [`brute_force_pairs`].
    pub fn candidate_pairs(
        &mut self,
        bx: &PeriodicBox,
        positions: &[Vec2],
        radii: &[Real],
        margin: Real,
        out: &mut Vec<CandidatePair>,
    ) {
        check_inputs(positions, radii, margin);
        out.clear();
        self.dims = None;
        let n = positions.len();
        if n < 2 {
            return;
        }
        let r_max = radii.iter().copied().fold(0.0, Real::max);
        let cutoff = 2.0 * r_max + margin;
        if cutoff.is_nan() || cutoff <= 0.0 {
            return; // no pair can be within a non-positive cutoff
        }

        let coord_scale = positions
            .iter()
            .fold(bx.lx().max(bx.ly()), |m, p| m.max(p.x.abs()).max(p.y.abs()));
        let side_min = cutoff * (1.0 + CELL_SLACK) + 16.0 * Real::EPSILON * coord_scale;
        let Some((nx, ny)) = grid_dims(bx.lx(), bx.ly(), side_min, 4 * n + 16) else {
            brute_force_pairs(bx, positions, radii, margin, out);
            return;
        };
        self.dims = Some((nx, ny));
        self.bin(bx, positions, nx, ny);

        for (i, (&pi, &ri)) in positions.iter().zip(radii).enumerate() {
            let oi = self.offsets[i];
            let c = self.cell_of[i] as usize;
            let (cx, cy) = (c % nx, c / nx);
            let start = out.len();
            for dy in -1..=1 {
                let (ncy, swy) = neighbour_cell(cy, dy, ny);
                for dx in -1..=1 {
                    let (ncx, swx) = neighbour_cell(cx, dx, nx);
                    let cell = ncy * nx + ncx;
                    let range = self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize;
                    let members = &self.members[range];
                    // Members are in increasing order: skip those with j <= i.
                    let first = members.partition_point(|&m| m as usize <= i);
                    for &j in &members[first..] {
                        let ju = j as usize;
                        let s = IVec2::new(swx, swy) + oi - self.offsets[ju];
                        if within(bx, pi, positions[ju], s, ri + radii[ju] + margin) {
                            out.push(CandidatePair {
                                i: i as u32,
                                j,
                                shift: s,
                            });
                        }
                    }
                }
            }
            out[start..].sort_unstable_by_key(pair_key);
        }
    }

    /// Wrap every position and bin it (counting sort into `cell_start` / `members`).
    fn bin(&mut self, bx: &PeriodicBox, positions: &[Vec2], nx: usize, ny: usize) {
        let n = positions.len();
        let ncell = nx * ny;
        let inv_x = nx as Real / bx.lx();
        let inv_y = ny as Real / bx.ly();
        self.wrapped.clear();
        self.offsets.clear();
        self.cell_of.clear();
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for &p in positions {
            let w = bx.wrap(p);
            self.wrapped.push(w);
            self.offsets.push(bx.min_image_shift(p, w));
            // w is in [0, L): truncation is floor; `min` guards round-off at the far edge.
            let cx = ((w.x * inv_x) as usize).min(nx - 1);
            let cy = ((w.y * inv_y) as usize).min(ny - 1);
            let c = cy * nx + cx;
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        // Fill, using cell_start[c] as the cursor of cell c; afterwards cell_start[c]
        // holds the end of cell c, so shift it back by one cell.
        self.members.clear();
        self.members.resize(n, 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.cell_start[c as usize];
            self.members[*slot as usize] = i as u32;
            *slot += 1;
        }
        for c in (1..=ncell).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
    }
}

/// A Verlet-style neighbour list with a skin: holds a superset of the pairs within
/// `R_i + R_j + margin`, rebuilt (through a [`CellGrid`], cutoff `margin + skin`) only when
/// something moved more than half the skin, or the margin grew. See the module docs.
///
/// Between rebuilds, [`pairs`](Self::pairs) keeps referring to the positions passed to the
/// last [`update`](Self::update): if a caller re-wraps a centre into the box, the shifts of
/// its pairs are relabelled (no rebuild needed).
#[derive(Debug, Clone)]
pub struct NeighbourList {
    skin: Real,
    grid: CellGrid,
    pairs: Vec<CandidatePair>,
    /// Box of the last build; `None` before the first build or after `invalidate`.
    box_at_build: Option<PeriodicBox>,
    margin_at_build: Real,
    /// Positions and radii at the last build.
    reference: Vec<Vec2>,
    radii_at_build: Vec<Real>,
    /// Per bubble, `min_image_shift(reference, positions)` that the shifts in `pairs`
    /// currently account for (zero right after a build).
    images: Vec<IVec2>,
    /// Scratch for the next `images`.
    images_now: Vec<IVec2>,
    rebuilds: usize,
}

impl NeighbourList {
    /// A list with the given skin, in units of R0 (e.g. 0.3).
    ///
    /// # Panics
    /// If `skin` is negative or not finite.
    pub fn new(skin: Real) -> Self {
        assert!(
            skin.is_finite() && skin >= 0.0,
            "neighbour list: skin must be finite and >= 0, got {skin}"
        );
        Self {
            skin,
            grid: CellGrid::new(),
            pairs: Vec::new(),
            box_at_build: None,
            margin_at_build: 0.0,
            reference: Vec::new(),
            radii_at_build: Vec::new(),
            images: Vec::new(),
            images_now: Vec::new(),
            rebuilds: 0,
        }
    }

    /// The skin (R0 units).
    pub fn skin(&self) -> Real {
        self.skin
    }

    /// Ensure [`pairs`](Self::pairs) contains every pair with `|d| < R_i + R_j + margin` at
    /// the current positions. Rebuilds (with cutoff `margin + skin`) only if
    /// `2 · max displacement since the build + (margin − margin at build) > skin`, or the
    /// number of bubbles, the radii or the box changed, or after [`invalidate`](Self::invalidate).
    /// Displacements are minimum-image ([`PeriodicBox::min_image`]). Returns true if it rebuilt.
    ///
    /// # Panics
    /// As [`brute_force_pairs`].
    pub fn update(
        &mut self,
        bx: &PeriodicBox,
        positions: &[Vec2],
        radii: &[Real],
        margin: Real,
    ) -> bool {
        check_inputs(positions, radii, margin);
        if self.still_valid(bx, positions, radii, margin) {
            return false;
        }
        self.grid
            .candidate_pairs(bx, positions, radii, margin + self.skin, &mut self.pairs);
        self.box_at_build = Some(*bx);
        self.margin_at_build = margin;
        self.reference.clear();
        self.reference.extend_from_slice(positions);
        self.radii_at_build.clear();
        self.radii_at_build.extend_from_slice(radii);
        self.images.clear();
        self.images.resize(positions.len(), IVec2::ZERO);
        self.images_now.clear();
        self.images_now.resize(positions.len(), IVec2::ZERO);
        self.rebuilds += 1;
        true
    }

    /// True if the list still covers `margin` at `positions`; relabels shifts of re-wrapped
    /// bubbles on the way.
    fn still_valid(
        &mut self,
        bx: &PeriodicBox,
        positions: &[Vec2],
        radii: &[Real],
        margin: Real,
    ) -> bool {
        if self.box_at_build != Some(*bx)
            || positions.len() != self.reference.len()
            || radii != self.radii_at_build.as_slice()
        {
            return false;
        }
        // Rebuild iff 2 max|Δ| + (margin − margin_at_build) > skin, i.e. iff some
        // |Δ| > budget / 2.
        let budget = self.skin - (margin - self.margin_at_build);
        if budget.is_nan() || budget < 0.0 {
            return false;
        }
        let half_sq = 0.25 * budget * budget;
        // A centre that moved less than a quarter of the box along both axes has minimum
        // image shift 0 (|Δ/L| ≤ 1/4 rounds to 0) and displacement Δ itself: the common
        // case, without the two divisions and roundings of `min_image_shift`.
        let (quarter_x, quarter_y) = (0.25 * bx.lx(), 0.25 * bx.ly());
        let mut reimaged = false;
        for (i, (&old, &new)) in self.reference.iter().zip(positions).enumerate() {
            let d = new - old;
            let (t, moved_sq) = if d.x.abs() <= quarter_x && d.y.abs() <= quarter_y {
                (IVec2::ZERO, d.length_squared())
            } else {
                let t = bx.min_image_shift(old, new);
                (t, bx.displacement(old, new, t).length_squared())
            };
            if moved_sq > half_sq {
                return false;
            }
            self.images_now[i] = t;
            reimaged |= t != self.images[i];
        }
        if reimaged {
            // new ≈ reference − shift_vector(t): the shift that reached j from i for the
            // reference positions gains t_j − t_i. Adding the same vector to every shift of
            // a pair (i, j) keeps the (i, j, shift) order.
            for p in &mut self.pairs {
                let (i, j) = (p.i as usize, p.j as usize);
                p.shift +=
                    (self.images_now[j] - self.images[j]) - (self.images_now[i] - self.images[i]);
            }
            std::mem::swap(&mut self.images, &mut self.images_now);
        }
        true
    }

    /// Force a rebuild at the next [`update`](Self::update) (e.g. after a box rescale).
    pub fn invalidate(&mut self) {
        self.box_at_build = None;
    }

    /// A superset of the pairs within `R_i + R_j + margin` (callers filter), sorted by
    /// `(i, j, shift.x, shift.y)`. Empty before the first [`update`](Self::update).
    pub fn pairs(&self) -> &[CandidatePair] {
        &self.pairs
    }

    /// How many rebuilds so far.
    pub fn rebuilds(&self) -> usize {
        self.rebuilds
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bx(lx: Real, ly: Real) -> PeriodicBox {
        PeriodicBox::new(lx, ly).unwrap()
    }

    #[test]
    fn within_is_strict_and_refuses_non_positive_cutoffs() {
        let b = bx(10.0, 10.0);
        let a = Vec2::new(1.0, 1.0);
        let c = Vec2::new(3.0, 1.0);
        assert!(within(&b, a, c, IVec2::ZERO, 2.0 + 1e-12));
        assert!(!within(&b, a, c, IVec2::ZERO, 2.0));
        assert!(!within(&b, a, a, IVec2::ZERO, 0.0));
        assert!(!within(&b, a, a, IVec2::ZERO, -1.0));
        assert!(within(&b, a, Vec2::new(10.5, 1.0), IVec2::new(-1, 0), 1.0));
    }

    #[test]
    fn grid_dims_needs_three_cells_and_respects_the_cap() {
        assert_eq!(grid_dims(3.0, 3.0, 1.0, 100), Some((3, 3)));
        assert_eq!(grid_dims(2.999, 3.0, 1.0, 100), None);
        assert_eq!(grid_dims(10.0, 2.0, 1.0, 100), None);
        assert_eq!(grid_dims(4.5, 12.2, 1.0, 100), Some((4, 12)));
        // Cap: the larger count is halved until the total fits; never below 3.
        let (nx, ny) = grid_dims(1000.0, 1000.0, 1.0, 100).unwrap();
        assert!(nx * ny <= 100 && nx >= 3 && ny >= 3, "{nx} {ny}");
        let (nx, ny) = grid_dims(3.5, 1e12, 1.0, 64).unwrap();
        assert!(nx == 3 && nx * ny <= 64 && ny >= 3, "{nx} {ny}");
        assert_eq!(grid_dims(Real::NAN, 3.0, 1.0, 100), None);
        assert_eq!(grid_dims(5.0, 5.0, Real::INFINITY, 100), None);
    }

    #[test]
    fn neighbour_cell_wraps_with_the_right_shift() {
        assert_eq!(neighbour_cell(0, -1, 3), (2, -1));
        assert_eq!(neighbour_cell(2, 1, 3), (0, 1));
        assert_eq!(neighbour_cell(1, -1, 3), (0, 0));
        assert_eq!(neighbour_cell(1, 1, 3), (2, 0));
        assert_eq!(neighbour_cell(1, 0, 3), (1, 0));
    }

    #[test]
    fn binning_is_a_counting_sort_of_wrapped_positions() {
        let b = bx(4.0, 3.0);
        let positions = [
            Vec2::new(-0.5, 0.5), // wraps to (3.5, 0.5): cell (3, 0)
            Vec2::new(0.5, 0.5),  // cell (0, 0)
            Vec2::new(8.2, -0.1), // wraps to (0.2, 2.9): cell (0, 2)
            Vec2::new(3.9, 0.1),  // cell (3, 0)
        ];
        let mut g = CellGrid::new();
        g.bin(&b, &positions, 4, 3);
        assert_eq!(g.cell_of, vec![3, 0, 8, 3]);
        assert_eq!(g.cell_start.len(), 13);
        assert_eq!(&g.cell_start[..5], &[0, 1, 1, 1, 3]);
        assert_eq!(g.cell_start[8..], [3, 4, 4, 4, 4]);
        assert_eq!(g.members, vec![1, 0, 3, 2]);
        for (p, (w, o)) in positions.iter().zip(g.wrapped.iter().zip(&g.offsets)) {
            assert!((*w - (*p - b.shift_vector(*o))).length() < 1e-12);
        }
        assert_eq!(g.offsets[2], IVec2::new(2, -1));
    }

    #[test]
    fn cell_order_lists_wrapped_cells_row_by_row() {
        let b = bx(4.0, 3.0);
        let positions = [
            Vec2::new(-0.5, 0.5), // wraps to (3.5, 0.5): cell (3, 0)
            Vec2::new(0.5, 0.5),  // cell (0, 0)
            Vec2::new(8.2, -0.1), // wraps to (0.2, 2.9): cell (0, 2)
            Vec2::new(3.9, 0.1),  // cell (3, 0), after bubble 0 by index
            Vec2::new(1.2, 1.5),  // cell (1, 1)
        ];
        assert_eq!(cell_order(&b, &positions, 1.0), vec![1, 0, 3, 4, 2]);
        // Cells larger than the box: one cell, the order of the indices.
        assert_eq!(cell_order(&b, &positions, 10.0), vec![0, 1, 2, 3, 4]);
    }
}
