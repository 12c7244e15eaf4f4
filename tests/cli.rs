//! The `mwfoam` binary end to end: help texts, generate → relax → sweep, the demo on a small
//! ensemble (same results on 1 and 2 threads), and bad input failing with one clear line.

use serde_json::Value;
use std::path::{Path, PathBuf};

mod common;
use common::{arg as s, fails, generate_args, ok, packed_args, run_mwfoam as run, Scratch};

fn generate(dir: &Scratch, n: usize, phi: f64, seed: u64) -> PathBuf {
    let out = dir.path("start.xyz");
    let (n, phi, seed) = (n.to_string(), phi.to_string(), seed.to_string());
    let log = ok(&generate_args(&n, &phi, &seed, s(&out)));
    assert!(
        log.contains(&format!("N = {n}")) && log.contains("CV"),
        "{log}"
    );
    out
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn help_of_every_subcommand_teaches_its_flags() {
    let cases: [(&str, &[&str]); 11] = [
        (
            "",
            &[
                "generate",
                "relax",
                "sweep",
                "ensemble",
                "merge",
                "analyse",
                "render",
                "hexagonal",
                "two-bubble",
                "demo",
                "γ = 1",
                "R0",
            ],
        ),
        (
            "generate",
            &[
                "--n",
                "--polydispersity",
                "--phi",
                "--seed",
                "--aspect",
                "--jammed",
                "--output",
                "coefficient of variation",
                "Example",
            ],
        ),
        (
            "relax",
            &[
                "--phi",
                "--scheme",
                "--tolerance",
                "--max-iterations",
                "--fire-regions",
                "--box",
                "--threads",
                "--output",
                "1 − Σ π R_i²",
                "Example",
            ],
        ),
        (
            "sweep",
            &[
                "--from",
                "--to",
                "--step",
                "--scheme",
                "--tolerance",
                "--output",
                "sweep.csv",
                "Example",
            ],
        ),
        ("demo", &["--output", "0.843", "report.md", "Example"]),
        (
            "ensemble",
            &[
                "--members",
                "--n",
                "--polydispersity",
                "--seed",
                "--from",
                "--to",
                "--step",
                "--threads",
                "--shard",
                "--output",
                "SplitMix64",
                "Resumable",
                "wall_s",
                "Example",
            ],
        ),
        (
            "merge",
            &["--output", "duplicate", "gaps", "members.csv", "Example"],
        ),
        (
            "analyse",
            &[
                "--output",
                "--bin-width",
                "--partial",
                "eps_vs_dphi.svg",
                "dz_vs_dphi.svg",
                "force_distribution.svg",
                "foam.svg",
                "Example",
            ],
        ),
        ("render", &["--output", "PICTURE.csv", "ρ(θ)", "Example"]),
        ("hexagonal", &["--output", "Princen", "eq. (20)", "Example"]),
        ("two-bubble", &["--output", "eq. (9)", "Example"]),
    ];
    for (cmd, flags) in cases {
        let args: Vec<&str> = [cmd, "--help"]
            .into_iter()
            .filter(|a| !a.is_empty())
            .collect();
        let o = run(&args);
        assert!(o.status.success(), "{args:?}");
        let help = String::from_utf8_lossy(&o.stdout);
        for f in flags {
            assert!(
                help.contains(f),
                "`mwfoam {cmd} --help` does not mention {f}"
            );
        }
    }
}

#[test]
fn generate_then_relax_writes_the_contract_keys() {
    let dir = Scratch::new("relax");
    let start = generate(&dir, 20, 0.2, 3);
    let xyz = std::fs::read_to_string(&start).unwrap();
    assert!(
        xyz.starts_with("20\nLattice=\"") && xyz.contains(" seed=3 "),
        "{xyz}"
    );
    let out = dir.path("relaxed.json");
    let log = ok(&["relax", s(&start), "--phi", "0.13", "-o", s(&out)]);
    assert_eq!(log.lines().count(), 1, "{log}");
    assert!(
        log.contains("iterations") && log.contains("ε =") && log.contains("Z ="),
        "{log}"
    );
    let v = json(&out);
    for key in [
        "phi",
        "energy_per_bubble",
        "converged",
        "iterations",
        "max_net_force",
        "z",
        "z_nonrattler",
        "contacts",
    ] {
        assert!(v.get(key).is_some(), "no key {key}");
    }
    assert!((v["phi"].as_f64().unwrap() - 0.13).abs() < 1e-12);
    // The cost of the relaxation independent of the machine: its force solves (one per
    // FIRE step that did not ask for more than eq. 10 gives), with their Newton iterations
    // (at most 60 per solve) and CG iterations (at most 500 per Newton iteration).
    let work = &v["force_solve_work"];
    let solves = work["solves"].as_u64().unwrap();
    let newton = work["newton_iterations"].as_u64().unwrap();
    let cg = work["cg_iterations"].as_u64().unwrap();
    assert!(solves > 10 && newton > 10 && cg > newton, "{work}");
    assert!(newton <= 60 * solves && cg <= 500 * newton, "{work}");
    assert_eq!(v["converged"], Value::Bool(true), "{}", v["reason"]);
    assert!(v["energy_per_bubble"].as_f64().unwrap() > 0.0);
    assert_eq!(v["seed"], 3);
    assert!(v["command"].as_str().unwrap().starts_with("mwfoam relax "));
    let contacts = v["contacts"].as_array().unwrap();
    assert!(!contacts.is_empty());
    for c in contacts {
        let c = c.as_array().unwrap();
        assert_eq!(c.len(), 3);
        let (i, j) = (c[0].as_u64().unwrap(), c[1].as_u64().unwrap());
        assert!(i < j && j < 20, "{c:?}");
        assert!(c[2].as_f64().unwrap() >= 0.0);
    }
    // The state reads back: relaxing it again at the same φ converges at once.
    let again = dir.path("again.json");
    ok(&[
        "relax",
        s(&out),
        "--phi",
        "0.13",
        "--scheme",
        "fire",
        "-o",
        s(&again),
    ]);
    let w = json(&again);
    assert_eq!(w["converged"], Value::Bool(true));
    assert_eq!(w["seed"], 3);
}

/// `relax --fire-regions M` relaxes in FIRE regions, records M in the state's parameters and
/// reaches an equilibrium (the library's tests check it against every condition); the
/// default records 0.
#[test]
fn relax_in_fire_regions_records_the_region_size() {
    let dir = Scratch::new("regions");
    let start = generate(&dir, 400, 0.2, 5);
    let (one, four) = (dir.path("one.json"), dir.path("four.json"));
    ok(&["relax", s(&start), "--phi", "0.16", "-o", s(&one)]);
    ok(&[
        "relax",
        s(&start),
        "--phi",
        "0.16",
        "--fire-regions",
        "100",
        "-o",
        s(&four),
    ]);
    let (a, b) = (json(&one), json(&four));
    assert_eq!(a["parameters"]["fire"]["region_bubbles"], 0);
    assert_eq!(b["parameters"]["fire"]["region_bubbles"], 100);
    assert_eq!(b["converged"], Value::Bool(true), "{}", b["reason"]);
    assert_ne!(
        a["iterations"], b["iterations"],
        "the regions took the same path"
    );
}

/// `relax -o x.xyz` writes the relaxed state as extended XYZ (docs/formats.md), with the
/// same numbers as the JSON state of the same relaxation.
#[test]
fn relax_writes_extended_xyz_by_the_output_extension() {
    let dir = Scratch::new("relax-xyz");
    let start = generate(&dir, 100, 0.2, 4);
    let (json_out, xyz_out) = (dir.path("r.json"), dir.path("r.xyz"));
    ok(&["relax", s(&start), "--phi", "0.15", "-o", s(&json_out)]);
    ok(&["relax", s(&start), "--phi", "0.15", "-o", s(&xyz_out)]);
    let state = json(&json_out);
    let text = std::fs::read_to_string(&xyz_out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap().trim(), "100");
    let header = lines.next().unwrap();
    assert!(
        header.contains("bubble_energy:R:1") && header.contains("pbc=\"T T F\""),
        "{header}"
    );
    assert!(header.contains("converged=T"), "{header}");
    assert!(
        header.contains(&format!("iterations={}", state["iterations"])),
        "{header}"
    );
    // The per-bubble energies are the JSON state's, to the printed precision.
    let cols: Vec<&str> = header
        .split("Properties=")
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .split(':')
        .collect();
    let mut col = 0;
    let mut energy_col = None;
    for k in (0..cols.len()).step_by(3) {
        if cols[k] == "bubble_energy" {
            energy_col = Some(col);
        }
        col += cols[k + 2].parse::<usize>().unwrap();
    }
    let energy_col = energy_col.unwrap();
    let sum: f64 = lines
        .map(|l| {
            l.split_whitespace()
                .nth(energy_col)
                .unwrap()
                .parse::<f64>()
                .unwrap()
        })
        .sum();
    let eps = state["energy_per_bubble"].as_f64().unwrap();
    assert!(
        (sum / 100.0 - eps).abs() <= 1e-9 * eps.abs().max(1e-12),
        "{sum} vs {eps}"
    );
}

#[test]
fn a_compression_beyond_the_validity_limit_is_continued_in_steps_and_a_sweep_reports_it() {
    let dir = Scratch::new("relax-too-far");
    let start = generate(&dir, 500, 0.2, 1);
    let out = dir.path("relaxed.json");
    // 0.2 → 0.14 in one affine step overlaps some pairs beyond eq. (10); relax then compresses
    // in steps of 0.01 from the input, as `sweep --step 0.01` would, and gets there.
    let log = ok(&["relax", s(&start), "--phi", "0.14", "-o", s(&out)]);
    assert!(
        log.contains(
            "relax: converged (one affine step exceeded the validity limit; continued through \
             φ = 0.19, 0.18, 0.17, 0.16, 0.15)"
        ),
        "{log}"
    );
    assert!(!log.contains("Compress in steps instead"), "{log}");
    let state = json(&out);
    assert_eq!(state["converged"], Value::Bool(true));
    // φ of the file is computed from the rescaled box: 0.14 to rounding.
    assert!(
        (state["phi"].as_f64().unwrap() - 0.14).abs() < 1e-12,
        "{}",
        state["phi"]
    );
    // The same step in a sweep (whose grid is the user's) says so in its progress line.
    let sweep = dir.path("sweep");
    let log = ok(&[
        "sweep",
        s(&start),
        "--from",
        "0.2",
        "--to",
        "0.14",
        "--step",
        "0.06",
        "-o",
        s(&sweep),
    ]);
    assert!(
        log.contains(
            "φ = 0.1400  NOT converged (validity_exceeded)  no state could be solved (400 \
             overlap-separating steps), the start is kept"
        ),
        "{log}"
    );
}

/// A `generate --packed` start at 0.12 whose soft-disk overlaps Morse–Witten cannot hold
/// (seed 2 of 200 bubbles, `tests/generate.rs`): relax relaxes it wetter first (at 0.13),
/// then at 0.12, says so, and writes that equilibrium. A sweep from the same packing walks
/// its first step, which has no equilibrium behind it, the same way, so it writes the state
/// `relax` writes, and goes on from it.
#[test]
fn a_packed_start_beyond_the_validity_limit_is_relaxed_wetter_first() {
    let dir = Scratch::new("relax-packed");
    let start = dir.path("packed.xyz");
    ok(&packed_args("200", "0.12", "2", s(&start)));
    let out = dir.path("relaxed.json");
    let log = ok(&["relax", s(&start), "--phi", "0.12", "-o", s(&out)]);
    assert!(
        log.contains(
            "relax: converged (the input's own overlaps exceed the validity limit of eq. (10) \
             at its φ = 0.12; relaxed at φ = 0.13 first); "
        ),
        "{log}"
    );
    let mut relaxed = json(&out);
    assert_eq!(relaxed["converged"], true, "{log}");
    assert!(
        (relaxed["phi"].as_f64().unwrap() - 0.12).abs() < 1e-12,
        "{log}"
    );

    let sweep = dir.path("sweep");
    let log = ok(&[
        "sweep",
        s(&start),
        "--from",
        "0.12",
        "--to",
        "0.11",
        "--step",
        "0.01",
        "-o",
        s(&sweep),
    ]);
    assert!(log.contains("2 of 2 steps converged"), "{log}");
    let mut first = json(&sweep.join("state_0.1200.json"));
    relaxed.as_object_mut().unwrap().remove("command");
    first.as_object_mut().unwrap().remove("command");
    assert_eq!(relaxed, first);
}

#[test]
fn plain_text_input_with_box_relaxes() {
    let dir = Scratch::new("text");
    // Four bubbles on a square lattice of spacing 2.5 in a 5 × 5 box (φ ≈ 0.497).
    let txt = dir.file(
        "foam.txt",
        "# x y r\n1.25 1.25 0.9\n3.75\t1.25 0.9\n\n1.25 3.75 0.9  # comment\r\n3.75 3.75 0.9\n",
    );
    let out = dir.path("out.json");
    ok(&[
        "relax",
        s(&txt),
        "--box",
        "10",
        "10",
        "--phi",
        "0.4",
        "-o",
        s(&out),
    ]);
    let v = json(&out);
    assert_eq!(v["n_bubbles"], 4);
    assert!((v["phi"].as_f64().unwrap() - 0.4).abs() < 1e-12);
}

#[test]
fn sweep_writes_one_row_per_step_and_the_states() {
    let dir = Scratch::new("sweep");
    let start = generate(&dir, 20, 0.2, 3);
    let out = dir.path("sweep");
    let log = ok(&[
        "sweep",
        s(&start),
        "--from",
        "0.14",
        "--to",
        "0.13",
        "--step",
        "0.005",
        "-o",
        s(&out),
    ]);
    let progress: Vec<&str> = log.lines().filter(|l| l.contains("φ = 0.1")).collect();
    assert_eq!(progress.len(), 3, "{log}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    let header =
        "phi,converged,iterations,max_net_force,energy_per_bubble,z,z_nonrattler,contacts,added,removed,wall_s";
    assert!(lines[0].starts_with(header), "{}", lines[0]);
    assert_eq!(lines.len(), 4, "{csv}");
    let phis: Vec<&str> = lines[1..]
        .iter()
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(phis, ["0.14", "0.135", "0.13"]);
    let ncol = lines[0].split(',').count();
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), ncol, "{l}");
        assert!(
            l.split(',').nth(1) == Some("true"),
            "step did not converge: {l}"
        );
    }
    for name in [
        "state_0.1400.json",
        "state_0.1350.json",
        "state_0.1300.json",
    ] {
        let v = json(&out.join(name));
        assert_eq!(v["seed"], 3, "{name}");
    }
    let settings = json(&out.join("sweep.json"));
    assert_eq!(settings["steps"], 3);
    assert_eq!(settings["completed"], Value::Bool(true));
    assert!(settings["command"].as_str().unwrap().contains("sweep"));
    // The last state equals the state of the sweep's last row.
    let last = json(&out.join("state_0.1300.json"));
    let row: Vec<&str> = lines[3].split(',').collect();
    assert_eq!(
        last["energy_per_bubble"].as_f64().unwrap().to_string(),
        row[4].parse::<f64>().unwrap().to_string()
    );
}

