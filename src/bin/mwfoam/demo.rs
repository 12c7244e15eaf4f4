//! `mwfoam demo`: the README's main job ([`mwfoam::study::demo`]): a small ensemble
//! (`mwfoam ensemble` with the paper's protocol), its analysis (`mwfoam analyse`) and a
//! report comparing with the paper.

use crate::cli::DemoArgs;
use crate::ensemble::{run_members, summary_line};
use crate::util::{command_line, ensure_dir, CliError, Stop};
use mwfoam::io;
use mwfoam::study::files::write_json;
use mwfoam::study::{self, AnalysisSettings, DemoSpec, EnsembleSettings};
use std::time::Instant;

pub fn run(a: &DemoArgs) -> Result<(), CliError> {
    let t = Instant::now();
    let demo = DemoSpec {
        members: a.members,
        n: a.n,
        polydispersity: a.polydispersity,
        seed: a.seed,
        step: a.step,
    };
    let st = EnsembleSettings::new(&demo.request())?;
    ensure_dir(&a.output)?;
    let analysis = AnalysisSettings::default();
    write_json(
        &a.output.join("demo.json"),
        &demo.record(&st, &analysis, &command_line()),
    )?;
    let stop = Stop::install(None)?;
    let summary = run_members(&st, None, a.threads, &a.output, &stop)?;
    log!("demo: ensemble: {}", summary_line(&summary));
    let data = study::load(std::slice::from_ref(&a.output), false)?;
    let o = study::write_analysis(&data, &analysis, &a.output)?;
    let wall = t.elapsed().as_secs_f64();
    let report = demo.report(&command_line(), wall, &summary, &o.report);
    io::write_atomic(&a.output.join("report.md"), report.as_bytes())?;
    log!(
        "demo: done in {wall:.1} s; {} → {}",
        o.summary_line(),
        a.output.join("report.md").display()
    );
    Ok(())
}
