//! Ensembles: M random foams swept through jamming in parallel, one seed per member derived
//! from a master seed, resumable and shardable; and the layout of an ensemble directory.
//!
//! A member's files are written only when it is finished, `sweep.csv` last, so "sweep.csv
//! lists every step and member.json records these settings" means "complete"
//! ([`member_complete`]): a rerun skips it, and redoes any other member from scratch.
//! Everything a member writes is a function of the settings, the master seed and k alone
//! (states and start.xyz record a canonical command built from the settings,
//! [`EnsembleSettings::command`]), except the wall_s column of sweep.csv. When the [`Stop`]
//! fires no member starts and the members in progress are abandoned at their next step;
//! the rerun redoes them. Members run on the current rayon pool (`pool.install(|| …)` to
//! choose the threads); the results never depend on the thread count.

use super::files::{create_dir, different_settings, first_difference, read_csv, read_json};
use super::files::{write_generated, write_json};
use super::rows::{Step, SweepRow, SWEEP_COLUMNS};
use super::sweep::SweepObserver;
use super::sweep::{
    check_reachable, check_state_names, phi_grid, state_name, sweep_steps, StepOutput,
};
use super::{Stop, StopCause, StudyError};
use crate::generate::random_unjammed;
use crate::io::{self, fmt_real, CsvTable, ParamsRecord, StateRecord};
use crate::jamming::{self, PhiCFit};
use crate::solver::SolverParams;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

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

/// A shard of an ensemble: the members k with k % count == index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 0 ≤ index < count.
    pub index: usize,
    /// The number of shards.
    pub count: usize,
}

