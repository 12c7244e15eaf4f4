//! `mwfoam ensemble`, `merge`, `analyse`, `render`, `hexagonal` and `two-bubble` end to end on
//! tiny inputs (4 members × 12 bubbles, φ 0.16 → 0.15 by 0.005): member results do not
//! depend on the thread count or the sharding, an interrupted ensemble resumes to
//! byte-identical merged results, merge refuses gaps, duplicates and mixed settings. (An
//! ensemble stopped by a real SIGTERM and by --max-walltime: tests/cli_resume.rs.)

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;
use common::{arg as s, fails, ok, read, small_ensemble, without_wall, Scratch};

/// The ensemble of these tests: 4 members (`common::small_ensemble`).
const MEMBERS: &str = "4";

/// `mwfoam ensemble` of the small ensemble, master seed 7, plus `extra`.
fn ensemble(out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["ensemble"];
    args.extend(small_ensemble(MEMBERS));
    args.extend(["--seed", "7", "-o", s(out)]);
    args.extend(extra);
    ok(&args)
}

/// Every deterministic file a member writes.
fn member_files(dir: &Path, k: usize) -> String {
    let m = dir.join(format!("member_{k}"));
    let mut all = String::new();
    for f in ["member.json", "final.json", "start.xyz"] {
        all.push_str(&read(&m.join(f)));
    }
    all.push_str(&without_wall(&read(&m.join("sweep.csv"))));
    all.push_str(&without_wall(&read(&m.join("compress.csv"))));
    all
}

/// The deterministic output of a merge (everything but ensemble.json and wall_times.csv).
const MERGED: [&str; 17] = [
    "members.csv",
    "final_forces.csv",
    "analysis.json",
    "analysis.md",
    "per_member.csv",
    "shifted.csv",
    "eps_binned.csv",
    "dz_binned.csv",
    "fraction_converged.csv",
    "eps_vs_dphi.svg",
    "eps_vs_dphi.csv",
    "dz_vs_dphi.svg",
    "dz_vs_dphi.csv",
    "force_distribution.svg",
    "force_distribution.csv",
    "foam.svg",
    "foam.csv",
];

fn merged(dir: &Path) -> Vec<(String, String)> {
    MERGED
        .iter()
        .map(|f| (f.to_string(), read(&dir.join(f))))
        .collect()
}

