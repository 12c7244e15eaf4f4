//! `mwfoam ensemble`: the command line over [`mwfoam::study::ensemble`] (progress display,
//! messages, the exit on a stop). What an ensemble writes, how its members get their seeds,
//! how it resumes and shards: see [`mwfoam::study::run_ensemble`].

use crate::analyse;
use crate::cli::{EnsembleArgs, XyzStates};
use crate::sweep::solver_params;
use crate::sweep::write_xyz_beside;
use crate::util::{command_line, resume_hint, thread_pool, CliError, Stop};
use indicatif::{ProgressBar, ProgressStyle};
use mwfoam::study::ensemble::EnsembleBegin;
use mwfoam::study::{
    self, run_ensemble, EnsembleObserver, EnsembleRequest, EnsembleSettings, EnsembleSummary,
    MemberOutcome, Shard, StudyError,
};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// How the run reports progress: a bar on a terminal, sparse lines otherwise.
struct Bar {
    bar: ProgressBar,
    terminal: bool,
    total: usize,
    every: usize,
    done: AtomicUsize,
    last_line: Mutex<Instant>,
    start: Instant,
}

impl Bar {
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

pub fn member_line(m: &MemberOutcome) -> String {
    let fit = match &m.phi_c {
        Some(f) => format!("φc = {:.4} (packing {:.4})", f.phi_c, f.packing_fraction()),
        None => "no φc fit".into(),
    };
    format!(
        "member {} (seed {}): {}/{} steps converged, {fit}, {:.1} s",
        m.k, m.seed, m.converged, m.steps, m.wall_s
    )
}

/// The messages of an ensemble run: the start line, then the bar (or lines) from
/// [`Bar`], which is made once the number of members to run is known.
pub struct EnsembleMessages {
    /// Says what is run, before the members start (`ensemble: …`).
    header: Box<dyn Fn(&EnsembleBegin) -> String + Sync>,
    /// Printed after the start line: the default snapshot φ is not on the grid.
    note: Option<String>,
    steps_each: usize,
    bar: OnceLock<Bar>,
}

impl EnsembleMessages {
    /// Messages for the ensemble `st` (its start line names the shard and `dir`).
    pub fn new(st: &EnsembleSettings, shard: Option<Shard>, dir: &Path) -> Self {
        let steps_each = st.steps_per_member();
        let st = st.clone();
        let dir = dir.to_path_buf();
        let header = move |b: &EnsembleBegin| {
            let shard_text = shard.map_or(String::new(), |s| {
                format!(" (shard {}/{}: {} members)", s.index, s.count, b.in_shard)
            });
            format!(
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
                b.to_run,
                b.skipped,
                b.threads,
                dir.display()
            )
        };
        // An explicit --snapshot is on the grid (`Command::check`); the default may not be.
        let note = st.snapshot_phi.is_none().then(|| {
            format!(
                "ensemble: note: the default snapshot φ = {} is not on the sweep grid --from {} \
                 --to {} --step {}: no state_<φ>.json is kept per member and foam.svg draws the \
                 final state (`mwfoam ensemble --snapshot PHI` keeps a φ of the grid)",
                EnsembleRequest::default().snapshot,
                st.from,
                st.to,
                st.step
            )
        });
        Self {
            header: Box::new(header),
            note,
            steps_each,
            bar: OnceLock::new(),
        }
    }

    /// Clear the bar.
    pub fn finish(&self) {
        if let Some(b) = self.bar.get() {
            b.finish();
        }
    }
}

impl EnsembleObserver for EnsembleMessages {
    fn start(&self, b: &EnsembleBegin) {
        log!("{}", (self.header)(b));
        if let Some(note) = &self.note {
            log!("{note}");
        }
        let _ = self.bar.set(Bar::new(b.to_run, self.steps_each));
    }

    fn step(&self, _k: usize) {
        if let Some(b) = self.bar.get() {
            b.step();
        }
    }

    fn member_done(&self, m: &MemberOutcome) {
        if let Some(b) = self.bar.get() {
            b.member_done(member_line(m));
        }
    }

    fn member_failed(&self, k: usize, e: &StudyError) {
        if let Some(b) = self.bar.get() {
            b.member_done(format!("member {k} FAILED: {e}"));
        }
    }
}

/// One sentence about a run.
pub fn summary_line(s: &EnsembleSummary) -> String {
    let (conv, steps) = s.steps_converged();
    let fit = match s.packing_fraction_stats() {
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
        snapshot: a.snapshot.unwrap_or(EnsembleRequest::default().snapshot),
        params: solver_params(&a.solve),
    }
}

/// Run (or resume) the members of `shard` into `dir` on `threads` workers, showing
/// progress; a stop or a failed member becomes the error that says what is complete and
/// how to go on.
pub fn run_members(
    st: &EnsembleSettings,
    shard: Option<Shard>,
    threads: Option<usize>,
    dir: &Path,
    stop: &Stop,
) -> Result<EnsembleSummary, CliError> {
    let pool = thread_pool(threads)?;
    let messages = EnsembleMessages::new(st, shard, dir);
    let result =
        pool.install(|| run_ensemble(st, shard, dir, stop.token(), &command_line(), &messages));
    messages.finish();
    let summary = result?;
    let failures = summary.failed.first().map(|(k, e)| {
        format!(
            "{} of {} members failed (rerun to retry them); first: member {k}: {e}",
            summary.failed.len(),
            summary.in_shard - summary.skipped
        )
    });
    if let Some(cause) = summary.stopped {
        let failures = failures.map_or(String::new(), |f| format!("; {f}"));
        return Err(CliError::Stopped {
            cause,
            message: format!(
                "{} of {} members complete in {} ({} finished in this run; the members in \
                 progress were abandoned and are redone from scratch on resume){failures}; {}",
                summary.skipped + summary.run.len(),
                summary.in_shard,
                dir.display(),
                summary.run.len(),
                resume_hint(cause)
            ),
        });
    }
    if let Some(f) = failures {
        return Err(CliError::Input(f));
    }
    Ok(summary)
}

pub fn run(a: &EnsembleArgs) -> Result<(), CliError> {
    // Checked on the command line already (`Command::check`), with the shard and analysis.
    let st = EnsembleSettings::new(&request_from_args(a))?;
    let stop = Stop::install(a.stop.max_walltime)?;
    let summary = run_members(&st, a.shard, a.solve.threads, &a.output, &stop)?;
    if let Some(which) = a.xyz {
        write_members_xyz(&st, a.shard, &a.output, which)?;
    }
    log!("ensemble: {}", summary_line(&summary));
    if a.analyse {
        let data = study::load(std::slice::from_ref(&a.output), false)?;
        analyse::write_and_tell(&data, &a.analysis, &a.output)?;
    }
    Ok(())
}

/// `--xyz`: the states of every complete member of the shard also as extended XYZ, beside
/// their JSON (members complete from an earlier run included).
fn write_members_xyz(
    st: &EnsembleSettings,
    shard: Option<Shard>,
    dir: &Path,
    which: XyzStates,
) -> Result<(), CliError> {
    let settings = st.to_value();
    for k in (0..st.members).filter(|&k| shard.is_none_or(|s| s.contains(k))) {
        if !study::ensemble::member_complete(dir, k, st, &settings) {
            continue;
        }
        let mdir = dir.join(study::ensemble::member_dir_name(k));
        if which == XyzStates::Each {
            if let Some(p) = st.snapshot_phi {
                write_xyz_beside(&mdir.join(study::sweep::state_name(p)))?;
            }
        }
        write_xyz_beside(&mdir.join("final.json"))?;
    }
    Ok(())
}
