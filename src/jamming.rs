//! The jamming analysis of section 5 of the paper: read-only views of swept ensembles.
//!
//! Everything here works on plain numbers (the rows of sweep tables, lists of contact
//! forces), so it is testable against synthetic data and usable on tables written by any
//! program. Nothing here prints or touches files.
//!
//! - **φc per member** ([`fit_phi_c`]): the paper's fit, "a straight line to the lowest eight
//!   points of the square root of the energy curve that were above 1e-4", extrapolated to
//!   ε = 0. Read as follows:
//!   - the threshold applies to ε itself ([`ENERGY_THRESHOLD`]). Above jamming a state
//!     relaxed to a net force of 1e-4 γ does not have ε = 0 but a noise floor of order
//!     F x ~ 1e-8 (sqrt(ε) ~ 1e-4), and the states just past the jamming point lie in a
//!     rounded crossover; a threshold of 1e-4 on sqrt(ε) would keep those noisy points;
//!   - "lowest" means nearest jamming: the [`FIT_POINTS`] points of largest φ among those
//!     with ε above the threshold. For a monotonic ε(φ) these are also the eight of lowest
//!     ε, but a 100-bubble foam has rearrangements after which ε drops, and picking by ε
//!     value would then mix points of different branches;
//!   - the points come from one branch: walking from large to small φ, every drop of ε is a
//!     rearrangement that starts a new branch, and the line goes through the points above
//!     the threshold of the first branch that has at least [`MIN_FIT_POINTS`] of them (the
//!     [`FIT_POINTS`] nearest jamming). Without this a drop just past the threshold — seen
//!     in about one 100-bubble foam in six — bends the line and throws φc off by up to 0.17;
//!   - only converged states enter ([`member_phi_c`] filters them).
//! - **Power laws with uncertainties** ([`power_law_fit`]): y = A x^β by ordinary least
//!   squares on (ln x, ln y), with the standard errors of β and ln A from the scatter of the
//!   residuals (n − 2 degrees of freedom); the error of A is A × se(ln A). The errors are
//!   statistical only: they assume independent, equally noisy points and say nothing about
//!   the choice of fit range or a curvature of the data on log–log axes.
//! - **Shift and average** ([`shift_curve`], [`bin_average`]): each member's curve is
//!   shifted by its own φc, Δφ = φc − φ, and the points of all members are averaged in bins
//!   [k w, (k + 1) w) of Δφ, w = [`BIN_WIDTH`] = 0.001 as in the paper. A bin reports the
//!   mean Δφ and mean value of its points, their standard deviation and standard error.
//!   [`fit_bins`] fits a power law through the bin means inside a [`FitRange`].
//! - **Z − Z_c per member** ([`excess_coordination`]): Z over non-rattlers minus the
//!   isostatic Z_c = 4 (1 − 1/N') of the N' non-rattlers ([`crate::analysis::coordination`]).
//!   A foam that is all rattlers has Z = Z_c = 0, so Z − Z_c = 0.
//! - **Fraction converged per φ** ([`fraction_converged`]).
//! - **Normalised contact-force distribution** ([`force_distribution`]): each state's forces
//!   divided by that state's mean force, pooled, and counted by [`crate::render::histogram`]
//!   (the one histogram of the crate) as a probability density of f/⟨f⟩.
//! - [`analyse_ensemble`] does all of it for an ensemble of sweeps.
//!
//! # Example
//! ```
//! use mwfoam::jamming::{fit_phi_c, power_law_fit};
//! // ε = (2 (0.16 − φ))² below φc = 0.16, a noise floor above.
//! let pts: Vec<(f64, f64)> = (0..=30)
//!     .map(|k| 0.18 - 0.002 * k as f64)
//!     .map(|phi| (phi, if phi < 0.16 { (2.0 * (0.16 - phi)).powi(2) } else { 1e-8 }))
//!     .collect();
//! let fit = fit_phi_c(&pts).unwrap();
//! assert!((fit.phi_c - 0.16).abs() < 1e-9);
//! let law = power_law_fit(&[(0.01, 3.0e-4), (0.02, 1.2e-3), (0.04, 4.8e-3)]).unwrap();
//! assert!((law.exponent - 2.0).abs() < 1e-9);
//! ```

use crate::math::Real;
use crate::render;

/// The threshold on ε above which points enter the φc fit (the paper's 1e-4).
pub const ENERGY_THRESHOLD: Real = 1e-4;
/// How many points (the nearest jamming with ε above the threshold) the φc line goes through.
pub const FIT_POINTS: usize = 8;
/// The fewest points for which a φc fit is reported.
pub const MIN_FIT_POINTS: usize = 3;
/// Bin width in Δφ for averaging shifted curves (the paper's 0.001).
pub const BIN_WIDTH: Real = 0.001;
/// Bins of the contact-force histogram.
pub const FORCE_BINS: usize = 30;

