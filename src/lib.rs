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
//!
//! # Quick start
//!
//! Generate a random foam, relax it at a liquid fraction, read what it became, write it:
//!
//! ```
//! use mwfoam::{coordination, energy_per_bubble, random_unjammed, relax, SolverParams};
//!
//! // 30 bubbles, polydispersity (CV of R) 0.2, generated unjammed at φ = 0.25, seed 1.
//! let mut foam = random_unjammed(30, 0.2, 0.25, 1)?;
//! foam.set_liquid_fraction(0.15)?;
//! let report = relax(&mut foam, &SolverParams::default());
//! assert!(report.converged, "{}", report.stop);
//! let z = coordination(&foam).z;
//! let largest_net_force = foam.net_forces().iter().map(|f| f.length()).fold(0.0, f64::max);
//! assert!(largest_net_force <= 1e-4);
//! println!("ε = {:e}, Z = {z}, {} contacts", energy_per_bubble(&foam), foam.contacts().len());
//! let path = std::env::temp_dir().join("mwfoam-quickstart.xyz");
//! mwfoam::write_xyz(&path, &foam, &[])?;
//! # std::fs::remove_file(&path)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Past one relaxation, [`study`] runs sweeps of φ ([`run_sweep`]) and ensembles
//! ([`run_ensemble`]) into directories, resumably, and analyses them; [`reference`](mod@reference) holds
//! the paper's numbers and the analytic hexagonal foam to compare with. The 3D laws of the
//! paper's section 6 are pure functions in [`morse_witten_3d`], with the fcc and bcc foams
//! solved from them in [`reference_3d`]; the engine relaxes 2D foams only.

#![warn(missing_docs)]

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
pub mod morse_witten_3d;
pub mod reference;
pub mod reference_3d;
pub mod render;
pub mod solver;
pub mod space;
pub mod study;
mod team;
pub mod two_bubble;
pub mod two_bubble_3d;

pub use analysis::{coordination, energy_per_bubble, Coordination};
pub use foam::{Foam, FoamError};
pub use generate::{
    hexagonal, jammed_packing, random_unjammed, random_unjammed_in, soft_disk_packing_in,
    GenerateError,
};
pub use io::{read_input, read_state, read_xyz, write_state, write_xyz, IoError, StateRecord};
pub use solver::{relax, relax_observed, Scheme, SolveReport, SolverParams, StopReason};
pub use study::{load, merge, run_ensemble, run_sweep, write_analysis, Stop, StudyError};
