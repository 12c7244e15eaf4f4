//! Clean stops and resumes of `mwfoam sweep`, `mwfoam ensemble` (issue 5) and `mwfoam relax`
//! (which writes the state it reached, and continues from it when run on it): a run stopped
//! by a real SIGINT or SIGTERM, or by `--max-walltime`, exits with its documented code
//! (130, 143, 124) and one line saying what is finished and how to resume, and the same
//! command run again finishes the job with results byte-identical to an uninterrupted run
//! (except the wall_s timing column). Small inputs: 20 bubbles × 61 steps, 24 members × 12
//! bubbles.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;

mod common;
use common::{
    generate_args, ok_in, packed_args, read, run_mwfoam_in as run_in, small_ensemble,
    stderr_text as stderr, without_wall, Scratch,
};

const BIN: &str = env!("CARGO_BIN_EXE_mwfoam");

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&read(p)).unwrap()
}

/// Spawn mwfoam in `cwd`, wait for the first stderr line containing `trigger`, send `signal`,
/// and return the exit code and all of stderr.
fn signal_after(cwd: &Path, args: &[&str], trigger: &str, signal: i32) -> (i32, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("spawn mwfoam");
    let pid = child.id() as i32;
    let mut log = String::new();
    let mut sent = false;
    for line in BufReader::new(child.stderr.take().unwrap()).lines() {
        let line = line.unwrap();
        log.push_str(&line);
        log.push('\n');
        if !sent && line.contains(trigger) {
            // SAFETY: kill(2) on our own child's pid.
            assert_eq!(unsafe { libc::kill(pid, signal) }, 0, "kill failed");
            sent = true;
        }
    }
    let status = child.wait().unwrap();
    assert!(sent, "no stderr line contained {trigger:?}: {log}");
    (status.code().expect("exited, not killed"), log)
}

/// Spawn mwfoam in `cwd`, send SIGINT after `ms` milliseconds, and return the exit code and
/// all of stderr.
fn sigint_after(cwd: &Path, args: &[&str], ms: u64) -> (i32, String) {
    let child = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn mwfoam");
    std::thread::sleep(std::time::Duration::from_millis(ms));
    // SAFETY: kill(2) on our own child's pid.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let out = child.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    (out.status.code().expect("exited, not killed"), log)
}

// ---------------------------------------------------------------------------------------
// Sweeps. Every run happens in a directory of its own with the same relative paths
// (`start.xyz`, `-o out`), so the command lines the states record are the same.
// ---------------------------------------------------------------------------------------

const SWEEP: [&str; 9] = [
    "sweep",
    "start.xyz",
    "--from",
    "0.18",
    "--to",
    "0.12",
    "--step",
    "0.001",
    "-o",
];
/// Enough steps (~5 ms each) that a signal sent after the first one arrives mid-run.
const STEPS: usize = 61;

/// The generated start, made once.
fn start() -> &'static Path {
    static START: OnceLock<PathBuf> = OnceLock::new();
    START.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("mwfoam-resume-start-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        ok_in(&dir, &generate_args("20", "0.2", "3", "start.xyz"));
        dir.join("start.xyz")
    })
}

/// A run directory with a copy of the start.
fn run_dir(s: &Scratch, name: &str) -> PathBuf {
    let d = s.path(name);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::copy(start(), d.join("start.xyz")).unwrap();
    d
}

fn sweep_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut a: Vec<&str> = SWEEP.to_vec();
    a.push("out");
    a.extend(extra);
    a
}

/// The uninterrupted sweep, made once: its run directory.
fn reference_sweep() -> &'static Path {
    static REF: OnceLock<PathBuf> = OnceLock::new();
    REF.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("mwfoam-resume-ref-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::copy(start(), d.join("start.xyz")).unwrap();
        ok_in(&d, &sweep_args(&[]));
        d
    })
}

/// The state files of a sweep output, by name.
fn states(out: &Path) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_str().unwrap();
            n.starts_with("state_") && n.ends_with(".json")
        })
        .map(|p| {
            (
                p.file_name().unwrap().to_str().unwrap().to_string(),
                read(&p),
            )
        })
        .collect();
    v.sort();
    v
}