// ---------------------------------------------------------------------------------------
// Straight lines and power laws.
// ---------------------------------------------------------------------------------------

/// A least-squares straight line y = intercept + slope x with standard errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearFit {
    /// The slope.
    pub slope: Real,
    /// The intercept.
    pub intercept: Real,
    /// Standard error of the slope (NaN with only two points: no degree of freedom left).
    pub slope_err: Real,
    /// Standard error of the intercept (NaN with two points).
    pub intercept_err: Real,
    /// Root-mean-square residual with n − 2 degrees of freedom (NaN with two points).
    pub residual_std: Real,
    /// Points fitted.
    pub points: usize,
}

/// Ordinary least squares through the finite points. None with fewer than two finite
/// points or when all x are equal.
pub fn linear_fit(points: &[(Real, Real)]) -> Option<LinearFit> {
    let p: Vec<(Real, Real)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as Real;
    let mx = p.iter().map(|q| q.0).sum::<Real>() / n;
    let my = p.iter().map(|q| q.1).sum::<Real>() / n;
    let sxx: Real = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let sxy: Real = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    if sxx.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    if !(slope.is_finite() && intercept.is_finite()) {
        return None;
    }
    let (residual_std, slope_err, intercept_err) = if p.len() > 2 {
        let ss: Real = p
            .iter()
            .map(|q| (q.1 - intercept - slope * q.0).powi(2))
            .sum();
        let s = (ss / (n - 2.0)).sqrt();
        (s, s / sxx.sqrt(), s * (1.0 / n + mx * mx / sxx).sqrt())
    } else {
        (Real::NAN, Real::NAN, Real::NAN)
    };
    Some(LinearFit {
        slope,
        intercept,
        slope_err,
        intercept_err,
        residual_std,
        points: p.len(),
    })
}

/// A power law y = prefactor × x^exponent fitted on log–log axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerLawFit {
    /// The exponent.
    pub exponent: Real,
    /// Standard error of the exponent (NaN with two points).
    pub exponent_err: Real,
    /// The prefactor.
    pub prefactor: Real,
    /// Standard error of the prefactor, prefactor × se(ln prefactor) (NaN with two points).
    pub prefactor_err: Real,
    /// Points fitted.
    pub points: usize,
    /// Smallest x fitted.
    pub x_min: Real,
    /// Largest x fitted.
    pub x_max: Real,
}

impl PowerLawFit {
    /// prefactor × x^exponent.
    pub fn eval(&self, x: Real) -> Real {
        self.prefactor * x.powf(self.exponent)
    }

    /// `samples` points of the law, log-spaced over [x_min, x_max] (for drawing).
    pub fn curve(&self, samples: usize) -> Vec<(Real, Real)> {
        log_spaced(self.x_min, self.x_max, samples)
            .into_iter()
            .map(|x| (x, self.eval(x)))
            .collect()
    }
}

/// Fit y = A x^β by least squares on (ln x, ln y) through the points with finite, positive
/// x and y. None with fewer than two such points or all x equal.
pub fn power_law_fit(points: &[(Real, Real)]) -> Option<PowerLawFit> {
    let logs: Vec<(Real, Real)> = points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let line = linear_fit(&logs)?;
    let prefactor = line.intercept.exp();
    let x_min = logs
        .iter()
        .map(|p| p.0)
        .fold(Real::INFINITY, Real::min)
        .exp();
    let x_max = logs
        .iter()
        .map(|p| p.0)
        .fold(Real::NEG_INFINITY, Real::max)
        .exp();
    Some(PowerLawFit {
        exponent: line.slope,
        exponent_err: line.slope_err,
        prefactor,
        prefactor_err: prefactor * line.intercept_err,
        points: line.points,
        x_min,
        x_max,
    })
}

/// `n` log-spaced values from `lo` to `hi` (both > 0), ends included.
pub fn log_spaced(lo: Real, hi: Real, n: usize) -> Vec<Real> {
    if n == 0 || !(lo > 0.0 && hi > 0.0) {
        return Vec::new();
    }
    if n == 1 {
        return vec![lo];
    }
    let (a, b) = (lo.ln(), hi.ln());
    (0..n)
        .map(|k| (a + (b - a) * k as Real / (n - 1) as Real).exp())
        .collect()
}

// ---------------------------------------------------------------------------------------
// The jamming point of one sweep.
// ---------------------------------------------------------------------------------------

/// A fitted jamming point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhiCFit {
    /// Liquid fraction at which the fitted sqrt(ε) line reaches 0.
    pub phi_c: Real,
    /// Slope of sqrt(ε) ≈ intercept + slope φ.
    pub slope: Real,
    /// Intercept of that line.
    pub intercept: Real,
    /// Points the line went through (≤ [`FIT_POINTS`]).
    pub points: usize,
    /// The largest φ of those points.
    pub phi_max: Real,
    /// The smallest φ of those points.
    pub phi_min: Real,
}