#[test]
fn bad_input_fails_with_one_line_naming_the_problem() {
    let dir = Scratch::new("bad");
    let out = dir.path("out.json");
    let missing = dir.path("missing.xyz");
    fails(
        &["relax", s(&missing), "--phi", "0.13", "-o", s(&out)],
        &["missing.xyz"],
    );
    let bad = dir.file(
        "bad.xyz",
        "2\nLattice=\"10 0 0 0 10 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1\nB 1 1 0 1\nB 4 abc 0 1\n",
    );
    fails(
        &["relax", s(&bad), "--phi", "0.13", "-o", s(&out)],
        &["bad.xyz", "line 4", "abc"],
    );
    let short = dir.file(
        "short.xyz",
        "3\nLattice=\"10 0 0 0 10 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1\nB 1 1 0 1\nB 4 4 0 1\n",
    );
    fails(
        &["relax", s(&short), "--phi", "0.13", "-o", s(&out)],
        &["short.xyz", "truncated"],
    );
    let txt = dir.file("foam.txt", "1 1 1\n4 4 1\n");
    fails(
        &["relax", s(&txt), "--phi", "0.13", "-o", s(&out)],
        &["foam.txt", "box"],
    );
    let code = fails(
        &[
            "relax",
            s(&txt),
            "--box",
            "10",
            "10",
            "--phi",
            "1.5",
            "-o",
            s(&out),
        ],
        &["1.5", "--phi"],
    );
    assert_eq!(code, 2);
    fails(
        &[
            "sweep",
            s(&txt),
            "--box",
            "10",
            "10",
            "--from",
            "0",
            "-o",
            s(&out),
        ],
        &["--from", "0"],
    );
    assert!(!out.exists());
}

