//! Hostile but realistic use of the command line (issue 16, STRESS.md "Hostile use"): a log
//! pipe that goes away, outputs that are devices, links or FIFOs, absurd sizes, inputs that
//! are not files, signals outside the loops, two runs into one directory, states that are
//! not foams, and bad values on the command line. Each test names its family.

mod common;

use common::{
    arg as s, generate_args, packed_args, read, run_mwfoam as run, stderr_text as stderr, Scratch,
};
use std::fs;
use std::io::Read;
use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_mwfoam");

/// Run, expect exit `code` and a stderr containing every one of `needles`; returns stderr.
fn exits(args: &[&str], code: i32, needles: &[&str]) -> String {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {n:?} not in {err}");
    }
    err
}

/// `generate` of a 30-bubble unjammed start at φ = 0.2 into `out`.
fn start_args(out: &str) -> Vec<&str> {
    generate_args("30", "0.2", "1", out)
}

/// A 30-bubble unjammed start at φ = 0.2 in `dir`.
fn start(dir: &Scratch) -> std::path::PathBuf {
    let p = dir.path("start.xyz");
    exits(&start_args(s(&p)), 0, &[]);
    p
}

/// `sweep INPUT --from A --to B --step S -o OUT`, the grid given as [A, B, S].
fn sweep_args<'a>(input: &'a Path, grid: [&'a str; 3], out: &'a Path) -> Vec<&'a str> {
    vec![
        "sweep",
        s(input),
        "--from",
        grid[0],
        "--to",
        grid[1],
        "--step",
        grid[2],
        "-o",
        s(out),
    ]
}

/// Spawn with stderr a pipe that is closed at once (its reader gone: every write is EPIPE).
fn run_with_closed_stderr(args: &[&str]) -> std::process::ExitStatus {
    let mut child = Command::new(BIN)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn mwfoam");
    drop(child.stderr.take());
    child.wait().unwrap()
}

// Family 1: a closed stderr pipe never crashes or stops a run.

#[test]
fn family1_a_closed_stderr_pipe_neither_crashes_nor_stops_sweep_relax_or_ensemble() {
    let d = Scratch::new("epipe");
    let st = start(&d);
    let out = d.path("sweep");
    let status = run_with_closed_stderr(&sweep_args(&st, ["0.2", "0.15", "0.01"], &out));
    assert!(status.success(), "{status}");
    assert_eq!(read(&out.join("sweep.csv")).lines().count(), 1 + 6);
    let relaxed = d.path("r.json");
    let status = run_with_closed_stderr(&["relax", s(&st), "--phi", "0.15", "-o", s(&relaxed)]);
    assert!(status.success(), "{status}");
    assert!(read(&relaxed).contains("\"converged\": true"));
    let ens = d.path("ens");
    let status = run_with_closed_stderr(&[
        "ensemble",
        "--members",
        "2",
        "--n",
        "16",
        "--from",
        "0.2",
        "--to",
        "0.18",
        "--step",
        "0.01",
        "--generate-at",
        "0.25",
        "--snapshot",
        "0.18",
        "-o",
        s(&ens),
    ]);
    assert!(status.success(), "{status}");
    assert!(ens.join("member_1/final.json").exists());
}

// Family 2: -o never destroys special files; symlinks are followed.

