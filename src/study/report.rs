//! The section 5 analysis of an ensemble ([`crate::jamming`]) written as tables, pictures
//! with their data beside them, a JSON summary and a short report comparing with the
//! paper ([`crate::reference`]). Every file written here depends only on the members'
//! results (no paths, no timings), so it is byte-identical for any thread count, sharding
//! or restart.

use super::collect::EnsembleData;
use super::files::{create_dir, write_json};
use super::StudyError;
use crate::io::{self, fmt_real, CsvTable};
use crate::jamming::{self, Bin, EnsembleAnalysis, FitRange, ForceDistribution, PowerLawFit};
use crate::reference::{PAPER_DZ_EXPONENT, PAPER_EPS_EXPONENT, PAPER_PACKING};
use crate::render::{self, FoamPictureOptions, Plot, Series, Style};
use std::fmt::Write as _;
use std::path::Path;

/// How an ensemble is analysed.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisSettings {
    /// Bin width in Δφ = φc − φ for averaging the shifted curves (the paper's 0.001).
    pub bin_width: f64,
    /// Smallest mean Δφ of a bin in the power-law fits (None: one bin width, leaving out
    /// the bin [0, w) that the error of each member's φc dominates).
    pub fit_min: Option<f64>,
    /// Largest mean Δφ of a bin in the power-law fits (None: no limit).
    pub fit_max: Option<f64>,
    /// Leave bins with fewer points than this fraction of the fullest bin out of the fits.
    pub min_bin_fraction: f64,
    /// Bins of the contact-force histogram.
    pub force_bins: usize,
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        Self {
            bin_width: jamming::BIN_WIDTH,
            fit_min: None,
            fit_max: None,
            min_bin_fraction: 0.5,
            force_bins: jamming::FORCE_BINS,
        }
    }
}

impl AnalysisSettings {
    /// The fit range.
    pub fn fit_range(&self) -> FitRange {
        FitRange {
            min_dphi: self.fit_min.unwrap_or(self.bin_width),
            max_dphi: self.fit_max.unwrap_or(f64::INFINITY),
            min_count_fraction: self.min_bin_fraction,
        }
    }
}

/// Sub-ranges of Δφ over which the exponents are fitted again, to show how much they depend
/// on the range (ε(Δφ) is rounded near the extrapolated φc).
pub const SENSITIVITY_RANGES: [(f64, f64); 3] =
    [(0.001, 0.005), (0.005, 0.015), (0.015, f64::INFINITY)];

/// Power laws through the bins of each of [`SENSITIVITY_RANGES`].
pub fn range_fits(bins: &[Bin], range: &FitRange) -> Vec<((f64, f64), Option<PowerLawFit>)> {
    SENSITIVITY_RANGES
        .iter()
        .map(|&(lo, hi)| {
            let r = FitRange {
                min_dphi: lo,
                max_dphi: hi,
                ..*range
            };
            ((lo, hi), jamming::fit_bins(bins, &r))
        })
        .collect()
}

fn range_fits_json(fits: &[((f64, f64), Option<PowerLawFit>)]) -> serde_json::Value {
    fits.iter()
        .map(|((lo, hi), f)| {
            serde_json::json!({
                "min_dphi": lo,
                "max_dphi": if hi.is_finite() { Some(*hi) } else { None },
                "exponent": f.map(|f| f.exponent),
                "exponent_err": f.map(|f| f.exponent_err),
                "points": f.map_or(0, |f| f.points),
            })
        })
        .collect()
}

/// What an analysis found.
#[derive(Debug)]
pub struct AnalysisOutcome {
    /// φc per member, the binned curves and their power-law fits.
    pub analysis: EnsembleAnalysis,
    /// The contact-force distribution of the final states.
    pub forces: ForceDistribution,
    /// Members analysed.
    pub members: usize,
    /// Members of the ensemble's settings.
    pub expected: usize,
    /// The member drawn in foam.svg and its φ.
    pub picture: Option<(usize, f64)>,
    /// The text of analysis.md.
    pub report: String,
}

/// Write `name.svg` and the plotted data `name.csv`.
pub fn write_plot(dir: &Path, name: &str, plot: &Plot) -> Result<(), StudyError> {
    io::write_atomic(
        &dir.join(format!("{name}.svg")),
        render::line_plot_svg(plot).as_bytes(),
    )?;
    io::write_atomic(
        &dir.join(format!("{name}.csv")),
        render::plot_csv(plot).as_bytes(),
    )?;
    Ok(())
}