/// `out` holds exactly the reference's sweep: the same table (but wall_s) and the same
/// states byte for byte, and no temporary file.
fn assert_same_sweep(out: &Path) {
    let want = reference_sweep().join("out");
    assert_eq!(
        without_wall(&read(&out.join("sweep.csv"))),
        without_wall(&read(&want.join("sweep.csv"))),
        "sweep.csv differs from the uninterrupted run"
    );
    let (got, want) = (states(out), states(&want));
    assert_eq!(got.len(), STEPS);
    assert_eq!(
        got.iter().map(|(n, _)| n).collect::<Vec<_>>(),
        want.iter().map(|(n, _)| n).collect::<Vec<_>>()
    );
    for ((name, a), (_, b)) in got.iter().zip(&want) {
        assert!(a == b, "{name} differs from the uninterrupted run");
    }
    for e in std::fs::read_dir(out).unwrap() {
        let n = e.unwrap().file_name();
        assert!(!n.to_str().unwrap().ends_with(".tmp"), "{n:?} left behind");
    }
    let meta = json(&out.join("sweep.json"));
    assert_eq!(meta["completed"], true);
    assert_eq!(meta["finished_steps"], STEPS);
}

/// The number before " of N steps finished" in a stop message.
fn finished_steps(line: &str) -> usize {
    let k = line.find(" of 61 steps finished").expect(line);
    line[..k]
        .rsplit(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|_| panic!("{line}"))
}

#[test]
fn a_sweep_stopped_by_sigint_resumes_to_byte_identical_results() {
    let s = Scratch::new("sigint");
    let d = run_dir(&s, "run");
    let (code, log) = signal_after(&d, &sweep_args(&[]), "sweep: φ = ", libc::SIGINT);
    assert_eq!(code, 130, "{log}");
    let last = log.lines().last().unwrap();
    assert!(
        last.starts_with("mwfoam: stopped by SIGINT: ")
            && last.contains("rerun the same command to resume: mwfoam sweep start.xyz")
            && last.contains("sweep.csv and the states up to state_0.1"),
        "{log}"
    );
    let k = finished_steps(last);
    assert!((1..STEPS).contains(&k), "{k} steps finished: {log}");
    let out = d.join("out");
    let csv = read(&out.join("sweep.csv"));
    assert_eq!(csv.lines().count(), 1 + k, "{csv}");
    assert_eq!(states(&out).len(), k);
    let meta = json(&out.join("sweep.json"));
    assert_eq!(meta["completed"], false);
    assert_eq!(meta["finished_steps"], k);
    assert_eq!(meta["stopped"], "stopped by SIGINT");
    // Resume: the same command skips the k finished steps.
    let log = ok_in(&d, &sweep_args(&[]));
    assert!(
        log.contains(&format!("resuming: {k} of {STEPS} steps already finished")),
        "{log}"
    );
    assert_eq!(
        log.lines().filter(|l| l.contains("sweep: φ = ")).count(),
        STEPS - k,
        "{log}"
    );
    assert_same_sweep(&out);
    // The rows finished before the stop are kept as they were (their wall_s too).
    let table = read(&out.join("sweep.csv"));
    assert_eq!(
        table.lines().take(1 + k).collect::<Vec<_>>(),
        csv.lines().collect::<Vec<_>>()
    );
    // A rerun of a finished sweep has nothing to do and changes no file.
    let log = ok_in(&d, &sweep_args(&["--threads", "1"]));
    assert!(
        log.contains(&format!(
            "resuming: {STEPS} of {STEPS} steps already finished"
        )),
        "{log}"
    );
    assert!(!log.contains("sweep: φ = "), "{log}");
    assert_eq!(read(&out.join("sweep.csv")), table);
}

#[test]
fn a_sweep_at_its_max_walltime_stops_with_124_and_resumes_with_another_limit() {
    let s = Scratch::new("walltime");
    let d = run_dir(&s, "run");
    let o = run_in(&d, &sweep_args(&["--max-walltime", "0"]));
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(124), "{log}");
    let last = log.lines().last().unwrap();
    assert!(
        last.starts_with("mwfoam: stopped at the --max-walltime limit of 0 s: 0 of 61 steps")
            && last.contains("no step is finished yet")
            && last.contains("(it goes on for another --max-walltime)")
            && last.contains("mwfoam sweep start.xyz"),
        "{log}"
    );
    assert!(!d.join("out/sweep.csv").exists());
    assert_eq!(
        json(&d.join("out/sweep.json"))["stopped"],
        "stopped at the --max-walltime limit of 0 s"
    );
    // The limit does not enter the results: resumed with another one (and other threads),
    // the sweep equals the uninterrupted run byte for byte, states' command lines included.
    ok_in(&d, &sweep_args(&["--max-walltime", "1h", "--threads", "2"]));
    assert_same_sweep(&d.join("out"));
}

