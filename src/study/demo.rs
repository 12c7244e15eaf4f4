//! The demo (`mwfoam demo`, the README's main job): a small ensemble with the paper's
//! protocol, swept through jamming from above it, its section 5 analysis, and a report
//! (`report.md`) that compares with the paper. [`DemoSpec`] holds the protocol and writes
//! the demo's own record (`demo.json`) and report; the ensemble and the analysis are
//! [`run_ensemble`](super::run_ensemble) and [`write_analysis`](super::write_analysis).

use super::{AnalysisSettings, EnsembleRequest, EnsembleSettings, EnsembleSummary};
use crate::reference::{PAPER_DZ_EXPONENT, PAPER_EPS_EXPONENT, PAPER_PACKING};
use crate::solver::SolverParams;
use std::fmt::Write as _;

/// The demo's ensemble: `members` foams of `n` bubbles, swept by `step` through the
/// paper's range.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoSpec {
    /// Foams in the ensemble.
    pub members: usize,
    /// Bubbles per foam.
    pub n: usize,
    /// Polydispersity (CV of R).
    pub polydispersity: f64,
    /// Seed of the ensemble (member seeds derive from it).
    pub seed: u64,
    /// Step of the sweep in φ.
    pub step: f64,
}

impl DemoSpec {
    /// The sweep's first liquid fraction.
    pub const FROM: f64 = 0.18;
    /// The sweep's last liquid fraction.
    pub const TO: f64 = 0.12;
    /// Where the foams are generated (unjammed, above the sweep).
    pub const GENERATE_AT: f64 = 0.25;
    /// The step from [`DemoSpec::GENERATE_AT`] down to [`DemoSpec::FROM`].
    pub const COMPRESS_STEP: f64 = 0.01;
    /// The liquid fraction whose state every member keeps.
    pub const SNAPSHOT: f64 = 0.13;

    /// The ensemble the demo runs.
    pub fn request(&self) -> EnsembleRequest {
        EnsembleRequest {
            members: self.members,
            n: self.n,
            polydispersity: self.polydispersity,
            seed: self.seed,
            from: Self::FROM,
            to: Self::TO,
            step: self.step,
            generate_at: Self::GENERATE_AT,
            compress_step: Self::COMPRESS_STEP,
            snapshot: Self::SNAPSHOT,
            params: SolverParams::default(),
        }
    }

    /// `demo.json` (schema `mwfoam-demo/1`): the ensemble's settings `st` (from
    /// [`DemoSpec::request`]), the `analysis` settings and the `command` that ran the demo.
    pub fn record(
        &self,
        st: &EnsembleSettings,
        analysis: &AnalysisSettings,
        command: &str,
    ) -> serde_json::Value {
        serde_json::json!({
            "schema": "mwfoam-demo/1",
            "mwfoam_version": env!("CARGO_PKG_VERSION"),
            "command": command,
            "ensemble": st.to_value(),
            "reproduce_ensemble": st.command(),
            "analysis": {
                "bin_width": analysis.bin_width,
                "min_bin_fraction": analysis.min_bin_fraction,
                "force_bins": analysis.force_bins,
            },
        })
    }

    /// `report.md`: the protocol against the paper's, how the run went (`command`, wall
    /// time `wall_s` in s, the ensemble's `summary`), then the analysis report
    /// `analysis_report` one heading level down.
    pub fn report(
        &self,
        command: &str,
        wall_s: f64,
        summary: &EnsembleSummary,
        analysis_report: &str,
    ) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# mwfoam demo\n");
        let _ = writeln!(
            s,
            "The main job: {} foams × {} bubbles, polydispersity {}, generated unjammed, swept \
             through jamming φ = {} → {} by {} and analysed as in section 5 of the paper. \
             The paper: 1000 foams × 100 bubbles, polydispersity 0.21, jamming packing fraction \
             {} ± {}, ε ∝ Δφ^{PAPER_EPS_EXPONENT}, Z − Z_c ∝ Δφ^{PAPER_DZ_EXPONENT}.\n",
            self.members,
            self.n,
            self.polydispersity,
            Self::FROM,
            Self::TO,
            self.step,
            PAPER_PACKING.0,
            PAPER_PACKING.1
        );
        let _ = writeln!(
            s,
            "Command: `{command}`. Wall time {wall_s:.1} s on {} threads ({} members run now, {} \
             reused from an earlier run into the same directory).\n",
            summary.threads,
            summary.run.len(),
            summary.skipped
        );
        let _ = writeln!(
            s,
            "A demo-sized ensemble is small: the fitted exponents and the mean φc are noisy \
             (their ± are statistical standard errors and do not cover the choice of fit \
             range). For numbers to compare with the paper run a larger ensemble (`mwfoam \
             ensemble --members 1000 ...`, see RESULTS.md).\n"
        );
        for line in analysis_report.lines() {
            if line.starts_with('#') {
                let _ = writeln!(s, "#{line}");
            } else {
                let _ = writeln!(s, "{line}");
            }
        }
        let _ = writeln!(
            s,
            "\nThe ensemble itself: ensemble.json, member_<k>/ (sweep.csv, compress.csv, \
             member.json, start.xyz, state_{:.4}.json, final.json); demo.json records the \
             settings.",
            Self::SNAPSHOT
        );
        s
    }
}