/// "2.21 ± 0.05".
pub fn pm(v: f64, e: f64) -> String {
    if e.is_finite() {
        let digits = if e > 0.0 {
            ((-e.log10()).ceil() as i64 + 1).clamp(1, 8) as usize
        } else {
            4
        };
        format!("{v:.digits$} ± {e:.digits$}")
    } else {
        format!("{v:.3} (no error: too few points)")
    }
}

fn fit_json(f: &Option<PowerLawFit>, paper: f64) -> serde_json::Value {
    match f {
        Some(f) => serde_json::json!({
            "exponent": f.exponent,
            "exponent_err": f.exponent_err,
            "prefactor": f.prefactor,
            "prefactor_err": f.prefactor_err,
            "points": f.points,
            "dphi_min": f.x_min,
            "dphi_max": f.x_max,
            "paper_exponent": paper,
        }),
        None => serde_json::json!({"exponent": null, "paper_exponent": paper}),
    }
}

fn bins_table(bins: &[Bin], range: &FitRange) -> CsvTable {
    let fitted = range.select(bins);
    let mut t = CsvTable::new(&[
        "dphi_lo",
        "dphi_hi",
        "dphi_mean",
        "mean",
        "std",
        "sem",
        "count",
        "in_fit",
    ]);
    for b in bins {
        t.push(&[
            fmt_real(b.lo),
            fmt_real(b.hi),
            fmt_real(b.dphi_mean),
            fmt_real(b.mean),
            fmt_real(b.std),
            fmt_real(b.sem),
            b.count.to_string(),
            fitted.iter().any(|x| std::ptr::eq(*x, b)).to_string(),
        ]);
    }
    t
}

/// The log–log plot of binned means with the fit and the paper's exponent.
#[allow(clippy::too_many_arguments)]
fn scaling_plot(
    title: String,
    y_label: &str,
    symbol: &str,
    bins: &[Bin],
    range: &FitRange,
    fit: &Option<PowerLawFit>,
    paper: f64,
    bin_width: f64,
) -> Plot {
    let fitted = range.select(bins);
    let (inside, outside): (Vec<&Bin>, Vec<&Bin>) = bins
        .iter()
        .filter(|b| b.dphi_mean > 0.0 && b.mean > 0.0)
        .partition(|b| fitted.iter().any(|x| std::ptr::eq(*x, *b)));
    let pts = |v: &[&Bin]| v.iter().map(|b| (b.dphi_mean, b.mean)).collect::<Vec<_>>();
    let mut series = vec![
        Series::new(
            format!("⟨{symbol}⟩, bins {bin_width}"),
            pts(&inside),
            Style::Points,
        ),
        Series::new("bins left out of the fit", pts(&outside), Style::Points),
    ];
    if let Some(f) = fit {
        series.push(Series::new(
            format!("fit β = {}", pm(f.exponent, f.exponent_err)),
            f.curve(40),
            Style::Dashed,
        ));
        // The paper's exponent through the middle of the fitted range.
        let xc = (f.x_min * f.x_max).sqrt();
        let a = f.eval(xc) / xc.powf(paper);
        let pts = jamming::log_spaced(f.x_min, f.x_max, 40)
            .into_iter()
            .map(|x| (x, a * x.powf(paper)))
            .collect();
        series.push(Series::new(format!("paper β = {paper}"), pts, Style::Line));
    }
    Plot {
        title,
        x_label: "Δφ = φc − φ".into(),
        y_label: y_label.into(),
        log_x: true,
        log_y: true,
        series,
    }
}

