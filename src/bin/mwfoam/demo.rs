//! `mwfoam demo`: the README's main job. A small ensemble (`mwfoam ensemble` with the paper's
//! protocol), its analysis (`mwfoam analyse`) and a report comparing with the paper.

use crate::cli::DemoArgs;
use crate::ensemble::{run_members, summary_line};
use crate::util::{command_line, ensure_dir, CliError, Stop};
use mwfoam::io;
use mwfoam::reference::{PAPER_DZ_EXPONENT, PAPER_EPS_EXPONENT, PAPER_PACKING};
use mwfoam::solver::SolverParams;
use mwfoam::study::files::write_json;
use mwfoam::study::{self, AnalysisSettings, EnsembleRequest, EnsembleSettings};
use std::fmt::Write as _;
use std::time::Instant;

/// The built-in protocol (the paper's sweep, generated above it).
const FROM: f64 = 0.18;
const TO: f64 = 0.12;
const GENERATE_AT: f64 = 0.25;
const COMPRESS_STEP: f64 = 0.01;
const SNAPSHOT: f64 = 0.13;

pub fn run(a: &DemoArgs) -> Result<(), CliError> {
    let t = Instant::now();
    let req = EnsembleRequest {
        members: a.members,
        n: a.n,
        polydispersity: a.polydispersity,
        seed: a.seed,
        from: FROM,
        to: TO,
        step: a.step,
        generate_at: GENERATE_AT,
        compress_step: COMPRESS_STEP,
        snapshot: SNAPSHOT,
        params: SolverParams::default(),
    };
    let st = EnsembleSettings::new(&req)?;
    ensure_dir(&a.output)?;
    let analysis = AnalysisSettings::default();
    write_json(
        &a.output.join("demo.json"),
        &serde_json::json!({
            "schema": "mwfoam-demo/1",
            "mwfoam_version": env!("CARGO_PKG_VERSION"),
            "command": command_line(),
            "ensemble": st.to_value(),
            "reproduce_ensemble": st.command(),
            "analysis": {
                "bin_width": analysis.bin_width,
                "min_bin_fraction": analysis.min_bin_fraction,
                "force_bins": analysis.force_bins,
            },
        }),
    )?;
    let stop = Stop::install(None)?;
    let summary = run_members(&st, None, a.threads, &a.output, &stop)?;
    eprintln!("demo: ensemble: {}", summary_line(&summary));
    let data = study::load(std::slice::from_ref(&a.output), false)?;
    let o = study::write_analysis(&data, &analysis, &a.output)?;
    let wall = t.elapsed().as_secs_f64();
    let mut s = String::new();
    let _ = writeln!(s, "# mwfoam demo\n");
    let _ = writeln!(
        s,
        "The main job: {} foams × {} bubbles, polydispersity {}, generated unjammed, swept \
         through jamming φ = {FROM} → {TO} by {} and analysed as in section 5 of the paper. \
         The paper: 1000 foams × 100 bubbles, polydispersity 0.21, jamming packing fraction \
         {} ± {}, ε ∝ Δφ^{PAPER_EPS_EXPONENT}, Z − Z_c ∝ Δφ^{PAPER_DZ_EXPONENT}.\n",
        a.members, a.n, a.polydispersity, a.step, PAPER_PACKING.0, PAPER_PACKING.1
    );
    let _ = writeln!(
        s,
        "Command: `{}`. Wall time {wall:.1} s on {} threads ({} members run now, {} reused from \
         an earlier run into the same directory).\n",
        command_line(),
        summary.threads,
        summary.run.len(),
        summary.skipped
    );
    let _ = writeln!(
        s,
        "A demo-sized ensemble is small: the fitted exponents and the mean φc are noisy (their \
         ± are statistical standard errors and do not cover the choice of fit range). For \
         numbers to compare with the paper run a larger ensemble (`mwfoam ensemble --members \
         1000 ...`, see RESULTS.md).\n"
    );
    // The analysis report, one heading level down.
    for line in o.report.lines() {
        if line.starts_with('#') {
            let _ = writeln!(s, "#{line}");
        } else {
            let _ = writeln!(s, "{line}");
        }
    }
    let _ = writeln!(
        s,
        "\nThe ensemble itself: ensemble.json, member_<k>/ (sweep.csv, compress.csv, \
         member.json, start.xyz, state_0.1300.json, final.json); demo.json records the \
         settings."
    );
    io::write_atomic(&a.output.join("report.md"), s.as_bytes())?;
    eprintln!(
        "demo: done in {wall:.1} s; {} → {}",
        o.summary_line(),
        a.output.join("report.md").display()
    );
    Ok(())
}
