//! `mwfoam analyse`: the section 5 analysis of an ensemble, written by
//! [`mwfoam::study::write_analysis`] (see `mwfoam analyse --help` for the files).

use crate::cli::{AnalyseArgs, AnalysisArgs};
use crate::util::CliError;
use mwfoam::study::{self, AnalysisOutcome, AnalysisSettings, EnsembleData};
use std::path::Path;

/// The analysis settings of the command line.
pub fn settings(a: &AnalysisArgs) -> AnalysisSettings {
    AnalysisSettings {
        bin_width: a.bin_width,
        fit_min: a.fit_min,
        fit_max: a.fit_max,
        min_bin_fraction: a.min_bin_fraction,
        force_bins: a.force_bins,
    }
}

/// Analyse `data` into `out` and say what was found (`analyse: …`).
pub fn write_and_tell(
    data: &EnsembleData,
    a: &AnalysisArgs,
    out: &Path,
) -> Result<AnalysisOutcome, CliError> {
    let o = study::write_analysis(data, &settings(a), out)?;
    eprintln!("analyse: {}", o.summary_line());
    Ok(o)
}

pub fn run(a: &AnalyseArgs) -> Result<(), CliError> {
    let data = study::load(&a.inputs, a.partial)?;
    let o = study::write_analysis(&data, &settings(&a.analysis), &a.output)?;
    eprintln!(
        "analyse: {} → {}",
        o.summary_line(),
        a.output.join("analysis.md").display()
    );
    Ok(())
}
