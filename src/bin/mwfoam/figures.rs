//! `mwfoam hexagonal` (Figure 6a), `mwfoam two-bubble` (Figure 3) and `mwfoam render`.

use crate::cli::{HexagonalArgs, RenderArgs, TwoBubbleArgs};
use crate::sweep::{read_input, solver_params, Input};
use crate::util::{ensure_dir, thread_pool, CliError, Stop, Watch};
use mwfoam::io;
use mwfoam::reference::hexagonal_wet_limit;
use mwfoam::render::{self, FoamPictureOptions};
use mwfoam::solver::{Progress, SolverParams};
use mwfoam::study::two_bubble::{self, TwoBubbleSpec};
use mwfoam::study::{self, HexagonalObserver, HexagonalRow, HexagonalSpec};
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

pub fn run_two_bubble(a: &TwoBubbleArgs) -> Result<(), CliError> {
    let spec = TwoBubbleSpec {
        max_force: a.max_force,
        points: a.points,
    };
    spec.forces()?;
    ensure_dir(&a.output)?;
    let t = Instant::now();
    let outcome = two_bubble::run_two_bubble(&spec, &a.output)?;
    log!(
        "two-bubble: {} rows in {:.1} s; largest |relative error| of eq. (9) {:.2} % for f ≤ {} → {}",
        outcome.rows.len(),
        t.elapsed().as_secs_f64(),
        100.0 * outcome.worst_error(),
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
