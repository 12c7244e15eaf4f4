//! Sweeps: a foam relaxed at every φ of a grid in turn, each step from the previous
//! equilibrium, into a directory that a rerun resumes.
//!
//! [`run_sweep`] writes each step's state, then its row of `sweep.csv` (the row marks the
//! step finished), and goes on from the state as written. When its [`Stop`] fires it stops
//! the relaxation in progress at its next iteration, abandons that step and starts no new
//! one; a rerun with the same settings ([`sweep_resume_point`]) skips the finished rows and
//! restarts from the last finished state, so it computes exactly what the uninterrupted
//! sweep would have. [`sweep_steps`] is the loop alone, without a directory.

use super::files::{
    create_dir, different_settings, first_difference, fnv1a64, read_csv, read_json, write_json,
};
use super::rows::{Step, SweepRow, SWEEP_COLUMNS};
use super::{Stop, StopCause, StudyError};
use crate::foam::Foam;
use crate::io::{self, fmt_real, CsvTable, ParamsRecord, StateRecord};
use crate::solver::{Control, Progress, SolverParams, StopReason};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The liquid fractions from `from` to `to` (either direction) in steps of `step`; `to` is
/// included when it lies on the grid (within 1e-9 of a step). Values are rounded to 12
/// decimals so that 0.18 − 60 × 0.001 prints as 0.12.
pub fn phi_grid(from: f64, to: f64, step: f64) -> Result<Vec<f64>, StudyError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(StudyError::Invalid(format!("--step {step} must be > 0")));
    }
    let span = (to - from).abs();
    let count = (span / step + 1e-9).floor() + 1.0;
    if count > 1e6 {
        return Err(StudyError::Invalid(format!(
            "--from {from} --to {to} --step {step} makes {count} steps (at most 1e6)"
        )));
    }
    let sign = if to < from { -1.0 } else { 1.0 };
    Ok((0..count as usize)
        .map(|k| ((from + sign * k as f64 * step) * 1e12).round() / 1e12)
        .collect())
}

/// `state_<phi>.json` with φ to 4 decimals.
pub fn state_name(phi: f64) -> String {
    format!("state_{phi:.4}.json")
}

/// Refuse grids whose state file names (φ with 4 decimals) would collide.
pub fn check_state_names(phis: &[f64], step: f64) -> Result<(), StudyError> {
    let mut names: Vec<String> = phis.iter().map(|&p| state_name(p)).collect();
    names.dedup();
    if names.len() != phis.len() {
        return Err(StudyError::Invalid(format!(
            "--step {step} is below 1e-4: state files are named by φ with 4 decimals and would \
             overwrite each other"
        )));
    }
    Ok(())
}

/// Where [`sweep_steps`] writes: the table (if wanted), the per-step states (if wanted) and
/// what they record, and when to stop early.
#[derive(Debug, Clone, Default)]
pub struct StepOutput<'a> {
    /// Rewritten after every step when given (so it is always complete on disk).
    pub csv: Option<PathBuf>,
    /// Rows of the steps finished before (a resumed sweep): the table starts with them.
    pub done_rows: Vec<SweepRow>,
    /// Where `state_<phi>.json` of every step goes (None: no states).
    pub states_dir: Option<&'a Path>,
    /// The seed the states record.
    pub seed: Option<u64>,
    /// The command the states record.
    pub command: String,
    /// Checked before every step and during it: when it fires, no new step starts and the
    /// step in progress is abandoned (not written: a resumed sweep redoes it).
    pub stop: Option<&'a Stop>,
    /// The foam is not known to be an equilibrium (a sweep's own start, not a state it reached
    /// before): until a step reaches a state, steps run `continued` ([`Step::run`]), so
    /// that a start past the validity limit at the first φ is walked there as `relax` walks
    /// it. Every later step is one relaxation from the state before, as a sweep's are.
    pub continue_from_start: bool,
}

