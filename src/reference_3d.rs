//! The ordered 3D foams to compare with: fcc and bcc lattices of equal bubbles (R = R0 = 1,
//! γ = 1), solved from the 3D laws ([`crate::morse_witten_3d`]) and the lattice geometry
//! alone (docs/physics-3d.md, "Reference 6").
//!
//! By symmetry every contact force of a lattice is the same f, so eq. (25) is
//! x = (f/4π)(A − ln f), A = ln 8π − 5/6 + 4π S, with S = Σ G over the angles between one
//! contact direction and the others. The geometry gives x = 1 − [(1 − φc)/(1 − φc + Δφ)]^(1/3)
//! (Δφ = φc − φ; the centre distance scales with the cube root of the volume per bubble).
//! Then ε = Z (f x/2 − f²/16π)/4π and, from the virial, Π = Z f d (1 − φ)/(6 V_b) with
//! d = 2(1 − x) and V_b = 4π/3. x(f) is largest at f* = exp(A − 1); past its Δφ the lattice
//! has no solution (the validity limit).
//!
//! ```
//! use mwfoam::reference_3d::{CubicLattice, FCC_TABLE};
//! let row = &FCC_TABLE[3];
//! let state = CubicLattice::Fcc.solve(row.dphi).expect("within the validity limit");
//! assert!((state.force / row.force - 1.0).abs() < 1e-4);
//! ```

use crate::math::{Mat3, Real, Vec3};
use crate::morse_witten_3d::{
    contact_energy, energy_per_bubble, green_between, self_deformation, virial_stress,
};
use std::f64::consts::PI;

/// A cubic lattice of equal bubbles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CubicLattice {
    /// Face-centred cubic: 12 contacts, along the permutations of (±1, ±1, 0)/√2.
    Fcc,
    /// Body-centred cubic: 8 contacts, along (±1, ±1, ±1)/√3.
    Bcc,
}

/// A lattice's equilibrium at one Δφ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeState {
    /// The indentation x of each bubble at each contact (R0).
    pub x: Real,
    /// The contact force f (γR0).
    pub force: Real,
    /// The osmotic pressure Π (γ/R0), from the virial.
    pub pressure: Real,
    /// The excess energy per bubble ε = ΔE/(4π R0² γ).
    pub energy: Real,
}

impl CubicLattice {
    /// The unit vectors from a bubble's centre to its contacts.
    pub fn contact_directions(self) -> Vec<Vec3> {
        let signs = [-1.0, 1.0];
        let mut out = Vec::new();
        match self {
            CubicLattice::Fcc => {
                for zero_axis in 0..3 {
                    for a in signs {
                        for b in signs {
                            let mut v = [0.0; 3];
                            let axes = (0..3).filter(|&axis| axis != zero_axis);
                            for (axis, value) in axes.zip([a, b]) {
                                v[axis] = value;
                            }
                            out.push(Vec3::from_array(v) / 2f64.sqrt());
                        }
                    }
                }
            }
            CubicLattice::Bcc => {
                for a in signs {
                    for b in signs {
                        for c in signs {
                            out.push(Vec3::new(a, b, c) / 3f64.sqrt());
                        }
                    }
                }
            }
        }
        out
    }

    /// The wet limit φc: the liquid fraction at which equal spheres on the lattice touch,
    /// 1 − π/(3√2) (fcc) or 1 − π√3/8 (bcc).
    pub fn wet_limit(self) -> Real {
        match self {
            CubicLattice::Fcc => 1.0 - PI / (3.0 * 2f64.sqrt()),
            CubicLattice::Bcc => 1.0 - PI * 3f64.sqrt() / 8.0,
        }
    }

    /// S = Σ_{k≠j} G(Δθ_jk), seen from one contact j (the same for every j by symmetry).
    pub fn green_sum(self) -> Real {
        let directions = self.contact_directions();
        let j = directions[0];
        directions[1..].iter().map(|&k| green_between(j, k)).sum()
    }

    /// A = ln 8π − 5/6 + 4π S of x = (f/4π)(A − ln f).
    fn a(self) -> Real {
        (8.0 * PI).ln() - 5.0 / 6.0 + 4.0 * PI * self.green_sum()
    }

    /// The lattice's law x(f): eq. (23) for an equal partner plus f S, eq. (25).
    pub fn x_of_force(self, f: Real) -> Real {
        lattice_law(f, self.green_sum())
    }

    /// The force f* = exp(A − 1) at which x(f) is largest.
    pub fn turning_force(self) -> Real {
        (self.a() - 1.0).exp()
    }

    /// The geometric indentation x = 1 − [(1 − φc)/(1 − φc + Δφ)]^(1/3).
    pub fn geometric_x(self, dphi: Real) -> Real {
        let packing = 1.0 - self.wet_limit();
        1.0 - (packing / (packing + dphi)).cbrt()
    }