#[test]
fn family2_outputs_write_through_devices_and_fifos_follow_links_and_refuse_the_rest() {
    let d = Scratch::new("outputs");
    let st = start(&d);
    // A character device is written through and stays a device (as root, the atomic rename
    // used to leave a regular file in place of /dev/null).
    exits(
        &["relax", s(&st), "--phi", "0.15", "-o", "/dev/null"],
        0,
        &[],
    );
    assert!(fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
    assert!(!Path::new("/dev/null.tmp").exists());
    exits(
        &["relax", s(&st), "--phi", "0.15", "-o", "/dev/full"],
        1,
        &["/dev/full", "No space left"],
    );
    assert!(fs::metadata("/dev/full")
        .unwrap()
        .file_type()
        .is_char_device());
    // A symbolic link is followed: the link stays, its target gets the state.
    let target = d.path("target.json");
    fs::write(&target, "old").unwrap();
    let link = d.path("link.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    exits(&["relax", s(&st), "--phi", "0.15", "-o", s(&link)], 0, &[]);
    assert!(fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(read(&target).contains("mwfoam-state/1"));
    // A link to a missing file, a directory: refused before any work, nothing written.
    let dangling = d.path("dangling.json");
    std::os::unix::fs::symlink(d.path("missing.json"), &dangling).unwrap();
    exits(
        &["relax", s(&st), "--phi", "0.15", "-o", s(&dangling)],
        1,
        &["symbolic link to a missing file"],
    );
    assert!(!d.path("missing.json").exists());
    let dir = d.path("dir.json");
    fs::create_dir(&dir).unwrap();
    let err = exits(
        &["relax", s(&st), "--phi", "0.15", "-o", s(&dir)],
        1,
        &["is a directory"],
    );
    assert!(
        !err.contains("relax:"),
        "refused only after the work: {err}"
    );
    // A FIFO is written through to its reader.
    let fifo = d.path("pipe.json");
    make_fifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut text = String::new();
            fs::File::open(&fifo)
                .unwrap()
                .read_to_string(&mut text)
                .unwrap();
            text
        })
    };
    exits(&["relax", s(&st), "--phi", "0.15", "-o", s(&fifo)], 0, &[]);
    assert!(reader.join().unwrap().contains("mwfoam-state/1"));
    assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

fn make_fifo(p: &Path) {
    let c = std::ffi::CString::new(s(p)).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo");
}

// Family 3: every size checked before allocating; bounded input reading.

#[test]
fn family3_absurd_sizes_are_refused_on_the_command_line_before_any_allocation() {
    let d = Scratch::new("sizes");
    let out = d.path("out");
    let o = s(&out);
    let gen = [
        "generate",
        "--polydispersity",
        "0.2",
        "--phi",
        "0.2",
        "--seed",
        "1",
    ];
    let with = |extra: &[&'static str], file: &str| -> Vec<String> {
        gen.iter()
            .chain(extra)
            .map(|x| x.to_string())
            .chain(["-o".to_string(), file.to_string()])
            .collect()
    };
    let xyz = format!("{o}.xyz");
    for (args, needles) in [
        (with(&["--n", "1000000000000"], &xyz), vec!["--n", "PB"]),
        (with(&["--n", "100000000000"], &xyz), vec!["--n", "memory"]),
        (with(&["--n", "0"], &xyz), vec!["--n", "at least 2"]),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        exits(&args, 2, &needles);
    }
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &[
                "hexagonal",
                "--cols",
                "1000000",
                "--rows",
                "1000000",
                "-o",
                o,
            ],
            &["--cols 1000000 × --rows 1000000", "memory"],
        ),
        (
            &["ensemble", "--members", "1000000000000", "-o", o],
            &["--members", "at most 1000000"],
        ),
        (
            &["analyse", "ens", "--force-bins", "1000000000", "-o", o],
            &["--force-bins", "at most 100000"],
        ),
        (
            &["ensemble", "--threads", "0", "-o", o],
            &["--threads", "at least one thread"],
        ),
        (
            &["render", "x.json", "--width", "1e308", "-o", "x.svg"],
            &["--width"],
        ),
    ];
    for (args, needles) in cases {
        exits(args, 2, needles);
    }
    assert!(!out.exists(), "a refused command made its output directory");
}

#[test]
fn family3_threads_beyond_the_cores_are_clamped_with_a_note() {
    let d = Scratch::new("threads");
    let st = start(&d);
    let out = d.path("r.json");
    let err = exits(
        &[
            "relax",
            s(&st),
            "--phi",
            "0.15",
            "--threads",
            "1000000",
            "-o",
            s(&out),
        ],
        0,
        &["--threads 1000000", "using"],
    );
    assert!(err.contains("converged"), "{err}");
}

