//! Reference values to compare with: the numbers the paper reports for disordered foams
//! (section 5), and the ordered hexagonal monodisperse foam (Figure 6a) — its analytic
//! Morse–Witten solution, Princen's exact energy, the paper's eq. (20) and the table of
//! these at six Δφ.
//!
//! The hexagonal foam: by symmetry all six forces are equal and eq. (10) gives
//! x/R = k f − f²/8 with k = (6 − √3π)/(2π), while the geometry gives
//! x/R = 1 − sqrt(φh/(φh + Δφ)), Δφ = φc − φ, φh = π/(2√3), φc = 1 − φh; then
//! ε = (3/2π)(x/R) f. The equations have no solution past x/R = 2k² (f = 4k = 0.35562,
//! Δφ ≈ 0.02937).
//!
//! ```
//! use mwfoam::reference::{hexagonal_energy, HEXAGONAL_TABLE};
//! let row = &HEXAGONAL_TABLE[3];
//! assert!((hexagonal_energy(row.dphi) / row.energy_morse_witten - 1.0).abs() < 1e-5);
//! ```

use std::f64::consts::PI;

/// The paper's jamming point as a packing fraction 1 − φc, with its uncertainty
/// (section 5: 0.843 ± 0.003).
pub const PAPER_PACKING: (f64, f64) = (0.843, 0.003);
/// The paper's exponent of ε ∝ Δφ^2.2 (Figure 6b).
pub const PAPER_EPS_EXPONENT: f64 = 2.2;
/// The paper's exponent of Z − Z_c ∝ Δφ^0.52 (Figure 7).
pub const PAPER_DZ_EXPONENT: f64 = 0.52;

/// φh = π/(2√3), the packing fraction of touching disks on a triangular lattice.
pub const PHI_H: f64 = PI / (2.0 * 1.732_050_807_568_877_2);

/// The wet limit φc = 1 − φh of the hexagonal foam (liquid fraction).
pub fn hexagonal_wet_limit() -> f64 {
    1.0 - PHI_H
}

/// k = (6 − √3π)/(2π) of x/R = k f − f²/8 (eq. 10 for six equal contacts).
fn k_hex() -> f64 {
    (6.0 - 3f64.sqrt() * PI) / (2.0 * PI)
}

/// The geometric deformation x/R = 1 − sqrt(φh/(φh + Δφ)) of the hexagonal foam.
pub fn hexagonal_x(dphi: f64) -> f64 {
    1.0 - (PHI_H / (PHI_H + dphi)).sqrt()
}

/// The analytic Morse–Witten force of the hexagonal foam at Δφ, the root of
/// x/R = k f − f²/8 (NaN past the validity limit Δφ ≈ 0.02937).
pub fn hexagonal_force(dphi: f64) -> f64 {
    let k = k_hex();
    4.0 * (k - (k * k - hexagonal_x(dphi) / 2.0).sqrt())
}

/// The analytic Morse–Witten ε = (3/2π)(x/R) f of the hexagonal foam (eq. 18 per bubble).
pub fn hexagonal_energy(dphi: f64) -> f64 {
    3.0 / (2.0 * PI) * hexagonal_x(dphi) * hexagonal_force(dphi)
}

/// Princen's exact ε of the hexagonal foam at liquid fraction φ: with c = 2√3 − π and
/// u = sqrt(2√3 φ / c), ε = (4√3 − 2cu) / (2 sqrt(π (2√3 − c u²))) − 1.
pub fn princen(phi: f64) -> f64 {
    let s3 = 3f64.sqrt();
    let c = 2.0 * s3 - PI;
    let u = (2.0 * s3 * phi / c).sqrt();
    (4.0 * s3 - 2.0 * c * u) / (2.0 * (PI * (2.0 * s3 - c * u * u)).sqrt()) - 1.0
}

/// The paper's eq. (20): ε = (3/√(2π) · Δφ/(Δφ + φh))².
pub fn eq20(dphi: f64) -> f64 {
    (3.0 / (2.0 * PI).sqrt() * dphi / (dphi + PHI_H)).powi(2)
}

/// One row of [`HEXAGONAL_TABLE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HexagonalRow {
    /// Δφ = φc − φ.
    pub dphi: f64,
    /// x/R.
    pub x: f64,
    /// The contact force f.
    pub force: f64,
    /// ε, Morse–Witten.
    pub energy_morse_witten: f64,
    /// ε, Princen (exact).
    pub energy_princen: f64,
    /// ε, eq. (20).
    pub energy_eq20: f64,
}

/// The hexagonal foam tabulated at six Δφ, to the digits given (independent of the
/// formulas above, which reproduce it).
pub const HEXAGONAL_TABLE: [HexagonalRow; 6] = [
    hex(
        0.001,
        5.508734e-04,
        0.006251,
        1.644207e-06,
        1.639469e-06,
        1.737748e-06,
    ),
    hex(
        0.002,
        1.100837e-03,
        0.012606,
        6.625696e-06,
        6.586354e-06,
        6.935707e-06,
    ),
    hex(
        0.005,
        2.745298e-03,
        0.032351,
        4.240482e-05,
        4.171456e-05,
        4.306342e-05,
    ),
    hex(
        0.010,
        5.468109e-03,
        0.068009,
        1.775589e-04,
        1.707515e-04,
        1.703802e-04,
    ),
    hex(
        0.015,
        8.168740e-03,
        0.108405,
        4.228123e-04,
        3.936631e-04,
        3.792083e-04,
    ),
    hex(
        0.020,
        1.084749e-02,
        0.156410,
        8.100918e-04,
        7.181254e-04,
        6.668945e-04,
    ),
];

const fn hex(dphi: f64, x: f64, force: f64, mw: f64, princen: f64, eq20: f64) -> HexagonalRow {
    HexagonalRow {
        dphi,
        x,
        force,
        energy_morse_witten: mw,
        energy_princen: princen,
        energy_eq20: eq20,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_formulas_reproduce_the_table() {
        let phi_c = hexagonal_wet_limit();
        assert!((phi_c - 0.0931003).abs() < 1e-7);
        assert!((k_hex() - 0.0889043).abs() < 1e-7);
        for r in HEXAGONAL_TABLE {
            let rel = |a: f64, b: f64| ((a - b) / b).abs();
            assert!(rel(hexagonal_x(r.dphi), r.x) < 1e-6, "x at {}", r.dphi);
            assert!((hexagonal_force(r.dphi) - r.force).abs() < 1e-6);
            assert!(rel(hexagonal_energy(r.dphi), r.energy_morse_witten) < 1e-5);
            assert!(rel(princen(phi_c - r.dphi), r.energy_princen) < 1e-5);
            assert!(rel(eq20(r.dphi), r.energy_eq20) < 1e-5);
        }
        // No solution past the validity limit Δφ ≈ 0.02937.
        assert!(hexagonal_force(0.0293).is_finite());
        assert!(hexagonal_force(0.03).is_nan());
    }
}