impl PhiCFit {
    /// The packing fraction 1 − φc (the paper's 0.843).
    pub fn packing_fraction(&self) -> Real {
        1.0 - self.phi_c
    }
}

/// φc from a sweep's (φ, ε) points (converged states only): least-squares line
/// sqrt(ε) = a + b φ through the [`FIT_POINTS`] points of largest φ (nearest jamming) with
/// ε > [`ENERGY_THRESHOLD`] on the first branch that has at least [`MIN_FIT_POINTS`] such
/// points (a branch ends where ε drops as φ decreases: a rearrangement), and φc = −a / b.
/// None without such a branch, or when the line does not fall towards jamming (b ≥ 0 would
/// mean ε grows with the liquid fraction).
pub fn fit_phi_c(points: &[(Real, Real)]) -> Option<PhiCFit> {
    let mut pts: Vec<(Real, Real)> = points
        .iter()
        .copied()
        .filter(|&(phi, e)| phi.is_finite() && e.is_finite())
        .collect();
    // Decreasing φ; equal φ by increasing ε, so a duplicate is never a drop.
    pts.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1)));
    let mut above: Vec<(Real, Real)> = Vec::with_capacity(FIT_POINTS);
    let mut previous: Option<Real> = None;
    for &(phi, e) in &pts {
        if previous.is_some_and(|p| e < p) {
            // A rearrangement: keep the branch if it is long enough, else start again.
            if above.len() >= MIN_FIT_POINTS {
                break;
            }
            above.clear();
        }
        previous = Some(e);
        if e > ENERGY_THRESHOLD {
            above.push((phi, e));
            if above.len() == FIT_POINTS {
                break;
            }
        }
    }
    if above.len() < MIN_FIT_POINTS {
        return None;
    }
    let roots: Vec<(Real, Real)> = above.iter().map(|&(phi, e)| (phi, e.sqrt())).collect();
    let line = linear_fit(&roots)?;
    if line.slope >= 0.0 {
        return None;
    }
    Some(PhiCFit {
        phi_c: -line.intercept / line.slope,
        slope: line.slope,
        intercept: line.intercept,
        points: above.len(),
        phi_max: above[0].0,
        phi_min: above[above.len() - 1].0,
    })
}

/// One row of a sweep table, as the analysis needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// Liquid fraction φ.
    pub phi: Real,
    /// Whether every equilibrium condition held.
    pub converged: bool,
    /// ε of eq. (18) per bubble.
    pub energy_per_bubble: Real,
    /// Z over non-rattlers.
    pub z_nonrattler: Real,
    /// Z_c = 4 (1 − 1/N') of the non-rattlers.
    pub z_isostatic: Real,
}

/// Z − Z_c of one state: Z over non-rattlers minus the isostatic count of the non-rattlers.
pub fn excess_coordination(p: &SweepPoint) -> Real {
    p.z_nonrattler - p.z_isostatic
}

/// [`fit_phi_c`] through the converged points of a sweep.
pub fn member_phi_c(sweep: &[SweepPoint]) -> Option<PhiCFit> {
    let pts: Vec<(Real, Real)> = sweep
        .iter()
        .filter(|p| p.converged)
        .map(|p| (p.phi, p.energy_per_bubble))
        .collect();
    fit_phi_c(&pts)
}

/// A curve of (φ, value) shifted by its own φc: (Δφ = φc − φ, value), in the same order.
pub fn shift_curve(phi_c: Real, points: &[(Real, Real)]) -> Vec<(Real, Real)> {
    points.iter().map(|&(phi, v)| (phi_c - phi, v)).collect()
}

// ---------------------------------------------------------------------------------------
// Averaging shifted curves.
// ---------------------------------------------------------------------------------------

/// One bin [lo, hi) of Δφ with the statistics of the points that fell in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bin {
    /// Lower edge of the bin.
    pub lo: Real,
    /// Upper edge of the bin.
    pub hi: Real,
    /// Mean Δφ of the points in the bin.
    pub dphi_mean: Real,
    /// Mean value.
    pub mean: Real,
    /// Sample standard deviation of the values (0 for one point).
    pub std: Real,
    /// Standard error of the mean, std / sqrt(count).
    pub sem: Real,
    /// Points in the bin (one per member and bin when the sweep step equals the bin width).
    pub count: usize,
}

impl Bin {
    /// The centre (lo + hi) / 2.
    pub fn centre(&self) -> Real {
        0.5 * (self.lo + self.hi)
    }
}