#[test]
fn family3_inputs_that_are_not_regular_files_or_too_large_are_refused_unread() {
    let d = Scratch::new("inputs");
    let out = d.path("r.json");
    exits(
        &[
            "relax",
            "/dev/zero",
            "--box",
            "10",
            "10",
            "--phi",
            "0.15",
            "-o",
            s(&out),
        ],
        1,
        &["/dev/zero", "not a regular file"],
    );
    let fifo = d.path("in.xyz");
    make_fifo(&fifo);
    let t = Instant::now();
    exits(
        &["relax", s(&fifo), "--phi", "0.15", "-o", s(&out)],
        1,
        &["not a regular file"],
    );
    assert!(t.elapsed() < Duration::from_secs(10), "blocked on the FIFO");
    // A sparse file above the limit: refused from its size, without reading it.
    let big = d.path("big.xyz");
    fs::File::create(&big)
        .unwrap()
        .set_len(mwfoam::io::MAX_INPUT_BYTES + 1)
        .unwrap();
    exits(
        &["relax", s(&big), "--phi", "0.15", "-o", s(&out)],
        1,
        &["more than the 4 GiB"],
    );
    assert!(!out.exists());
}

// Family 4: a first SIGTERM ends any phase within about a second.

fn signal(child: &std::process::Child, sig: i32) {
    assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
}

/// Start mwfoam, check it still runs after `wait`, send SIGTERM; its output and how long it
/// took to end after the signal.
fn sigterm_after(args: &[&str], wait: Duration) -> (std::process::Output, Duration) {
    let child = Command::new(BIN)
        .args(args)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(wait);
    let mut child = child;
    assert!(child.try_wait().unwrap().is_none(), "{args:?} ended early");
    let t = Instant::now();
    signal(&child, libc::SIGTERM);
    let out = child.wait_with_output().unwrap();
    (out, t.elapsed())
}

#[test]
fn family4_a_first_sigterm_outside_a_polling_loop_ends_the_run_within_seconds() {
    let d = Scratch::new("signals");
    let st = start(&d);
    // relax finishes in well under a second, then blocks opening a FIFO nobody reads: the
    // phase no loop polls. SIGTERM must end it (exit 143) within the grace of 1 s.
    let fifo = d.path("blocked.json");
    make_fifo(&fifo);
    let (out, took) = sigterm_after(
        &["relax", s(&st), "--phi", "0.15", "-o", s(&fifo)],
        Duration::from_secs(3),
    );
    assert_eq!(out.status.code(), Some(143), "{}", stderr(&out));
    assert!(took < Duration::from_secs(3), "{took:?}");
    assert!(stderr(&out).contains("exiting at once"), "{}", stderr(&out));
    // A command without a polling loop (generate --jammed: 1000 disks take many seconds)
    // ends at the first signal at once, writing nothing.
    let jammed = d.path("j.xyz");
    let (out, took) = sigterm_after(
        &[
            "generate",
            "--n",
            "1000",
            "--polydispersity",
            "0.2",
            "--jammed",
            "--seed",
            "1",
            "-o",
            s(&jammed),
        ],
        Duration::from_millis(500),
    );
    assert_eq!(out.status.code(), Some(143), "{}", stderr(&out));
    assert!(took < Duration::from_secs(1), "{took:?}");
    assert!(!jammed.exists());
}

// Family 8: one run at a time into an output directory.

#[test]
fn family8_a_second_run_into_a_locked_directory_is_refused_naming_the_holder() {
    let d = Scratch::new("lock");
    let st = start(&d);
    let out = d.path("sweep");
    fs::create_dir(&out).unwrap();
    let lock = fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(true)
        .open(out.join(".mwfoam.lock"))
        .unwrap();
    lock.lock().unwrap();
    fs::write(out.join(".mwfoam.lock"), "pid 4242: mwfoam sweep holder\n").unwrap();
    let args = sweep_args(&st, ["0.2", "0.19", "0.01"], &out);
    exits(
        &args,
        1,
        &[
            "in use by another mwfoam run (pid 4242: mwfoam sweep holder)",
            "another -o DIR",
        ],
    );
    assert!(!out.join("sweep.csv").exists());
    drop(lock);
    exits(&args, 0, &[]);
    let holder = read(&out.join(".mwfoam.lock"));
    assert!(
        holder.starts_with("pid ") && holder.contains("mwfoam sweep"),
        "{holder}"
    );
}

// Family 7: render checks the state it draws.

