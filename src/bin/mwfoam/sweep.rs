//! `mwfoam relax` and `mwfoam sweep`: the command line over [`mwfoam::study::sweep`]
//! (reading the input, the messages, the exit on a stop). What a sweep writes and how it
//! resumes is the library's: see [`mwfoam::study::run_sweep`].

use crate::cli::{InputArgs, RelaxArgs, SolveArgs, SweepArgs, XyzStates};
use crate::util::{
    command_line, ensure_dir, print_warnings, reproducible_command_line, resume_hint, thread_pool,
    CliError, Stop, Watch,
};
use mwfoam::analysis;
use mwfoam::foam::Foam;
use mwfoam::io::{self, StateRecord};
use mwfoam::solver::{self, Progress, SolverParams, StopReason};
use mwfoam::study::sweep::{check_state_names, state_name, SweepBegin};
use mwfoam::study::{phi_grid, run_sweep, Invocation, Step, SweepObserver, SweepSpec, SweepStart};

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
            io::read_xyz_seed(path)?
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
    p.fire.region_bubbles = s.fire_regions;
    p
}

/// One progress line of a finished step: φ, status, iterations, ε.
pub fn progress_line(step: &Step) -> String {
    let r = &step.report;
    let status = if r.converged {
        "converged".to_string()
    } else {
        format!("NOT converged ({})", r.stop.code())
    };
    let Some(m) = &step.reached else {
        return format!(
            "φ = {:.4}  {status}  no state could be solved ({} overlap-separating steps), \
             the start is kept: nothing is measured or written at this φ  {:.2} s",
            step.phi, r.iterations, step.wall_s
        );
    };
    format!(
        "φ = {:.4}  {status}  iterations {}  ε = {:.4e}  Z = {:.3}  max net force {:.2e}  {:.2} s",
        step.phi, r.iterations, m.energy, m.coord.z, r.max_net_force, step.wall_s
    )
}