/// Analyse `data` into `out`: analysis.md, analysis.json, per_member.csv, shifted.csv,
/// eps_binned.csv, dz_binned.csv, fraction_converged.csv and the pictures (Figures 6b, 7,
/// 8) with their data beside them (`mwfoam analyse --help` describes each).
pub fn write_analysis(
    data: &EnsembleData,
    a: &AnalysisSettings,
    out: &Path,
) -> Result<AnalysisOutcome, StudyError> {
    if a.force_bins == 0 {
        return Err(StudyError::Invalid(
            "--force-bins 0: need at least one bin".into(),
        ));
    }
    create_dir(out)?;
    let st = &data.settings;
    let range = a.fit_range();
    let sweeps: Vec<Vec<jamming::SweepPoint>> = data.members.iter().map(|m| m.points()).collect();
    let an = jamming::analyse_ensemble(&sweeps, a.bin_width, &range);
    let m_count = data.members.len();
    let label = format!("{m_count} foams × {} bubbles", st.n_bubbles);

    // Per member.
    let mut per = CsvTable::new(&[
        "member",
        "seed",
        "phi_c",
        "packing_fraction",
        "fit_points",
        "fit_phi_max",
        "fit_phi_min",
        "sqrt_eps_slope",
        "sqrt_eps_intercept",
        "steps",
        "converged_steps",
    ]);
    let mut shifted = CsvTable::new(&["member", "phi", "dphi", "energy_per_bubble", "z_minus_zc"]);
    for ((m, points), fit) in data.members.iter().zip(&sweeps).zip(&an.phi_c) {
        let conv = points.iter().filter(|p| p.converged).count();
        let f = |v: Option<f64>| v.map_or(String::new(), fmt_real);
        per.push(&[
            m.k.to_string(),
            m.seed.to_string(),
            f(fit.map(|x| x.phi_c)),
            f(fit.map(|x| x.packing_fraction())),
            fit.map_or("0".into(), |x| x.points.to_string()),
            f(fit.map(|x| x.phi_max)),
            f(fit.map(|x| x.phi_min)),
            f(fit.map(|x| x.slope)),
            f(fit.map(|x| x.intercept)),
            points.len().to_string(),
            conv.to_string(),
        ]);
        if let Some(fit) = fit {
            for p in points.iter().filter(|p| p.converged) {
                shifted.push(&[
                    m.k.to_string(),
                    fmt_real(p.phi),
                    fmt_real(fit.phi_c - p.phi),
                    fmt_real(p.energy_per_bubble),
                    fmt_real(jamming::excess_coordination(p)),
                ]);
            }
        }
    }
    per.write(&out.join("per_member.csv"))?;
    shifted.write(&out.join("shifted.csv"))?;
    bins_table(&an.energy_bins, &range).write(&out.join("eps_binned.csv"))?;
    bins_table(&an.dz_bins, &range).write(&out.join("dz_binned.csv"))?;
    let mut conv = CsvTable::new(&["phi", "members", "converged", "fraction"]);
    for c in &an.converged {
        conv.push(&[
            fmt_real(c.phi),
            c.members.to_string(),
            c.converged.to_string(),
            fmt_real(c.fraction()),
        ]);
    }
    conv.write(&out.join("fraction_converged.csv"))?;

    // Pictures.
    write_plot(
        out,
        "eps_vs_dphi",
        &scaling_plot(
            format!("Figure 6b: excess energy vs Δφ ({label})"),
            "ε (eq. 18, per bubble)",
            "ε",
            &an.energy_bins,
            &range,
            &an.energy_fit,
            PAPER_EPS_EXPONENT,
            a.bin_width,
        ),
    )?;
    write_plot(
        out,
        "dz_vs_dphi",
        &scaling_plot(
            format!("Figure 7: excess coordination vs Δφ ({label})"),
            "Z − Z_c (non-rattlers)",
            "Z − Z_c",
            &an.dz_bins,
            &range,
            &an.dz_fit,
            PAPER_DZ_EXPONENT,
            a.bin_width,
        ),
    )?;
    write_plot(
        out,
        "converged_vs_phi",
        &Plot {
            title: format!("Fraction of members converged ({label})"),
            x_label: "liquid fraction φ".into(),
            y_label: "fraction converged".into(),
            log_x: false,
            log_y: false,
            series: vec![Series::new(
                "all conditions (A)–(D) hold",
                an.converged.iter().map(|c| (c.phi, c.fraction())).collect(),
                Style::Line,
            )],
        },
    )?;
    let final_phi = st.phis.last().copied().unwrap_or(f64::NAN);
    let states: Vec<Vec<f64>> = data
        .members
        .iter()
        .map(|m| m.final_contacts.iter().map(|c| c.2).collect())
        .collect();
    let forces = jamming::force_distribution(&states, a.force_bins);
    // The histogram starts at 0, so the first bin centre is half a bin width.
    let top = match (forces.density.first(), forces.density.last()) {
        (Some(a), Some(b)) => b.0 + a.0,
        _ => 4.0,
    };
    write_plot(
        out,
        "force_distribution",
        &Plot {
            title: format!(
                "Figure 8 (right): contact forces, {} contacts of {} states at φ = {final_phi}",
                forces.contacts, forces.states
            ),
            x_label: "f/⟨f⟩ (each state's own mean)".into(),
            y_label: "probability density".into(),
            log_x: false,
            log_y: false,
            series: vec![
                Series::new("mwfoam", forces.density.clone(), Style::Line),
                Series::new(
                    "exp(−f/⟨f⟩) for comparison",
                    (0..=40)
                        .map(|k| {
                            let x = top * k as f64 / 40.0;
                            (x, (-x).exp())
                        })
                        .collect(),
                    Style::Dashed,
                ),
            ],
        },
    )?;
    let mut picture = None;
    if let Some(m) = data.picture_member() {
        let path = m.picture.as_ref().expect("picture member has a file");
        let (loaded, rec) = io::read_state_record(path)?;
        let phi = loaded.foam.liquid_fraction();
        let opts = FoamPictureOptions {
            title: Some(format!("Figure 8 (left): member {} (seed {})", m.k, m.seed)),
            converged: rec.converged,
            ..FoamPictureOptions::default()
        };
        io::write_atomic(
            &out.join("foam.svg"),
            render::foam_svg(&loaded.foam, &opts).as_bytes(),
        )?;
        io::write_atomic(
            &out.join("foam.csv"),
            render::foam_picture_csv(&loaded.foam).as_bytes(),
        )?;
        io::write_atomic(
            &out.join("foam_contacts.csv"),
            render::contact_network_csv(&loaded.foam).as_bytes(),
        )?;
        picture = Some((m.k, phi));
    }

    // Summary.
    let packing = packing_stats(&an);
    let total_steps: usize = an.converged.iter().map(|c| c.members).sum();
    let conv_steps: usize = an.converged.iter().map(|c| c.converged).sum();
    let stat_json = |s: Option<jamming::Stats>| match s {
        Some(s) => {
            serde_json::json!({"mean": s.mean, "std": s.std, "sem": s.sem, "count": s.count})
        }
        None => serde_json::Value::Null,
    };
    let json = serde_json::json!({
        "schema": "mwfoam-analysis/1",
        "mwfoam_version": env!("CARGO_PKG_VERSION"),
        "members": m_count,
        "members_expected": st.members,
        "members_missing": data.missing,
        "members_with_phi_c": an.phi_c.iter().flatten().count(),
        "settings": data.settings_value,
        "phi_c_fit": {
            "rule": "straight line through sqrt(ε) of the converged states nearest jamming \
                     (largest φ) with ε above the threshold on the first branch (a drop of ε \
                     as φ decreases, a rearrangement, starts a new branch) with at least \
                     min_points of them, extrapolated to ε = 0",
            "energy_threshold": jamming::ENERGY_THRESHOLD,
            "points": jamming::FIT_POINTS,
            "min_points": jamming::MIN_FIT_POINTS,
        },
        "phi_c": stat_json(an.phi_c_stats),
        "packing_fraction": stat_json(packing),
        "paper_packing_fraction": {"mean": PAPER_PACKING.0, "uncertainty": PAPER_PACKING.1},
        "bin_width": a.bin_width,
        "fit_range": {
            "min_dphi": range.min_dphi,
            "max_dphi": if range.max_dphi.is_finite() { Some(range.max_dphi) } else { None },
            "min_count_fraction": range.min_count_fraction,
        },
        "energy_fit": fit_json(&an.energy_fit, PAPER_EPS_EXPONENT),
        "dz_fit": fit_json(&an.dz_fit, PAPER_DZ_EXPONENT),
        "energy_fit_by_range": range_fits_json(&range_fits(&an.energy_bins, &range)),
        "dz_fit_by_range": range_fits_json(&range_fits(&an.dz_bins, &range)),
        "steps": total_steps,
        "converged_steps": conv_steps,
        "force_distribution": {
            "phi": final_phi,
            "states": forces.states,
            "contacts": forces.contacts,
            "bins": a.force_bins,
        },
        "picture": picture.map(|(k, phi)| serde_json::json!({"member": k, "phi": phi})),
    });
    write_json(&out.join("analysis.json"), &json)?;
    let mut o = AnalysisOutcome {
        analysis: an,
        forces,
        members: m_count,
        expected: st.members,
        picture,
        report: String::new(),
    };
    o.report = report(data, &o, packing);
    io::write_atomic(&out.join("analysis.md"), o.report.as_bytes())?;
    Ok(o)
}