/// Relax `foam` at every φ of `phis` in turn: each step starts from the last state reached.
/// After every step the state is written to `states_dir/state_<phi>.json` when
/// `out.states_dir` is given (and the sweep goes on from the state as written, so that a
/// sweep resumed from that file computes exactly what this one computes next), then the
/// whole table (`out.done_rows` and the new rows) is rewritten (atomically) to `out.csv`
/// when given: a row in the table means its step and state are finished. A step that
/// reaches no state ([`Step::reached`] None) writes no state file, its row has empty
/// measured cells, and `foam` goes back to the state the step started from, so the next
/// step starts from there. `observer` sees every iteration and then the step; then
/// `on_step` is called with the step and the foam (its error ends the sweep). When
/// `out.stop` fires the sweep returns [`StudyError::Stopped`].
pub fn sweep_steps(
    foam: &mut Foam,
    phis: &[f64],
    params: &SolverParams,
    out: &StepOutput,
    observer: &mut dyn SweepObserver,
    mut on_step: impl FnMut(&Step, &Foam) -> Result<(), StudyError>,
) -> Result<Vec<Step>, StudyError> {
    check_reachable(foam, phis)?;
    let mut table = CsvTable::new(&SWEEP_COLUMNS);
    for r in &out.done_rows {
        table.push(&r.fields());
    }
    let stopped = || out.stop.and_then(Stop::cause);
    let mut steps = Vec::with_capacity(phis.len());
    let mut from_start = out.continue_from_start;
    for &phi in phis {
        if let Some(cause) = stopped() {
            return Err(StudyError::Stopped(cause));
        }
        // A step that reaches no state leaves nothing of its φ: the sweep goes on from the
        // state it started from.
        let before = foam.clone();
        let mut observe = |p: &Progress| {
            observer.iteration(phi, p);
            if stopped().is_some() {
                Control::Stop
            } else {
                Control::Continue
            }
        };
        let step = Step::run(foam, phi, params, from_start, &mut observe)?;
        from_start &= step.reached.is_none();
        if step.report.stop == StopReason::Interrupted {
            let cause = stopped().expect("only a stop interrupts");
            return Err(StudyError::Stopped(cause));
        }
        if step.reached.is_none() {
            *foam = before;
        } else if let Some(dir) = out.states_dir {
            let rec = StateRecord::new(
                foam,
                Some(&step.report),
                params,
                out.seed,
                Some(out.command.clone()),
            );
            let path = dir.join(state_name(phi));
            io::write_state(&path, &rec)?;
            *foam = rec.to_loaded(&path)?.foam;
        }
        table.push(&step.row().fields());
        if let Some(csv) = &out.csv {
            table.write(csv)?;
        }
        observer.step(&step);
        on_step(&step, foam)?;
        steps.push(step);
    }
    Ok(steps)
}

/// Every φ of `phis` can be set on `foam` (its box rescaled at fixed radii, as each step
/// does): a grid that leaves the foam's reach (a bubble diameter reaching half the box) is
/// refused before any step, naming the first φ out of reach.
pub fn check_reachable(foam: &Foam, phis: &[f64]) -> Result<(), StudyError> {
    let mut probe = Foam::new(*foam.periodic_box(), foam.bubbles().clone())
        .map_err(|e| StudyError::Invalid(e.to_string()))?;
    for &phi in phis {
        probe.set_liquid_fraction(phi).map_err(|e| {
            StudyError::Invalid(format!("cannot set the liquid fraction to {phi}: {e}"))
        })?;
    }
    Ok(())
}

/// A step that cannot be set up (φ out of reach) names the input.
fn in_input(e: StudyError, input: &str) -> StudyError {
    match e {
        StudyError::Invalid(s) => StudyError::Invalid(format!("{input}: {s}")),
        e => e,
    }
}

/// The schema of `sweep.json`.
pub const SWEEP_SCHEMA: &str = "mwfoam-sweep/1";

/// The keys of `sweep.json` that must agree for a rerun to resume a sweep: everything that
/// determines its results (the input by the FNV-1a hash of its bytes, not by its path).
const SWEEP_RESUME_KEYS: [&str; 9] = [
    "schema",
    "mwfoam_version",
    "input_fnv1a64",
    "seed",
    "n_bubbles",
    "phis",
    "scheme",
    "parameters",
    "columns",
];

/// The start of a sweep: the foam, the seed it records, and what identifies its input.
#[derive(Debug, Clone)]
pub struct SweepStart {
    /// The foam at the start (any φ: the first step sets the first φ of the grid).
    pub foam: Foam,
    /// The seed the foam was generated with, if known (recorded in every state).
    pub seed: Option<u64>,
    /// The input as recorded in `sweep.json` (a path, or a description).
    pub input: String,
    /// The FNV-1a hash of the input: a rerun resumes only from the same input.
    pub input_fnv1a64: u64,
}

