//! The jamming point φc of one sweep by the paper's fit (section 5): a straight line through
//! sqrt(ε) against φ over the lowest eight points above the threshold, extrapolated to ε = 0.
//!
//! How "the lowest eight points of sqrt(ε) above 1e-4" is read here:
//!
//! - The threshold applies to ε itself. Above jamming a state relaxed to a net force of
//!   1e-4 γ does not have ε = 0 but a noise floor of order F x ~ 1e-8 (sqrt(ε) ~ 1e-4), and
//!   the states just past the jamming point lie in a rounded crossover; a threshold of 1e-4
//!   on sqrt(ε) would keep those noisy points and spoil the line.
//! - "Lowest" means nearest jamming: the eight points of largest φ among those with
//!   ε > 1e-4. For a monotonic ε(φ) these are also the eight of lowest ε; but a sweep of a
//!   100-bubble foam has rearrangements after which ε drops, and picking by ε value would
//!   then mix points of different branches (seen in the demo: member 4 gave φc = 0.171 that
//!   way, 0.158 nearest-jamming).
//!
//! Only converged points should be passed in.
//!
//! A first cut kept in the binary; a proper analysis module comes later.

/// The threshold on ε above which points enter the fit.
pub const ENERGY_THRESHOLD: f64 = 1e-4;
/// How many points (the nearest jamming with ε above the threshold) the line goes through.
pub const FIT_POINTS: usize = 8;
/// The fewest points for which a fit is reported.
pub const MIN_FIT_POINTS: usize = 3;

/// A fitted jamming point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhiCFit {
    /// Liquid fraction at which the fitted sqrt(ε) line reaches 0.
    pub phi_c: f64,
    /// sqrt(ε) ≈ intercept + slope φ.
    pub slope: f64,
    pub intercept: f64,
    /// Points the line went through (≤ [`FIT_POINTS`]).
    pub points: usize,
}

impl PhiCFit {
    /// The packing fraction 1 − φc.
    pub fn packing_fraction(&self) -> f64 {
        1.0 - self.phi_c
    }
}

/// φc from a sweep's (φ, ε) points: least-squares line sqrt(ε) = a + b φ through the
/// [`FIT_POINTS`] points of largest φ (nearest jamming) among those with
/// ε > [`ENERGY_THRESHOLD`], and φc = −a / b. None with fewer than [`MIN_FIT_POINTS`] such points, or when the line does
/// not fall towards jamming (b ≥ 0 would mean ε grows with the liquid fraction).
pub fn fit_phi_c(points: &[(f64, f64)]) -> Option<PhiCFit> {
    let mut above: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|&(phi, e)| phi.is_finite() && e.is_finite() && e > ENERGY_THRESHOLD)
        .collect();
    above.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1)));
    above.truncate(FIT_POINTS);
    if above.len() < MIN_FIT_POINTS {
        return None;
    }
    let n = above.len() as f64;
    let mx = above.iter().map(|p| p.0).sum::<f64>() / n;
    let my = above.iter().map(|p| p.1.sqrt()).sum::<f64>() / n;
    let sxx: f64 = above.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = above.iter().map(|p| (p.0 - mx) * (p.1.sqrt() - my)).sum();
    // The points are finite, so sxx ≥ 0; all φ equal gives no line.
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    if slope >= 0.0 || !slope.is_finite() {
        return None;
    }
    Some(PhiCFit {
        phi_c: -intercept / slope,
        slope,
        intercept,
        points: above.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
        // The eight points are those nearest jamming with ε > 1e-4: φ ≤ 0.154.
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
        // The eight of largest φ with ε > 1e-4 are 0.154 ... 0.140, all on the first branch.
        assert!((fit.phi_c - 0.16).abs() < 1e-12, "{fit:?}");
    }

    #[test]
    fn too_few_points_give_no_fit() {
        assert_eq!(fit_phi_c(&[(0.13, 1e-3), (0.12, 2e-3)]), None);
        assert_eq!(fit_phi_c(&[(0.15, 1e-8), (0.14, 1e-7), (0.13, 1e-6)]), None);
    }

    #[test]
    fn rising_energy_with_phi_is_refused() {
        assert_eq!(fit_phi_c(&[(0.12, 1e-3), (0.13, 2e-3), (0.14, 3e-3)]), None);
    }
}