/// The demo's deterministic data: member tables without the wall-time column, and the
/// analysis.
fn demo_data(dir: &Path, members: usize) -> String {
    let mut all = String::new();
    for k in 0..members {
        let csv = std::fs::read_to_string(dir.join(format!("member_{k}/sweep.csv"))).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let wall = header.iter().position(|h| *h == "wall_s").unwrap();
        for line in csv.lines() {
            let f: Vec<&str> = line
                .split(',')
                .enumerate()
                .filter(|(i, _)| *i != wall)
                .map(|(_, f)| f)
                .collect();
            all.push_str(&f.join(","));
            all.push('\n');
        }
    }
    for f in [
        "analysis.json",
        "per_member.csv",
        "eps_binned.csv",
        "dz_binned.csv",
        "fraction_converged.csv",
        "force_distribution.csv",
        "foam.csv",
    ] {
        all.push_str(&std::fs::read_to_string(dir.join(f)).unwrap());
    }
    all
}

#[test]
fn small_demo_writes_its_report_identically_on_one_and_two_threads() {
    let dir = Scratch::new("demo");
    let one = dir.path("one");
    let two = dir.path("two");
    let small = ["demo", "--members", "2", "--n", "20", "--step", "0.002"];
    let mut args = small.to_vec();
    args.extend(["--threads", "1", "-o", s(&one)]);
    ok(&args);
    let mut args = small.to_vec();
    args.extend(["--threads", "2", "-o", s(&two)]);
    ok(&args);
    assert_eq!(demo_data(&one, 2), demo_data(&two, 2));
    let conv = std::fs::read_to_string(one.join("fraction_converged.csv")).unwrap();
    let rows: Vec<&str> = conv.lines().collect();
    assert_eq!(rows[0], "phi,members,converged,fraction");
    assert_eq!(rows.len(), 1 + 31);
    let report = std::fs::read_to_string(one.join("report.md")).unwrap();
    for part in [
        "0.843",
        "2.2",
        "0.52",
        "noisy",
        "member",
        "converged",
        "Wall time",
    ] {
        assert!(report.contains(part), "report lacks {part:?}: {report}");
    }
    for f in [
        "eps_vs_dphi.svg",
        "eps_vs_dphi.csv",
        "dz_vs_dphi.svg",
        "dz_vs_dphi.csv",
        "force_distribution.svg",
        "force_distribution.csv",
        "foam.svg",
        "foam.csv",
        "demo.json",
        "ensemble.json",
    ] {
        assert!(one.join(f).exists(), "{f}");
    }
    for k in 0..2 {
        for f in [
            "sweep.csv",
            "compress.csv",
            "member.json",
            "start.xyz",
            "state_0.1300.json",
            "final.json",
        ] {
            assert!(
                one.join(format!("member_{k}/{f}")).exists(),
                "member_{k}/{f}"
            );
        }
    }
}

