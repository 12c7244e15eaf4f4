//! The studies through the library alone (no binary): a sweep stopped by its token and
//! resumed equals the uninterrupted sweep; ensembles resume, shard and merge to the same
//! members; directories with other settings, duplicates and gaps are refused.

mod common;

use common::{read, without_wall, Scratch};
use mwfoam::study::{
    self, EnsembleObserver, EnsembleRequest, EnsembleSettings, Invocation, Shard, Step, Stop,
    StopCause, StudyError, SweepObserver, SweepSpec, SweepStart,
};
use mwfoam::{random_unjammed, SolverParams};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

fn spec() -> SweepSpec {
    SweepSpec {
        phis: study::phi_grid(0.17, 0.15, 0.005).unwrap(),
        params: SolverParams::default(),
        invocation: Invocation::described("tests/study.rs"),
    }
}

fn start() -> SweepStart {
    let foam = random_unjammed(20, 0.2, 0.25, 3).unwrap();
    SweepStart::from_foam(foam, Some(3), "20 bubbles, seed 3")
}

/// Fires its token after `after` steps.
struct StopAfter {
    stop: Stop,
    after: usize,
    seen: usize,
}

impl SweepObserver for StopAfter {
    fn step(&mut self, _step: &Step) {
        self.seen += 1;
        if self.seen == self.after {
            self.stop.interrupt();
        }
    }
}

/// The files of a sweep directory that must not depend on being interrupted.
fn sweep_files(dir: &Path, phis: &[f64]) -> String {
    let mut s = without_wall(&read(&dir.join("sweep.csv")));
    for &p in phis {
        s.push_str(&read(&dir.join(study::sweep::state_name(p))));
    }
    s
}

#[test]
fn a_sweep_stopped_by_its_token_resumes_to_the_uninterrupted_files() {
    let d = Scratch::new("sweep");
    let spec = spec();
    let whole = study::run_sweep(&d.path("whole"), start(), &spec, &Stop::new(), &mut ()).unwrap();
    assert_eq!(whole.stopped, None);
    assert_eq!(whole.finished(), spec.phis.len());
    assert_eq!(whole.converged(), spec.phis.len());

    let dir = d.path("parts");
    let stop = Stop::new();
    let mut observer = StopAfter {
        stop: stop.clone(),
        after: 2,
        seen: 0,
    };
    let first = study::run_sweep(&dir, start(), &spec, &stop, &mut observer).unwrap();
    assert_eq!(first.stopped, Some(StopCause::Interrupt));
    assert_eq!(first.finished(), 2);
    let meta: serde_json::Value = serde_json::from_str(&read(&dir.join("sweep.json"))).unwrap();
    assert_eq!(meta["stopped"], "stopped by SIGINT");
    assert_eq!(meta["completed"], false);

    let rest = study::run_sweep(&dir, start(), &spec, &Stop::new(), &mut ()).unwrap();
    assert_eq!(rest.done_before.len(), 2);
    assert_eq!(rest.steps.len(), spec.phis.len() - 2);
    assert_eq!(
        sweep_files(&dir, &spec.phis),
        sweep_files(&d.path("whole"), &spec.phis)
    );
    let rows: Vec<Vec<String>> = rest.rows().iter().map(|r| r.fields()).collect();
    let whole_rows: Vec<Vec<String>> = whole.rows().iter().map(|r| r.fields()).collect();
    let no_wall = |v: &[Vec<String>]| -> Vec<Vec<String>> {
        v.iter().map(|r| [&r[..10], &r[11..]].concat()).collect()
    };
    assert_eq!(no_wall(&rows), no_wall(&whole_rows));
}

#[test]
fn a_sweep_directory_with_other_settings_is_refused() {
    let d = Scratch::new("refuse");
    let spec = spec();
    let dir = d.path("s");
    study::run_sweep(
        &dir,
        start(),
        &spec,
        &Stop::with_walltime(Default::default()),
        &mut (),
    )
    .unwrap();
    let other = SweepStart::from_foam(random_unjammed(20, 0.2, 0.25, 4).unwrap(), Some(4), "x");
    let e = study::run_sweep(&dir, other, &spec, &Stop::new(), &mut ()).unwrap_err();
    assert!(
        matches!(&e, StudyError::Invalid(m) if m.contains("different settings") && m.contains("input_fnv1a64")),
        "{e}"
    );
}

fn settings(members: usize) -> EnsembleSettings {
    EnsembleSettings::new(&EnsembleRequest {
        members,
        n: 12,
        polydispersity: 0.2,
        seed: 7,
        from: 0.16,
        to: 0.15,
        step: 0.005,
        snapshot: 0.155,
        ..EnsembleRequest::default()
    })
    .unwrap()
}

