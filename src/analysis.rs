//! Observables of a foam state: read-only views.
//!
//! - Excess energy, eq. (18), normalised per bubble (docs/physics.md, "The excess energy ε"):
//!   ε = (1 / (4π R0 γ N)) Σ_i Σ_j x_ij F_ij, with R0 the mean radius; the energy of bubble i
//!   is ε_i = (1 / (4π R0 γ)) Σ_j x_ij F_ij, so that ε is the mean of the ε_i.
//! - Coordination Z = 2 M / N over all bubbles, and over non-rattlers: bubbles with fewer than
//!   3 contacts are removed, recursively, with their contacts.
//! - The isostatic count of N frictionless disks in a periodic box, Z_c = 4 (1 − 1/N).

use crate::foam::Foam;
use crate::math::Real;
use std::f64::consts::PI;

/// ε of eq. (18) per bubble (the normalisation with which the hexagonal foam agrees with
/// Princen's exact result).
pub fn energy_per_bubble(foam: &Foam) -> Real {
    let e = bubble_energies(foam);
    e.iter().sum::<Real>() / foam.len() as Real
}

/// ε_i of every bubble: (1 / 4π R0 γ) Σ_j x_ij F_ij.
pub fn bubble_energies(foam: &Foam) -> Vec<Real> {
    let cs = &foam.contacts;
    let r0 = foam.bubbles().mean_radius();
    let mut e = vec![0.0; foam.len()];
    for c in 0..cs.len() {
        e[cs.i[c] as usize] += cs.x_ij[c] * cs.force[c];
        e[cs.j[c] as usize] += cs.x_ji[c] * cs.force[c];
    }
    for v in e.iter_mut() {
        *v /= 4.0 * PI * r0;
    }
    e
}

/// Number of contacts of every bubble.
pub fn contact_numbers(foam: &Foam) -> Vec<usize> {
    let cs = &foam.contacts;
    let mut z = vec![0; foam.len()];
    for c in 0..cs.len() {
        z[cs.i[c] as usize] += 1;
        z[cs.j[c] as usize] += 1;
    }
    z
}

/// Which bubbles are rattlers: fewer than 3 contacts once the other rattlers are removed.
pub fn rattlers(foam: &Foam) -> Vec<bool> {
    let cs = &foam.contacts;
    let mut z = contact_numbers(foam);
    let mut rattler = vec![false; foam.len()];
    let mut stack: Vec<usize> = (0..foam.len()).filter(|&b| z[b] < 3).collect();
    while let Some(b) = stack.pop() {
        if rattler[b] {
            continue;
        }
        rattler[b] = true;
        for s in cs.slots_of(b) {
            let p = cs.slot_partner(s);
            if !rattler[p] {
                z[p] -= 1;
                if z[p] < 3 {
                    stack.push(p);
                }
            }
        }
    }
    rattler
}

/// Coordination numbers of a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coordination {
    /// Z = 2 M / N over all bubbles.
    pub z: Real,
    /// Z over non-rattlers (0 if every bubble is a rattler).
    pub z_nonrattler: Real,
    /// Number of non-rattlers.
    pub nonrattlers: usize,
    /// Z_c = 4 (1 − 1/N') with N' the number of non-rattlers (0 if none).
    pub z_isostatic: Real,
    /// Contacts in the whole foam.
    pub contacts: usize,
}

/// Z, Z without rattlers and the isostatic Z_c.
pub fn coordination(foam: &Foam) -> Coordination {
    let cs = &foam.contacts;
    let rattler = rattlers(foam);
    let nonrattlers = rattler.iter().filter(|r| !**r).count();
    let backbone = (0..cs.len())
        .filter(|&c| !rattler[cs.i[c] as usize] && !rattler[cs.j[c] as usize])
        .count();
    let z_nonrattler = if nonrattlers > 0 {
        2.0 * backbone as Real / nonrattlers as Real
    } else {
        0.0
    };
    Coordination {
        z: 2.0 * cs.len() as Real / foam.len() as Real,
        z_nonrattler,
        nonrattlers,
        z_isostatic: isostatic_z(nonrattlers),
        contacts: cs.len(),
    }
}

/// Z_c = 4 (1 − 1/N) for N frictionless disks in a periodic box (0 for N = 0).
pub fn isostatic_z(n: usize) -> Real {
    if n == 0 {
        0.0
    } else {
        4.0 * (1.0 - 1.0 / n as Real)
    }
}

/// The contact list as (i, j, F) with i < j, sorted by (i, j) then force.
pub fn contact_forces(foam: &Foam) -> Vec<(usize, usize, Real)> {
    let cs = &foam.contacts;
    let mut out: Vec<(usize, usize, Real)> = (0..cs.len())
        .map(|c| {
            let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
            (i.min(j), i.max(j), cs.force[c])
        })
        .collect();
    out.sort_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2.total_cmp(&b.2)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bubbles::Bubbles;
    use crate::contacts::ContactStore;
    use crate::math::{IVec2, Vec2};
    use crate::space::PeriodicBox;

    /// A triangle 0-1-2 with a dangling bubble 3 attached to 0 and a free bubble 4.
    fn toy() -> Foam {
        let bx = PeriodicBox::new(20.0, 20.0).unwrap();
        let pos = vec![
            Vec2::new(5.0, 5.0),
            Vec2::new(7.0, 5.0),
            Vec2::new(6.0, 6.7),
            Vec2::new(3.0, 5.0),
            Vec2::new(15.0, 15.0),
        ];
        let b = Bubbles::new(pos, vec![1.0; 5]).unwrap();
        let mut cs = ContactStore::new();
        for (i, j) in [(0, 1), (1, 2), (0, 2), (0, 3)] {
            cs.push(i, j, IVec2::ZERO, 0.1);
        }
        cs.x_ij.iter_mut().for_each(|x| *x = 0.01);
        cs.x_ji.iter_mut().for_each(|x| *x = 0.02);
        Foam::with_contacts(bx, b, cs).unwrap()
    }

    #[test]
    fn rattlers_are_removed_recursively() {
        // Bubble 3 has one contact; removing it leaves 0,1,2 with 2 contacts each: all rattlers.
        let f = toy();
        assert_eq!(rattlers(&f), vec![true; 5]);
        let c = coordination(&f);
        assert!((c.z - 8.0 / 5.0).abs() < 1e-15);
        assert_eq!(c.nonrattlers, 0);
        assert_eq!(c.z_isostatic, 0.0);
    }

    #[test]
    fn energy_is_mean_of_bubble_energies() {
        let f = toy();
        let e = bubble_energies(&f);
        let total: Real = 4.0 * 0.1 * 0.03 / (4.0 * PI);
        assert!((e.iter().sum::<Real>() - total).abs() < 1e-15);
        assert!((energy_per_bubble(&f) - total / 5.0).abs() < 1e-15);
        assert!((e[0] - 0.1 * 0.01 * 3.0 / (4.0 * PI)).abs() < 1e-15);
    }

    #[test]
    fn isostatic_count() {
        assert!((isostatic_z(10) - 3.6).abs() < 1e-15);
    }
}