#[test]
fn family7_render_reports_inconsistent_states_and_never_writes_inf() {
    let d = Scratch::new("render");
    let st = start(&d);
    let relaxed = d.path("r.json");
    exits(
        &["relax", s(&st), "--phi", "0.15", "-o", s(&relaxed)],
        0,
        &[],
    );
    let state: serde_json::Value = serde_json::from_str(&read(&relaxed)).unwrap();
    let variant = |name: &str, edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = state.clone();
        edit(&mut v);
        let p = d.path(name);
        fs::write(&p, v.to_string()).unwrap();
        p
    };
    let set_force = |v: &mut serde_json::Value, f: f64| {
        v["contact_details"][0]["force"] = f.into();
        v["contacts"][0][2] = f.into();
    };
    let cases = [
        (variant("huge.json", &|v| set_force(v, 1e308)), "outline"),
        (
            variant("negative.json", &|v| set_force(v, -0.5)),
            "not a finite number ≥ 0",
        ),
        (
            variant("shift.json", &|v| {
                v["contact_details"][1]["shift"] = serde_json::json!([1000, 0])
            }),
            "image shift (1000, 0)",
        ),
        (variant("far.json", &|v| add_far_contact(v)), "R0 apart"),
    ];
    for (input, needle) in &cases {
        let svg = input.with_extension("svg");
        let err = exits(
            &["render", s(input), "-o", s(&svg)],
            0,
            &["inconsistent state", needle],
        );
        let text = read(&svg);
        assert!(text.contains("Inconsistent state"), "{err}");
        assert!(
            !text.contains("inf") && !text.contains("NaN"),
            "{}",
            input.display()
        );
    }
    let svg = d.path("fine.svg");
    let err = exits(&["render", s(&relaxed), "-o", s(&svg)], 0, &[]);
    assert!(!err.contains("inconsistent"), "{err}");
    assert!(!read(&svg).contains("Inconsistent state"));
}

/// Add a contact between bubble 0 and the bubble farthest from it (minimum image).
fn add_far_contact(v: &mut serde_json::Value) {
    let pos = v["positions"].as_array().unwrap().clone();
    let l: Vec<f64> = v["box"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let xy = |k: usize| (pos[k][0].as_f64().unwrap(), pos[k][1].as_f64().unwrap());
    let (x0, y0) = xy(0);
    let dist = |k: usize| {
        let (x, y) = xy(k);
        let (dx, dy) = (x - x0, y - y0);
        let (dx, dy) = (
            dx - l[0] * (dx / l[0]).round(),
            dy - l[1] * (dy / l[1]).round(),
        );
        dx.hypot(dy)
    };
    let far = (1..pos.len())
        .max_by(|&a, &b| dist(a).total_cmp(&dist(b)))
        .unwrap();
    assert!(dist(far) > 4.0);
    v["contact_details"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!(
            {"i": 0, "j": far, "shift": [0, 0], "force": 0.05, "x_ij": 0.001, "x_ji": 0.001}
        ));
    v["contacts"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!([0, far, 0.05]));
    let n = v["n_contacts"].as_u64().unwrap();
    v["n_contacts"] = (n + 1).into();
}

// Family 9: bad command-line values exit 2; the extension chooses the format.

#[test]
fn family9_the_output_extension_chooses_the_format_or_is_refused() {
    let d = Scratch::new("extensions");
    let st = start(&d);
    exits(
        &["relax", s(&st), "--phi", "0.15", "-o", s(&d.path("x.txt"))],
        2,
        &["--output", ".json or .xyz or .extxyz"],
    );
    exits(
        &start_args(s(&d.path("x.txt"))),
        2,
        &["--output", ".xyz or .extxyz or .json"],
    );
    exits(
        &["render", s(&st), "-o", s(&d.path("x.png"))],
        2,
        &["--output", ".svg"],
    );
    assert!(!d.path("x.txt").exists());
}

#[test]
fn family9_long_junk_in_an_input_gives_a_short_error_line() {
    let d = Scratch::new("junk");
    let junk = d.file("junk.txt", &format!("{} 1 1\n2 2 1\n", "\0".repeat(5000)));
    let err = exits(
        &[
            "relax",
            s(&junk),
            "--box",
            "10",
            "10",
            "--phi",
            "0.15",
            "-o",
            s(&d.path("r.json")),
        ],
        1,
        &["junk.txt", "cannot parse x", "(5000 characters)"],
    );
    assert!(err.len() < 400, "{} bytes: {err}", err.len());
}

#[test]
fn family9_flags_that_contradict_each_other_exit_2_before_any_work() {
    let d = Scratch::new("contradictions");
    let st = start(&d);
    let out = d.path("sweep");
    exits(
        &sweep_args(&st, ["0.18", "0.17", "0.5"], &out),
        2,
        &["--step 0.5 is longer than the range", "at most 0.01"],
    );
    assert!(!out.exists());
    exits(
        &[
            "analyse",
            s(&out),
            "--fit-min",
            "0.02",
            "--fit-max",
            "0.01",
            "-o",
            s(&out),
        ],
        2,
        &["--fit-min 0.02 is not below --fit-max 0.01"],
    );
    exits(&sweep_args(&st, ["0.2", "0.19", "0.01"], &out), 0, &[]);
    let own = out.join("state_0.1900.json");
    let before = read(&own);
    exits(
        &sweep_args(&own, ["0.19", "0.18", "0.01"], &out),
        2,
        &["is a file this sweep writes into -o"],
    );
    assert_eq!(read(&own), before);
}

#[test]
fn family9_relax_of_plain_text_far_below_its_phi_continues_instead_of_advising() {
    let d = Scratch::new("advice");
    let st = start(&d);
    let xyz = read(&st);
    let lattice = xyz.lines().nth(1).unwrap();
    let lx = lattice
        .split('"')
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap();
    let text: String = xyz
        .lines()
        .skip(2)
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            format!("{} {} {}\n", f[1], f[2], f[4])
        })
        .collect();
    let txt = d.file("start.txt", &text);
    let out = d.path("t.json");
    let err = exits(
        &[
            "relax",
            s(&txt),
            "--box",
            lx,
            lx,
            "--phi",
            "0.1",
            "-o",
            s(&out),
        ],
        0,
        &["one affine step exceeded the validity limit; continued through φ ="],
    );
    // No advice to paste: relax compressed in steps itself and says where it went.
    assert!(!err.contains("Compress in steps instead"), "{err}");
    let state: serde_json::Value = serde_json::from_str(&read(&out)).unwrap();
    assert_eq!(state["converged"], true, "{err}");
    // φ of the file is computed from the rescaled box: 0.1 to rounding.
    assert!(
        (state["phi"].as_f64().unwrap() - 0.1).abs() < 1e-12,
        "{err}"
    );
}

