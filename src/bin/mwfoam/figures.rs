//! `mwfoam hexagonal` (Figure 6a), `mwfoam two-bubble` (Figure 3) and `mwfoam render`.

use crate::cli::{HexagonalArgs, RenderArgs, TwoBubbleArgs};
use crate::sweep::{read_input, solver_params, Input};
use crate::util::{ensure_dir, thread_pool, CliError, Stop, Watch};
use mwfoam::io::{self, fmt_real, CsvTable};
use mwfoam::morse_witten::two_bubble_separation_change;
use mwfoam::reference::hexagonal_wet_limit;
use mwfoam::render::{self, FoamPictureOptions, Plot, Series, Style};
use mwfoam::solver::{Progress, SolverParams};
use mwfoam::study::report::write_plot;
use mwfoam::study::{self, HexagonalObserver, HexagonalRow, HexagonalSpec};
use mwfoam::two_bubble::{two_bubble_table, MAX_FORCE};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// The messages of `mwfoam hexagonal`: a progress line of a long step every 15 s.
struct HexagonalMessages<'a> {
    params: &'a SolverParams,
    /// The step in progress and its watch.
    watch: Option<(f64, Watch<'static>)>,
}

impl HexagonalObserver for HexagonalMessages<'_> {
    fn iteration(&mut self, dphi: f64, p: &Progress) {
        if self.watch.as_ref().is_none_or(|(at, _)| *at != dphi) {
            let label = Some(format!("hexagonal: Δφ = {dphi:.4}"));
            self.watch = Some((dphi, Watch::new(label, None, self.params)));
        }
        let (_, watch) = self.watch.as_mut().expect("just set");
        watch.observe(p);
    }

    fn step(&mut self, _row: &HexagonalRow) {
        self.watch = None;
    }
}

pub fn run_hexagonal(a: &HexagonalArgs) -> Result<(), CliError> {
    let stop = Stop::install(None)?;
    let pool = thread_pool(a.solve.threads)?;
    let spec = HexagonalSpec {
        cols: a.cols,
        rows: a.rows,
        step: a.step,
        to: a.to,
        params: solver_params(&a.solve),
    };
    spec.check()?;
    ensure_dir(&a.output)?;
    log!(
        "hexagonal: {} × {} lattice stepped down from the wet limit φc = {:.6} to Δφ = {} \
         by {}, scheme {}, tolerance {:e}",
        a.cols,
        a.rows,
        hexagonal_wet_limit(),
        a.to,
        a.step,
        spec.params.scheme,
        spec.params.tolerances.net_force
    );
    let t = Instant::now();
    let mut messages = HexagonalMessages {
        params: &spec.params,
        watch: None,
    };
    let outcome =
        pool.install(|| study::run_hexagonal(&spec, &a.output, stop.token(), &mut messages))?;
    let failed = outcome.failed();
    log!(
        "hexagonal: {} of {} steps converged in {:.1} s; largest relative deviation from the \
         analytic Morse–Witten ε {:.1e}{} → {}",
        outcome.rows.len() - failed.len(),
        outcome.rows.len(),
        t.elapsed().as_secs_f64(),
        outcome.worst_deviation(),
        match failed.first() {
            None => String::new(),
            Some(d) => format!("; not converged from Δφ = {d:.3} (validity limit ≈ 0.02937)"),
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
