//! The periodic box: the one owner of periodicity.
//!
//! A rectangular box `[0, Lx) × [0, Ly)` with periodic wrap. Other code never rounds
//! coordinates: a pair of bubbles is identified by an integer image shift `s`, and the
//! vector from bubble `i` to the image of `j` is `c_j + (s.x Lx, s.y Ly) − c_i`
//! ([`PeriodicBox::displacement`]).

use crate::math::{IVec2, Real, Vec2};

/// A rectangular periodic box of sides `lx × ly`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicBox {
    lx: Real,
    ly: Real,
}

/// A box side that is not finite and positive.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("box sides must be finite and positive, got Lx = {lx}, Ly = {ly}")]
pub struct BadBox {
    /// The side Lx given.
    pub lx: Real,
    /// The side Ly given.
    pub ly: Real,
}

impl PeriodicBox {
    /// A box `lx × ly`; both sides finite and positive.
    pub fn new(lx: Real, ly: Real) -> Result<Self, BadBox> {
        if lx.is_finite() && ly.is_finite() && lx > 0.0 && ly > 0.0 {
            Ok(Self { lx, ly })
        } else {
            Err(BadBox { lx, ly })
        }
    }

    /// Side lengths as a vector `(Lx, Ly)`.
    pub fn lengths(&self) -> Vec2 {
        Vec2::new(self.lx, self.ly)
    }

    /// The side Lx.
    pub fn lx(&self) -> Real {
        self.lx
    }

    /// The side Ly.
    pub fn ly(&self) -> Real {
        self.ly
    }

    /// The area Lx Ly.
    pub fn area(&self) -> Real {
        self.lx * self.ly
    }

    /// The shorter side.
    pub fn min_side(&self) -> Real {
        self.lx.min(self.ly)
    }

    /// The box scaled by `s` in both directions (affine compression or dilation).
    pub fn scaled(&self, s: Real) -> Self {
        Self {
            lx: self.lx * s,
            ly: self.ly * s,
        }
    }

    /// The image of `p` inside `[0, Lx) × [0, Ly)`. Idempotent.
    pub fn wrap(&self, p: Vec2) -> Vec2 {
        Vec2::new(wrap1(p.x, self.lx), wrap1(p.y, self.ly))
    }

    /// The lattice translation `(s.x Lx, s.y Ly)` of an image shift.
    pub fn shift_vector(&self, s: IVec2) -> Vec2 {
        Vec2::new(s.x as Real * self.lx, s.y as Real * self.ly)
    }

    /// The vector from `a` to the image `s` of `b`: `b + shift_vector(s) − a`.
    pub fn displacement(&self, a: Vec2, b: Vec2, s: IVec2) -> Vec2 {
        b + self.shift_vector(s) - a
    }

    /// The image shift `s` that makes `displacement(a, b, s)` the minimum image.
    pub fn min_image_shift(&self, a: Vec2, b: Vec2) -> IVec2 {
        let d = b - a;
        IVec2::new(
            -(d.x / self.lx).round() as i32,
            -(d.y / self.ly).round() as i32,
        )
    }

    /// The minimum-image vector from `a` to `b`.
    pub fn min_image(&self, a: Vec2, b: Vec2) -> Vec2 {
        self.displacement(a, b, self.min_image_shift(a, b))
    }
}

fn wrap1(x: Real, l: Real) -> Real {
    let mut w = x - (x / l).floor() * l;
    // x / l can round across an integer, leaving w an ulp outside [0, l): fold it back.
    if w < 0.0 {
        w += l;
    }
    if w >= l {
        w -= l;
    }
    // Whatever round-off is left (coordinates so far out that l is below their ulp) maps to
    // the box edge; `+ 0.0` turns −0 into +0.
    if (0.0..l).contains(&w) {
        w + 0.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_is_idempotent_and_in_range() {
        let b = PeriodicBox::new(3.0, 2.0).unwrap();
        let near_lines = [
            (-1e-17, 0.0),
            (3.0, 2.0),
            (-7.3, 5.1),
            (1.5, -0.5),
            (1e6, -1e6),
            (-5e-324, -0.0),
            (3.0f64.next_up(), 2.0f64.next_down()),
            (-3.0f64.next_up(), -6.0f64.next_down()),
            (1e300, -1e300),
        ];
        for &(x, y) in &near_lines {
            let w = b.wrap(Vec2::new(x, y));
            assert!(
                w.x >= 0.0 && w.x < 3.0 && w.y >= 0.0 && w.y < 2.0,
                "{x} {y} → {w:?}"
            );
            assert!(w.x.is_sign_positive() && w.y.is_sign_positive());
            assert_eq!(b.wrap(w), w);
        }
    }

    #[test]
    fn min_image_is_shortest_over_images() {
        let b = PeriodicBox::new(4.0, 3.0).unwrap();
        let a = Vec2::new(0.2, 2.9);
        let c = Vec2::new(3.9, 0.1);
        let d = b.min_image(a, c);
        assert!((d - Vec2::new(-0.3, 0.2)).length() < 1e-12);
        let s = b.min_image_shift(a, c);
        for sx in -2..=2 {
            for sy in -2..=2 {
                let other = b.displacement(a, c, IVec2::new(sx, sy));
                assert!(other.length() >= b.displacement(a, c, s).length() - 1e-12);
            }
        }
    }

    #[test]
    fn bad_boxes_are_refused() {
        assert!(PeriodicBox::new(0.0, 1.0).is_err());
        assert!(PeriodicBox::new(1.0, f64::NAN).is_err());
        assert!(PeriodicBox::new(-1.0, 1.0).is_err());
    }
}
