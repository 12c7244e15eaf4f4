//! # mwfoam
//!
//! Equilibrium structure of wet two-dimensional foams and emulsions with the Morse–Witten
//! theory, after F. F. Dunne, J. Winkelmann, D. Weaire and S. Hutzler, *Implementation of
//! Morse–Witten theory for a polydisperse wet 2D foam simulation*, Phil. Mag. 2019.
//!
//! Units: line tension γ = 1; lengths in units of the mean radius R0; forces in γ.
//!
//! Data flow of one solve: positions + [`space::PeriodicBox`] → [`grid`] candidate pairs
//! → [`contacts::ContactStore`] → force solve (eq. 10) → net forces (eq. 13) → moved
//! centres → [`equilibrium`] check of conditions (A)–(D).

pub mod analysis;
pub mod bubbles;
pub mod contacts;
pub mod equilibrium;
pub mod foam;
pub mod generate;
pub mod grid;
pub mod io;
pub mod jamming;
pub mod math;
pub mod morse_witten;
pub mod reference;
pub mod render;
pub mod solver;
pub mod space;
pub mod study;
pub mod two_bubble;