#[test]
fn family8_two_ensembles_into_one_directory_the_second_is_refused_while_the_first_runs() {
    let d = Scratch::new("race");
    let ens = d.path("ens");
    let args = [
        "ensemble",
        "--members",
        "64",
        "--n",
        "30",
        "--from",
        "0.2",
        "--to",
        "0.15",
        "--step",
        "0.005",
        "--threads",
        "1",
        "-o",
        s(&ens),
    ];
    let mut first = Command::new(BIN)
        .args(args)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let lock = ens.join(".mwfoam.lock");
    let t = Instant::now();
    while !fs::read_to_string(&lock).is_ok_and(|h| h.contains("mwfoam ensemble")) {
        assert!(t.elapsed() < Duration::from_secs(20), "no lock taken");
        std::thread::sleep(Duration::from_millis(20));
    }
    let second = run(&args);
    let running = first.try_wait().unwrap().is_none();
    signal(&first, libc::SIGTERM);
    let status = first.wait().unwrap();
    assert!(
        running,
        "the first ensemble ended before the second started"
    );
    assert_eq!(second.status.code(), Some(1), "{}", stderr(&second));
    let err = stderr(&second);
    assert!(
        err.contains(&format!("in use by another mwfoam run (pid {}", first.id())),
        "{err}"
    );
    assert_eq!(status.code(), Some(143));
}

/// Slow (a 10⁴-bubble packed start, then its relaxation): run with
/// `cargo test --release --test cli_hostile -- --ignored`.
#[test]
#[ignore = "slow: cargo test --release --test cli_hostile -- --ignored"]
fn family4_a_first_sigterm_stops_a_large_relaxation_within_about_a_second() {
    let d = Scratch::new("large");
    let st = d.path("packed.xyz");
    exits(&packed_args("10000", "0.14", "1", s(&st)), 0, &[]);
    let out = d.path("relaxed.json");
    let (o, took) = sigterm_after(
        &["relax", s(&st), "--phi", "0.14", "-o", s(&out)],
        Duration::from_secs(5),
    );
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    assert!(took < Duration::from_secs(2), "{took:?}");
    assert!(read(&out).contains("\"stop\": \"interrupted\""));
}

