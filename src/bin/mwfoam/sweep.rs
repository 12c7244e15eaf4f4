//! `mwfoam relax` and `mwfoam sweep`, and the sweep loop the ensemble shares.
//!
//! A sweep writes each step's state, then its row of sweep.csv (the row marks the step
//! finished), and goes on from the state as written. On SIGINT, SIGTERM or `--max-walltime`
//! ([`Stop`]) it stops the relaxation in progress at its next iteration ([`Watch`]),
//! abandons that step and starts no new one; a rerun with the same settings ([`sweep_resume_point`])
//! skips the finished rows and restarts from the last finished state, so it computes exactly
//! what the uninterrupted sweep would have.

use crate::cli::{InputArgs, RelaxArgs, SolveArgs, SweepArgs};
use crate::util::{
    command_line, different_settings, ensure_dir, first_difference, fnv1a64, print_warnings,
    read_csv, read_json, reproducible_command_line, resume_hint, thread_pool, xyz_seed, CliError,
    Stop, Watch,
};
use mwfoam::analysis::{self, Coordination};
use mwfoam::foam::Foam;
use mwfoam::io::{self, fmt_real, CsvTable, ParamsRecord, StateRecord};
use mwfoam::solver::{self, SolveReport, SolverParams, StopReason};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The columns of `sweep.csv`: the contract's eleven first, then extras.
pub const SWEEP_COLUMNS: [&str; 15] = [
    "phi",
    "converged",
    "iterations",
    "max_net_force",
    "energy_per_bubble",
    "z",
    "z_nonrattler",
    "contacts",
    "added",
    "removed",
    "wall_s",
    "z_isostatic",
    "n_rattlers",
    "stop",
    "reason",
];

/// A foam read from the command line's input, with the seed it records (if any).
pub struct Input {
    pub foam: Foam,
    pub seed: Option<u64>,
}

/// Read INPUT (by extension) with the optional `--box`; print the reader's warnings.
pub fn read_input(a: &InputArgs) -> Result<Input, CliError> {
    let box_sides = a.box_sides.as_ref().map(|v| (v[0], v[1]));
    let path = &a.input;
    let is = |ext: &[&str]| {
        path.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| ext.iter().any(|x| e.eq_ignore_ascii_case(x)))
    };
    let (loaded, seed) = if is(&["json"]) && box_sides.is_none() {
        let (loaded, rec) = io::read_state_record(path)?;
        (loaded, rec.seed)
    } else {
        let loaded = io::read_input(path, box_sides)?;
        let seed = if is(&["xyz", "extxyz"]) {
            xyz_seed(path)
        } else {
            None
        };
        (loaded, seed)
    };
    print_warnings(&loaded.warnings);
    if loaded.wrapped > 0 {
        log!(
            "mwfoam: note: {}: {} bubble centres lay outside the box and were wrapped into it",
            path.display(),
            loaded.wrapped
        );
    }
    Ok(Input {
        foam: loaded.foam,
        seed,
    })
}

/// Solver parameters from the command line (library defaults for the rest).
pub fn solver_params(s: &SolveArgs) -> SolverParams {
    let mut p = SolverParams {
        scheme: s.scheme,
        max_iterations: s.max_iterations,
        ..SolverParams::default()
    };
    p.tolerances.net_force = s.tolerance;
    p
}

/// Set φ (affine rescaling at fixed radii), naming φ if the box becomes too small.
pub fn set_phi(foam: &mut Foam, phi: f64) -> Result<(), CliError> {
    foam.set_liquid_fraction(phi)
        .map_err(|e| CliError::Input(format!("cannot set the liquid fraction to {phi}: {e}")))
}

/// What one relaxation produced.
pub struct Step {
    /// The φ asked for (the grid value).
    pub phi: f64,
    pub report: SolveReport,
    pub energy: f64,
    pub coord: Coordination,
    pub n_bubbles: usize,
    pub wall_s: f64,
}

