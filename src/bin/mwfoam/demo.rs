//! `mwfoam demo`: a small ensemble generated, compressed and swept through jamming in
//! parallel, with φc per member by the paper's fit, a summary table and a report.

use crate::cli::DemoArgs;
use crate::fit::{self, fit_phi_c, PhiCFit};
use crate::generate::write_configuration;
use crate::sweep::{self, phi_grid, sweep_settings, write_json, Step, SweepOutput};
use crate::util::{command_line, ensure_dir, thread_pool, CliError};
use indicatif::{ProgressBar, ProgressStyle};
use mwfoam::generate::random_unjammed;
use mwfoam::io::{self, fmt_real, CsvTable, ParamsRecord, StateRecord};
use mwfoam::solver::SolverParams;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

/// The built-in protocol.
const PHI_GENERATE: f64 = 0.25;
const COMPRESS: (f64, f64, f64) = (0.25, 0.19, 0.01);
const SWEEP: (f64, f64, f64) = (0.18, 0.12, 0.002);
/// The paper's jamming point as a packing fraction, with its uncertainty.
const PAPER_PACKING: (f64, f64) = (0.843, 0.003);

/// What one member produced.
struct Member {
    k: usize,
    seed: u64,
    cv: f64,
    cv_paper: f64,
    side: (f64, f64),
    compress: Vec<Step>,
    steps: Vec<Step>,
    fit: Option<PhiCFit>,
    wall_s: f64,
}

