//! `mwfoam ensemble`: M random foams swept through jamming in parallel, one seed per member
//! derived from a master seed, resumable and shardable.
//!
//! A member's files are written only when it is finished, `sweep.csv` last, so "sweep.csv
//! lists every step and member.json records these settings" means "complete": a rerun skips
//! it, and redoes any other member from scratch. Everything a member writes is a function of
//! the settings, the master seed and k alone (states and start.xyz record a canonical command
//! built from the settings, not this process's command line), except the wall_s column of
//! sweep.csv. On SIGINT, SIGTERM or `--max-walltime` ([`Stop`]) no member starts and the
//! members in progress are abandoned at their next step; the rerun redoes them.

use crate::analyse;
use crate::cli::{AnalysisArgs, EnsembleArgs, Shard};
use crate::generate::write_configuration;
use crate::sweep::{
    self, check_state_names, phi_grid, solver_params, state_name, write_json, Step, SweepOutput,
    SWEEP_COLUMNS,
};
use crate::util::{
    command_line, different_settings, ensure_dir, first_difference, read_csv, read_json,
    resume_hint, thread_pool, CliError, Stop,
};
use indicatif::{ProgressBar, ProgressStyle};
use mwfoam::generate::random_unjammed;
use mwfoam::io::{self, fmt_real, CsvTable, ParamsRecord, StateRecord};
use mwfoam::jamming::{self, PhiCFit, SweepPoint};
use mwfoam::solver::SolverParams;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Schema of `ensemble.json` in an ensemble directory.
pub const ENSEMBLE_SCHEMA: &str = "mwfoam-ensemble/1";
/// Schema of `member_<k>/member.json`.
pub const MEMBER_SCHEMA: &str = "mwfoam-member/1";

/// The Weyl increment of SplitMix64 (2^64 / golden ratio).
pub const SEED_INCREMENT: u64 = 0x9E37_79B9_7F4A_7C15;

/// How member seeds are derived, as recorded in every ensemble.json.
pub const SEED_RULE: &str = "seed_k = mix(S + (k + 1) * 0x9E3779B97F4A7C15 mod 2^64), the \
    (k+1)-th output of SplitMix64 seeded with the master seed S (k = 0..M-1); mix(z): z = (z ^ \
    (z >> 30)) * 0xBF58476D1CE4E5B9; z = (z ^ (z >> 27)) * 0x94D049BB133111EB; z ^ (z >> 31)";

/// SplitMix64's output function (Steele, Lea and Flood 2014).
pub fn splitmix64_mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of member k (see [`SEED_RULE`]).
pub fn member_seed(master: u64, k: usize) -> u64 {
    splitmix64_mix(master.wrapping_add((k as u64).wrapping_add(1).wrapping_mul(SEED_INCREMENT)))
}

/// `member_<k>`.
pub fn member_dir_name(k: usize) -> String {
    format!("member_{k}")
}

/// Everything that determines the members' results (and which files they write). Two
/// directories can be merged only if these agree exactly.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EnsembleSettings {
    pub members: usize,
    pub n_bubbles: usize,
    /// Target polydispersity: the coefficient of variation of R.
    pub polydispersity_cv: f64,
    pub master_seed: u64,
    pub seed_rule: String,
    pub generator: String,
    /// φ at which members are generated.
    pub phi_generate: f64,
    pub compress_step: f64,
    /// The relaxation steps from phi_generate down to the sweep.
    pub compress: Vec<f64>,
    pub from: f64,
    pub to: f64,
    pub step: f64,
    /// The sweep grid.
    pub phis: Vec<f64>,
    /// φ of the extra state kept per member (None: not on the grid).
    pub snapshot_phi: Option<f64>,
    pub scheme: String,
    pub parameters: ParamsRecord,
    pub mwfoam_version: String,
}

/// The inputs of an ensemble run, whoever asks for it (`ensemble` or `demo`).
#[derive(Debug, Clone)]
pub struct EnsembleRequest {
    pub members: usize,
    pub n: usize,
    pub polydispersity: f64,
    pub seed: u64,
    pub from: f64,
    pub to: f64,
    pub step: f64,
    pub generate_at: f64,
    pub compress_step: f64,
    pub snapshot: f64,
    pub params: SolverParams,
}