fn assert_same_merge(a: &Path, b: &Path) {
    for ((name, x), (_, y)) in merged(a).iter().zip(merged(b)) {
        assert!(
            *x == y,
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// The unsharded reference ensemble (2 threads), made once, and its merge.
fn reference() -> &'static (PathBuf, PathBuf) {
    static REF: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    REF.get_or_init(|| {
        let root = std::env::temp_dir().join(format!("mwfoam-ens-ref-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let ens = root.join("ens");
        let log = ensemble(&ens, &["--threads", "2"]);
        assert!(
            log.contains("4 to run") && log.contains("2 threads"),
            "{log}"
        );
        let m = root.join("merged");
        ok(&["merge", s(&ens), "-o", s(&m)]);
        (ens, m)
    })
}

#[test]
fn one_and_two_threads_give_identical_members() {
    let (ens, _) = reference();
    let dir = Scratch::new("threads");
    let one = dir.path("one");
    ensemble(&one, &["--threads", "1"]);
    for k in 0..4 {
        assert_eq!(member_files(&one, k), member_files(ens, k), "member {k}");
    }
    let meta: serde_json::Value = serde_json::from_str(&read(&one.join("ensemble.json"))).unwrap();
    assert_eq!(meta["threads"], 1);
    assert_eq!(meta["completed"], true);
    assert_eq!(meta["settings"]["master_seed"], 7);
    assert!(meta["command"].as_str().unwrap().contains("--threads 1"));
    // Member seeds are the documented SplitMix64 stream of the master seed.
    let m0: serde_json::Value =
        serde_json::from_str(&read(&one.join("member_0/member.json"))).unwrap();
    assert_eq!(m0["seed"].as_u64().unwrap(), splitmix64_output(7, 0));
}

/// The (k+1)-th output of SplitMix64 seeded with `seed`, written out independently.
fn splitmix64_output(seed: u64, k: u64) -> u64 {
    let mut state = seed;
    let mut z = 0;
    for _ in 0..=k {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

#[test]
fn shards_merged_equal_the_unsharded_run() {
    let (ens, m) = reference();
    let dir = Scratch::new("shards");
    let (a, b) = (dir.path("part_0"), dir.path("part_1"));
    let log = ensemble(&a, &["--shard", "0/2", "--threads", "1"]);
    assert!(log.contains("shard 0/2: 2 members"), "{log}");
    ensemble(&b, &["--shard", "1/2", "--threads", "2"]);
    assert!(a.join("member_0").is_dir() && a.join("member_2").is_dir());
    assert!(!a.join("member_1").exists() && b.join("member_3").is_dir());
    let joined = dir.path("joined");
    let log = ok(&["merge", s(&b), s(&a), "-o", s(&joined)]);
    assert!(log.contains("4 members from 2 directories"), "{log}");
    assert_same_merge(m, &joined);
    for k in 0..4 {
        let part = if k % 2 == 0 { &a } else { &b };
        assert_eq!(member_files(part, k), member_files(ens, k), "member {k}");
    }
    // A merged directory can be merged and analysed again.
    let again = dir.path("again");
    ok(&["merge", s(&joined), "-o", s(&again)]);
    assert_same_merge(m, &again);
    let an = dir.path("an");
    ok(&["analyse", s(&a), s(&b), "-o", s(&an)]);
    for f in [
        "analysis.json",
        "eps_binned.csv",
        "foam.svg",
        "force_distribution.csv",
    ] {
        assert_eq!(read(&an.join(f)), read(&m.join(f)), "{f}");
    }
    let members = read(&m.join("members.csv"));
    let header = members.lines().next().unwrap();
    assert!(
        header.starts_with("member,seed,phi,converged,iterations"),
        "{header}"
    );
    assert!(!header.contains("wall_s"));
    assert_eq!(members.lines().count(), 1 + 4 * 3);
    assert_eq!(read(&m.join("wall_times.csv")).lines().count(), 1 + 4 * 3);
}

#[test]
fn merge_refuses_gaps_duplicates_and_mixed_settings() {
    let (ens, _) = reference();
    let dir = Scratch::new("refuse");
    let part = dir.path("part_1");
    ensemble(&part, &["--shard", "1/2"]);
    let out = dir.path("out");
    fails(
        &["merge", s(&part), "-o", s(&out)],
        &["gap", "2 of 4 members missing", "member 0, 2"],
    );
    fails(
        &["merge", s(ens), s(&part), "-o", s(&out)],
        &["duplicate member", "member 1", "part_1"],
    );
    let other = dir.path("other");
    let mut args = vec!["ensemble"];
    args.extend(small_ensemble(MEMBERS));
    args.extend(["--seed", "8", "--shard", "0/2", "-o", s(&other)]);
    ok(&args);
    fails(
        &["merge", s(&other), s(&part), "-o", s(&out)],
        &["mixed settings", "master_seed = 8 vs 7"],
    );
    fails(
        &["merge", s(&dir.path("nothing")), "-o", s(&out)],
        &["not an ensemble directory"],
    );
    fails(&["merge", s(ens), "-o", s(ens)], &["is one of the inputs"]);
    // Analyse of a part needs --partial.
    fails(&["analyse", s(&part), "-o", s(&out)], &["gap"]);
    ok(&["analyse", s(&part), "--partial", "-o", s(&out)]);
    assert!(read(&out.join("analysis.md")).contains("Partial ensemble"));
    // Resuming into a directory with other settings is refused too.
    let mut args = vec!["ensemble"];
    args.extend(small_ensemble(MEMBERS));
    args.extend(["--seed", "9", "--shard", "1/2", "-o", s(&part)]);
    fails(&args, &["different settings", "master_seed = 7 vs 9"]);
    fails(
        &[
            "ensemble",
            "--members",
            "4",
            "--shard",
            "2/2",
            "-o",
            s(&out),
        ],
        &["shard", "2/2"],
    );
}

#[test]
fn an_interrupted_ensemble_resumes_to_identical_results() {
    let (_, m) = reference();
    let dir = Scratch::new("resume");
    let ens = dir.path("ens");
    ensemble(&ens, &[]);
    // As if killed: member 2 never finished, member 1 was writing its files when stopped.
    std::fs::remove_dir_all(ens.join("member_2")).unwrap();
    std::fs::remove_file(ens.join("member_1/sweep.csv")).unwrap();
    std::fs::write(ens.join("member_1/final.json.tmp"), "{ half written").unwrap();
    let before = read(&ens.join("member_0/sweep.csv"));
    let log = ensemble(&ens, &["--threads", "1"]);
    assert!(log.contains("2 to run, 2 already complete"), "{log}");
    // Complete members are not touched (not even their wall_s).
    assert_eq!(read(&ens.join("member_0/sweep.csv")), before);
    let joined = dir.path("joined");
    ok(&["merge", s(&ens), "-o", s(&joined)]);
    assert_same_merge(m, &joined);
    // A rerun of a complete ensemble has nothing to do.
    let log = ensemble(&ens, &["--analyse"]);
    assert!(log.contains("0 to run, 4 already complete"), "{log}");
    assert!(ens.join("eps_vs_dphi.svg").exists() && ens.join("analysis.md").exists());
}

#[test]
fn render_writes_svg_and_csv_beside_it() {
    let (ens, _) = reference();
    let dir = Scratch::new("render");
    let pic = dir.path("pictures/final.svg");
    let log = ok(&["render", s(&ens.join("member_0/final.json")), "-o", s(&pic)]);
    assert!(log.contains("12 bubbles"), "{log}");
    let svg = read(&pic);
    assert!(
        svg.starts_with("<svg") && svg.contains("<polygon"),
        "{svg:.200}"
    );
    let csv = read(&dir.path("pictures/final.csv"));
    assert!(csv.starts_with("index,x,y,radius,energy,contacts"));
    assert_eq!(csv.lines().count(), 13);
    assert!(read(&dir.path("pictures/final_contacts.csv")).starts_with("contact,i,j"));
    fails(
        &["render", s(&dir.path("missing.json")), "-o", s(&pic)],
        &["missing.json"],
    );
}

#[test]
fn hexagonal_and_two_bubble_commands_write_their_figures() {
    let dir = Scratch::new("figures");
    let hex = dir.path("hex");
    let log = ok(&["hexagonal", "--to", "0.03", "-o", s(&hex)]);
    assert!(log.contains("29 of 30 steps converged"), "{log}");
    let table = read(&hex.join("hexagonal.csv"));
    let rows: Vec<Vec<&str>> = table.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 31);
    let col = |name: &str| rows[0].iter().position(|h| *h == name).unwrap();
    // Δφ = 0.001: the analytic Morse–Witten ε of docs/physics.md, Reference 2, 1.644207e-6.
    let e: f64 = rows[1][col("energy_per_bubble")].parse().unwrap();
    assert!((e - 1.644207e-6).abs() < 1e-11, "{e}");
    assert_eq!(rows[30][col("stop")], "validity_exceeded");
    for f in ["eps_hexagonal.svg", "eps_hexagonal.csv", "hexagonal.md"] {
        assert!(hex.join(f).exists(), "{f}");
    }
    let two = dir.path("two");
    let log = ok(&["two-bubble", "--points", "2", "-o", s(&two)]);
    assert!(log.contains("6 rows"), "{log}");
    let t = read(&two.join("two_bubble_table.csv"));
    // ΔR = 0, f = 0.5: geometric 0.090103 (docs/physics.md, Reference 1).
    let row = t.lines().find(|l| l.starts_with("0.0,0.5,")).unwrap();
    let g: f64 = row.split(',').nth(2).unwrap().parse().unwrap();
    assert!((g - 0.090103).abs() < 1e-6, "{row}");
    for f in [
        "two_bubble.svg",
        "two_bubble.csv",
        "two_bubble_error.svg",
        "two_bubble_error.csv",
        "two_bubble.md",
    ] {
        assert!(two.join(f).exists(), "{f}");
    }
}