/// Average the points (Δφ, value) of all curves in bins [k w, (k + 1) w) of Δφ, k any
/// integer (so the unjammed side Δφ < 0 is binned too). Non-finite points are skipped; empty
/// bins are not returned; bins come in increasing Δφ. The result does not depend on the order
/// of the points within a bin beyond floating-point summation order, which follows the order
/// of `curves` and of their points.
pub fn bin_average(curves: &[Vec<(Real, Real)>], width: Real) -> Vec<Bin> {
    if !(width > 0.0 && width.is_finite()) {
        return Vec::new();
    }
    let mut keyed: Vec<(i64, Real, Real)> = curves
        .iter()
        .flatten()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|&(x, y)| ((x / width).floor() as i64, x, y))
        .collect();
    // A stable sort keeps the curve order inside each bin.
    keyed.sort_by_key(|p| p.0);
    let mut bins = Vec::new();
    let mut start = 0;
    while start < keyed.len() {
        let k = keyed[start].0;
        let end = start + keyed[start..].iter().take_while(|p| p.0 == k).count();
        let group = &keyed[start..end];
        let n = group.len() as Real;
        let dphi_mean = group.iter().map(|p| p.1).sum::<Real>() / n;
        let mean = group.iter().map(|p| p.2).sum::<Real>() / n;
        let std = if group.len() > 1 {
            (group.iter().map(|p| (p.2 - mean).powi(2)).sum::<Real>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        bins.push(Bin {
            lo: k as Real * width,
            hi: (k + 1) as Real * width,
            dphi_mean,
            mean,
            std,
            sem: std / n.sqrt(),
            count: group.len(),
        });
        start = end;
    }
    bins
}

/// Which bins a power law is fitted through.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitRange {
    /// Smallest mean Δφ of a bin fitted. Default [`BIN_WIDTH`]: the first bin [0, w) is
    /// dominated by the error of each member's φc.
    pub min_dphi: Real,
    /// Largest mean Δφ of a bin fitted. Default ∞.
    pub max_dphi: Real,
    /// Bins with fewer points than this fraction of the fullest bin are left out. Default
    /// 0.5: at the largest Δφ only the members with the highest φc reach the bin, and their
    /// average is biased towards them.
    pub min_count_fraction: Real,
}

impl Default for FitRange {
    fn default() -> Self {
        Self {
            min_dphi: BIN_WIDTH,
            max_dphi: Real::INFINITY,
            min_count_fraction: 0.5,
        }
    }
}

impl FitRange {
    /// The bins inside the range (positive mean values only, as a log–log fit needs).
    pub fn select<'a>(&self, bins: &'a [Bin]) -> Vec<&'a Bin> {
        let most = bins.iter().map(|b| b.count).max().unwrap_or(0) as Real;
        bins.iter()
            .filter(|b| {
                b.dphi_mean >= self.min_dphi
                    && b.dphi_mean <= self.max_dphi
                    && b.count as Real >= self.min_count_fraction * most
                    && b.mean > 0.0
                    && b.mean.is_finite()
            })
            .collect()
    }
}

/// A power law through the means (mean Δφ, mean value) of the bins inside `range`.
pub fn fit_bins(bins: &[Bin], range: &FitRange) -> Option<PowerLawFit> {
    let pts: Vec<(Real, Real)> = range
        .select(bins)
        .iter()
        .map(|b| (b.dphi_mean, b.mean))
        .collect();
    power_law_fit(&pts)
}

// ---------------------------------------------------------------------------------------
// Convergence, forces, summary statistics.
// ---------------------------------------------------------------------------------------

/// How many members converged at one φ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvergedAt {
    /// The liquid fraction.
    pub phi: Real,
    /// Members with a state at this φ.
    pub members: usize,
    /// Of those, how many converged.
    pub converged: usize,
}

impl ConvergedAt {
    /// converged / members (0 without members).
    pub fn fraction(&self) -> Real {
        if self.members == 0 {
            0.0
        } else {
            self.converged as Real / self.members as Real
        }
    }
}

/// Per φ (in the order φ first appears, sweep by sweep), the members with a state there and
/// how many of them converged. φ values within 1e-9 of each other count as the same.
pub fn fraction_converged(sweeps: &[Vec<SweepPoint>]) -> Vec<ConvergedAt> {
    let mut out: Vec<ConvergedAt> = Vec::new();
    for sweep in sweeps {
        for p in sweep {
            if !p.phi.is_finite() {
                continue;
            }
            match out.iter_mut().find(|c| (c.phi - p.phi).abs() < 1e-9) {
                Some(c) => {
                    c.members += 1;
                    c.converged += p.converged as usize;
                }
                None => out.push(ConvergedAt {
                    phi: p.phi,
                    members: 1,
                    converged: p.converged as usize,
                }),
            }
        }
    }
    out
}

/// The normalised distribution of contact forces.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceDistribution {
    /// States that contributed (those with at least one positive force).
    pub states: usize,
    /// Forces counted.
    pub contacts: usize,
    /// (f/⟨f⟩ at the bin centre, probability density), from [`render::histogram`].
    pub density: Vec<(Real, Real)>,
}