pub fn run(a: &DemoArgs) -> Result<(), CliError> {
    if a.members == 0 {
        return Err(CliError::Input(
            "--members 0: need at least one member".into(),
        ));
    }
    if a.n < 2 {
        return Err(CliError::Input(format!(
            "--n {}: need at least 2 bubbles",
            a.n
        )));
    }
    let pool = thread_pool(a.threads)?;
    let compress = phi_grid(COMPRESS.0, COMPRESS.1, COMPRESS.2)?;
    let phis = phi_grid(SWEEP.0, SWEEP.1, SWEEP.2)?;
    let params = SolverParams::default();
    ensure_dir(&a.output)?;
    let settings = serde_json::json!({
        "schema": "mwfoam-demo/1",
        "mwfoam_version": env!("CARGO_PKG_VERSION"),
        "command": command_line(),
        "members": a.members,
        "seeds": (1..=a.members).collect::<Vec<_>>(),
        "n_bubbles": a.n,
        "polydispersity_cv": a.polydispersity,
        "generator": "random_unjammed",
        "phi_generate": PHI_GENERATE,
        "compress": {"from": COMPRESS.0, "to": COMPRESS.1, "step": COMPRESS.2},
        "sweep": {"from": SWEEP.0, "to": SWEEP.1, "step": SWEEP.2},
        "scheme": params.scheme.name(),
        "parameters": ParamsRecord::from(&params),
        "phi_c_fit": {
            "energy_threshold": fit::ENERGY_THRESHOLD,
            "points": fit::FIT_POINTS,
            "min_points": fit::MIN_FIT_POINTS,
        },
    });
    write_json(&a.output.join("demo.json"), &settings)?;
    eprintln!(
        "demo: {} foams × {} bubbles, polydispersity {}, seeds 1..{}, generated at φ = {}, \
         compressed {} → {} by {}, swept {} → {} by {} on {} threads → {}",
        a.members,
        a.n,
        a.polydispersity,
        a.members,
        PHI_GENERATE,
        COMPRESS.0,
        COMPRESS.1,
        COMPRESS.2,
        SWEEP.0,
        SWEEP.1,
        SWEEP.2,
        pool.current_num_threads(),
        a.output.display()
    );
    let terminal = std::io::stderr().is_terminal();
    let bar = if terminal {
        let b = ProgressBar::new((a.members * (compress.len() + phis.len())) as u64);
        b.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} steps  {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let t = Instant::now();
    let results: Vec<Result<Member, CliError>> = pool.install(|| {
        (1..=a.members)
            .into_par_iter()
            .map(|k| {
                let m = run_member(k, a, &compress, &phis, &params, &bar)?;
                let line = member_line(&m, phis.len());
                if terminal {
                    bar.println(line);
                } else {
                    eprintln!("{line}");
                }
                Ok(m)
            })
            .collect()
    });
    bar.finish_and_clear();
    let members: Vec<Member> = results.into_iter().collect::<Result<_, _>>()?;
    let wall = t.elapsed().as_secs_f64();
    write_summary(&a.output.join("summary.csv"), &members, &phis)?;
    let report = report(a, &members, &phis, wall, pool.current_num_threads());
    io::write_atomic(&a.output.join("report.md"), report.as_bytes())?;
    eprintln!(
        "demo: done in {wall:.1} s; {} → {}",
        fit_sentence(&members),
        a.output.join("report.md").display()
    );
    Ok(())
}

fn run_member(
    k: usize,
    a: &DemoArgs,
    compress: &[f64],
    phis: &[f64],
    params: &SolverParams,
    bar: &ProgressBar,
) -> Result<Member, CliError> {
    let t = Instant::now();
    let seed = k as u64;
    let dir = a.output.join(format!("member_{k}"));
    ensure_dir(&dir)?;
    let mut foam = random_unjammed(a.n, a.polydispersity, PHI_GENERATE, seed).map_err(|e| {
        CliError::Input(format!(
            "member {k}: cannot generate {} bubbles at φ = {PHI_GENERATE} (seed {seed}): {e}",
            a.n
        ))
    })?;
    write_configuration(&dir.join("start.xyz"), &foam, seed, a.polydispersity)?;
    let command = command_line();
    let mut settings = sweep_settings("generated", phis, params, Some(seed), &foam);
    settings["member"] = k.into();
    settings["compress"] = serde_json::json!(compress);
    write_json(&dir.join("sweep.json"), &settings)?;
    let pre = SweepOutput {
        csv: dir.join("compress.csv"),
        states_dir: None,
        seed: Some(seed),
        command: command.clone(),
    };
    let compress_steps = sweep::sweep(&mut foam, compress, params, &pre, |_| bar.inc(1))?;
    let out = SweepOutput {
        csv: dir.join("sweep.csv"),
        states_dir: None,
        seed: Some(seed),
        command: command.clone(),
    };
    let steps = sweep::sweep(&mut foam, phis, params, &out, |_| bar.inc(1))?;
    if let Some(last) = steps.last() {
        let rec = StateRecord::new(&foam, Some(&last.report), params, Some(seed), Some(command));
        io::write_state(&dir.join("final.json"), &rec)?;
    }
    let points: Vec<(f64, f64)> = steps
        .iter()
        .filter(|s| s.report.converged)
        .map(|s| (s.phi, s.energy))
        .collect();
    let b = foam.bubbles();
    Ok(Member {
        k,
        seed,
        cv: b.polydispersity_cv(),
        cv_paper: b.polydispersity_paper(),
        side: (foam.periodic_box().lx(), foam.periodic_box().ly()),
        compress: compress_steps,
        fit: fit_phi_c(&points),
        steps,
        wall_s: t.elapsed().as_secs_f64(),
    })
}

fn converged(steps: &[Step]) -> usize {
    steps.iter().filter(|s| s.report.converged).count()
}

fn member_line(m: &Member, total: usize) -> String {
    let fit = match &m.fit {
        Some(f) => format!(
            "φc = {:.4} (packing {:.4}, {} points)",
            f.phi_c,
            f.packing_fraction(),
            f.points
        ),
        None => "no φc fit (too few converged points with ε > 1e-4)".into(),
    };
    format!(
        "demo: member {} (seed {}): {}/{} sweep steps converged, {fit}, {:.1} s",
        m.k,
        m.seed,
        converged(&m.steps),
        total,
        m.wall_s
    )
}

/// Mean and sample standard deviation (0 for one value).
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let std = if v.len() > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (mean, std)
}

fn packings(members: &[Member]) -> Vec<f64> {
    members
        .iter()
        .filter_map(|m| m.fit.map(|f| f.packing_fraction()))
        .collect()
}

fn fit_sentence(members: &[Member]) -> String {
    let p = packings(members);
    if p.is_empty() {
        return "no member gave a φc fit".into();
    }
    let (mean, std) = mean_std(&p);
    format!(
        "jamming packing fraction {mean:.4} ± {std:.4} over {} members (paper {} ± {})",
        p.len(),
        PAPER_PACKING.0,
        PAPER_PACKING.1
    )
}

/// Per φ of the sweep: mean ε, mean Z without rattlers, fraction converged (over members).
fn summary_rows(members: &[Member], phis: &[f64]) -> Vec<(f64, f64, f64, f64)> {
    let m = members.len() as f64;
    phis.iter()
        .enumerate()
        .map(|(i, &phi)| {
            let e = members.iter().map(|x| x.steps[i].energy).sum::<f64>() / m;
            let z = members
                .iter()
                .map(|x| x.steps[i].coord.z_nonrattler)
                .sum::<f64>()
                / m;
            let c = members
                .iter()
                .filter(|x| x.steps[i].report.converged)
                .count() as f64
                / m;
            (phi, e, z, c)
        })
        .collect()
}