#[test]
fn a_sweep_rerun_with_other_settings_or_input_is_refused() {
    let reference = reference_sweep();
    let out = reference.join("out");
    let before = read(&out.join("sweep.csv"));
    let fails = |args: &[&str], cwd: &Path, parts: &[&str]| {
        let o = run_in(cwd, args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        let last = err.lines().last().unwrap();
        assert!(last.starts_with("mwfoam: error: "), "{err}");
        for p in parts {
            assert!(last.contains(p), "{args:?}: {last:?} does not name {p:?}");
        }
    };
    fails(
        &sweep_args(&["--tolerance", "1e-5"]),
        reference,
        &[
            "already holds a sweep made with different settings",
            "parameters.tolerance = 0.0001 vs 0.00001",
            "use another -o DIR",
        ],
    );
    let mut other_grid = sweep_args(&[]);
    other_grid[7] = "0.002";
    fails(&other_grid, reference, &["different settings", "phis = "]);
    // The same path with other contents.
    let s = Scratch::new("refuse");
    let d = run_dir(&s, "run");
    let copy = |from: &Path, to: &Path| {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    };
    copy(&out, &d.join("out"));
    // (a blank line at the end: the same foam, other bytes)
    let text = read(&d.join("start.xyz")) + "\n";
    std::fs::write(d.join("start.xyz"), text).unwrap();
    fails(
        &sweep_args(&[]),
        &d,
        &["different settings", "input_fnv1a64 = "],
    );
    // A table without its settings cannot be resumed.
    std::fs::remove_file(d.join("out/sweep.json")).unwrap();
    fails(
        &sweep_args(&[]),
        &d,
        &["holds a sweep.csv but no sweep.json", "use another -o DIR"],
    );
    // A table whose last state is gone cannot be resumed either.
    std::fs::copy(reference.join("start.xyz"), d.join("start.xyz")).unwrap();
    std::fs::copy(out.join("sweep.json"), d.join("out/sweep.json")).unwrap();
    std::fs::remove_file(d.join("out/state_0.1200.json")).unwrap();
    fails(
        &sweep_args(&[]),
        &d,
        &[
            "its last row (φ = 0.12) has no state file",
            "state_0.1200.json",
        ],
    );
    // Nothing was written into the reference by the refusals.
    assert_eq!(read(&out.join("sweep.csv")), before);
}

// ---------------------------------------------------------------------------------------
// Ensembles: 24 members × 12 bubbles, φ 0.16 → 0.15 by 0.005 (~20 ms a member).
// ---------------------------------------------------------------------------------------

/// `mwfoam ensemble` of 24 members (`common::small_ensemble`), master seed 11, into `out`,
/// plus `extra`.
fn ensemble_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["ensemble"];
    a.extend(small_ensemble("24"));
    a.extend(["--seed", "11", "-o", out]);
    a.extend(extra);
    a
}

/// The deterministic output of a merge.
const MERGED: [&str; 6] = [
    "members.csv",
    "final_forces.csv",
    "analysis.json",
    "per_member.csv",
    "shifted.csv",
    "foam.svg",
];

/// The uninterrupted ensemble (2 threads) merged, made once.
fn reference_merge() -> &'static Path {
    static REF: OnceLock<PathBuf> = OnceLock::new();
    REF.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("mwfoam-resume-ens-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        ok_in(&d, &ensemble_args("ens", &["--threads", "2"]));
        ok_in(&d, &["merge", "ens", "-o", "merged"]);
        d.join("merged")
    })
}

fn assert_same_merge(dir: &Path) {
    for f in MERGED {
        assert!(
            read(&dir.join(f)) == read(&reference_merge().join(f)),
            "{f} differs from the uninterrupted ensemble"
        );
    }
}

fn complete_members(ens: &Path) -> Vec<usize> {
    (0..24)
        .filter(|k| ens.join(format!("member_{k}/sweep.csv")).is_file())
        .collect()
}