/// The rows of a sweep table, split (no field of these tables holds a quoted comma before
/// the reason, the last column).
fn table(csv: &str) -> Vec<Vec<String>> {
    csv.lines()
        .map(|l| l.splitn(15, ',').map(str::to_string).collect())
        .collect()
}

/// 30 bubbles swept past the validity limit (0.14 → 0.08 by 0.01): the steps from φ = 0.1 on
/// reach no state. Their rows leave every measured cell empty (never the last converged
/// step's ε, Z and net force), no state file is written for them, the next step starts from
/// the last state reached, a resume from such a row goes on from that state to the same
/// rows, and a damaged state file of a finished step is noticed on resume.
#[test]
fn family6_a_step_that_reaches_no_state_has_an_empty_row_and_no_state_file() {
    let d = Scratch::new("stale-rows");
    let st = start(&d);
    let out = d.path("sweep");
    let args = sweep_args(&st, ["0.14", "0.08", "0.01"], &out);
    let log = exits(&args, 0, &["4 of 7 steps converged"]);
    assert!(
        log.contains("φ = 0.1000  NOT converged (validity_exceeded)  no state could be solved"),
        "{log}"
    );
    let csv = read(&out.join("sweep.csv"));
    let rows = table(&csv);
    assert_eq!(rows.len(), 8, "{csv}");
    for r in &rows[1..5] {
        assert_eq!(r[1], "true", "{r:?}");
        assert!(
            r[3..10].iter().chain(&r[11..13]).all(|c| !c.is_empty()),
            "{r:?}"
        );
    }
    for r in &rows[5..] {
        assert_eq!(r[1], "false", "{r:?}");
        assert_eq!(r[13], "validity_exceeded", "{r:?}");
        // max_net_force … removed, z_isostatic, n_rattlers: empty; wall_s is measured.
        assert!(
            r[3..10].iter().chain(&r[11..13]).all(String::is_empty),
            "{r:?}"
        );
        assert!(!r[10].is_empty(), "{r:?}");
    }
    for phi in ["0.1400", "0.1300", "0.1200", "0.1100"] {
        assert!(out.join(format!("state_{phi}.json")).is_file(), "{phi}");
    }
    for phi in ["0.1000", "0.0900", "0.0800"] {
        assert!(!out.join(format!("state_{phi}.json")).exists(), "{phi}");
    }
    // Resume after the first empty row: from the state of 0.11, to the same rows.
    let head: Vec<&str> = csv.lines().take(6).collect();
    fs::write(out.join("sweep.csv"), head.join("\n") + "\n").unwrap();
    exits(
        &args,
        0,
        &[
            "resuming: 5 of 7 steps already finished",
            "going on from",
            "state_0.1100.json",
        ],
    );
    let again = read(&out.join("sweep.csv"));
    assert_eq!(
        common::without_wall(&again),
        common::without_wall(&csv),
        "{again}"
    );
    // A truncated state of a finished step is noticed before any work.
    let mid = out.join("state_0.1200.json");
    let text = read(&mid);
    fs::write(&mid, &text[..text.len() / 2]).unwrap();
    exits(
        &args,
        1,
        &["state of its row φ = 0.12 cannot be read", "truncated"],
    );
}