/// The probability density of f/⟨f⟩: each state's positive, finite forces divided by that
/// state's mean force, pooled over states, in `bins` equal bins over [0, largest].
/// Normalising each state by its own mean lets states at different distances from jamming
/// share one distribution.
pub fn force_distribution(states: &[Vec<Real>], bins: usize) -> ForceDistribution {
    let mut pooled = Vec::new();
    let mut used = 0;
    for forces in states {
        let f: Vec<Real> = forces
            .iter()
            .copied()
            .filter(|f| f.is_finite() && *f > 0.0)
            .collect();
        if f.is_empty() {
            continue;
        }
        let mean = f.iter().sum::<Real>() / f.len() as Real;
        pooled.extend(f.iter().map(|x| x / mean));
        used += 1;
    }
    ForceDistribution {
        states: used,
        contacts: pooled.len(),
        density: render::histogram(&pooled, bins, false),
    }
}

/// Mean, sample standard deviation and standard error of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// The mean.
    pub mean: Real,
    /// Sample standard deviation (n − 1; 0 for one value).
    pub std: Real,
    /// std / sqrt(n).
    pub sem: Real,
    /// Values in the sample.
    pub count: usize,
}

/// [`Stats`] of the finite values; None when there are none.
pub fn stats(values: &[Real]) -> Option<Stats> {
    let v: Vec<Real> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len() as Real;
    let mean = v.iter().sum::<Real>() / n;
    let std = if v.len() > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    Some(Stats {
        mean,
        std,
        sem: std / n.sqrt(),
        count: v.len(),
    })
}

// ---------------------------------------------------------------------------------------
// The whole analysis.
// ---------------------------------------------------------------------------------------

/// The analysis of section 5 for an ensemble of sweeps.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleAnalysis {
    /// φc of every sweep, in input order (None: too few points above the threshold).
    pub phi_c: Vec<Option<PhiCFit>>,
    /// Statistics of the fitted φc (liquid fraction).
    pub phi_c_stats: Option<Stats>,
    /// ε averaged in bins of Δφ over the converged states of the members with a φc.
    pub energy_bins: Vec<Bin>,
    /// ε ∝ Δφ^β through [`Self::energy_bins`] in the fit range (paper: β = 2.2).
    pub energy_fit: Option<PowerLawFit>,
    /// Z − Z_c averaged the same way.
    pub dz_bins: Vec<Bin>,
    /// Z − Z_c ∝ Δφ^β (paper: β = 0.52).
    pub dz_fit: Option<PowerLawFit>,
    /// Fraction of members converged at every φ.
    pub converged: Vec<ConvergedAt>,
    /// The bin width in Δφ.
    pub bin_width: Real,
    /// The range of the power-law fits.
    pub range: FitRange,
}