#[test]
fn an_ensemble_killed_by_sigterm_resumes_to_byte_identical_merged_results() {
    let s = Scratch::new("sigterm");
    let d = s.path("run");
    std::fs::create_dir_all(&d).unwrap();
    let args = ensemble_args("ens", &["--threads", "1"]);
    let (code, log) = signal_after(&d, &args, "members done", libc::SIGTERM);
    assert_eq!(code, 143, "{log}");
    let last = log.lines().last().unwrap();
    assert!(
        last.starts_with("mwfoam: stopped by SIGTERM: ")
            && last.contains("of 24 members complete in ens")
            && last.contains("redone from scratch on resume")
            && last.contains("rerun the same command to resume: mwfoam ensemble --members 24"),
        "{log}"
    );
    let ens = d.join("ens");
    let done = complete_members(&ens);
    assert!(
        !done.is_empty() && done.len() < 24,
        "{done:?} complete: {log}"
    );
    assert!(
        last.contains(&format!("{} of 24 members complete", done.len())),
        "{log}"
    );
    let meta = json(&ens.join("ensemble.json"));
    assert_eq!(meta["completed"], false);
    assert_eq!(meta["stopped"], "stopped by SIGTERM");
    let kept: Vec<String> = done
        .iter()
        .map(|k| read(&ens.join(format!("member_{k}/sweep.csv"))))
        .collect();
    // Resume (on another thread count) and merge.
    let log = ok_in(&d, &ensemble_args("ens", &["--threads", "2"]));
    assert!(
        log.contains(&format!(
            "{} to run, {} already complete",
            24 - done.len(),
            done.len()
        )),
        "{log}"
    );
    assert_eq!(complete_members(&ens).len(), 24);
    for (k, before) in done.iter().zip(&kept) {
        assert_eq!(
            &read(&ens.join(format!("member_{k}/sweep.csv"))),
            before,
            "finished member {k} was touched"
        );
    }
    ok_in(&d, &["merge", "ens", "-o", "merged"]);
    assert_same_merge(&d.join("merged"));
}

#[test]
fn an_ensemble_at_its_max_walltime_stops_with_124_and_resumes() {
    let s = Scratch::new("ens-walltime");
    let d = s.path("run");
    std::fs::create_dir_all(&d).unwrap();
    let o = run_in(&d, &ensemble_args("ens", &["--max-walltime", "0s"]));
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(124), "{log}");
    let last = log.lines().last().unwrap();
    assert!(
        last.starts_with("mwfoam: stopped at the --max-walltime limit of 0 s: 0 of 24 members")
            && last.contains("(it goes on for another --max-walltime)"),
        "{log}"
    );
    assert!(complete_members(&d.join("ens")).is_empty());
    let log = ok_in(&d, &ensemble_args("ens", &["--max-walltime", "30m"]));
    assert!(log.contains("24 to run, 0 already complete"), "{log}");
    ok_in(&d, &["merge", "ens", "-o", "merged"]);
    assert_same_merge(&d.join("merged"));
}