impl Shard {
    /// Whether member k belongs to this shard.
    pub fn contains(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

/// Everything that determines the members' results (and which files they write). Two
/// directories can be merged only if these agree exactly.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EnsembleSettings {
    /// Members M.
    pub members: usize,
    /// Bubbles per member.
    pub n_bubbles: usize,
    /// Target polydispersity: the coefficient of variation of R.
    pub polydispersity_cv: f64,
    /// The master seed S of [`SEED_RULE`].
    pub master_seed: u64,
    /// [`SEED_RULE`].
    pub seed_rule: String,
    /// How members are generated.
    pub generator: String,
    /// φ at which members are generated.
    pub phi_generate: f64,
    /// Steps of φ from `phi_generate` down to the sweep.
    pub compress_step: f64,
    /// The relaxation steps from phi_generate down to the sweep.
    pub compress: Vec<f64>,
    /// First φ of the sweep.
    pub from: f64,
    /// Last φ of the sweep.
    pub to: f64,
    /// Step of φ in the sweep.
    pub step: f64,
    /// The sweep grid.
    pub phis: Vec<f64>,
    /// φ of the extra state kept per member (None: not on the grid).
    pub snapshot_phi: Option<f64>,
    /// The solver scheme's name.
    pub scheme: String,
    /// The solver parameters.
    pub parameters: ParamsRecord,
    /// The mwfoam version that ran the members.
    pub mwfoam_version: String,
}

/// The inputs of an ensemble run.
#[derive(Debug, Clone)]
pub struct EnsembleRequest {
    /// Members M.
    pub members: usize,
    /// Bubbles per member.
    pub n: usize,
    /// Target polydispersity (CV of R).
    pub polydispersity: f64,
    /// The master seed.
    pub seed: u64,
    /// First φ of the sweep.
    pub from: f64,
    /// Last φ of the sweep.
    pub to: f64,
    /// Step of φ in the sweep.
    pub step: f64,
    /// φ at which members are generated (unjammed).
    pub generate_at: f64,
    /// Steps of φ from `generate_at` down to `from`.
    pub compress_step: f64,
    /// φ of the state kept per member (ignored when not on the grid).
    pub snapshot: f64,
    /// The solver parameters.
    pub params: SolverParams,
}

impl Default for EnsembleRequest {
    /// The paper's ensemble: 1000 foams × 100 bubbles, polydispersity 0.21, generated at
    /// φ = 0.25, compressed by 0.01, swept 0.18 → 0.12 by 0.001, a state kept at 0.13.
    fn default() -> Self {
        Self {
            members: 1000,
            n: 100,
            polydispersity: 0.21,
            seed: 1,
            from: 0.18,
            to: 0.12,
            step: 0.001,
            generate_at: 0.25,
            compress_step: 0.01,
            snapshot: 0.13,
            params: SolverParams::default(),
        }
    }
}

impl EnsembleSettings {
    /// The settings of a request, checked (at least one member and two bubbles, a grid
    /// whose state files do not collide).
    pub fn new(r: &EnsembleRequest) -> Result<Self, StudyError> {
        if r.members == 0 {
            return Err(StudyError::Invalid(
                "--members 0: need at least one member".into(),
            ));
        }
        if r.n < 2 {
            return Err(StudyError::Invalid(format!(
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

    /// Settings read back from JSON; `what` names the file in errors.
    pub fn from_value(v: &serde_json::Value, what: &str) -> Result<Self, StudyError> {
        serde_json::from_value(v.clone())
            .map_err(|e| StudyError::Invalid(format!("{what}: unreadable ensemble settings: {e}")))
    }

    /// The solver parameters.
    pub fn solver_params(&self) -> Result<SolverParams, StudyError> {
        let scheme = self
            .scheme
            .parse()
            .map_err(|e: String| StudyError::Invalid(format!("ensemble settings: {e}")))?;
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
        if p.fire.region_bubbles != 0 {
            c.push_str(&format!(" --fire-regions {}", p.fire.region_bubbles));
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
    /// The member index k.
    pub k: usize,
    /// Its seed ([`member_seed`]).
    pub seed: u64,
    /// Sweep steps.
    pub steps: usize,
    /// Sweep steps that converged.
    pub converged: usize,
    /// The member's jamming point by the paper's fit (None: no fit).
    pub phi_c: Option<PhiCFit>,
    /// Wall time of the member (s).
    pub wall_s: f64,
}

/// The table of a list of steps, in the columns of `sweep.csv`.
pub fn steps_table(steps: &[Step]) -> CsvTable {
    let mut t = CsvTable::new(&SWEEP_COLUMNS);
    for s in steps {
        t.push(&s.row().fields());
    }
    t
}

/// Counts the relaxations of a member for [`EnsembleObserver::step`].
struct MemberSteps<'a> {
    observer: &'a dyn EnsembleObserver,
    k: usize,
}

impl SweepObserver for MemberSteps<'_> {
    fn step(&mut self, _step: &Step) {
        self.observer.step(self.k);
    }
}

/// Generate, compress and sweep member k into `dir/member_<k>/`; `observer` sees every
/// relaxation. When `stop` fires the member is abandoned ([`StudyError::Stopped`]): it
/// has no sweep.csv, so a rerun redoes it.
pub fn run_member(
    dir: &Path,
    k: usize,
    st: &EnsembleSettings,
    stop: &Stop,
    observer: &dyn EnsembleObserver,
) -> Result<MemberOutcome, StudyError> {
    let t = Instant::now();
    let params = st.solver_params()?;
    let seed = member_seed(st.master_seed, k);
    let mdir = dir.join(member_dir_name(k));
    create_dir(&mdir)?;
    // An old table would make a half-redone member look complete.
    let csv = mdir.join("sweep.csv");
    if csv.exists() {
        std::fs::remove_file(&csv).map_err(|e| {
            StudyError::Invalid(format!(
                "{}: cannot remove the stale table: {e}",
                csv.display()
            ))
        })?;
    }
    let mut foam = random_unjammed(st.n_bubbles, st.polydispersity_cv, st.phi_generate, seed)
        .map_err(|e| {
            StudyError::Invalid(format!(
                "member {k}: cannot generate {} bubbles at φ = {} (seed {seed}): {e}",
                st.n_bubbles, st.phi_generate
            ))
        })?;
    let command = format!("{} [member {k}, seed {seed}]", st.command());
    write_generated(
        &mdir.join("start.xyz"),
        &foam,
        seed,
        st.polydispersity_cv,
        command.clone(),
        vec![("generator", "random_unjammed".to_string())],
    )?;
    let out = StepOutput {
        seed: Some(seed),
        command: command.clone(),
        stop: Some(stop),
        ..StepOutput::default()
    };
    // The whole grid is checked before the compression does any work.
    check_reachable(&foam, &st.phis)?;
    let mut counter = MemberSteps { observer, k };
    let compress = sweep_steps(
        &mut foam,
        &st.compress,
        &params,
        &out,
        &mut counter,
        |_, _| Ok(()),
    )?;
    let steps = sweep_steps(&mut foam, &st.phis, &params, &out, &mut counter, |s, f| {
        if s.reached.is_some() && st.snapshot_phi.is_some_and(|p| (p - s.phi).abs() < 1e-9) {
            let rec = StateRecord::new(
                f,
                Some(&s.report),
                &params,
                Some(seed),
                Some(command.clone()),
            );
            io::write_state(&mdir.join(state_name(s.phi)), &rec)?;
        }
        Ok(())
    })?;
    // The foam is the last state reached; its report is that of the step that reached it.
    let reached = compress
        .iter()
        .chain(&steps)
        .rev()
        .find(|s| s.reached.is_some());
    let rec = StateRecord::new(
        &foam,
        reached.map(|s| &s.report),
        &params,
        Some(seed),
        Some(command),
    );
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
    let points: Vec<_> = steps.iter().map(|s| s.row().point()).collect();
    Ok(MemberOutcome {
        k,
        seed,
        steps: steps.len(),
        converged,
        phi_c: jamming::member_phi_c(&points),
        wall_s: t.elapsed().as_secs_f64(),
    })
}

/// The sweep rows of member k in `dir` if it is complete for `st`: member.json records
/// these settings (`settings` is [`EnsembleSettings::to_value`]) and this member's seed,
/// sweep.csv has the sweep columns and one row per φ of the grid (in order), final.json
/// exists and so does the snapshot state if its step reached one. None otherwise (the
/// member is redone).
pub fn complete_member_rows(
    dir: &Path,
    k: usize,
    st: &EnsembleSettings,
    settings: &serde_json::Value,
) -> Option<Vec<SweepRow>> {
    let mdir = dir.join(member_dir_name(k));
    let m = read_json(&mdir.join("member.json")).ok()?;
    if m["schema"] != MEMBER_SCHEMA
        || m["member"] != k
        || m["seed"] != member_seed(st.master_seed, k)
        || &m["settings"] != settings
    {
        return None;
    }
    if !mdir.join("final.json").is_file() {
        return None;
    }
    let path = mdir.join("sweep.csv");
    let t = read_csv(&path).ok()?;
    let fits = t.header == SWEEP_COLUMNS
        && t.rows.len() == st.phis.len()
        && t.rows
            .iter()
            .zip(&st.phis)
            .all(|(r, p)| r[0] == fmt_real(*p));
    if !fits {
        return None;
    }
    let what = path.display().to_string();
    let rows: Vec<SweepRow> = t
        .rows
        .iter()
        .map(|r| SweepRow::parse(r, &what).ok())
        .collect::<Option<_>>()?;
    // The snapshot exists when its step reached a state.
    if let Some(p) = st.snapshot_phi {
        let reached = rows
            .iter()
            .any(|r| (r.phi - p).abs() < 1e-9 && r.state.is_some());
        if reached && !mdir.join(state_name(p)).is_file() {
            return None;
        }
    }
    Some(rows)
}

/// Whether member k in `dir` is complete for these settings (see [`complete_member_rows`]).
pub fn member_complete(
    dir: &Path,
    k: usize,
    st: &EnsembleSettings,
    settings: &serde_json::Value,
) -> bool {
    complete_member_rows(dir, k, st, settings).is_some()
}

/// Where an ensemble run starts, shown to [`EnsembleObserver::start`].
#[derive(Debug, Clone)]
pub struct EnsembleBegin {
    /// Members of the shard (all members without one).
    pub in_shard: usize,
    /// Members to run now.
    pub to_run: usize,
    /// Members already complete in the directory (skipped).
    pub skipped: usize,
    /// Worker threads of the pool.
    pub threads: usize,
}

/// What an ensemble run shows while it runs; called from the worker threads (every method
/// does nothing by default).
pub trait EnsembleObserver: Sync {
    /// Once, before the first member starts.
    fn start(&self, _begin: &EnsembleBegin) {}
    /// Member k finished a relaxation (compression or sweep step).
    fn step(&self, _k: usize) {}
    /// A member finished and is complete on disk.
    fn member_done(&self, _outcome: &MemberOutcome) {}
    /// A member failed (it is redone by a rerun); the run goes on with the others.
    fn member_failed(&self, _k: usize, _error: &StudyError) {}
}

/// The observer that shows nothing.
impl EnsembleObserver for () {}

/// What an ensemble run did.
#[derive(Debug)]
pub struct EnsembleSummary {
    /// The ensemble directory.
    pub dir: PathBuf,
    /// Members of the shard (all members without one).
    pub in_shard: usize,
    /// The members run now (in member order).
    pub run: Vec<MemberOutcome>,
    /// Members already complete (skipped).
    pub skipped: usize,
    /// Members that failed, with their errors (in member order): a rerun retries them.
    pub failed: Vec<(usize, StudyError)>,
    /// Set when the [`Stop`] fired: the members in progress were abandoned.
    pub stopped: Option<StopCause>,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Worker threads used.
    pub threads: usize,
}

impl EnsembleSummary {
    /// Whether every member of the shard is now complete.
    pub fn complete(&self) -> bool {
        self.failed.is_empty() && self.stopped.is_none()
    }

    /// Sweep steps of the members run now: (converged, all).
    pub fn steps_converged(&self) -> (usize, usize) {
        let converged = self.run.iter().map(|m| m.converged).sum();
        let steps = self.run.iter().map(|m| m.steps).sum();
        (converged, steps)
    }

    /// Mean, standard deviation and count of the jamming packing fraction 1 − φ_c over the
    /// members run now that have a fit (None: none has).
    pub fn packing_fraction_stats(&self) -> Option<jamming::Stats> {
        let packings: Vec<f64> = self
            .run
            .iter()
            .filter_map(|m| m.phi_c.map(|f| f.packing_fraction()))
            .collect();
        jamming::stats(&packings)
    }
}

/// Run (or resume) the members of `shard` (all without one) into `dir` on the current
/// rayon pool. `dir/ensemble.json` records the settings, the shard, `command` (what ran
/// it) and, at the end, what was done; a directory holding an ensemble with other settings
/// is refused. A failing member does not stop the others: it is listed in
/// [`EnsembleSummary::failed`]. When `stop` fires, no new member starts, the members in
/// progress are abandoned at their next step and the summary has `stopped` set.
pub fn run_ensemble(
    st: &EnsembleSettings,
    shard: Option<Shard>,
    dir: &Path,
    stop: &Stop,
    command: &str,
    observer: &dyn EnsembleObserver,
) -> Result<EnsembleSummary, StudyError> {
    st.solver_params()?;
    let settings = st.to_value();
    create_dir(dir)?;
    let meta_path = dir.join("ensemble.json");
    if meta_path.exists() {
        let old = read_json(&meta_path)?;
        if old["schema"] != ENSEMBLE_SCHEMA {
            return Err(StudyError::Invalid(format!(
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
    let threads = rayon::current_num_threads();
    let meta =
        |done: bool, run: usize, failed: usize, wall: Option<f64>, stopped: Option<String>| {
            serde_json::json!({
                "schema": ENSEMBLE_SCHEMA,
                "mwfoam_version": env!("CARGO_PKG_VERSION"),
                "settings": settings,
                "shard": shard.map(|s| serde_json::json!({"index": s.index, "count": s.count})),
                "shard_members": in_shard.len(),
                "command": command,
                "reproduce": st.command(),
                "threads": threads,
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
    observer.start(&EnsembleBegin {
        in_shard: in_shard.len(),
        to_run: todo.len(),
        skipped,
        threads,
    });
    let t = Instant::now();
    let results: Vec<(usize, Result<MemberOutcome, StudyError>)> = todo
        .par_iter()
        .map(|&k| {
            if let Some(cause) = stop.cause() {
                return (k, Err(StudyError::Stopped(cause)));
            }
            let r = run_member(dir, k, st, stop, observer);
            match &r {
                Ok(m) => observer.member_done(m),
                Err(StudyError::Stopped(_)) => {}
                Err(e) => observer.member_failed(k, e),
            }
            (k, r)
        })
        .collect();
    let wall = t.elapsed().as_secs_f64();
    let mut run = Vec::new();
    let mut failed = Vec::new();
    let mut stopped = None;
    for (k, r) in results {
        match r {
            Ok(m) => run.push(m),
            Err(StudyError::Stopped(cause)) => stopped = stopped.or(Some(cause)),
            Err(e) => failed.push((k, e)),
        }
    }
    let summary = EnsembleSummary {
        dir: dir.to_path_buf(),
        in_shard: in_shard.len(),
        run,
        skipped,
        failed,
        stopped,
        wall_s: wall,
        threads,
    };
    write_json(
        &meta_path,
        &meta(
            summary.complete(),
            summary.run.len(),
            summary.failed.len(),
            Some(wall),
            stopped.map(|c| c.to_string()),
        ),
    )?;
    Ok(summary)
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

    /// The command that reproduces an ensemble names FIRE's regions when they were asked for
    /// (they change every trajectory), and only then.
    #[test]
    fn the_reproducing_command_names_the_fire_regions() {
        let mut request = EnsembleRequest {
            members: 2,
            n: 30,
            ..EnsembleRequest::default()
        };
        let plain = EnsembleSettings::new(&request).unwrap().command();
        assert!(!plain.contains("--fire-regions"), "{plain}");
        request.params.fire.region_bubbles = 300;
        let regions = EnsembleSettings::new(&request).unwrap().command();
        assert_eq!(regions, format!("{plain} --fire-regions 300"));
    }
}
