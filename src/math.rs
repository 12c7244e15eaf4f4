//! Numeric types. Everything is `f64`: force balance to 1e-4 γ with deformations of
//! 1e-3 R needs double precision. parry2d-f64 0.31 is built on the same glam `DVec2`, so no conversion is needed.

/// The scalar type of the whole crate.
pub type Real = f64;
/// A 2D vector (glam's `DVec2`, the type parry2d-f64 is built on).
pub type Vec2 = glam::DVec2;
/// An integer 2D vector: periodic image shifts.
pub type IVec2 = glam::IVec2;
/// A 3D vector (glam's `DVec3`).
pub type Vec3 = glam::DVec3;
/// A 3×3 matrix (glam's `DMat3`): stress tensors in 3D.
pub type Mat3 = glam::DMat3;