impl Step {
    /// Set φ, relax (watched by `watch`), measure.
    pub fn run(
        foam: &mut Foam,
        phi: f64,
        params: &SolverParams,
        watch: &mut Watch,
    ) -> Result<Self, CliError> {
        let t = Instant::now();
        set_phi(foam, phi)?;
        let report = solver::relax_observed(foam, params, &mut |p| watch.observe(p));
        let wall_s = t.elapsed().as_secs_f64();
        Ok(Self {
            phi,
            energy: analysis::energy_per_bubble(foam),
            coord: analysis::coordination(foam),
            n_bubbles: foam.len(),
            report,
            wall_s,
        })
    }

    /// The row of `sweep.csv` (order of [`SWEEP_COLUMNS`]).
    pub fn csv_row(&self) -> Vec<String> {
        let r = &self.report;
        let c = &self.coord;
        vec![
            fmt_real(self.phi),
            r.converged.to_string(),
            r.iterations.to_string(),
            fmt_real(r.max_net_force),
            fmt_real(self.energy),
            fmt_real(c.z),
            fmt_real(c.z_nonrattler),
            c.contacts.to_string(),
            r.contacts_added.to_string(),
            r.contacts_removed.to_string(),
            format!("{:.4}", self.wall_s),
            fmt_real(c.z_isostatic),
            (self.n_bubbles - c.nonrattlers).to_string(),
            r.stop.code().to_string(),
            if r.converged {
                String::new()
            } else {
                r.stop.to_string()
            },
        ]
    }

    /// One progress line: φ, status, iterations, ε.
    pub fn progress_line(&self) -> String {
        let r = &self.report;
        let status = if r.converged {
            "converged".to_string()
        } else {
            format!("NOT converged ({})", r.stop.code())
        };
        if r.kept_start {
            return format!(
                "φ = {:.4}  {status}  no state could be solved ({} overlap-separating steps), \
                 the start is kept  {:.2} s",
                self.phi, r.iterations, self.wall_s
            );
        }
        format!(
            "φ = {:.4}  {status}  iterations {}  ε = {:.4e}  Z = {:.3}  max net force {:.2e}  {:.2} s",
            self.phi, r.iterations, self.energy, self.coord.z, r.max_net_force, self.wall_s
        )
    }
}