pub fn run_relax(a: &RelaxArgs) -> Result<(), CliError> {
    let stop = Stop::install(a.stop.max_walltime)?;
    let pool = thread_pool(a.solve.threads)?;
    let Input { mut foam, seed } = read_input(&a.input)?;
    let phi0 = foam.liquid_fraction();
    let params = solver_params(&a.solve);
    let mut watch = Watch::new(Some("relax".into()), Some(&stop), &params);
    let walk = pool
        .install(|| solver::relax_at(&mut foam, a.phi, &params, &mut |p| watch.observe(p)))
        .map_err(|e| {
            CliError::Input(format!("cannot set the liquid fraction to {}: {e}", a.phi))
                .in_file(&a.input.input)
        })?;
    // The state records every iteration it took from the input and the force-solve work of
    // them, the walk's included.
    let mut report = walk.report.clone();
    report.iterations = walk.iterations;
    report.force_work = walk.force_work;
    let r = &report;
    let is_xyz = a
        .output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("xyz") || e.eq_ignore_ascii_case("extxyz"));
    // A relaxation that solved no state at φ (its first force solve failed even after the
    // overlap-separating steps) holds only the start scaled to φ, with no contacts or forces
    // of its own: no file is written for it, as a sweep writes none for such a step.
    if !r.kept_start {
        if is_xyz {
            let mut extra = vec![("command", command_line())];
            extra.extend(seed.map(|s| ("seed", s.to_string())));
            io::write_state_xyz(&a.output, &foam, Some(r), &extra)?;
        } else {
            let rec = StateRecord::new(&foam, Some(r), &params, seed, Some(command_line()));
            io::write_state(&a.output, &rec)?;
        }
    }
    // The φ passed through on the way (a walk of one relaxation stopped at its first step),
    // and the wetter φ an input beyond the validity limit at its own was relaxed at first.
    let through = |steps: &[f64]| -> String {
        let steps: Vec<String> = steps.iter().map(|p| p.to_string()).collect();
        steps.join(", ")
    };
    let before_last = &walk.path[..walk.path.len().saturating_sub(1)];
    let via = match walk.wet_start {
        Some(wet) => {
            let then = if before_last.len() > 1 {
                format!(
                    ", then continued through φ = {}",
                    through(&before_last[1..])
                )
            } else {
                String::new()
            };
            format!(
                " (the input's own overlaps exceed the validity limit of eq. (10) at its φ = \
                 {}; relaxed at φ = {wet} first{then})",
                crate::util::round_text(phi0)
            )
        }
        None if !before_last.is_empty() => format!(
            " (one affine step exceeded the validity limit; continued through φ = {})",
            through(before_last)
        ),
        None => String::new(),
    };
    if r.stop == StopReason::Interrupted && r.kept_start {
        let cause = stop.cause().expect("only a stop interrupts");
        return Err(CliError::Stopped {
            cause,
            message: format!(
                "relax stopped at φ = {}{via} before any state there was solved; no file was \
                 written ({} is untouched): run the command again to start over",
                walk.phi,
                a.output.display()
            ),
        });
    }
    if r.stop == StopReason::Interrupted {
        let cause = stop.cause().expect("only a stop interrupts");
        return Err(CliError::Stopped {
            cause,
            message: format!(
                "relax stopped after {} iterations at φ = {} (max net force {:.3e} γ){via}; \
                 the state reached is in {} (converged = false, stop = interrupted); `mwfoam \
                 relax {} --phi {} -o {}` continues from it",
                r.iterations,
                walk.phi,
                r.max_net_force,
                a.output.display(),
                a.output.display(),
                a.phi,
                a.output.display()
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
        log!(
            "relax: {status}{via}; no state at φ = {} could be solved ({} overlap-separating \
             steps tried): no state file was written ({} is untouched)",
            walk.phi,
            walk.report.iterations,
            a.output.display()
        );
    } else {
        let coord = analysis::coordination(&foam);
        log!(
            "relax: {status}{via}; {} iterations{solves}, max net force {:.3e} γ, ε = {:.6e}, \
             Z = {:.4} (without rattlers {:.4}, isostatic {:.4}), {} contacts, φ = {} → {}",
            r.iterations,
            r.max_net_force,
            analysis::energy_per_bubble(&foam),
            coord.z,
            coord.z_nonrattler,
            coord.z_isostatic,
            coord.contacts,
            walk.phi,
            a.output.display()
        );
    }
    if matches!(r.stop, StopReason::ValidityExceeded { .. }) {
        if walk.path.is_empty() {
            log!(
                "relax: the input exceeds the validity limit of eq. (10) at its own φ = {} and \
                 expanded to every φ up to {} tried: no equilibrium to continue from",
                crate::util::round_text(phi0),
                crate::util::round_text(
                    phi0 + solver::WET_STEPS[solver::WET_STEPS.len() - 1] * solver::PHI_STEP
                )
            );
        } else {
            log!(
                "relax: compressed in steps down to {:e} in φ, the foam still exceeds the \
                 validity limit at φ = {}: it has no Morse–Witten equilibrium there on this path",
                solver::PHI_STEP_MIN,
                walk.phi
            );
        }
    }
    Ok(())
}

/// The messages of `mwfoam sweep`: the start (and where it resumes), a progress line of a
/// long step every 15 s, a line per finished step.
struct SweepMessages<'a> {
    header: String,
    dir: &'a std::path::Path,
    params: &'a SolverParams,
    /// The step in progress and its watch (progress lines only: the library stops it).
    watch: Option<(f64, Watch<'static>)>,
}

impl SweepObserver for SweepMessages<'_> {
    fn start(&mut self, b: &SweepBegin) {
        log!("{}", self.header);
        print_warnings(b.warnings);
        if b.done > 0 {
            log!(
                "sweep: resuming: {} of {} steps already finished in {}; going on from {}",
                b.done,
                b.total,
                self.dir.display(),
                b.resume_from
                    .map_or("the input (no finished step reached a state)".into(), |p| {
                        p.display().to_string()
                    })
            );
        }
    }

    fn iteration(&mut self, phi: f64, p: &Progress) {
        if self.watch.as_ref().is_none_or(|(at, _)| *at != phi) {
            let label = Some(format!("sweep: φ = {phi:.4}"));
            self.watch = Some((phi, Watch::new(label, None, self.params)));
        }
        let (_, watch) = self.watch.as_mut().expect("just set");
        watch.observe(p);
    }

    fn step(&mut self, step: &Step) {
        self.watch = None;
        log!("sweep: {}", progress_line(step));
    }
}

pub fn run_sweep_command(a: &SweepArgs) -> Result<(), CliError> {
    let stop = Stop::install(a.stop.max_walltime)?;
    let pool = thread_pool(a.solve.threads)?;
    let phis = phi_grid(a.from, a.to, a.step)?;
    check_state_names(&phis, a.step)?;
    let input_path = &a.input.input;
    let Input { foam, seed } = read_input(&a.input)?;
    let input_bytes = std::fs::read(input_path)
        .map_err(|e| CliError::Input(format!("{}: cannot read: {e}", input_path.display())))?;
    let params = solver_params(&a.solve);
    ensure_dir(&a.output)?;
    let header = format!(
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
    let start = SweepStart::from_file(foam, seed, input_path, &input_bytes);
    let spec = SweepSpec {
        phis,
        params,
        invocation: Invocation {
            command: command_line(),
            reproduce: reproducible_command_line(),
        },
    };
    let mut messages = SweepMessages {
        header,
        dir: &a.output,
        params: &params,
        watch: None,
    };
    let summary =
        pool.install(|| run_sweep(&a.output, start, &spec, stop.token(), &mut messages))?;
    let total = summary.total;
    let finished = summary.finished();
    let xyz_of = match a.xyz {
        Some(XyzStates::Each) => &spec.phis[..finished],
        Some(XyzStates::Final) if finished == total => &spec.phis[total - 1..],
        _ => &[],
    };
    // A step that reached no state has no JSON, so no XYZ either.
    for json in xyz_of.iter().map(|&phi| a.output.join(state_name(phi))) {
        if json.is_file() {
            write_xyz_beside(&json)?;
        }
    }
    if let Some(cause) = summary.stopped {
        let rows = summary.rows();
        let last = match (finished, rows.iter().rposition(|r| r.state.is_some())) {
            (0, _) => "no step is finished yet".to_string(),
            (k, Some(j)) if j + 1 == k => format!(
                "sweep.csv and the states up to {} are complete",
                state_name(spec.phis[j])
            ),
            (k, reached) => format!(
                "sweep.csv is complete up to φ = {}, {}",
                spec.phis[k - 1],
                reached.map_or("no step reached a state".to_string(), |j| format!(
                    "the last state reached is {}",
                    state_name(spec.phis[j])
                ))
            ),
        };
        return Err(CliError::Stopped {
            cause,
            message: format!(
                "{finished} of {total} steps finished in {} ({last}); {}",
                a.output.display(),
                resume_hint(cause)
            ),
        });
    }
    let done = summary.done_before.len();
    let skipped = if done > 0 {
        format!(" ({done} finished before, {} now)", summary.steps.len())
    } else {
        String::new()
    };
    log!(
        "sweep: done, {} of {total} steps converged{skipped} in {:.1} s",
        summary.converged(),
        summary.wall_s
    );
    Ok(())
}

/// `--xyz`: the JSON state at `json` also as extended XYZ, the same name with `.xyz`.
pub fn write_xyz_beside(json: &std::path::Path) -> Result<(), CliError> {
    io::write_state_file_xyz(json, &json.with_extension("xyz"))?;
    Ok(())
}