impl EnsembleSettings {
    pub fn new(r: &EnsembleRequest) -> Result<Self, CliError> {
        if r.members == 0 {
            return Err(CliError::Input(
                "--members 0: need at least one member".into(),
            ));
        }
        if r.n < 2 {
            return Err(CliError::Input(format!(
                "--n {}: a foam needs at least 2 bubbles",
                r.n
            )));
        }
        let phis = phi_grid(r.from, r.to, r.step)?;
        check_state_names(&phis, r.step)?;
        let compress = if r.generate_at > r.from + 1e-9 {
            phi_grid(r.generate_at, r.from, r.compress_step)?
                .into_iter()
                .filter(|&p| p > r.from + 1e-9)
                .collect()
        } else {
            Vec::new()
        };
        let snapshot_phi = phis.iter().copied().find(|p| (p - r.snapshot).abs() < 1e-9);
        Ok(Self {
            members: r.members,
            n_bubbles: r.n,
            polydispersity_cv: r.polydispersity,
            master_seed: r.seed,
            seed_rule: SEED_RULE.to_string(),
            generator: "random_unjammed (log-normal radii with exact mean 1 and CV)".to_string(),
            phi_generate: r.generate_at,
            compress_step: r.compress_step,
            compress,
            from: r.from,
            to: r.to,
            step: r.step,
            phis,
            snapshot_phi,
            scheme: r.params.scheme.name().to_string(),
            parameters: ParamsRecord::from(&r.params),
            mwfoam_version: env!("CARGO_PKG_VERSION").to_string(),
        })
    }

    /// The settings as JSON (the `settings` object of ensemble.json and member.json).
    pub fn to_value(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("settings serialise")
    }

    /// Settings read back from JSON.
    pub fn from_value(v: &serde_json::Value, what: &str) -> Result<Self, CliError> {
        serde_json::from_value(v.clone())
            .map_err(|e| CliError::Input(format!("{what}: unreadable ensemble settings: {e}")))
    }

    /// The solver parameters.
    pub fn solver_params(&self) -> Result<SolverParams, CliError> {
        let scheme = self
            .scheme
            .parse()
            .map_err(|e: String| CliError::Input(format!("ensemble settings: {e}")))?;
        Ok(self.parameters.to_solver_params(scheme))
    }

    /// A command that reproduces the ensemble (whatever --threads, --shard and -o were).
    pub fn command(&self) -> String {
        let p = &self.parameters;
        let mut c = format!(
            "mwfoam ensemble --members {} --n {} --polydispersity {} --seed {} --from {} --to {} \
             --step {} --generate-at {} --compress-step {} --scheme {} --tolerance {} \
             --max-iterations {}",
            self.members,
            self.n_bubbles,
            self.polydispersity_cv,
            self.master_seed,
            self.from,
            self.to,
            self.step,
            self.phi_generate,
            self.compress_step,
            self.scheme,
            p.tolerance,
            p.max_iterations
        );
        if let Some(s) = self.snapshot_phi {
            c.push_str(&format!(" --snapshot {s}"));
        }
        c
    }

    /// Steps per member (compression and sweep).
    pub fn steps_per_member(&self) -> usize {
        self.compress.len() + self.phis.len()
    }
}

/// What one member produced.
#[derive(Debug, Clone)]
pub struct MemberOutcome {
    pub k: usize,
    pub seed: u64,
    pub steps: usize,
    pub converged: usize,
    pub phi_c: Option<PhiCFit>,
    pub wall_s: f64,
}

fn sweep_points(steps: &[Step]) -> Vec<SweepPoint> {
    steps
        .iter()
        .map(|s| SweepPoint {
            phi: s.phi,
            converged: s.report.converged,
            energy_per_bubble: s.energy,
            z_nonrattler: s.coord.z_nonrattler,
            z_isostatic: s.coord.z_isostatic,
        })
        .collect()
}