#[test]
fn help_says_what_a_signal_does_and_how_to_resume() {
    let help = |args: &[&str]| {
        let o = Command::new(BIN).args(args).output().unwrap();
        assert!(o.status.success());
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let top = help(&["--help"]);
    for p in ["SIGINT", "SIGTERM", "130", "143", "124", "resumes"] {
        assert!(top.contains(p), "mwfoam --help does not mention {p:?}");
    }
    for cmd in ["sweep", "ensemble"] {
        let h = help(&[cmd, "--help"]);
        for p in [
            "--max-walltime",
            "SIGINT",
            "SIGTERM",
            "130",
            "143",
            "124",
            "resume",
            "30m",
        ] {
            assert!(h.contains(p), "mwfoam {cmd} --help does not mention {p:?}");
        }
    }
    assert!(help(&["sweep", "--help"]).contains("byte for byte"));
    let relax = help(&["relax", "--help"]);
    for p in [
        "writes the state it reached",
        "--max-walltime",
        "124",
        "30m",
        "resume",
    ] {
        assert!(
            relax.contains(p),
            "mwfoam relax --help does not mention {p:?}"
        );
    }
}

#[test]
fn a_relaxation_at_its_max_walltime_writes_the_state_it_reached_and_exits_with_124() {
    let s = Scratch::new("relax-walltime");
    let d = s.path("run");
    std::fs::create_dir_all(&d).unwrap();
    ok_in(&d, &generate_args("200", "0.2", "1", "start.xyz"));
    let relax = |phi: &str, extra: &[&str], out: &str| {
        let mut args = vec!["relax", "start.xyz", "--phi", phi, "--threads", "1"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["-o", out]);
        run_in(&d, &args)
    };
    // A small compression: the first force solve succeeds, so the stop at the first
    // iteration leaves a state at φ.
    let o = relax("0.19", &["--max-walltime", "0"], "out.json");
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(124), "{log}");
    assert!(
        log.contains(
            "mwfoam: stopped at the --max-walltime limit of 0 s: relax stopped after 0 iterations"
        ) && log.contains("continues from it"),
        "{log}"
    );
    let state = json(&d.join("out.json"));
    assert_eq!(state["converged"], false, "{log}");
    assert_eq!(state["stop"], "interrupted");
    // 0.2 → 0.15 in one step is beyond the validity limit: stopped while the overlapping
    // disks are pushed apart, no state at φ exists, and nothing is written.
    let o = relax("0.15", &["--max-walltime", "0"], "none.json");
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(124), "{log}");
    assert!(log.contains("no file was written"), "{log}");
    assert!(!d.join("none.json").exists());
    // A limit the relaxation does not reach changes nothing: the same state as without one.
    let o = relax("0.19", &["--max-walltime", "1h"], "limit.json");
    assert!(o.status.success(), "{}", stderr(&o));
    let o = relax("0.19", &[], "plain.json");
    assert!(o.status.success(), "{}", stderr(&o));
    let (mut limit, mut plain) = (json(&d.join("limit.json")), json(&d.join("plain.json")));
    assert_eq!(limit["converged"], true);
    limit["command"].take();
    plain["command"].take();
    assert_eq!(limit, plain);
}

#[test]
fn a_relaxation_stopped_by_sigint_writes_the_state_it_reached_and_continues_from_it() {
    let s = Scratch::new("relax-sigint");
    let d = s.path("run");
    std::fs::create_dir_all(&d).unwrap();
    ok_in(&d, &generate_args("3000", "0.2", "1", "start.xyz"));
    // Compressed from 0.2 to 0.16 in one relaxation to 1e-10 γ: about 4000 FIRE steps to
    // the default 1e-4 alone (9 s here), so the signal arrives mid-run on any machine.
    let (code, log) = sigint_after(
        &d,
        &[
            "relax",
            "start.xyz",
            "--phi",
            "0.16",
            "--tolerance",
            "1e-10",
            "--threads",
            "1",
            "-o",
            "out.json",
        ],
        1500,
    );
    assert_eq!(code, 130, "{log}");
    assert!(
        log.contains("mwfoam: stopped by SIGINT: relax stopped after")
            && log.contains("continues from it"),
        "{log}"
    );
    let state = json(&d.join("out.json"));
    assert_eq!(state["converged"], false, "{log}");
    assert_eq!(state["stop"], "interrupted");
    let done = state["iterations"].as_u64().unwrap();
    assert!(done > 0, "{log}");
    // The state reached is a start like any other.
    let log = ok_in(
        &d,
        &[
            "relax",
            "out.json",
            "--phi",
            "0.16",
            "--tolerance",
            "1e-10",
            "--max-iterations",
            "3",
            "-o",
            "more.json",
        ],
    );
    let more = json(&d.join("more.json"));
    assert_eq!(more["iterations"], 3, "{log}");
    assert_eq!(more["stop"], "iteration_cap");
}

/// The key=value pairs of an XYZ file's comment line that `generate --packed` writes (no
/// spaces inside its soft_disk_ values).
fn comment_value(p: &Path, key: &str) -> Option<String> {
    let text = read(p);
    let comment = text.lines().nth(1).unwrap().to_string();
    comment
        .split(' ')
        .find_map(|kv| kv.strip_prefix(&format!("{key}=")).map(str::to_string))
}

/// Assert that the comment line of `p` has `key=value`.
fn assert_comment(p: &Path, key: &str, value: &str) {
    assert_eq!(
        comment_value(p, key).as_deref(),
        Some(value),
        "{}: {key}",
        p.display()
    );
}

