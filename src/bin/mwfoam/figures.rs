//! `mwfoam hexagonal` (Figure 6a), `mwfoam two-bubble` (Figure 3) and `mwfoam render`.

use crate::cli::{HexagonalArgs, RenderArgs, TwoBubbleArgs};
use crate::sweep::{read_input, solver_params, Input};
use crate::util::{ensure_dir, thread_pool, CliError};
use mwfoam::analysis::energy_per_bubble;
use mwfoam::generate::hexagonal;
use mwfoam::io::{self, fmt_real, CsvTable};
use mwfoam::jamming::log_spaced;
use mwfoam::morse_witten::two_bubble_separation_change;
use mwfoam::reference::{eq20, hexagonal_energy, hexagonal_force, hexagonal_wet_limit, princen};
use mwfoam::render::{self, FoamPictureOptions, Plot, Series, Style};
use mwfoam::solver::relax;
use mwfoam::study::report::write_plot;
use mwfoam::two_bubble::{two_bubble_table, MAX_FORCE};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

struct HexRow {
    dphi: f64,
    phi: f64,
    converged: bool,
    stop: String,
    f_mean: f64,
    f_spread: f64,
    eps: f64,
    contacts: usize,
    iterations: usize,
}

pub fn run_hexagonal(a: &HexagonalArgs) -> Result<(), CliError> {
    let pool = thread_pool(a.solve.threads)?;
    let params = solver_params(&a.solve);
    let phi_c = hexagonal_wet_limit();
    if a.to >= phi_c {
        return Err(CliError::Input(format!(
            "--to {}: Δφ must stay below the wet limit φc = {phi_c:.6} (φ = φc − Δφ > 0)",
            a.to
        )));
    }
    let count = (a.to / a.step + 1e-9).floor() as usize;
    if count == 0 || count > 100_000 {
        return Err(CliError::Input(format!(
            "--to {} --step {}: makes {count} steps (need 1 to 100000)",
            a.to, a.step
        )));
    }
    let mut foam = hexagonal(a.cols, a.rows, phi_c)
        .map_err(|e| CliError::Input(format!("--cols {} --rows {}: {e}", a.cols, a.rows)))?;
    ensure_dir(&a.output)?;
    log!(
        "hexagonal: {} × {} lattice stepped down from the wet limit φc = {phi_c:.6} to Δφ = {} \
         by {}, scheme {}, tolerance {:e}",
        a.cols,
        a.rows,
        a.to,
        a.step,
        params.scheme,
        params.tolerances.net_force
    );
    let t = Instant::now();
    let mut rows = Vec::new();
    for s in 1..=count {
        let dphi = ((s as f64 * a.step) * 1e12).round() / 1e12;
        let phi = phi_c - dphi;
        foam.set_liquid_fraction(phi)
            .map_err(|e| CliError::Input(format!("Δφ = {dphi}: {e}")))?;
        let r = pool.install(|| relax(&mut foam, &params));
        let f = &foam.contacts().force;
        let (f_mean, f_spread) = if f.is_empty() {
            (0.0, 0.0)
        } else {
            let mean = f.iter().sum::<f64>() / f.len() as f64;
            let lo = f.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (mean, hi - lo)
        };
        rows.push(HexRow {
            dphi,
            phi,
            converged: r.converged,
            stop: r.stop.code().to_string(),
            f_mean,
            f_spread,
            eps: energy_per_bubble(&foam),
            contacts: foam.contacts().len(),
            iterations: r.iterations,
        });
    }
    let mut table = CsvTable::new(&[
        "dphi",
        "phi",
        "converged",
        "stop",
        "iterations",
        "contacts",
        "force",
        "force_spread",
        "energy_per_bubble",
        "force_analytic",
        "energy_morse_witten",
        "energy_princen",
        "energy_eq20",
        "rel_dev_morse_witten",
        "rel_dev_princen",
    ]);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Hexagonal foam (Figure 6a)\n\n{} × {} monodisperse bubbles stepped down from the wet \
         limit φc = 1 − π/(2√3) = {phi_c:.7}, scheme `{}`, net-force tolerance {:e} γ. \
         Simulated ε against the analytic Morse–Witten solution, Princen's exact result and \
         eq. (20). Relative deviations are (simulated − reference)/reference.\n",
        a.cols, a.rows, params.scheme, params.tolerances.net_force
    );
    let _ = writeln!(
        md,
        "| Δφ | converged | f (mwfoam) | f (analytic) | ε (mwfoam) | ε Morse–Witten | ε Princen | ε eq. 20 | vs MW | vs Princen |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    let mut worst: f64 = 0.0;
    for r in &rows {
        let (fa, emw, ep, e20) = (
            hexagonal_force(r.dphi),
            hexagonal_energy(r.dphi),
            princen(r.phi),
            eq20(r.dphi),
        );
        // Deviations only for equilibria (a step that failed keeps the last good state).
        let (dmw, dp) = if r.converged {
            ((r.eps - emw) / emw, (r.eps - ep) / ep)
        } else {
            (f64::NAN, f64::NAN)
        };
        if r.converged && dmw.is_finite() {
            worst = worst.max(dmw.abs());
        }
        table.push(&[
            fmt_real(r.dphi),
            fmt_real(r.phi),
            r.converged.to_string(),
            r.stop.clone(),
            r.iterations.to_string(),
            r.contacts.to_string(),
            fmt_real(r.f_mean),
            fmt_real(r.f_spread),
            fmt_real(r.eps),
            fmt_real(fa),
            fmt_real(emw),
            fmt_real(ep),
            fmt_real(e20),
            fmt_real(dmw),
            fmt_real(dp),
        ]);
        let num = |v: f64| {
            if v.is_finite() {
                format!("{v:.6e}")
            } else {
                "—".into()
            }
        };
        let _ = writeln!(
            md,
            "| {:.3} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.dphi,
            if r.converged {
                "yes".to_string()
            } else {
                r.stop.clone()
            },
            if r.converged {
                format!("{:.6}", r.f_mean)
            } else {
                "—".into()
            },
            if fa.is_finite() {
                format!("{fa:.6}")
            } else {
                "none".into()
            },
            if r.converged {
                num(r.eps)
            } else {
                "—".into()
            },
            num(emw),
            num(ep),
            num(e20),
            if r.converged && dmw.is_finite() {
                format!("{dmw:+.1e}")
            } else {
                "—".into()
            },
            if r.converged {
                format!("{dp:+.2e}")
            } else {
                "—".into()
            },
        );
    }
    let failed: Vec<f64> = rows
        .iter()
        .filter(|r| !r.converged)
        .map(|r| r.dphi)
        .collect();
    let _ = writeln!(
        md,
        "\nLargest |relative deviation| from the analytic Morse–Witten ε over the converged \
         steps: {worst:.1e}. {}\n\nThe hexagonal Morse–Witten equations have no solution past \
         x/R = 2k² (f = 4k = 0.35562, Δφ ≈ 0.02937).\n\nFiles: hexagonal.csv (this table), \
         eps_hexagonal.svg with its data eps_hexagonal.csv.",
        if failed.is_empty() {
            "Every step converged.".to_string()
        } else {
            format!(
                "Not converged at Δφ = {}.",
                failed
                    .iter()
                    .map(|d| format!("{d:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    table.write(&a.output.join("hexagonal.csv"))?;
    io::write_atomic(&a.output.join("hexagonal.md"), md.as_bytes())?;
    let limit: f64 = 0.0293;
    let grid = log_spaced(a.step.min(5e-4), limit.min(a.to), 80);
    let plot = Plot {
        title: format!(
            "Figure 6a: hexagonal foam ({} × {}), ε vs Δφ",
            a.cols, a.rows
        ),
        x_label: "Δφ = φc − φ".into(),
        y_label: "ε (eq. 18, per bubble)".into(),
        log_x: true,
        log_y: true,
        series: vec![
            Series::new(
                "mwfoam (simulation)",
                rows.iter()
                    .filter(|r| r.converged)
                    .map(|r| (r.dphi, r.eps))
                    .collect(),
                Style::Points,
            ),
            Series::new(
                "Morse–Witten, analytic",
                grid.iter().map(|&d| (d, hexagonal_energy(d))).collect(),
                Style::Dashed,
            ),
            Series::new(
                "Princen (exact)",
                grid.iter().map(|&d| (d, princen(phi_c - d))).collect(),
                Style::Line,
            ),
            Series::new(
                "eq. (20)",
                grid.iter().map(|&d| (d, eq20(d))).collect(),
                Style::Dashed,
            ),
        ],
    };
    write_plot(&a.output, "eps_hexagonal", &plot)?;
    log!(
        "hexagonal: {} of {} steps converged in {:.1} s; largest relative deviation from the \
         analytic Morse–Witten ε {worst:.1e}{} → {}",
        rows.len() - failed.len(),
        rows.len(),
        t.elapsed().as_secs_f64(),
        if failed.is_empty() {
            String::new()
        } else {
            format!(
                "; not converged from Δφ = {:.3} (validity limit ≈ 0.02937)",
                failed[0]
            )
        },
        a.output.display()
    );
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Two bubbles (Figure 3).
// ---------------------------------------------------------------------------------------

/// ΔR/R0 of Figure 3.
pub const TWO_BUBBLE_DELTA_R: [f64; 3] = [0.0, 0.2, 0.4];

pub fn run_two_bubble(a: &TwoBubbleArgs) -> Result<(), CliError> {
    if a.max_force >= MAX_FORCE {
        return Err(CliError::Input(format!(
            "--max-force {}: the profile self-intersects beyond f = {MAX_FORCE:.3}",
            a.max_force
        )));
    }
    if a.points == 0 || a.points > 200 {
        return Err(CliError::Input(format!(
            "--points {}: need 1 to 200 forces",
            a.points
        )));
    }
    ensure_dir(&a.output)?;
    let forces: Vec<f64> = (1..=a.points)
        .map(|k| a.max_force * k as f64 / a.points as f64)
        .collect();
    let t = Instant::now();
    let rows = two_bubble_table(&forces, &TWO_BUBBLE_DELTA_R);
    let mut table = CsvTable::new(&[
        "delta_r",
        "force",
        "geometric",
        "eq9",
        "eq9_relative_error",
        "linear",
        "linear_relative_error",
    ]);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Two bubbles (Figure 3)\n\nR1 = 1 + ΔR, R2 = 1 − ΔR pressed together by a point \
         force f: 1 − Δ12/2R0 from overlapping the drawn outlines (geometric) against eq. (9) \
         and its linear part 3f/4π; relative errors are (theory − geometric)/geometric.\n"
    );
    let _ = writeln!(
        md,
        "| ΔR | f | geometric 1 − Δ12/2R0 | eq. (9) | eq. (9) rel. error | linear-only rel. error |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    let mut worst: f64 = 0.0;
    for r in &rows {
        let linear = 3.0 * r.force / (4.0 * PI);
        worst = worst.max(r.eq9_relative_error.abs());
        table.push(&[
            fmt_real(r.delta_r),
            fmt_real(r.force),
            fmt_real(r.separation_change),
            fmt_real(r.eq9),
            fmt_real(r.eq9_relative_error),
            fmt_real(linear),
            fmt_real(r.linear_relative_error),
        ]);
        let _ = writeln!(
            md,
            "| {:.1} | {:.3} | {:.6} | {:.6} | {:+.4} | {:+.3} |",
            r.delta_r,
            r.force,
            r.separation_change,
            r.eq9,
            r.eq9_relative_error,
            r.linear_relative_error
        );
    }
    let _ = writeln!(
        md,
        "\nLargest |relative error| of eq. (9) for f ≤ {}: {:.2} % (the paper: below 2 % for \
         f < 0.5).\n\nFiles: two_bubble_table.csv (this table), two_bubble.svg and \
         two_bubble_error.svg with their data beside them (.csv).",
        a.max_force,
        100.0 * worst
    );
    table.write(&a.output.join("two_bubble_table.csv"))?;
    io::write_atomic(&a.output.join("two_bubble.md"), md.as_bytes())?;
    let fine: Vec<f64> = (0..=50).map(|k| a.max_force * k as f64 / 50.0).collect();
    let mut series = Vec::new();
    for &dr in &TWO_BUBBLE_DELTA_R {
        series.push(Series::new(
            format!("geometric, ΔR = {dr}"),
            rows.iter()
                .filter(|r| r.delta_r == dr)
                .map(|r| (r.force, r.separation_change))
                .collect(),
            Style::Points,
        ));
        series.push(Series::new(
            format!("eq. (9), ΔR = {dr}"),
            fine.iter()
                .map(|&f| (f, two_bubble_separation_change(f, dr)))
                .collect(),
            Style::Line,
        ));
    }
    series.push(Series::new(
        "linear part 3f/4π",
        fine.iter().map(|&f| (f, 3.0 * f / (4.0 * PI))).collect(),
        Style::Dashed,
    ));
    write_plot(
        &a.output,
        "two_bubble",
        &Plot {
            title: "Figure 3: two bubbles, change in separation vs force".into(),
            x_label: "f = F/γ".into(),
            y_label: "1 − Δ12/(2R0)".into(),
            log_x: false,
            log_y: false,
            series,
        },
    )?;
    write_plot(
        &a.output,
        "two_bubble_error",
        &Plot {
            title: "Figure 3: relative error of eq. (9)".into(),
            x_label: "f = F/γ".into(),
            y_label: "(eq. 9 − geometric)/geometric (%)".into(),
            log_x: false,
            log_y: false,
            series: TWO_BUBBLE_DELTA_R
                .iter()
                .map(|&dr| {
                    Series::new(
                        format!("ΔR = {dr}"),
                        rows.iter()
                            .filter(|r| r.delta_r == dr)
                            .map(|r| (r.force, 100.0 * r.eq9_relative_error))
                            .collect(),
                        Style::Line,
                    )
                })
                .collect(),
        },
    )?;
    log!(
        "two-bubble: {} rows in {:.1} s; largest |relative error| of eq. (9) {:.2} % for f ≤ {} → {}",
        rows.len(),
        t.elapsed().as_secs_f64(),
        100.0 * worst,
        a.max_force,
        a.output.display()
    );
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Render.
// ---------------------------------------------------------------------------------------

/// `PICTURE.csv` and `PICTURE_contacts.csv` beside `PICTURE.svg`.
fn beside(picture: &std::path::Path) -> (PathBuf, PathBuf) {
    let stem = picture
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "picture".into());
    (
        picture.with_file_name(format!("{stem}.csv")),
        picture.with_file_name(format!("{stem}_contacts.csv")),
    )
}

/// Whether the state in `path` was relaxed and converged, as it records it: `converged` of a
/// JSON state or of an extended XYZ comment line (None: not relaxed, or not recorded).
fn recorded_converged(path: &std::path::Path) -> Option<bool> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "json" => io::read_state_record(path).ok()?.1.converged,
        "xyz" | "extxyz" => {
            let text = std::fs::read_to_string(path).ok()?;
            text.lines().nth(1)?.split_whitespace().find_map(|w| {
                let (k, v) = w.split_once('=')?;
                k.eq_ignore_ascii_case("converged")
                    .then(|| matches!(v.trim_matches('"'), "T" | "True" | "true"))
            })
        }
        _ => None,
    }
}

pub fn run_render(a: &RenderArgs) -> Result<(), CliError> {
    let (csv, contacts) = beside(&a.output);
    if csv == a.output || contacts == a.output {
        return Err(CliError::Input(format!(
            "-o {}: the picture would overwrite its own CSV; name it .svg",
            a.output.display()
        )));
    }
    let Input { foam, .. } = read_input(&a.input)?;
    let opts = FoamPictureOptions {
        width_px: a.width,
        show_forces: !a.no_forces,
        show_energy: !a.no_energy,
        title: a.title.clone(),
        converged: recorded_converged(&a.input.input),
    };
    if let Some(dir) = a.output.parent().filter(|d| !d.as_os_str().is_empty()) {
        ensure_dir(dir)?;
    }
    let problems = render::inconsistencies(&foam);
    for p in &problems {
        log!(
            "mwfoam: warning: {}: inconsistent state: {p}",
            a.input.input.display()
        );
    }
    io::write_atomic(&a.output, render::foam_svg(&foam, &opts).as_bytes())?;
    io::write_atomic(&csv, render::foam_picture_csv(&foam).as_bytes())?;
    io::write_atomic(&contacts, render::contact_network_csv(&foam).as_bytes())?;
    log!(
        "render: {} bubbles, {} contacts, φ = {:.4} → {} (+ {}, {})",
        foam.len(),
        foam.contacts().len(),
        foam.liquid_fraction(),
        a.output.display(),
        csv.display(),
        contacts.display()
    );
    Ok(())
}