impl SweepStart {
    /// A start read from a file: `input_bytes` are the file's bytes (their hash identifies
    /// the input on resume).
    pub fn from_file(foam: Foam, seed: Option<u64>, path: &Path, input_bytes: &[u8]) -> Self {
        Self {
            foam,
            seed,
            input: path.display().to_string(),
            input_fnv1a64: fnv1a64(input_bytes),
        }
    }

    /// A start made in memory: identified by the hash of its state file (positions, radii,
    /// box and contacts exactly), so that a rerun from the same foam resumes.
    pub fn from_foam(foam: Foam, seed: Option<u64>, input: impl Into<String>) -> Self {
        let json = StateRecord::new(&foam, None, &SolverParams::default(), seed, None).to_json();
        Self {
            input_fnv1a64: fnv1a64(json.as_bytes()),
            foam,
            seed,
            input: input.into(),
        }
    }
}

/// What a sweep records of the program that ran it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Invocation {
    /// The command as given (recorded in `sweep.json`).
    pub command: String,
    /// The command without the options that change no result (recorded in every state, so
    /// that a run resumed with other such options writes the same bytes).
    pub reproduce: String,
}

impl Invocation {
    /// A program that is not a command line (a library caller): both are `text`.
    pub fn described(text: impl Into<String>) -> Self {
        let text = text.into();
        Self {
            command: text.clone(),
            reproduce: text,
        }
    }
}

/// The settings of a sweep as JSON (for `sweep.json`).
pub fn sweep_settings(
    start: &SweepStart,
    phis: &[f64],
    params: &SolverParams,
    invocation: &Invocation,
) -> serde_json::Value {
    let foam = &start.foam;
    serde_json::json!({
        "schema": SWEEP_SCHEMA,
        "mwfoam_version": env!("CARGO_PKG_VERSION"),
        "command": invocation.command,
        "reproduce": invocation.reproduce,
        "input": start.input,
        "input_fnv1a64": format!("{:016x}", start.input_fnv1a64),
        "seed": start.seed,
        "n_bubbles": foam.len(),
        "polydispersity_cv": foam.bubbles().polydispersity_cv(),
        "polydispersity_paper": foam.bubbles().polydispersity_paper(),
        "from": phis.first(),
        "to": phis.last(),
        "steps": phis.len(),
        "phis": phis,
        "scheme": params.scheme.name(),
        "parameters": ParamsRecord::from(params),
        "columns": SWEEP_COLUMNS,
    })
}

/// Where a rerun of a sweep into the same directory goes on.
#[derive(Debug, Default)]
pub struct SweepResume {
    /// The rows of `sweep.csv` of the finished steps (the first `done_rows.len()` of the grid).
    pub done_rows: Vec<SweepRow>,
    /// The state of the last finished step that reached one (None: none did, start from
    /// the input).
    pub last_state: Option<PathBuf>,
    /// The command the states of the first run recorded (kept, so that every state of the
    /// sweep records the same command).
    pub command: Option<String>,
}