fn write_summary(path: &Path, members: &[Member], phis: &[f64]) -> Result<(), CliError> {
    let mut t = CsvTable::new(&[
        "phi",
        "mean_energy_per_bubble",
        "mean_z_nonrattler",
        "fraction_converged",
        "members",
    ]);
    for (phi, e, z, c) in summary_rows(members, phis) {
        t.push(&[
            fmt_real(phi),
            fmt_real(e),
            fmt_real(z),
            fmt_real(c),
            members.len().to_string(),
        ]);
    }
    t.write(path)?;
    Ok(())
}

fn report(a: &DemoArgs, members: &[Member], phis: &[f64], wall: f64, threads: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# mwfoam demo\n");
    let _ = writeln!(
        s,
        "{} foams × {} bubbles, polydispersity (CV of R) {}, seeds 1..{}; generated unjammed at \
         φ = {PHI_GENERATE}, relaxed {} → {} in steps of {}, then swept φ = {} → {} in steps of \
         {} ({} steps), each step from the previous equilibrium; scheme `fire`, net-force \
         tolerance 1e-4 γ. Wall time {wall:.1} s on {threads} threads.\n",
        a.members,
        a.n,
        a.polydispersity,
        a.members,
        COMPRESS.0,
        COMPRESS.1,
        COMPRESS.2,
        SWEEP.0,
        SWEEP.1,
        SWEEP.2,
        phis.len()
    );
    let _ = writeln!(s, "Command: `{}`\n", command_line());
    let _ = writeln!(s, "## Jamming point\n");
    let _ = writeln!(
        s,
        "Per member, the paper's fit: a straight line through sqrt(ε) against φ over the {} \
         converged points nearest jamming (largest φ) with ε > {:e}, extrapolated to ε = 0 \
         (φc as liquid fraction; 1 − φc as packing fraction). The threshold is read as one on \
         ε: unjammed states relaxed to 1e-4 γ keep a noise floor ε ~ 1e-8, i.e. sqrt(ε) ~ \
         1e-4.\n",
        fit::FIT_POINTS,
        fit::ENERGY_THRESHOLD
    );
    let _ = writeln!(
        s,
        "| member | seed | CV | paper's formula | box | φc | packing 1 − φc | points | converged (sweep) | converged (compression) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for m in members {
        let (pc, pk, np) = match &m.fit {
            Some(f) => (
                format!("{:.4}", f.phi_c),
                format!("{:.4}", f.packing_fraction()),
                f.points.to_string(),
            ),
            None => ("—".into(), "—".into(), "0".into()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:.4} | {:.2} × {:.2} | {pc} | {pk} | {np} | {}/{} | {}/{} |",
            m.k,
            m.seed,
            m.cv,
            m.cv_paper,
            m.side.0,
            m.side.1,
            converged(&m.steps),
            m.steps.len(),
            converged(&m.compress),
            m.compress.len()
        );
    }
    let p = packings(members);
    let _ = writeln!(s);
    if p.is_empty() {
        let _ = writeln!(
            s,
            "No member gave a fit (too few converged points with ε > 1e-4).\n"
        );
    } else {
        let (mean, std) = mean_std(&p);
        let sem = std / (p.len() as f64).sqrt();
        let _ = writeln!(
            s,
            "Packing fraction at jamming: **{mean:.4}** (standard deviation {std:.4} over {} \
             members, standard error {sem:.4}); liquid fraction φc = {:.4}. The paper: \
             **{} ± {}** (1000 foams × 100 bubbles, polydispersity 0.21).\n",
            p.len(),
            1.0 - mean,
            PAPER_PACKING.0,
            PAPER_PACKING.1
        );
    }
    let total: usize = members.iter().map(|m| m.steps.len()).sum();
    let conv: usize = members.iter().map(|m| converged(&m.steps)).sum();
    let _ = writeln!(
        s,
        "Converged: {conv} of {total} sweep steps ({:.1} %).\n",
        100.0 * conv as f64 / total.max(1) as f64
    );
    let _ = writeln!(s, "## Ensemble averages (summary.csv)\n");
    let _ = writeln!(
        s,
        "| φ | mean ε | mean Z (no rattlers) | fraction converged |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for (phi, e, z, c) in summary_rows(members, phis) {
        let _ = writeln!(s, "| {phi:.3} | {e:.3e} | {z:.3} | {c:.2} |");
    }
    let _ = writeln!(
        s,
        "\nFiles: `member_<k>/sweep.csv` (one row per step), `member_<k>/compress.csv`, \
         `member_<k>/start.xyz`, `member_<k>/final.json`, `summary.csv`, `demo.json` (settings)."
    );
    s
}