/// A `relax` that solves no state at its φ (a 6 × 6 hexagonal lattice at Δφ = 0.045, past
/// its validity limit Δφ ≈ 0.02937, written by the library as an XYZ start: relaxed wetter
/// first, its walk back stops at the limit) writes no state file, as a sweep writes none for
/// such a step: a file already at -o is untouched, and the exit code is 0, as for any
/// relaxation that does not converge.
#[test]
fn family6_a_relax_that_solves_no_state_writes_no_file() {
    let d = Scratch::new("relax-no-state");
    let phi = mwfoam::reference::hexagonal_wet_limit() - 0.045;
    let lattice = d.path("hexagonal.xyz");
    let foam = mwfoam::generate::hexagonal(6, 6, phi).unwrap();
    mwfoam::io::write_state_xyz(&lattice, &foam, None, &[]).unwrap();
    let phi_text = phi.to_string();
    let relax = |out: &Path, needles: &[&str]| {
        exits(
            &["relax", s(&lattice), "--phi", &phi_text, "-o", s(out)],
            0,
            needles,
        )
    };
    for out in [d.path("relaxed.json"), d.path("relaxed.xyz")] {
        relax(
            &out,
            &[
                "NOT converged (Morse-Witten validity exceeded",
                "relaxed at φ = ",
                "could be solved",
                "no state file was written",
                "it has no Morse–Witten equilibrium there on this path",
            ],
        );
        assert!(!out.exists(), "{}", out.display());
    }
    let existing = d.file("existing.json", "{}");
    relax(&existing, &["no state file was written", "is untouched"]);
    assert_eq!(read(&existing), "{}");
    let mut names: Vec<_> = fs::read_dir(d.path("."))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["existing.json", "hexagonal.xyz"],
        "no temporary file is left"
    );
}

/// An ensemble whose members go past the validity limit: the empty rows are read back by
/// the resume (members complete), the merge and the analysis; `final.json` is the last
/// state reached, with that step's outcome.
#[test]
fn family6_empty_rows_pass_through_resume_merge_and_analysis() {
    let d = Scratch::new("stale-ensemble");
    let ens = |extra: &[&str], out: &Path| {
        let mut a = vec![
            "ensemble",
            "--members",
            "2",
            "--n",
            "30",
            "--seed",
            "1",
            "--from",
            "0.12",
            "--to",
            "0.08",
            "--step",
            "0.01",
            "-o",
        ];
        a.push(s(out));
        a.extend_from_slice(extra);
        exits(&a, 0, &[]);
    };
    let (a0, a1) = (d.path("a0"), d.path("a1"));
    ens(&["--shard", "0/2"], &a0);
    ens(&["--shard", "1/2"], &a1);
    let csv = read(&a0.join("member_0/sweep.csv"));
    assert!(csv.contains(",false,400,,,,,,,,"), "{csv}");
    let fin: serde_json::Value =
        serde_json::from_str(&read(&a0.join("member_0/final.json"))).unwrap();
    assert_eq!(fin["converged"], true, "{fin}");
    assert!((fin["phi"].as_f64().unwrap() - 0.11).abs() < 1e-12, "{fin}");
    ens(&["--shard", "0/2"], &a0);
    let skipped = read(&a0.join("member_0/sweep.csv"));
    assert_eq!(skipped, csv, "a complete member is not redone");
    let merged = d.path("merged");
    exits(&["merge", s(&a0), s(&a1), "-o", s(&merged)], 0, &[]);
    let members = read(&merged.join("members.csv"));
    assert_eq!(
        members.matches(",false,400,,,,,,,,,").count(),
        6,
        "{members}"
    );
    let an = d.path("an");
    exits(&["analyse", s(&merged), "-o", s(&an)], 0, &["2 members"]);
    // The report's caveat names the foams' own size (family 9).
    let md = read(&an.join("analysis.md"));
    assert!(md.contains("these have 30 bubbles"), "{md}");
}

/// Every option of `sweep` and `ensemble` is checked before any work: a grid whose state
/// names collide and `--analyse` with a shard exit 2 before the output directory is made;
/// a grid that leaves the foam's reach is refused before the first step (no state, no
/// directory left behind).
#[test]
fn family5_sweep_and_ensemble_options_are_checked_before_any_work() {
    let d = Scratch::new("options-first");
    let st = start(&d);
    let out = d.path("out");
    exits(
        &sweep_args(&st, ["0.2", "0.19", "0.00001"], &out),
        2,
        &["--step 0.00001 is below 1e-4"],
    );
    exits(
        &[
            "ensemble",
            "--members",
            "2",
            "--n",
            "30",
            "--analyse",
            "--shard",
            "0/2",
            "-o",
            s(&out),
        ],
        2,
        &["--analyse with --shard 0/2", "mwfoam merge"],
    );
    // Three bubbles (radii 1, 1, 1.2): at φ = 0.7 and 0.6 the square box (side 6, 5.2) has
    // room, at 0.5 its side 4.65 is below twice the largest diameter.
    let three = d.file("three.txt", "1 1 1\n5 5 1\n9 9 1.2\n");
    exits(
        &[
            "sweep",
            s(&three),
            "--box",
            "10",
            "10",
            "--from",
            "0.7",
            "--to",
            "0.3",
            "--step",
            "0.1",
            "-o",
            s(&out),
        ],
        1,
        &["cannot set the liquid fraction to 0.5", "below half of it"],
    );
    assert!(!out.exists(), "a refused run leaves no directory");
}