/// The table of a list of steps, in the columns of `sweep.csv`.
pub fn steps_table(steps: &[Step]) -> CsvTable {
    let mut t = CsvTable::new(&SWEEP_COLUMNS);
    for s in steps {
        t.push(&s.csv_row());
    }
    t
}

/// Generate, compress and sweep member k into `dir/member_<k>/`; `on_step` is called after
/// every relaxation. When `stop` fires before a step the member is abandoned
/// ([`CliError::Stopped`]): it has no sweep.csv, so a rerun redoes it.
pub fn run_member(
    dir: &Path,
    k: usize,
    st: &EnsembleSettings,
    params: &SolverParams,
    on_step: &(dyn Fn() + Sync),
    stop: &Stop,
) -> Result<MemberOutcome, CliError> {
    let t = Instant::now();
    let seed = member_seed(st.master_seed, k);
    let mdir = dir.join(member_dir_name(k));
    ensure_dir(&mdir)?;
    // An old table would make a half-redone member look complete.
    let csv = mdir.join("sweep.csv");
    if csv.exists() {
        std::fs::remove_file(&csv).map_err(|e| {
            CliError::Input(format!(
                "{}: cannot remove the stale table: {e}",
                csv.display()
            ))
        })?;
    }
    let mut foam = random_unjammed(st.n_bubbles, st.polydispersity_cv, st.phi_generate, seed)
        .map_err(|e| {
            CliError::Input(format!(
                "member {k}: cannot generate {} bubbles at φ = {} (seed {seed}): {e}",
                st.n_bubbles, st.phi_generate
            ))
        })?;
    let command = format!("{} [member {k}, seed {seed}]", st.command());
    write_configuration(
        &mdir.join("start.xyz"),
        &foam,
        seed,
        st.polydispersity_cv,
        command.clone(),
    )?;
    let out = SweepOutput {
        csv: None,
        done_rows: Vec::new(),
        states_dir: None,
        seed: Some(seed),
        command: command.clone(),
        stop: Some(stop),
        progress: false,
    };
    let compress = sweep::sweep(&mut foam, &st.compress, params, &out, |_, _| {
        on_step();
        Ok(())
    })?;
    let steps = sweep::sweep(&mut foam, &st.phis, params, &out, |s, f| {
        on_step();
        if st.snapshot_phi.is_some_and(|p| (p - s.phi).abs() < 1e-9) {
            let rec = StateRecord::new(
                f,
                Some(&s.report),
                params,
                Some(seed),
                Some(command.clone()),
            );
            io::write_state(&mdir.join(state_name(s.phi)), &rec)?;
        }
        Ok(())
    })?;
    let last = steps.last().expect("a sweep grid has at least one φ");
    let rec = StateRecord::new(&foam, Some(&last.report), params, Some(seed), Some(command));
    io::write_state(&mdir.join("final.json"), &rec)?;
    steps_table(&compress).write(&mdir.join("compress.csv"))?;
    let b = foam.bubbles();
    let converged = steps.iter().filter(|s| s.report.converged).count();
    let member = serde_json::json!({
        "schema": MEMBER_SCHEMA,
        "member": k,
        "seed": seed,
        "n_bubbles": foam.len(),
        "polydispersity_cv": b.polydispersity_cv(),
        "polydispersity_paper": b.polydispersity_paper(),
        "box": [foam.periodic_box().lx(), foam.periodic_box().ly()],
        "steps": steps.len(),
        "converged_steps": converged,
        "compress_converged_steps": compress.iter().filter(|s| s.report.converged).count(),
        "settings": st.to_value(),
    });
    write_json(&mdir.join("member.json"), &member)?;
    // Last: the table marks the member complete.
    steps_table(&steps).write(&csv)?;
    Ok(MemberOutcome {
        k,
        seed,
        steps: steps.len(),
        converged,
        phi_c: jamming::member_phi_c(&sweep_points(&steps)),
        wall_s: t.elapsed().as_secs_f64(),
    })
}