/// The liquid fractions from `from` to `to` (either direction) in steps of `step`; `to` is
/// included when it lies on the grid (within 1e-9 of a step). Values are rounded to 12
/// decimals so that 0.18 − 60 × 0.001 prints as 0.12.
pub fn phi_grid(from: f64, to: f64, step: f64) -> Result<Vec<f64>, CliError> {
    if !(step.is_finite() && step > 0.0) {
        return Err(CliError::Input(format!("--step {step} must be > 0")));
    }
    let span = (to - from).abs();
    let count = (span / step + 1e-9).floor() + 1.0;
    if count > 1e6 {
        return Err(CliError::Input(format!(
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

/// Where a sweep writes: the table (if wanted), the per-step states (if wanted) and what
/// they record, and when to stop early.
pub struct SweepOutput<'a> {
    /// Rewritten after every step when given (so it is always complete on disk).
    pub csv: Option<PathBuf>,
    /// Rows of the steps finished before (a resumed sweep): the table starts with them.
    pub done_rows: Vec<Vec<String>>,
    pub states_dir: Option<&'a Path>,
    pub seed: Option<u64>,
    pub command: String,
    /// Checked before every step and during it: when it fires, no new step starts and the
    /// step in progress is abandoned (not written: a resumed sweep redoes it).
    pub stop: Option<&'a Stop>,
    /// Print progress lines of a long step to stderr (`sweep`, not the ensemble's members).
    pub progress: bool,
}

/// Relax `foam` at every φ of `phis` in turn: each step starts from the previous
/// equilibrium. After every step the state is written to `states_dir/state_<phi>.json` when
/// `out.states_dir` is given (and the sweep goes on from the state as written, so that a
/// sweep resumed from that file computes exactly what this one computes next), then the
/// whole table (`out.done_rows` and the new rows) is rewritten (atomically) to `out.csv`
/// when given: a row in the table means its step and state are finished. Then `on_step` is
/// called with the step and the relaxed foam (its error stops the sweep). When `out.stop`
/// fires before a step, the sweep returns [`CliError::Stopped`] (with an empty message).
pub fn sweep(
    foam: &mut Foam,
    phis: &[f64],
    params: &SolverParams,
    out: &SweepOutput,
    mut on_step: impl FnMut(&Step, &Foam) -> Result<(), CliError>,
) -> Result<Vec<Step>, CliError> {
    let mut table = CsvTable::new(&SWEEP_COLUMNS);
    for r in &out.done_rows {
        table.push(r);
    }
    let mut steps = Vec::with_capacity(phis.len());
    for &phi in phis {
        if let Some(cause) = out.stop.and_then(Stop::cause) {
            return Err(CliError::Stopped {
                cause,
                message: String::new(),
            });
        }
        let label = out.progress.then(|| format!("sweep: φ = {phi:.4}"));
        let step = Step::run(foam, phi, params, &mut Watch::new(label, out.stop, params))?;
        if step.report.stop == StopReason::Interrupted {
            let cause = out
                .stop
                .and_then(Stop::cause)
                .expect("only a stop interrupts");
            return Err(CliError::Stopped {
                cause,
                message: String::new(),
            });
        }
        if let Some(dir) = out.states_dir {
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
        table.push(&step.csv_row());
        if let Some(csv) = &out.csv {
            table.write(csv)?;
        }
        on_step(&step, foam)?;
        steps.push(step);
    }
    Ok(steps)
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

/// The settings of a sweep as JSON (for `sweep.json`); `input_bytes` are the input file's.
pub fn sweep_settings(
    input: &str,
    input_bytes: &[u8],
    phis: &[f64],
    params: &SolverParams,
    seed: Option<u64>,
    foam: &Foam,
) -> serde_json::Value {
    serde_json::json!({
        "schema": SWEEP_SCHEMA,
        "mwfoam_version": env!("CARGO_PKG_VERSION"),
        "command": command_line(),
        "reproduce": reproducible_command_line(),
        "input": input,
        "input_fnv1a64": format!("{:016x}", fnv1a64(input_bytes)),
        "seed": seed,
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
    pub done_rows: Vec<Vec<String>>,
    /// The state of the last finished step (None: nothing finished, start from the input).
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
) -> Result<SweepResume, CliError> {
    let meta = dir.join("sweep.json");
    let csv = dir.join("sweep.csv");
    if !meta.exists() {
        if csv.exists() {
            return Err(CliError::Input(format!(
                "{}: holds a sweep.csv but no sweep.json, so its settings are unknown and it \
                 cannot be resumed; use another -o DIR (or remove sweep.csv)",
                dir.display()
            )));
        }
        return Ok(SweepResume::default());
    }
    let old = read_json(&meta)?;
    if old["schema"] != SWEEP_SCHEMA {
        return Err(CliError::Input(format!(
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
        CliError::Input(format!(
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
    let last_state = match t.rows.len() {
        0 => None,
        k => {
            let p = dir.join(state_name(phis[k - 1]));
            if !p.is_file() {
                return Err(misfit(format!(
                    "its last row (φ = {}) has no state file {}",
                    fmt_real(phis[k - 1]),
                    p.display()
                )));
            }
            Some(p)
        }
    };
    Ok(SweepResume {
        done_rows: t.rows,
        last_state,
        command,
    })
}

/// Write a JSON value atomically, pretty-printed.
pub fn write_json(path: &Path, v: &serde_json::Value) -> Result<(), CliError> {
    let mut text = serde_json::to_string_pretty(v).expect("a JSON value serialises");
    text.push('\n');
    io::write_atomic(path, text.as_bytes())?;
    Ok(())
}

pub fn run_relax(a: &RelaxArgs) -> Result<(), CliError> {
    let stop = Stop::install(None)?;
    let pool = thread_pool(a.solve.threads)?;
    let Input { mut foam, seed } = read_input(&a.input)?;
    let phi_start = foam.liquid_fraction();
    let params = solver_params(&a.solve);
    let mut watch = Watch::new(Some("relax".into()), Some(&stop), &params);
    let step = pool
        .install(|| Step::run(&mut foam, a.phi, &params, &mut watch))
        .map_err(|e| e.in_file(&a.input.input))?;
    let rec = StateRecord::new(
        &foam,
        Some(&step.report),
        &params,
        seed,
        Some(command_line()),
    );
    io::write_state(&a.output, &rec)?;
    let r = &step.report;
    if r.stop == StopReason::Interrupted {
        let cause = stop.cause().expect("only a stop interrupts");
        return Err(CliError::Stopped {
            cause,
            message: format!(
                "relax stopped after {} iterations (max net force {:.3e} γ); the state reached \
                 is in {} (converged = false, stop = interrupted); `mwfoam relax {} --phi {} \
                 -o …` continues from it",
                r.iterations,
                r.max_net_force,
                a.output.display(),
                a.output.display(),
                a.phi
            ),
        });
    }
    let status = if r.converged {
        "converged".to_string()
    } else {
        format!("NOT converged ({})", r.stop)
    };
    let work = &r.force_work;
    let solves = if work.solves > 0 {
        format!(
            " ({} force solves: {} Newton, {} CG iterations)",
            work.solves, work.newton_iterations, work.cg_iterations
        )
    } else {
        String::new()
    };
    if r.kept_start {
        // The file holds the unsolved start: its contacts and net forces (none for a
        // configuration without forces) say nothing about the foam at φ.
        log!(
            "relax: {status}; no state at φ = {} could be solved ({} overlap-separating steps \
             tried): {} holds the start, scaled to that φ",
            a.phi,
            r.iterations,
            a.output.display()
        );
    } else {
        log!(
            "relax: {status}; {} iterations{solves}, max net force {:.3e} γ, ε = {:.6e}, \
             Z = {:.4} (without rattlers {:.4}, isostatic {:.4}), {} contacts, φ = {} → {}",
            r.iterations,
            r.max_net_force,
            step.energy,
            step.coord.z,
            step.coord.z_nonrattler,
            step.coord.z_isostatic,
            step.coord.contacts,
            a.phi,
            a.output.display()
        );
    }
    if matches!(r.stop, StopReason::ValidityExceeded { .. }) {
        if phi_start - a.phi > SWEEP_HINT_DPHI {
            log!(
                "relax: the start is at φ = {phi_start:.4}; compressed to {} in one affine step, \
                 overlaps beyond what eq. (10) allows remain. Compress in steps instead: \
                 `mwfoam sweep {}{} --from {:.2} --to {} --step 0.01 -o DIR`",
                a.phi,
                a.input.input.display(),
                a.input
                    .box_sides
                    .as_ref()
                    .map_or(String::new(), |b| format!(" --box {} {}", b[0], b[1])),
                phi_start - 0.01,
                a.phi
            );
        } else if a.phi <= PACKED_HINT_PHI - 0.01 + 1e-9 {
            log!(
                "relax: the start's own overlaps at φ = {} are beyond what eq. (10) allows (as \
                 for some `generate --packed` starts below φ = 0.13). Make the foam at \
                 {PACKED_HINT_PHI} and step down: `mwfoam generate … --phi {PACKED_HINT_PHI} \
                 --packed -o start.xyz`, `mwfoam relax start.xyz --phi {PACKED_HINT_PHI} -o \
                 s.json`, `mwfoam sweep s.json --from {:.2} --to {} --step 0.01 -o DIR`",
                a.phi,
                PACKED_HINT_PHI - 0.01,
                a.phi
            );
        }
    }
    Ok(())
}

/// A relaxation that fails the validity limit after a compression by more than this gets a
/// hint to compress in steps (a sweep).
const SWEEP_HINT_DPHI: f64 = 0.015;

/// A relaxation at 0.01 or more below this φ that fails the validity limit without such a
/// compression gets a hint to make the foam here and sweep down: `generate --packed` starts
/// relax at 0.14 and 0.13 but can exceed the limit at 0.12 (`tests/generate.rs`).
const PACKED_HINT_PHI: f64 = 0.14;

pub fn run_sweep_command(a: &SweepArgs) -> Result<(), CliError> {
    let stop = Stop::install(a.stop.max_walltime)?;
    let pool = thread_pool(a.solve.threads)?;
    let phis = phi_grid(a.from, a.to, a.step)?;
    check_state_names(&phis, a.step)?;
    let input_path = &a.input.input;
    let Input { mut foam, seed } = read_input(&a.input)?;
    let input_bytes = std::fs::read(input_path)
        .map_err(|e| CliError::Input(format!("{}: cannot read: {e}", input_path.display())))?;
    let params = solver_params(&a.solve);
    ensure_dir(&a.output)?;
    let mut settings = sweep_settings(
        &input_path.display().to_string(),
        &input_bytes,
        &phis,
        &params,
        seed,
        &foam,
    );
    let resume = sweep_resume_point(&a.output, &settings, &phis)?;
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
    let settings_path = a.output.join("sweep.json");
    write_json(&settings_path, &settings)?;
    log!(
        "sweep: {} bubbles, φ {} → {} in {} steps of {}, scheme {}, tolerance {:e} → {}",
        foam.len(),
        a.from,
        a.to,
        phis.len(),
        a.step,
        params.scheme,
        params.tolerances.net_force,
        a.output.display()
    );
    if let Some(state) = &resume.last_state {
        let (loaded, _) = io::read_state_record(state)?;
        print_warnings(&loaded.warnings);
        foam = loaded.foam;
        log!(
            "sweep: resuming: {done} of {} steps already finished in {}; going on from {}",
            phis.len(),
            a.output.display(),
            state.display()
        );
    }
    let out = SweepOutput {
        csv: Some(a.output.join("sweep.csv")),
        done_rows: resume.done_rows,
        states_dir: Some(&a.output),
        seed,
        command,
        stop: Some(&stop),
        progress: true,
    };
    let t = Instant::now();
    let mut finished = done;
    let result = pool.install(|| {
        sweep(&mut foam, &phis[done..], &params, &out, |s, _| {
            finished += 1;
            log!("sweep: {}", s.progress_line());
            Ok(())
        })
    });
    let steps = match result {
        Ok(steps) => steps,
        Err(CliError::Stopped { cause, .. }) => {
            settings["stopped"] = cause.to_string().into();
            settings["finished_steps"] = finished.into();
            settings["wall_s"] = t.elapsed().as_secs_f64().into();
            write_json(&settings_path, &settings)?;
            let last = match finished {
                0 => "no step is finished yet".to_string(),
                k => format!(
                    "sweep.csv and the states up to {} are complete",
                    state_name(phis[k - 1])
                ),
            };
            return Err(CliError::Stopped {
                cause,
                message: format!(
                    "{finished} of {} steps finished in {} ({last}); {}",
                    phis.len(),
                    a.output.display(),
                    resume_hint(cause)
                ),
            });
        }
        Err(e) => return Err(e.in_file(input_path)),
    };
    let converged = out.done_rows.iter().filter(|r| r[1] == "true").count()
        + steps.iter().filter(|s| s.report.converged).count();
    settings["completed"] = true.into();
    settings["finished_steps"] = phis.len().into();
    settings["converged_steps"] = converged.into();
    settings["wall_s"] = t.elapsed().as_secs_f64().into();
    write_json(&settings_path, &settings)?;
    let skipped = if done > 0 {
        format!(" ({done} finished before, {} now)", steps.len())
    } else {
        String::new()
    };
    log!(
        "sweep: done, {converged} of {} steps converged{skipped} in {:.1} s",
        phis.len(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Refuse grids whose state file names (φ with 4 decimals) would collide.
pub fn check_state_names(phis: &[f64], step: f64) -> Result<(), CliError> {
    let mut names: Vec<String> = phis.iter().map(|&p| state_name(p)).collect();
    names.dedup();
    if names.len() != phis.len() {
        return Err(CliError::Input(format!(
            "--step {step} is below 1e-4: state files are named by φ with 4 decimals and would \
             overwrite each other"
        )));
    }
    Ok(())
}