/// Counts members and fires a token after the first.
#[derive(Default)]
struct Count {
    done: AtomicUsize,
    stop: Option<Stop>,
}

impl EnsembleObserver for Count {
    fn member_done(&self, _m: &study::MemberOutcome) {
        self.done.fetch_add(1, Ordering::SeqCst);
        if let Some(s) = &self.stop {
            s.terminate();
        }
    }
}

fn members_csv(dir: &Path) -> String {
    read(&dir.join("members.csv"))
}

#[test]
fn ensembles_resume_shard_and_merge_to_the_same_members() {
    let d = Scratch::new("ensemble");
    let st = settings(4);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let run = |dir: &PathBuf, shard: Option<Shard>, stop: &Stop, o: &Count| {
        pool.install(|| study::run_ensemble(&st, shard, dir, stop, "tests/study.rs", o))
    };

    let whole = d.path("whole");
    let counted = Count::default();
    let s = run(&whole, None, &Stop::new(), &counted).unwrap();
    assert!(s.complete());
    assert_eq!(s.run.len(), 4);
    assert_eq!(counted.done.load(Ordering::SeqCst), 4);

    // Stopped after its first member, then resumed: the first member is not redone.
    let resumed = d.path("resumed");
    let stop = Stop::new();
    let stopper = Count {
        stop: Some(stop.clone()),
        ..Count::default()
    };
    let s = run(&resumed, None, &stop, &stopper).unwrap();
    assert_eq!(s.stopped, Some(StopCause::Terminate));
    assert_eq!(s.run.len(), 1);
    let s = run(&resumed, None, &Stop::new(), &Count::default()).unwrap();
    assert!(s.complete());
    assert_eq!((s.skipped, s.run.len()), (1, 3));

    let shards: Vec<PathBuf> = (0..2).map(|i| d.path(&format!("shard{i}"))).collect();
    for (i, dir) in shards.iter().enumerate() {
        let s = run(
            dir,
            Some(Shard { index: i, count: 2 }),
            &Stop::new(),
            &Count::default(),
        );
        assert_eq!(s.unwrap().in_shard, 2);
    }

    let merged = |name: &str, inputs: &[PathBuf]| {
        let out = d.path(name);
        study::merge(inputs, &out, "tests/study.rs").map(|_| out)
    };
    let from_whole = merged("m_whole", std::slice::from_ref(&whole)).unwrap();
    let from_resumed = merged("m_resumed", &[resumed]).unwrap();
    let from_shards = merged("m_shards", &shards).unwrap();
    let again = merged("m_again", std::slice::from_ref(&from_shards)).unwrap();
    let expected = members_csv(&from_whole);
    assert_eq!(expected.lines().count(), 1 + 4 * 3);
    for dir in [&from_resumed, &from_shards, &again] {
        assert_eq!(members_csv(dir), expected, "{}", dir.display());
        for f in ["final_forces.csv", "snapshot.json"] {
            assert_eq!(read(&dir.join(f)), read(&from_whole.join(f)), "{f}");
        }
    }

    // The analysis of the merge is the analysis of the whole run.
    let data = study::load(std::slice::from_ref(&from_shards), false).unwrap();
    assert_eq!(data.members.len(), 4);
    assert!(data.missing.is_empty());
    let a = study::write_analysis(&data, &Default::default(), &d.path("a1")).unwrap();
    let b = study::write_analysis(
        &study::load(std::slice::from_ref(&whole), false).unwrap(),
        &Default::default(),
        &d.path("a2"),
    )
    .unwrap();
    assert_eq!(a.report, b.report);
    assert_eq!(
        read(&d.path("a1").join("analysis.json")),
        read(&d.path("a2").join("analysis.json"))
    );

    let refused = |inputs: &[PathBuf], words: &[&str]| {
        let e = merged("m_refused", inputs).unwrap_err().to_string();
        for w in words {
            assert!(e.contains(w), "{e:?} does not say {w:?}");
        }
    };
    refused(&[shards[0].clone()], &["gap", "2 of 4 members missing"]);
    refused(
        &[shards[0].clone(), whole.clone()],
        &["duplicate member: member 0"],
    );
    let other = d.path("other");
    pool.install(|| study::run_ensemble(&settings(2), None, &other, &Stop::new(), "t", &()))
        .unwrap();
    refused(
        &[whole.clone(), other],
        &["mixed settings", "members = 4 vs 2"],
    );
    let e = run(&whole, None, &Stop::new(), &Count::default());
    assert!(e.unwrap().skipped == 4, "a complete ensemble is skipped");
    let e = pool
        .install(|| study::run_ensemble(&settings(2), None, &whole, &Stop::new(), "t", &()))
        .unwrap_err();
    assert!(e.to_string().contains("different settings"), "{e}");
}