/// An explicit `--snapshot` off the ensemble's grid is refused before any work, naming the
/// grid and its nearest φ; the default 0.13 off a custom grid is skipped with a note (no
/// `state_<φ>.json`, the final state kept as always); a `--snapshot` on the grid is kept.
#[test]
fn family5_an_explicit_snapshot_off_the_grid_is_refused_the_default_is_skipped() {
    let d = Scratch::new("snapshot-grid");
    let ens = |out: &Path, snapshot: Option<&str>| {
        let mut a = vec!["ensemble", "--members", "1", "--n", "12", "--from", "0.2"];
        a.extend(["--to", "0.18", "--step", "0.01"]);
        a.extend(snapshot.map(|p| ["--snapshot", p]).into_iter().flatten());
        a.extend(["-o", s(out)]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let refused = d.path("refused");
    let args = ens(&refused, Some("0.187"));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    exits(
        &args,
        2,
        &[
            "--snapshot 0.187 is not on the sweep grid --from 0.2 --to 0.18 --step 0.01 (3 values)",
            "the nearest grid φ is 0.19",
        ],
    );
    assert!(!refused.exists(), "a refused run leaves no directory");
    let default = d.path("default");
    let args = ens(&default, None);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    exits(
        &args,
        0,
        &[
            "note: the default snapshot φ = 0.13 is not on the sweep grid",
            "1 of 1 members run",
        ],
    );
    let member = default.join("member_0");
    assert!(member.join("final.json").is_file());
    let states = fs::read_dir(&member)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("state_")
        })
        .count();
    assert_eq!(states, 0);
    let meta: serde_json::Value =
        serde_json::from_str(&read(&default.join("ensemble.json"))).unwrap();
    let reproduce = meta["reproduce"].as_str().unwrap();
    assert!(!reproduce.contains("--snapshot"), "{reproduce}");
    let on = d.path("on-grid");
    let args = ens(&on, Some("0.19"));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let log = exits(&args, 0, &["1 of 1 members run"]);
    assert!(!log.contains("note:"), "{log}");
    assert!(on.join("member_0/state_0.1900.json").is_file());
}

/// A box whose area overflows (1e308 × 1e308) is named as such, not as "the shorter box
/// side is 0".
#[test]
fn family9_a_box_whose_area_overflows_is_named() {
    let d = Scratch::new("huge-box");
    let three = d.file("three.txt", "1 1 1\n5 5 1\n9 9 1.2\n");
    let err = exits(
        &[
            "relax",
            s(&three),
            "--box",
            "1e308",
            "1e308",
            "--phi",
            "0.7",
            "-o",
            s(&d.path("x.json")),
        ],
        1,
        &["the box 1e308 × 1e308 is too large", "area Lx·Ly overflows"],
    );
    assert!(!err.contains("side is 0"), "{err}");
}

/// `--max-iterations 0` does no iteration at all: the overlap-separating steps a start
/// needs count against the cap (they reported 5 iterations at φ = 0.14 of this foam).
#[test]
fn family9_max_iterations_0_does_no_iteration() {
    let d = Scratch::new("zero-iterations");
    let st = d.path("s.xyz");
    exits(&generate_args("100", "0.18", "1", s(&st)), 0, &[]);
    let out = d.path("sw");
    exits(
        &[
            "sweep",
            s(&st),
            "--from",
            "0.15",
            "--to",
            "0.14",
            "--step",
            "0.005",
            "--max-iterations",
            "0",
            "-o",
            s(&out),
        ],
        0,
        &["0 of 3 steps converged"],
    );
    let rows = table(&read(&out.join("sweep.csv")));
    assert_eq!(rows.len(), 4);
    for r in &rows[1..] {
        assert_eq!(
            (r[2].as_str(), r[13].as_str()),
            ("0", "iteration_cap"),
            "{r:?}"
        );
    }
}