    /// The largest Δφ with a solution: where the geometric x reaches x(f*).
    pub fn validity_limit(self) -> Real {
        let x_star = self.x_of_force(self.turning_force());
        let packing = 1.0 - self.wet_limit();
        packing * ((1.0 - x_star).powi(-3) - 1.0)
    }

    /// The equilibrium at Δφ ≥ 0 on the branch f ≤ f*, or `None` past the validity limit.
    /// Bisection on the increasing part of x(f), to the last bits.
    pub fn solve(self, dphi: Real) -> Option<LatticeState> {
        let x = self.geometric_x(dphi);
        let green_sum = self.green_sum();
        let (mut lo, mut hi) = (0.0, self.turning_force());
        if x > lattice_law(hi, green_sum) {
            return None;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if lattice_law(mid, green_sum) < x {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let force = 0.5 * (lo + hi);
        let z = self.contact_directions().len() as Real;
        let sigma = self.stress(dphi, x, force);
        Some(LatticeState {
            x,
            force,
            pressure: (sigma.x_axis.x + sigma.y_axis.y + sigma.z_axis.z) / 3.0,
            energy: energy_per_bubble(z * contact_energy(force, x)),
        })
    }

    /// The virial stress of the lattice at indentation x and force f: one bubble's share of
    /// its contacts (half of each, centres 2(1 − x) apart) over its share of the box,
    /// V_b/(1 − φ) with V_b = 4π/3.
    pub fn stress(self, dphi: Real, x: Real, force: Real) -> Mat3 {
        let packing = 1.0 - self.wet_limit() + dphi;
        let distance = 2.0 * (1.0 - x);
        let contacts = self
            .contact_directions()
            .into_iter()
            .map(|u| (u * distance, 0.5 * force));
        virial_stress(contacts, 4.0 * PI / 3.0 / packing)
    }
}

/// x(f) = eq. (23) for an equal partner + f S, with S = Σ G of the other contacts.
fn lattice_law(f: Real, green_sum: Real) -> Real {
    self_deformation(f, 1.0, 1.0) + f * green_sum
}

/// One row of [`FCC_TABLE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FccRow {
    /// Δφ = φc − φ.
    pub dphi: Real,
    /// x/R0.
    pub x: Real,
    /// The contact force f.
    pub force: Real,
    /// Π R0/γ.
    pub pressure: Real,
    /// ε.
    pub energy: Real,
}

const fn fcc(dphi: Real, x: Real, force: Real, pressure: Real, energy: Real) -> FccRow {
    FccRow {
        dphi,
        x,
        force,
        pressure,
        energy,
    }
}

/// The fcc foam tabulated at six Δφ, to the digits given (computed independently of this
/// module; [`CubicLattice::solve`] reproduces it).
pub const FCC_TABLE: [FccRow; 6] = [
    fcc(0.001, 0.000450, 7.4081e-4, 5.2430e-4, 1.487e-7),
    fcc(0.002, 0.000899, 1.6546e-3, 1.1721e-3, 6.580e-7),
    fcc(0.005, 0.002241, 4.9068e-3, 3.4852e-3, 4.792e-6),
    fcc(0.010, 0.004461, 1.1466e-2, 8.1802e-3, 2.193e-5),
    fcc(0.020, 0.008844, 2.7743e-2, 1.9969e-2, 1.025e-4),
    fcc(0.030, 0.013151, 4.7707e-2, 3.4639e-2, 2.563e-4),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// The angles (degrees, rounded) between one contact direction and the others, counted.
    fn angle_counts(lattice: CubicLattice) -> Vec<(i64, usize)> {
        let d = lattice.contact_directions();
        let mut counts: Vec<(i64, usize)> = Vec::new();
        for k in &d[1..] {
            let deg = (d[0].dot(*k).clamp(-1.0, 1.0).acos().to_degrees() * 100.0).round() as i64;
            match counts.iter_mut().find(|(a, _)| *a == deg) {
                Some((_, n)) => *n += 1,
                None => counts.push((deg, 1)),
            }
        }
        counts.sort();
        counts
    }

    #[test]
    fn the_lattices_have_their_contact_angles_and_wet_limits() {
        assert_eq!(
            angle_counts(CubicLattice::Fcc),
            [(6000, 4), (9000, 2), (12000, 4), (18000, 1)]
        );
        assert_eq!(
            angle_counts(CubicLattice::Bcc),
            [(7053, 3), (10947, 3), (18000, 1)]
        );
        for lattice in [CubicLattice::Fcc, CubicLattice::Bcc] {
            let d = lattice.contact_directions();
            for (i, u) in d.iter().enumerate() {
                assert!((u.length() - 1.0).abs() < 1e-15);
                assert!(d[i + 1..].iter().all(|v| (*u - *v).length() > 0.5));
                assert!(d.iter().any(|v| (*u + *v).length() < 1e-15), "no opposite");
            }
        }
        assert!((CubicLattice::Fcc.wet_limit() - 0.25952).abs() < 5e-6);
        assert!((CubicLattice::Bcc.wet_limit() - 0.31983).abs() < 5e-6);
    }

    #[test]
    fn the_fcc_solution_reproduces_the_table() {
        assert!((CubicLattice::Fcc.green_sum() + 0.156723).abs() < 5e-7);
        assert!((CubicLattice::Fcc.a() - 0.4214).abs() < 5e-5);
        let rel = |a: Real, b: Real| (a / b - 1.0).abs();
        for row in FCC_TABLE {
            let s = CubicLattice::Fcc.solve(row.dphi).unwrap();
            assert!((s.x - row.x).abs() < 5e-7, "x at {}", row.dphi);
            assert!(
                rel(s.force, row.force) < 1e-4,
                "f at {}: {}",
                row.dphi,
                s.force
            );
            assert!(
                rel(s.pressure, row.pressure) < 1e-4,
                "Π at {}: {}",
                row.dphi,
                s.pressure
            );
            assert!(
                rel(s.energy, row.energy) < 1e-3,
                "ε at {}: {}",
                row.dphi,
                s.energy
            );
            assert!((CubicLattice::Fcc.x_of_force(s.force) - s.x).abs() < 1e-15);
        }
    }

    #[test]
    fn the_validity_limit_is_where_the_law_turns() {
        let fcc = CubicLattice::Fcc;
        assert!((fcc.turning_force() - 0.5607).abs() < 5e-5);
        assert!((fcc.x_of_force(fcc.turning_force()) - 0.04462).abs() < 5e-6);
        assert!((fcc.validity_limit() - 0.1087).abs() < 5e-5);
        for lattice in [CubicLattice::Fcc, CubicLattice::Bcc] {
            let limit = lattice.validity_limit();
            assert!(lattice.solve(0.999 * limit).is_some());
            assert!(lattice.solve(1.001 * limit).is_none());
        }
    }

    #[test]
    fn the_lattice_stress_is_isotropic_with_the_virial_pressure() {
        // Cubic symmetry makes σ = Π 1; Π = Z f d (1 − φ) / (6 V_b).
        for lattice in [CubicLattice::Fcc, CubicLattice::Bcc] {
            let dphi = 0.01;
            let s = lattice.solve(dphi).unwrap();
            let sigma = lattice.stress(dphi, s.x, s.force);
            let z = lattice.contact_directions().len() as Real;
            let packing = 1.0 - lattice.wet_limit() + dphi;
            let pressure = z * s.force * 2.0 * (1.0 - s.x) * packing / (6.0 * 4.0 * PI / 3.0);
            let off = (sigma - Mat3::from_diagonal(Vec3::splat(pressure))).abs();
            assert!(
                off.to_cols_array().iter().all(|e| *e < 1e-15 * pressure),
                "{sigma:?}"
            );
            assert!((s.pressure / pressure - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn the_virial_pressure_is_minus_the_energy_derivative() {
        // Π = −dE/dV at fixed bubble volume: Π R0/γ = 3 (1 − φ)² dε/dΔφ. This holds only if
        // the energy carries eq. (23)'s −F²/16π term, so it checks the energy against the law.
        for lattice in [CubicLattice::Fcc, CubicLattice::Bcc] {
            for dphi in [0.002, 0.01, 0.03, 0.06] {
                let h = 1e-6;
                let e = |d: Real| lattice.solve(d).unwrap().energy;
                let derivative = (e(dphi + h) - e(dphi - h)) / (2.0 * h);
                let packing = 1.0 - lattice.wet_limit() + dphi;
                let thermodynamic = 3.0 * packing * packing * derivative;
                let virial = lattice.solve(dphi).unwrap().pressure;
                assert!(
                    (virial / thermodynamic - 1.0).abs() < 1e-6,
                    "{lattice:?} at {dphi}: {virial} vs {thermodynamic}"
                );
            }
        }
    }

    #[test]
    fn the_pressure_follows_the_log_form_not_a_power_law() {
        // Π ∝ Δφ / ln(1/Δφ) near the wet limit: the local exponent d ln Π / d ln Δφ rises
        // from about 1.15 to about 1.40 across the table's range instead of staying put.
        let exponent = |d: Real| {
            let p = |d: Real| CubicLattice::Fcc.solve(d).unwrap().pressure.ln();
            (p(d * 1.01) - p(d / 1.01)) / (2.0 * 1.01f64.ln())
        };
        let (low, high) = (exponent(0.001), exponent(0.03));
        assert!(
            (low - 1.15).abs() < 0.01 && (high - 1.40).abs() < 0.01,
            "{low}, {high}"
        );
    }
}