/// What `dir` already holds of the sweep `settings` over `phis`: nothing (a new sweep), or
/// the finished steps to skip. Refuses a directory holding a sweep with other settings, a
/// `sweep.csv` without `sweep.json`, or a table that does not fit the grid.
pub fn sweep_resume_point(
    dir: &Path,
    settings: &serde_json::Value,
    phis: &[f64],
) -> Result<SweepResume, StudyError> {
    let meta = dir.join("sweep.json");
    let csv = dir.join("sweep.csv");
    if !meta.exists() {
        if csv.exists() {
            return Err(StudyError::Invalid(format!(
                "{}: holds a sweep.csv but no sweep.json, so its settings are unknown and it \
                 cannot be resumed; use another -o DIR (or remove sweep.csv)",
                dir.display()
            )));
        }
        return Ok(SweepResume::default());
    }
    let old = read_json(&meta)?;
    if old["schema"] != SWEEP_SCHEMA {
        return Err(StudyError::Invalid(format!(
            "{}: holds {} (not an {SWEEP_SCHEMA} run); write the sweep into another directory",
            meta.display(),
            old["schema"]
        )));
    }
    let pick = |v: &serde_json::Value| -> serde_json::Value {
        SWEEP_RESUME_KEYS
            .iter()
            .filter_map(|k| v.get(*k).map(|x| (k.to_string(), x.clone())))
            .collect::<serde_json::Map<_, _>>()
            .into()
    };
    if let Some(d) = first_difference(&pick(&old), &pick(settings)) {
        return Err(different_settings(dir, "a sweep", &d));
    }
    let command = old["reproduce"].as_str().map(str::to_string);
    if !csv.exists() {
        return Ok(SweepResume {
            command,
            ..SweepResume::default()
        });
    }
    let t = read_csv(&csv)?;
    let misfit = |detail: String| {
        StudyError::Invalid(format!(
            "{}: {detail}, so the sweep cannot be resumed from it; use another -o DIR",
            csv.display()
        ))
    };
    if t.header != SWEEP_COLUMNS {
        return Err(misfit("the header is not that of a sweep table".into()));
    }
    if t.rows.len() > phis.len() {
        return Err(misfit(format!(
            "{} rows for a grid of {} steps",
            t.rows.len(),
            phis.len()
        )));
    }
    for (k, (r, &p)) in t.rows.iter().zip(phis).enumerate() {
        if r[0] != fmt_real(p) {
            return Err(misfit(format!(
                "row {} is φ = {}, but step {} of the grid is φ = {}",
                k + 1,
                r[0],
                k + 1,
                fmt_real(p)
            )));
        }
    }
    let what = csv.display().to_string();
    let done_rows = t
        .rows
        .iter()
        .map(|r| SweepRow::parse(r, &what))
        .collect::<Result<Vec<_>, _>>()?;
    // Every finished step's state must be there and whole: the sweep goes on from the last
    // one, and a damaged one would leave the directory's results incomplete unnoticed.
    let mut last_state = None;
    for (k, (row, &phi)) in done_rows.iter().zip(phis).enumerate() {
        if row.state.is_none() {
            continue;
        }
        let p = dir.join(state_name(phi));
        if !p.is_file() {
            let which = if k + 1 == done_rows.len() {
                "its last row"
            } else {
                "its row"
            };
            return Err(misfit(format!(
                "{which} (φ = {}) has no state file {}",
                fmt_real(phi),
                p.display()
            )));
        }
        let (_, rec) = io::read_state_record(&p).map_err(|e| {
            misfit(format!(
                "the state of its row φ = {} cannot be read ({e})",
                fmt_real(phi)
            ))
        })?;
        if rec.converged != Some(row.converged) {
            return Err(misfit(format!(
                "{} says converged = {:?} but its row says {}",
                p.display(),
                rec.converged,
                row.converged
            )));
        }
        last_state = Some(p);
    }
    Ok(SweepResume {
        done_rows,
        last_state,
        command,
    })
}

/// A sweep into a directory: the grid, the solver and what the files record.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// The liquid fractions, in order ([`phi_grid`]).
    pub phis: Vec<f64>,
    /// The solver parameters of every step.
    pub params: SolverParams,
    /// The program that runs the sweep.
    pub invocation: Invocation,
}

/// Where a sweep starts, shown to [`SweepObserver::start`].
#[derive(Debug)]
pub struct SweepBegin<'a> {
    /// Steps of the grid.
    pub total: usize,
    /// Steps finished by an earlier run into the same directory (skipped).
    pub done: usize,
    /// The state the sweep goes on from, when resuming.
    pub resume_from: Option<&'a Path>,
    /// What the reader of that state found suspicious (see [`crate::io::Loaded::warnings`]).
    pub warnings: &'a [String],
}

/// What a sweep shows while it runs (every method does nothing by default).
pub trait SweepObserver {
    /// Once, after the directory was checked and before the first step.
    fn start(&mut self, _begin: &SweepBegin) {}
    /// Every iteration of the relaxation at `phi`.
    fn iteration(&mut self, _phi: f64, _progress: &Progress) {}
    /// A step finished and written.
    fn step(&mut self, _step: &Step) {}
}

/// The observer that shows nothing.
impl SweepObserver for () {}

