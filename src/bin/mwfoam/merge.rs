//! `mwfoam merge`: shards and earlier merges joined by [`mwfoam::study::merge`] (which
//! refuses mixed settings, duplicates and gaps), then analysed.

use crate::analyse;
use crate::cli::MergeArgs;
use crate::util::{command_line, CliError};
use mwfoam::study;

pub fn run(a: &MergeArgs) -> Result<(), CliError> {
    let data = study::merge(&a.inputs, &a.output, &command_line())?;
    eprintln!(
        "merge: {} members from {} directories → {}",
        data.members.len(),
        data.sources.len(),
        a.output.display()
    );
    analyse::write_and_tell(&data, &a.analysis, &a.output)?;
    Ok(())
}