/// Whether member k in `dir` is complete for these settings: member.json records them and
/// this member's seed, sweep.csv has the sweep columns and one row per φ of the grid (in
/// order), and final.json and the snapshot state exist.
pub fn member_complete(
    dir: &Path,
    k: usize,
    st: &EnsembleSettings,
    settings: &serde_json::Value,
) -> bool {
    let mdir = dir.join(member_dir_name(k));
    let Ok(m) = read_json(&mdir.join("member.json")) else {
        return false;
    };
    if m["schema"] != MEMBER_SCHEMA
        || m["member"] != k
        || m["seed"] != member_seed(st.master_seed, k)
        || &m["settings"] != settings
    {
        return false;
    }
    if !mdir.join("final.json").is_file() {
        return false;
    }
    if let Some(p) = st.snapshot_phi {
        if !mdir.join(state_name(p)).is_file() {
            return false;
        }
    }
    let Ok(t) = read_csv(&mdir.join("sweep.csv")) else {
        return false;
    };
    t.header == SWEEP_COLUMNS
        && t.rows.len() == st.phis.len()
        && t.rows
            .iter()
            .zip(&st.phis)
            .all(|(r, p)| r[0] == fmt_real(*p))
}

/// How the run reports progress: a bar on a terminal, sparse lines otherwise.
struct Progress {
    bar: ProgressBar,
    terminal: bool,
    total: usize,
    every: usize,
    done: AtomicUsize,
    last_line: Mutex<Instant>,
    start: Instant,
}

impl Progress {
    fn new(members: usize, steps_each: usize) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = if terminal {
            let b = ProgressBar::new((members * steps_each) as u64);
            b.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {pos}/{len} steps, ETA {eta}  {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b
        } else {
            ProgressBar::hidden()
        };
        Self {
            bar,
            terminal,
            total: members,
            every: members.div_ceil(20).max(1),
            done: AtomicUsize::new(0),
            last_line: Mutex::new(Instant::now()),
            start: Instant::now(),
        }
    }

    fn step(&self) {
        self.bar.inc(1);
    }