/// What [`run_sweep`] did.
#[derive(Debug)]
pub struct SweepSummary {
    /// Steps of the grid.
    pub total: usize,
    /// The rows of the steps finished by earlier runs (skipped).
    pub done_before: Vec<SweepRow>,
    /// The steps run now.
    pub steps: Vec<Step>,
    /// Set when the [`Stop`] fired: the steps finished are on disk, a rerun resumes.
    pub stopped: Option<StopCause>,
    /// Wall time of this run (s).
    pub wall_s: f64,
}

impl SweepSummary {
    /// Steps finished, before and now.
    pub fn finished(&self) -> usize {
        self.done_before.len() + self.steps.len()
    }

    /// Steps that converged, before and now.
    pub fn converged(&self) -> usize {
        self.done_before.iter().filter(|r| r.converged).count()
            + self.steps.iter().filter(|s| s.report.converged).count()
    }

    /// Every row of the table: the finished steps, before and now.
    pub fn rows(&self) -> Vec<SweepRow> {
        let mut rows = self.done_before.clone();
        rows.extend(self.steps.iter().map(Step::row));
        rows
    }
}

/// Sweep `start` over `spec.phis` into `dir`, or resume the sweep that `dir` holds:
/// `dir/sweep.json` (settings; `completed`, `stopped` when it stopped), `dir/sweep.csv`
/// (one row per finished step) and `dir/state_<phi>.json` per step. A directory holding a
/// sweep with other settings is refused. When `stop` fires, the result is a summary with
/// `stopped` set; a step that does not converge is a result, recorded in its row.
pub fn run_sweep(
    dir: &Path,
    start: SweepStart,
    spec: &SweepSpec,
    stop: &Stop,
    observer: &mut dyn SweepObserver,
) -> Result<SweepSummary, StudyError> {
    let phis = &spec.phis;
    let params = &spec.params;
    check_reachable(&start.foam, phis).map_err(|e| in_input(e, &start.input))?;
    create_dir(dir)?;
    let mut settings = sweep_settings(&start, phis, params, &spec.invocation);
    let resume = sweep_resume_point(dir, &settings, phis)?;
    let done = resume.done_rows.len();
    if let Some(c) = &resume.command {
        settings["reproduce"] = c.clone().into();
    }
    let command = settings["reproduce"]
        .as_str()
        .expect("reproduce is a string")
        .to_string();
    settings["resumed_after_steps"] = done.into();
    settings["completed"] = false.into();
    let settings_path = dir.join("sweep.json");
    write_json(&settings_path, &settings)?;
    let SweepStart {
        mut foam,
        seed,
        input,
        ..
    } = start;
    let mut warnings = Vec::new();
    if let Some(state) = &resume.last_state {
        let (loaded, _) = io::read_state_record(state)?;
        warnings = loaded.warnings;
        foam = loaded.foam;
    }
    observer.start(&SweepBegin {
        total: phis.len(),
        done,
        resume_from: resume.last_state.as_deref(),
        warnings: &warnings,
    });
    let out = StepOutput {
        csv: Some(dir.join("sweep.csv")),
        done_rows: resume.done_rows,
        states_dir: Some(dir),
        seed,
        command,
        stop: Some(stop),
        continue_from_start: resume.last_state.is_none(),
    };
    let t = Instant::now();
    let mut steps = Vec::new();
    let result = sweep_steps(&mut foam, &phis[done..], params, &out, observer, |s, _| {
        steps.push(s.clone());
        Ok(())
    });
    let stopped = match result {
        Ok(_) => None,
        Err(StudyError::Stopped(cause)) => Some(cause),
        Err(e) => return Err(in_input(e, &input)),
    };
    let summary = SweepSummary {
        total: phis.len(),
        done_before: out.done_rows,
        steps,
        stopped,
        wall_s: t.elapsed().as_secs_f64(),
    };
    match stopped {
        Some(cause) => {
            settings["stopped"] = cause.to_string().into();
            settings["finished_steps"] = summary.finished().into();
        }
        None => {
            settings["completed"] = true.into();
            settings["finished_steps"] = phis.len().into();
            settings["converged_steps"] = summary.converged().into();
        }
    }
    settings["wall_s"] = summary.wall_s.into();
    write_json(&settings_path, &settings)?;
    Ok(summary)
}