#[test]
fn a_packed_generation_stopped_by_sigint_keeps_the_centres_reached_in_an_xyz_output() {
    let s = Scratch::new("packed-sigint");
    let d = s.path("run");
    std::fs::create_dir_all(&d).unwrap();
    // 50 000 soft disks at 0.14: about 45 000 FIRE steps, minutes here, so the signal
    // arrives mid-minimisation on any machine.
    let (code, log) = sigint_after(&d, &packed_args("50000", "0.14", "1", "packed.xyz"), 1500);
    assert_eq!(code, 130, "{log}");
    let last = log.lines().last().unwrap();
    assert!(
        last.starts_with("mwfoam: stopped by SIGINT: generate --packed stopped after")
            && last.contains("packed.xyz holds the centres reached (soft_disk_complete=false)")
            && last.contains("rerun the same command to resume"),
        "{log}"
    );
    let partial = d.join("packed.xyz");
    assert_eq!(read(&partial).lines().next(), Some("50000"));
    assert_comment(&partial, "soft_disk_complete", "false");
    assert_comment(&partial, "generator", "soft_disk_packing");
    // A JSON output has no place for an unfinished packing: nothing is written.
    let (code, log) = sigint_after(&d, &packed_args("50000", "0.14", "1", "packed.json"), 1500);
    assert_eq!(code, 130, "{log}");
    assert!(log.contains("nothing was written"), "{log}");
    assert!(!d.join("packed.json").exists());
}

#[test]
fn a_packed_generation_at_its_max_walltime_resumes_to_the_uninterrupted_packing() {
    let s = Scratch::new("packed-walltime");
    let d = s.path("run");
    std::fs::create_dir_all(&d).unwrap();
    let args = |out: &'static str, extra: &[&'static str]| {
        let mut a = packed_args("2000", "0.14", "2", out);
        a.extend_from_slice(extra);
        a
    };
    let o = run_in(&d, &args("p.xyz", &["--max-walltime", "0"]));
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(124), "{log}");
    assert!(
        log.lines().last().unwrap().starts_with(
            "mwfoam: stopped at the --max-walltime limit of 0 s: generate --packed stopped \
             after 0 soft-disk FIRE steps"
        ),
        "{log}"
    );
    let partial = d.join("p.xyz");
    assert_comment(&partial, "soft_disk_complete", "false");
    assert_comment(&partial, "soft_disk_fire_steps", "0");
    // Stopped before its first step, the minimisation resumes from the drawn centres at rest,
    // which is where an uninterrupted one starts: the same packing, bit for bit.
    let log = ok_in(&d, &args("p.xyz", &[]));
    assert!(
        log.contains("resuming from p.xyz (0 soft-disk FIRE steps so far)"),
        "{log}"
    );
    ok_in(&d, &args("q.xyz", &[]));
    let without_command = |p: &Path| -> String {
        read(p)
            .lines()
            .enumerate()
            .map(|(k, l)| {
                if k == 1 {
                    l.split(" command=").next().unwrap()
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(without_command(&partial), without_command(&d.join("q.xyz")));
    assert_comment(&partial, "soft_disk_complete", "true");
    // Run again on the finished packing, the command makes it afresh (the same file).
    ok_in(&d, &args("p.xyz", &[]));
    assert_eq!(without_command(&partial), without_command(&d.join("q.xyz")));
}

#[test]
fn an_unfinished_packing_of_other_settings_is_refused_and_kept() {
    let s = Scratch::new("packed-other");
    let d = s.path("run");
    std::fs::create_dir_all(&d).unwrap();
    let mut begin = packed_args("300", "0.14", "2", "p.xyz");
    begin.extend_from_slice(&["--max-walltime", "0"]);
    assert_eq!(run_in(&d, &begin).status.code(), Some(124));
    let before = read(&d.join("p.xyz"));
    let o = run_in(&d, &packed_args("300", "0.14", "3", "p.xyz"));
    let log = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{log}");
    assert_eq!(log.lines().count(), 1, "{log}");
    assert!(
        log.contains("p.xyz holds an unfinished packing that is not this command's")
            && log.contains("other radii"),
        "{log}"
    );
    assert_eq!(read(&d.join("p.xyz")), before);
}