/// φc per sweep, then ε and Z − Z_c of the converged states shifted by each sweep's own φc,
/// averaged in bins of `bin_width` and fitted by power laws inside `range`; and the fraction
/// converged per φ (over all sweeps, with or without a φc).
pub fn analyse_ensemble(
    sweeps: &[Vec<SweepPoint>],
    bin_width: Real,
    range: &FitRange,
) -> EnsembleAnalysis {
    let phi_c: Vec<Option<PhiCFit>> = sweeps.iter().map(|s| member_phi_c(s)).collect();
    let values: Vec<Real> = phi_c.iter().flatten().map(|f| f.phi_c).collect();
    let mut eps_curves = Vec::new();
    let mut dz_curves = Vec::new();
    for (sweep, fit) in sweeps.iter().zip(&phi_c) {
        let Some(fit) = fit else { continue };
        let conv: Vec<&SweepPoint> = sweep.iter().filter(|p| p.converged).collect();
        let eps: Vec<(Real, Real)> = conv.iter().map(|p| (p.phi, p.energy_per_bubble)).collect();
        let dz: Vec<(Real, Real)> = conv
            .iter()
            .map(|p| (p.phi, excess_coordination(p)))
            .collect();
        eps_curves.push(shift_curve(fit.phi_c, &eps));
        dz_curves.push(shift_curve(fit.phi_c, &dz));
    }
    let energy_bins = bin_average(&eps_curves, bin_width);
    let dz_bins = bin_average(&dz_curves, bin_width);
    EnsembleAnalysis {
        phi_c_stats: stats(&values),
        energy_fit: fit_bins(&energy_bins, range),
        dz_fit: fit_bins(&dz_bins, range),
        phi_c,
        energy_bins,
        dz_bins,
        converged: fraction_converged(sweeps),
        bin_width,
        range: *range,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn recovers_the_zero_of_an_exact_square_law() {
        // ε = (2 (0.16 − φ))², zero at φ = 0.16, plus unjammed noise and a threshold edge.
        let mut pts: Vec<(f64, f64)> = (0..=30)
            .map(|k| {
                let phi = 0.18 - 0.002 * k as f64;
                let e = if phi < 0.16 {
                    (2.0 * (0.16 - phi)).powi(2)
                } else {
                    3e-8
                };
                (phi, e)
            })
            .collect();
        pts.push((0.17, f64::NAN));
        let fit = fit_phi_c(&pts).unwrap();
        assert_eq!(fit.points, FIT_POINTS);
        assert!((fit.phi_c - 0.16).abs() < 1e-12, "{fit:?}");
        assert!((fit.packing_fraction() - 0.84).abs() < 1e-12);
        assert!((fit.slope + 2.0).abs() < 1e-9);
    }

    #[test]
    fn takes_the_points_nearest_jamming_not_the_lowest_energies() {
        // Jammed branch ε = (2 (0.16 − φ))² down to φ = 0.13, then a rearrangement drops ε to
        // 2e-4, below most of the first branch: picking by energy would mix the branches.
        let pts: Vec<(f64, f64)> = (0..=20)
            .map(|k| {
                let phi = 0.16 - 0.002 * k as f64;
                let e = if phi > 0.129 {
                    (2.0 * (0.16 - phi)).powi(2)
                } else {
                    2e-4
                };
                (phi, e)
            })
            .collect();
        let fit = fit_phi_c(&pts).unwrap();
        assert_eq!(fit.points, FIT_POINTS);
        assert!((fit.phi_c - 0.16).abs() < 1e-12, "{fit:?}");
    }

    #[test]
    fn a_rearrangement_inside_the_fit_window_starts_a_new_branch() {
        // ε = (2 (0.16 − φ))² crosses 1e-4 at φ = 0.155; below φ = `drop` a rearrangement
        // leaves ε = (2 (0.145 − φ))² + 2e-5, a second branch jamming at 0.145.
        let sweep = |drop: f64| -> Vec<(f64, f64)> {
            (0..=40)
                .map(|k| {
                    let phi = ((0.17 - 0.001 * k as f64) * 1e12).round() / 1e12;
                    let e = if phi > drop {
                        (2.0 * (0.16 - phi).max(0.0)).powi(2) + 1e-8
                    } else {
                        (2.0 * (0.145 - phi).max(0.0)).powi(2) + 2e-5
                    };
                    (phi, e)
                })
                .collect()
        };
        // Drop after φ = 0.150: the first branch has 0.155 … 0.150 above the threshold.
        let fit = fit_phi_c(&sweep(0.1495)).unwrap();
        assert_eq!(fit.points, 6, "{fit:?}");
        assert!((fit.phi_max - 0.155).abs() < 1e-12 && (fit.phi_min - 0.150).abs() < 1e-12);
        assert!((fit.phi_c - 0.16).abs() < 1e-4, "{fit:?}");
        // Drop after φ = 0.154: two points are too few, so the second branch is used, its
        // eight points nearest jamming with ε > 1e-4 (φ ≤ 0.140).
        let fit = fit_phi_c(&sweep(0.1535)).unwrap();
        assert_eq!(fit.points, 8, "{fit:?}");
        assert!((fit.phi_max - 0.140).abs() < 1e-12, "{fit:?}");
        assert!((fit.phi_c - 0.145).abs() < 2e-3, "{fit:?}");
    }

    #[test]
    fn too_few_points_or_a_rising_line_give_no_fit() {
        assert_eq!(fit_phi_c(&[(0.13, 1e-3), (0.12, 2e-3)]), None);
        assert_eq!(fit_phi_c(&[(0.15, 1e-8), (0.14, 1e-7), (0.13, 1e-6)]), None);
        assert_eq!(fit_phi_c(&[(0.12, 1e-3), (0.13, 2e-3), (0.14, 3e-3)]), None);
    }

    #[test]
    fn exact_power_law_is_recovered_with_vanishing_errors() {
        let pts: Vec<(f64, f64)> = log_spaced(1e-3, 4e-2, 12)
            .into_iter()
            .map(|x| (x, 3.5 * x.powf(2.2)))
            .chain([(0.0, 1.0), (0.01, -1.0), (f64::NAN, 1.0)])
            .collect();
        let f = power_law_fit(&pts).unwrap();
        assert_eq!(f.points, 12);
        assert!((f.exponent - 2.2).abs() < 1e-10, "{f:?}");
        assert!((f.prefactor - 3.5).abs() < 1e-8, "{f:?}");
        assert!(f.exponent_err < 1e-10 && f.prefactor_err < 1e-8, "{f:?}");
        assert!((f.x_min - 1e-3).abs() < 1e-15 && (f.x_max - 4e-2).abs() < 1e-15);
        assert!((f.eval(0.02) - 3.5 * 0.02f64.powf(2.2)).abs() < 1e-12);
    }

    #[test]
    fn standard_errors_match_the_scatter_of_repeated_noisy_fits() {
        // y = 2 x^0.52 with 5 % log-normal noise: over many samples the exponent's spread
        // must equal the mean reported standard error, and the mean exponent must be 0.52.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let xs = log_spaced(1e-3, 3e-2, 20);
        let (mut sum, mut sum2, mut err, trials) = (0.0, 0.0, 0.0, 2000);
        for _ in 0..trials {
            let pts: Vec<(f64, f64)> = xs
                .iter()
                .map(|&x| {
                    // Sum of 12 uniforms − 6: a unit-variance near-Gaussian.
                    let g: f64 = (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0;
                    (x, 2.0 * x.powf(0.52) * (0.05 * g).exp())
                })
                .collect();
            let f = power_law_fit(&pts).unwrap();
            sum += f.exponent;
            sum2 += f.exponent * f.exponent;
            err += f.exponent_err;
        }
        let n = trials as f64;
        let mean = sum / n;
        let spread = (sum2 / n - mean * mean).sqrt();
        let reported = err / n;
        assert!(
            (mean - 0.52).abs() < 3.0 * spread / n.sqrt() + 1e-4,
            "{mean}"
        );
        assert!(
            (spread / reported - 1.0).abs() < 0.1,
            "spread {spread} vs reported {reported}"
        );
    }

    #[test]
    fn linear_fit_errors_follow_the_textbook_formulas() {
        let f = linear_fit(&[(0.0, 0.0), (1.0, 1.0), (2.0, 3.0)]).unwrap();
        // slope 1.5, intercept −1/6, residuals 1/6, −1/3, 1/6: SS = 1/6, s² = 1/6.
        assert!((f.slope - 1.5).abs() < 1e-14);
        assert!((f.intercept + 1.0 / 6.0).abs() < 1e-14);
        let s = (1.0f64 / 6.0).sqrt();
        assert!((f.slope_err - s / 2f64.sqrt()).abs() < 1e-14);
        assert!((f.intercept_err - s * (1.0 / 3.0 + 1.0 / 2.0f64).sqrt()).abs() < 1e-14);
        let two = linear_fit(&[(0.0, 1.0), (1.0, 2.0)]).unwrap();
        assert!(two.slope_err.is_nan() && two.points == 2);
        assert_eq!(linear_fit(&[(1.0, 1.0), (1.0, 2.0)]), None);
        assert_eq!(linear_fit(&[(1.0, 1.0)]), None);
    }

    #[test]
    fn bins_average_points_by_their_shifted_position() {
        let curves = vec![
            vec![(0.0005, 1.0), (0.0015, 2.0), (-0.0005, 9.0)],
            vec![(0.0007, 3.0), (0.0019, 4.0), (f64::NAN, 1.0)],
            vec![(0.0031, 5.0)],
        ];
        let b = bin_average(&curves, 0.001);
        assert_eq!(b.len(), 4);
        assert_eq!((b[0].count, b[0].mean), (1, 9.0));
        assert!((b[0].lo + 0.001).abs() < 1e-15 && b[0].hi.abs() < 1e-15);
        assert_eq!((b[1].count, b[1].mean), (2, 2.0));
        assert!((b[1].dphi_mean - 0.0006).abs() < 1e-15);
        assert!((b[1].std - 2f64.sqrt()).abs() < 1e-14);
        assert!((b[1].sem - 1.0).abs() < 1e-14);
        assert_eq!((b[2].count, b[2].mean), (2, 3.0));
        assert_eq!((b[3].count, b[3].mean, b[3].std), (1, 5.0, 0.0));
        assert!((b[3].centre() - 0.0035).abs() < 1e-15);
    }

    #[test]
    fn fit_range_drops_the_first_bin_sparse_bins_and_non_positive_means() {
        let bin = |k: i64, mean: f64, count: usize| Bin {
            lo: k as f64 * 0.001,
            hi: (k + 1) as f64 * 0.001,
            dphi_mean: (k as f64 + 0.5) * 0.001,
            mean,
            std: 0.0,
            sem: 0.0,
            count,
        };
        let bins = vec![
            bin(-1, 0.0, 10),
            bin(0, 1.0, 10),
            bin(1, 2.0, 10),
            bin(2, 0.0, 10),
            bin(3, 3.0, 6),
            bin(4, 4.0, 4),
        ];
        let sel: Vec<i64> = FitRange::default()
            .select(&bins)
            .iter()
            .map(|b| (b.lo / 0.001).round() as i64)
            .collect();
        assert_eq!(sel, vec![1, 3]);
    }

    /// Synthetic members: φc_k spread around 0.157, ε = A Δφ² (exactly the law the φc fit
    /// assumes, so φc is recovered exactly), Z − Z_c = B Δφ^0.52 below φc, noise floor and
    /// all-rattler Z above; a few unconverged points with garbage values.
    fn synthetic_ensemble(members: usize) -> (Vec<Vec<SweepPoint>>, Vec<f64>) {
        let mut sweeps = Vec::new();
        let mut phics = Vec::new();
        for k in 0..members {
            // Off the φ grid (a φc on a grid point would put two points of one sweep in one bin).
            let phi_c = 0.157_37 + 0.004 * ((k as f64 * 0.618_034) % 1.0 - 0.5);
            phics.push(phi_c);
            let sweep: Vec<SweepPoint> = (0..=60)
                .map(|s| {
                    let phi = ((0.18 - 0.001 * s as f64) * 1e12).round() / 1e12;
                    let d = phi_c - phi;
                    let (e, z, zc) = if d > 0.0 {
                        (0.9 * d * d, 3.96 + 2.5 * d.powf(0.52), 3.96)
                    } else {
                        (2e-9, 0.0, 0.0)
                    };
                    let bad = (s + k) % 17 == 5;
                    SweepPoint {
                        phi,
                        converged: !bad,
                        energy_per_bubble: if bad { 7.0 } else { e },
                        z_nonrattler: if bad { 99.0 } else { z },
                        z_isostatic: zc,
                    }
                })
                .collect();
            sweeps.push(sweep);
        }
        (sweeps, phics)
    }

    #[test]
    fn ensemble_analysis_recovers_the_synthetic_exponents() {
        let (sweeps, phics) = synthetic_ensemble(40);
        let a = analyse_ensemble(&sweeps, BIN_WIDTH, &FitRange::default());
        for (fit, want) in a.phi_c.iter().zip(&phics) {
            let fit = fit.expect("every member has a φc");
            assert!((fit.phi_c - want).abs() < 1e-9, "{} vs {want}", fit.phi_c);
        }
        let s = a.phi_c_stats.unwrap();
        assert_eq!(s.count, 40);
        assert!((s.mean - 0.157).abs() < 5e-4, "{s:?}");
        let e = a.energy_fit.unwrap();
        // Binning averages Δφ² over a bin, which raises the apparent prefactor slightly at
        // small Δφ: the exponent comes out within 1 %.
        assert!((e.exponent - 2.0).abs() < 0.02, "{e:?}");
        assert!((e.prefactor - 0.9).abs() < 0.1, "{e:?}");
        let z = a.dz_fit.unwrap();
        assert!((z.exponent - 0.52).abs() < 0.01, "{z:?}");
        assert!((z.prefactor - 2.5).abs() < 0.1, "{z:?}");
        assert!(e.points >= 15, "{e:?}");
        // Every φ is present in all 40 sweeps; the bad points are counted as not converged.
        assert_eq!(a.converged.len(), 61);
        assert!(a.converged.iter().all(|c| c.members == 40));
        let total: usize = a.converged.iter().map(|c| c.converged).sum();
        let bad: usize = (0..40)
            .map(|k| (0..=60).filter(|s| (s + k) % 17 == 5).count())
            .sum();
        assert_eq!(total, 40 * 61 - bad);
        assert!((a.converged[0].phi - 0.18).abs() < 1e-12);
    }

    #[test]
    fn members_without_a_jamming_point_are_left_out_of_the_averages() {
        let (mut sweeps, _) = synthetic_ensemble(4);
        for p in sweeps[2].iter_mut() {
            p.energy_per_bubble = 1e-9;
        }
        let a = analyse_ensemble(&sweeps, BIN_WIDTH, &FitRange::default());
        assert!(a.phi_c[2].is_none());
        assert_eq!(a.phi_c_stats.unwrap().count, 3);
        assert!(a.energy_bins.iter().all(|b| b.count <= 3));
        assert_eq!(a.converged[0].members, 4);
    }

    #[test]
    fn force_distribution_is_a_normalised_density_of_f_over_mean() {
        // Two states with forces in the ratio 1:2:3, the second twice as strong: after
        // normalising each by its own mean they coincide at 0.5, 1, 1.5.
        let states = vec![
            vec![1.0, 2.0, 3.0, 0.0, f64::NAN],
            vec![2.0, 4.0, 6.0],
            vec![],
        ];
        let d = force_distribution(&states, 3);
        assert_eq!((d.states, d.contacts), (2, 6));
        // Bins of width 0.5 over [0, 1.5]: 0.5 falls in the second, 1 and 1.5 in the last.
        let w = 1.5 / 3.0;
        let counts: Vec<f64> = d.density.iter().map(|p| p.1 * w * 6.0).collect();
        assert_eq!(d.density.len(), 3);
        for (c, want) in counts.iter().zip([0.0, 2.0, 4.0]) {
            assert!((c - want).abs() < 1e-12, "{counts:?}");
        }
        assert!((d.density[1].0 - 0.75).abs() < 1e-12);
    }

    #[test]
    fn stats_and_log_spacing() {
        let s = stats(&[1.0, 2.0, 3.0, f64::NAN]).unwrap();
        assert_eq!((s.mean, s.std, s.count), (2.0, 1.0, 3));
        assert!((s.sem - 1.0 / 3f64.sqrt()).abs() < 1e-15);
        assert_eq!(stats(&[]), None);
        let x = log_spaced(1.0, 100.0, 3);
        assert!((x[1] - 10.0).abs() < 1e-12 && (x[2] - 100.0).abs() < 1e-12);
        let c = ConvergedAt {
            phi: 0.1,
            members: 4,
            converged: 3,
        };
        assert_eq!(c.fraction(), 0.75);
    }
}