/// `mwfoam bench` writes dashboard records (smaller-is-better `{name, unit, value}`) and a
/// rich record per case; the hexagonal case's error is against the analytic force.
#[test]
fn bench_writes_dashboard_and_rich_records() {
    let dir = Scratch::new("bench");
    let out = dir.path("bench");
    ok(&["bench", "--only", "hexagonal/fire/1e-6", "-o", s(&out)]);
    let board: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("benchmark.json")).unwrap())
            .unwrap();
    let names: Vec<&str> = board
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            assert!(r["value"].as_f64().is_some_and(|v| v >= 0.0), "{r}");
            assert!(r["unit"].is_string(), "{r}");
            r["name"].as_str().unwrap()
        })
        .collect();
    assert_eq!(
        names,
        [
            "hexagonal/fire/1e-6 wall",
            "hexagonal/fire/1e-6 cpu",
            "hexagonal/fire/1e-6 iterations",
            "hexagonal/fire/1e-6 max net force",
            "hexagonal/fire/1e-6 error"
        ]
    );
    let rich = json(&out.join("records.json"));
    assert_eq!(rich["schema"], "mwfoam-bench/1");
    let rec = &rich["records"][0];
    assert_eq!(rec["converged"], 1);
    assert!(rec["max_net_force"].as_f64().unwrap() <= 1e-6);
    // A force-balance residual of 1e-6 γ leaves the forces within a few 1e-5 of the analytic
    // ones (`cargo test --test hexagonal` asks 1e-4 at 1e-10 γ; the bench prints 3.1e-5).
    assert!(rec["error"].as_f64().unwrap() < 1e-4, "{rec}");
    assert!(rich["commit"].is_string() && rich["machine"]["cores"].as_u64().unwrap() >= 1);
    // A filter that matches nothing is refused.
    let code = fails(
        &[
            "bench",
            "--only",
            "nothing-like-this",
            "-o",
            s(&dir.path("b2")),
        ],
        &["no case of the quick suite"],
    );
    assert_eq!(code, 1);
}