/// The statistics of 1 − φc over the members with a fit.
fn packing_stats(an: &EnsembleAnalysis) -> Option<jamming::Stats> {
    jamming::stats(
        &an.phi_c
            .iter()
            .flatten()
            .map(|f| f.packing_fraction())
            .collect::<Vec<_>>(),
    )
}

fn fit_cell(f: &Option<PowerLawFit>) -> String {
    match f {
        Some(f) => format!(
            "β = {} ({} bins, Δφ {:.4}–{:.4})",
            pm(f.exponent, f.exponent_err),
            f.points,
            f.x_min,
            f.x_max
        ),
        None => "no fit (too few bins)".into(),
    }
}

/// analysis.md: our numbers next to the paper's.
fn report(data: &EnsembleData, o: &AnalysisOutcome, packing: Option<jamming::Stats>) -> String {
    let st = &data.settings;
    let an = &o.analysis;
    let mut s = String::new();
    let _ = writeln!(s, "# Ensemble analysis (section 5 of the paper)\n");
    let _ = writeln!(
        s,
        "{} of {} foams × {} bubbles, polydispersity (CV of R) {}, master seed {}; generated at \
         φ = {}, relaxed down in steps of {}, swept φ = {} → {} by {} ({} steps), scheme `{}`, \
         net-force tolerance {:e} γ.\n",
        o.members,
        o.expected,
        st.n_bubbles,
        st.polydispersity_cv,
        st.master_seed,
        st.phi_generate,
        st.compress_step,
        st.from,
        st.to,
        st.step,
        st.phis.len(),
        st.scheme,
        st.parameters.tolerance
    );
    if !data.missing.is_empty() {
        let _ = writeln!(
            s,
            "**Partial ensemble:** {} members missing.\n",
            data.missing.len()
        );
    }
    let _ = writeln!(s, "Reproduce: `{}`\n", st.command());
    let with_fit = an.phi_c.iter().flatten().count();
    let _ = writeln!(s, "| quantity | mwfoam | paper |");
    let _ = writeln!(s, "|---|---|---|");
    match packing {
        Some(p) => {
            let _ = writeln!(
                s,
                "| jamming point, packing fraction 1 − φc | {:.4} ± {:.4} (std over {} members; \
                 standard error {:.4}) | {} ± {} |",
                p.mean, p.std, p.count, p.sem, PAPER_PACKING.0, PAPER_PACKING.1
            );
            let _ = writeln!(
                s,
                "| jamming point, liquid fraction φc | {:.4} | {:.3} |",
                1.0 - p.mean,
                1.0 - PAPER_PACKING.0
            );
        }
        None => {
            let _ = writeln!(
                s,
                "| jamming point | no member gave a fit | {} ± {} |",
                PAPER_PACKING.0, PAPER_PACKING.1
            );
        }
    }
    let _ = writeln!(
        s,
        "| ε ∝ Δφ^β (Figure 6b) | {} | β = {PAPER_EPS_EXPONENT} |",
        fit_cell(&an.energy_fit)
    );
    let _ = writeln!(
        s,
        "| Z − Z_c ∝ Δφ^β (Figure 7) | {} | β = {PAPER_DZ_EXPONENT} |",
        fit_cell(&an.dz_fit)
    );
    let total: usize = an.converged.iter().map(|c| c.members).sum();
    let conv: usize = an.converged.iter().map(|c| c.converged).sum();
    let lowest = an
        .converged
        .iter()
        .filter(|c| c.fraction() < 1.0)
        .map(|c| format!("{:.3}", c.phi))
        .collect::<Vec<_>>();
    let _ = writeln!(
        s,
        "| states converged | {conv} of {total} ({:.1} %){} | all runs down to φ ≈ 0.12 |",
        100.0 * conv as f64 / total.max(1) as f64,
        if lowest.is_empty() {
            String::new()
        } else {
            format!(
                "; not all members at φ = {}{}",
                lowest
                    .iter()
                    .take(6)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", "),
                if lowest.len() > 6 { ", …" } else { "" }
            )
        }
    );
    let _ = writeln!(
        s,
        "| contact forces (Figure 8, right) | {} contacts of {} final states (φ = {}) | a \
         preliminary distribution |\n",
        o.forces.contacts,
        o.forces.states,
        st.phis.last().copied().unwrap_or(f64::NAN)
    );
    let _ = writeln!(
        s,
        "Exponents fitted over parts of the range (the same bins; ε(Δφ) is rounded near the \
         extrapolated φc, so the local slope grows with Δφ):\n"
    );
    let _ = writeln!(s, "| Δφ range | ε exponent | Z − Z_c exponent |");
    let _ = writeln!(s, "|---|---|---|");
    let e_fits = range_fits(&an.energy_bins, &an.range);
    let z_fits = range_fits(&an.dz_bins, &an.range);
    for (((lo, hi), e), (_, z)) in e_fits.iter().zip(&z_fits) {
        let cell = |f: &Option<PowerLawFit>| match f {
            Some(f) => format!("{} ({} bins)", pm(f.exponent, f.exponent_err), f.points),
            None => "—".into(),
        };
        let hi = if hi.is_finite() {
            format!("{hi}")
        } else {
            "end".into()
        };
        let _ = writeln!(s, "| {lo} – {hi} | {} | {} |", cell(e), cell(z));
    }
    let _ = writeln!(s);
    if with_fit == o.members {
        let _ = writeln!(s, "Every member gave a φc.\n");
    } else {
        let _ = writeln!(
            s,
            "{with_fit} of {} members gave a φc; the others have no branch of ε(φ) with {} \
             converged states above ε = {:e} (or its line does not fall towards jamming) and are \
             left out of the averages.\n",
            o.members,
            jamming::MIN_FIT_POINTS,
            jamming::ENERGY_THRESHOLD
        );
    }
    let _ = writeln!(s, "## How these numbers are made\n");
    let _ = writeln!(
        s,
        "- φc per member: the paper's fit, a straight line through sqrt(ε) of the {} converged \
         states nearest jamming (largest φ) with ε > {:e}, extrapolated to ε = 0. The threshold \
         is read as one on ε (states relaxed to 1e-4 γ keep a noise floor ε ~ 1e-8). The points \
         come from one branch of ε(φ): a drop of ε as φ decreases (a rearrangement) starts a new \
         branch, and the first branch with at least 3 points above the threshold is used.",
        jamming::FIT_POINTS,
        jamming::ENERGY_THRESHOLD
    );
    let _ = writeln!(
        s,
        "- Each member's converged states shifted by its own φc (Δφ = φc − φ), ε and Z − Z_c \
         (Z over non-rattlers, Z_c = 4(1 − 1/N') of the N' non-rattlers) averaged in bins of \
         Δφ = {}.",
        an.bin_width
    );
    let _ = writeln!(
        s,
        "- Power laws: least squares on log–log axes through the bin means with mean Δφ ≥ {} \
         and at least {:.0} % of the fullest bin's count; ± is the standard error of the slope. \
         It is statistical only: it does not include the choice of fit range, nor the \
         correlation between bins that share members.",
        an.range.min_dphi,
        100.0 * an.range.min_count_fraction
    );
    if o.members < 200 {
        let _ = writeln!(
            s,
            "- **Noise:** this is a small ensemble ({} members; the paper averaged 1000). φc of \
             single foams scatters from member to member (by several 0.001 for 100-bubble \
             foams; these have {} bubbles), and the exponents move by more than their standard \
             errors when the fit range changes. Compare with the paper only loosely.",
            o.members, st.n_bubbles
        );
    }
    let _ = writeln!(
        s,
        "\nFiles: per_member.csv, shifted.csv, eps_binned.csv, dz_binned.csv, \
         fraction_converged.csv, analysis.json; pictures eps_vs_dphi.svg (Figure 6b), \
         dz_vs_dphi.svg (Figure 7), force_distribution.svg (Figure 8, right), foam.svg \
         (Figure 8, left{}), converged_vs_phi.svg, each with its data as .csv beside it.",
        match o.picture {
            Some((k, phi)) => format!(": member {k} at φ = {phi:.4}"),
            None => String::new(),
        }
    );
    s
}

impl AnalysisOutcome {
    /// One sentence about the analysis: φc, the exponents, the paper's values.
    pub fn summary_line(&self) -> String {
        let o = self;
        let an = &o.analysis;
        let pk = match packing_stats(an) {
            Some(p) => format!(
                "jamming packing fraction {:.4} ± {:.4} (std, {} members)",
                p.mean, p.std, p.count
            ),
            None => "no φc fit".into(),
        };
        let ex = |f: &Option<PowerLawFit>| match f {
            Some(f) => pm(f.exponent, f.exponent_err),
            None => "—".into(),
        };
        format!(
            "{} members: {pk}, ε ∝ Δφ^{} (paper {PAPER_EPS_EXPONENT}), Z − Z_c ∝ Δφ^{} (paper \
         {PAPER_DZ_EXPONENT}); paper packing {} ± {}",
            o.members,
            ex(&an.energy_fit),
            ex(&an.dz_fit),
            PAPER_PACKING.0,
            PAPER_PACKING.1
        )
    }
}
