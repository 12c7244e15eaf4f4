//! Studies: everything past one relaxation. Sweeps of φ with resume ([`run_sweep`]),
//! ensembles of random foams with member seeds and shards ([`run_ensemble`]), reading and
//! merging ensemble directories ([`load`], [`merge`]) and the section 5 analysis with its
//! report ([`write_analysis`]). The `mwfoam` command line is a thin layer over these.
//!
//! Each study writes into a directory and can be stopped cooperatively: pass a [`Stop`]
//! and fire it from anywhere ([`Stop::interrupt`], a signal handler, a wall-time limit);
//! the relaxation in progress stops at its next iteration, nothing half-done is kept, and
//! running the same study into the same directory again resumes it, to byte-identical
//! results (except the `wall_s` timings). Progress is reported to an observer
//! ([`SweepObserver`], [`EnsembleObserver`]; `()` shows nothing), never printed.
//!
//! Modules, each depending only on those before it: [`stop`], [`files`], [`rows`]
//! (one relaxation and its typed table row), [`sweep`], [`ensemble`] (settings, seeds,
//! the directory layout, the parallel run), [`collect`] (ensembles read back, merge),
//! [`report`] (the analysis), [`demo`] (the README's main job: an ensemble and its
//! analysis compared with the paper), [`hexagonal`] (the hexagonal foam of Figure 6a against its
//! references), [`two_bubble`] (two bubbles of Figure 3 against eq. 9), [`bench`](mod@bench) (the
//! seeded suite of run time against error of `mwfoam bench`).
//!
//! ```no_run
//! use mwfoam::study::{self, EnsembleRequest, EnsembleSettings, Stop};
//! let request = EnsembleRequest { members: 4, n: 30, ..EnsembleRequest::default() };
//! let settings = EnsembleSettings::new(&request)?;
//! let dir = std::path::Path::new("ens");
//! let summary = study::run_ensemble(&settings, None, dir, &Stop::new(), "my program", &())?;
//! assert!(summary.complete());
//! let data = study::load(&[dir.to_path_buf()], false)?;
//! let analysis = study::write_analysis(&data, &Default::default(), dir)?;
//! println!("{}", analysis.summary_line());
//! # Ok::<(), mwfoam::study::StudyError>(())
//! ```

pub mod bench;
pub mod collect;
pub mod demo;
pub mod ensemble;
pub mod files;
pub mod hexagonal;
pub mod report;
pub mod rows;
pub mod stop;
pub mod sweep;
pub mod two_bubble;

pub use collect::{load, merge, EnsembleData, MemberData};
pub use demo::DemoSpec;
pub use ensemble::{
    member_seed, run_ensemble, EnsembleObserver, EnsembleRequest, EnsembleSettings,
    EnsembleSummary, MemberOutcome, Shard,
};
pub use hexagonal::{
    run_hexagonal, HexagonalObserver, HexagonalOutcome, HexagonalRow, HexagonalSpec,
};
pub use report::{write_analysis, AnalysisOutcome, AnalysisSettings};
pub use rows::{Reached, RowState, Step, SweepRow, SWEEP_COLUMNS};
pub use stop::{Stop, StopCause};
pub use sweep::{
    phi_grid, run_sweep, Invocation, SweepObserver, SweepSpec, SweepStart, SweepSummary,
};

use crate::io::IoError;

/// Why a study failed.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A file could not be read or written (the message names file, line, value).
    #[error(transparent)]
    Io(#[from] IoError),
    /// Settings that cannot be run, or a directory or file that does not hold what the
    /// study needs (the message names it and says what to do).
    #[error("{0}")]
    Invalid(String),
    /// The [`Stop`] fired before the step or member in progress finished (it was
    /// abandoned; everything finished is on disk).
    #[error("{0}")]
    Stopped(StopCause),
}