    fn member_done(&self, line: String) {
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if self.terminal {
            self.bar
                .set_message(format!("{done}/{} members", self.total));
            if self.total <= 50 {
                self.bar.println(line);
            }
            return;
        }
        let mut last = self.last_line.lock().expect("progress lock");
        let due = self.total <= 20
            || done.is_multiple_of(self.every)
            || done == self.total
            || last.elapsed() >= Duration::from_secs(60);
        if due {
            let elapsed = self.start.elapsed().as_secs_f64();
            let eta = elapsed / done as f64 * (self.total - done) as f64;
            log!(
                "ensemble: {done}/{} members done ({:.0} %), {:.0} s elapsed, about {:.0} s to \
                 go; last: {line}",
                self.total,
                100.0 * done as f64 / self.total as f64,
                elapsed,
                eta
            );
            *last = Instant::now();
        }
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

fn member_line(m: &MemberOutcome) -> String {
    let fit = match &m.phi_c {
        Some(f) => format!("φc = {:.4} (packing {:.4})", f.phi_c, f.packing_fraction()),
        None => "no φc fit".into(),
    };
    format!(
        "member {} (seed {}): {}/{} steps converged, {fit}, {:.1} s",
        m.k, m.seed, m.converged, m.steps, m.wall_s
    )
}

/// What a run did.
pub struct RunSummary {
    pub dir: PathBuf,
    pub in_shard: usize,
    pub run: Vec<MemberOutcome>,
    pub skipped: usize,
    pub wall_s: f64,
    pub threads: usize,
}

/// Run (or resume) the members of `shard` into `dir`. When `stop` fires, no new member
/// starts, the members in progress are abandoned at their next step, ensemble.json records
/// the stop, and the result is [`CliError::Stopped`] saying how many members are complete
/// and how to resume.
pub fn run_ensemble(
    st: &EnsembleSettings,
    shard: Option<Shard>,
    threads: Option<usize>,
    dir: &Path,
    stop: &Stop,
) -> Result<RunSummary, CliError> {
    let pool = thread_pool(threads)?;
    let params = st.solver_params()?;
    let settings = st.to_value();
    ensure_dir(dir)?;
    let meta_path = dir.join("ensemble.json");
    if meta_path.exists() {
        let old = read_json(&meta_path)?;
        if old["schema"] != ENSEMBLE_SCHEMA {
            return Err(CliError::Input(format!(
                "{}: holds {} (not an {ENSEMBLE_SCHEMA} run); write the ensemble into another \
                 directory",
                dir.display(),
                old["schema"]
            )));
        }
        if let Some(d) = first_difference(&old["settings"], &settings) {
            return Err(different_settings(dir, "an ensemble", &d));
        }
    }
    let in_shard: Vec<usize> = (0..st.members)
        .filter(|&k| shard.is_none_or(|s| s.contains(k)))
        .collect();
    let todo: Vec<usize> = in_shard
        .iter()
        .copied()
        .filter(|&k| !member_complete(dir, k, st, &settings))
        .collect();
    let skipped = in_shard.len() - todo.len();
    let threads_used = pool.current_num_threads();
    let meta =
        |done: bool, run: usize, failed: usize, wall: Option<f64>, stopped: Option<String>| {
            serde_json::json!({
                "schema": ENSEMBLE_SCHEMA,
                "mwfoam_version": env!("CARGO_PKG_VERSION"),
                "settings": settings,
                "shard": shard.map(|s| serde_json::json!({"index": s.index, "count": s.count})),
                "shard_members": in_shard.len(),
                "command": command_line(),
                "reproduce": st.command(),
                "threads": threads_used,
                "completed": done,
                "members_run": run,
                "members_skipped_complete": skipped,
                "members_failed": failed,
                "wall_s": wall,
                "stopped": stopped,
                "nondeterministic": "wall_s here and the wall_s column of member_<k>/sweep.csv; \
                                     everything else a member writes depends only on the settings",
            })
        };
    write_json(&meta_path, &meta(false, 0, 0, None, None))?;
    let shard_text = shard.map_or(String::new(), |s| {
        format!(
            " (shard {}/{}: {} members)",
            s.index,
            s.count,
            in_shard.len()
        )
    });
    log!(
        "ensemble: {} members{shard_text} × {} bubbles, polydispersity {}, master seed {}, sweep {} \
         → {} by {} ({} steps after {} compression steps from φ = {}); {} to run, {} already \
         complete, {} threads → {}",
        st.members,
        st.n_bubbles,
        st.polydispersity_cv,
        st.master_seed,
        st.from,
        st.to,
        st.step,
        st.phis.len(),
        st.compress.len(),
        st.phi_generate,
        todo.len(),
        skipped,
        threads_used,
        dir.display()
    );
    let t = Instant::now();
    let progress = Progress::new(todo.len(), st.steps_per_member());
    let results: Vec<(usize, Result<MemberOutcome, CliError>)> = pool.install(|| {
        todo.par_iter()
            .map(|&k| {
                if let Some(cause) = stop.cause() {
                    let message = String::new();
                    return (k, Err(CliError::Stopped { cause, message }));
                }
                let r = run_member(dir, k, st, &params, &|| progress.step(), stop);
                match &r {
                    Ok(m) => progress.member_done(member_line(m)),
                    Err(CliError::Stopped { .. }) => {}
                    Err(e) => progress.member_done(format!("member {k} FAILED: {e}")),
                }
                (k, r)
            })
            .collect()
    });
    progress.finish();
    let wall = t.elapsed().as_secs_f64();
    let mut run = Vec::new();
    let mut failed = Vec::new();
    let mut stopped = None;
    for (k, r) in results {
        match r {
            Ok(m) => run.push(m),
            Err(CliError::Stopped { cause, .. }) => stopped = stopped.or(Some(cause)),
            Err(e) => failed.push((k, e)),
        }
    }
    let complete = failed.is_empty() && stopped.is_none();
    write_json(
        &meta_path,
        &meta(
            complete,
            run.len(),
            failed.len(),
            Some(wall),
            stopped.map(|c| c.to_string()),
        ),
    )?;
    let failures = failed.first().map(|(k, e)| {
        format!(
            "{} of {} members failed (rerun to retry them); first: member {k}: {e}",
            failed.len(),
            todo.len()
        )
    });
    if let Some(cause) = stopped {
        let failures = failures.map_or(String::new(), |f| format!("; {f}"));
        return Err(CliError::Stopped {
            cause,
            message: format!(
                "{} of {} members complete in {} ({} finished in this run; the members in \
                 progress were abandoned and are redone from scratch on resume){failures}; {}",
                skipped + run.len(),
                in_shard.len(),
                dir.display(),
                run.len(),
                resume_hint(cause)
            ),
        });
    }
    if let Some(f) = failures {
        return Err(CliError::Input(f));
    }
    Ok(RunSummary {
        dir: dir.to_path_buf(),
        in_shard: in_shard.len(),
        run,
        skipped,
        wall_s: wall,
        threads: threads_used,
    })
}

/// One sentence about a run.
pub fn summary_line(s: &RunSummary) -> String {
    let steps: usize = s.run.iter().map(|m| m.steps).sum();
    let conv: usize = s.run.iter().map(|m| m.converged).sum();
    let packings: Vec<f64> = s
        .run
        .iter()
        .filter_map(|m| m.phi_c.map(|f| f.packing_fraction()))
        .collect();
    let fit = match jamming::stats(&packings) {
        Some(p) => format!(
            "; jamming packing fraction {:.4} ± {:.4} (std over the {} members run with a fit)",
            p.mean, p.std, p.count
        ),
        None => String::new(),
    };
    format!(
        "{} of {} members run in {:.1} s on {} threads, {} skipped (already complete); {conv}/{steps} \
         steps converged{fit} → {}",
        s.run.len(),
        s.in_shard,
        s.wall_s,
        s.threads,
        s.skipped,
        s.dir.display()
    )
}

pub fn request_from_args(a: &EnsembleArgs) -> EnsembleRequest {
    EnsembleRequest {
        members: a.members,
        n: a.n,
        polydispersity: a.polydispersity,
        seed: a.seed,
        from: a.from,
        to: a.to,
        step: a.step,
        generate_at: a.generate_at,
        compress_step: a.compress_step,
        snapshot: a.snapshot,
        params: solver_params(&a.solve),
    }
}

pub fn run(a: &EnsembleArgs) -> Result<(), CliError> {
    let st = EnsembleSettings::new(&request_from_args(a))?;
    if a.analyse && a.shard.is_some_and(|s| s.count > 1) {
        return Err(CliError::Input(format!(
            "--analyse with --shard {}/{}: a shard is not the whole ensemble; run `mwfoam merge` \
             on all the shards instead (it analyses the joined ensemble)",
            a.shard.unwrap().index,
            a.shard.unwrap().count
        )));
    }
    let stop = Stop::install(a.stop.max_walltime)?;
    let summary = run_ensemble(&st, a.shard, a.solve.threads, &a.output, &stop)?;
    log!("ensemble: {}", summary_line(&summary));
    if a.analyse {
        analyse_into(&a.output, &a.analysis)?;
    }
    Ok(())
}

/// `mwfoam analyse DIR -o DIR` after a run.
fn analyse_into(dir: &Path, a: &AnalysisArgs) -> Result<(), CliError> {
    let data = crate::merge::load(&[dir.to_path_buf()], false)?;
    let out = analyse::write_analysis(&data, a, dir)?;
    log!("analyse: {}", analyse::summary_line(&out));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn member_seeds_follow_splitmix64() {
        // The first outputs of SplitMix64 seeded with 0 (reference implementation).
        assert_eq!(member_seed(0, 0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(member_seed(0, 1), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(member_seed(0, 2), 0x06C4_5D18_8009_454F);
        let seeds: std::collections::HashSet<u64> = (0..3)
            .flat_map(|m| (0..1000).map(move |k| member_seed(m, k)))
            .collect();
        assert_eq!(seeds.len(), 3000);
    }
}
