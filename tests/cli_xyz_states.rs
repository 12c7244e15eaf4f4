//! `sweep --xyz` and `ensemble --xyz`: the relaxed states also as extended XYZ beside their
//! JSON (`each`, or only the `final` one), read back by our reader as the same foam, with
//! the header recording the state's outcome, and the text exactly what
//! `io::write_state_xyz` writes of the foam and report that the state holds.

use mwfoam::analysis;
use mwfoam::io;
use std::path::Path;

mod common;
use common::{arg as s, generate_args, ok, small_ensemble, Scratch};

/// The XYZ beside `json` holds the foam of `json` (bit for bit) and its outcome.
fn same_state(json: &Path) {
    let xyz = json.with_extension("xyz");
    let (state, rec) = io::read_state_record(json).unwrap();
    let back = io::read_xyz(&xyz).unwrap().foam;
    assert_eq!(
        back.positions(),
        state.foam.positions(),
        "{}",
        xyz.display()
    );
    assert_eq!(back.radii(), state.foam.radii());
    assert_eq!(back.periodic_box(), state.foam.periodic_box());
    let text = std::fs::read_to_string(&xyz).unwrap();
    let comment = text.lines().nth(1).unwrap();
    let converged = if rec.converged == Some(true) {
        "T"
    } else {
        "F"
    };
    assert!(
        comment.contains(&format!(" converged={converged} ")),
        "{comment}"
    );
    assert!(comment.contains(&format!(" iterations={} ", rec.iterations)));
    assert!(comment.contains(" command=\"mwfoam "), "{comment}");
    // Each bubble line carries the state's per-bubble energy and contact count.
    let energies = analysis::bubble_energies(&state.foam);
    let counts = analysis::contact_numbers(&state.foam);
    for (b, line) in text.lines().skip(2).enumerate() {
        let f: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(f[5].parse::<f64>().unwrap(), energies[b]);
        assert_eq!(f[10].parse::<usize>().unwrap(), counts[b]);
    }
    assert_eq!(energies, rec.bubble_energy);
}

/// The text of an XYZ file without the command line that wrote it.
fn without_command(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let at = text.find(" command=\"").expect("a command");
    let end = at + 10 + text[at + 10..].find('"').unwrap() + 1;
    format!("{}{}", &text[..at], &text[end..])
}

#[test]
fn a_sweep_writes_every_state_or_only_the_last_as_xyz() {
    let dir = Scratch::new("sweep");
    let start = dir.path("start.xyz");
    ok(&generate_args("20", "0.17", "3", s(&start)));
    let (each, last) = (dir.path("each"), dir.path("final"));
    let grid = ["--from", "0.17", "--to", "0.15", "--step", "0.01"];
    for (out, which) in [(&each, "each"), (&last, "final")] {
        let mut args = vec!["sweep", s(&start)];
        args.extend(grid);
        args.extend(["--xyz", which, "-o", s(out)]);
        ok(&args);
    }
    for phi in ["0.1700", "0.1600", "0.1500"] {
        same_state(&each.join(format!("state_{phi}.json")));
    }
    assert!(!last.join("state_0.1700.xyz").exists() && !last.join("state_0.1600.xyz").exists());
    same_state(&last.join("state_0.1500.json"));
    // The same state, whichever option wrote it (but for the command line).
    assert_eq!(
        without_command(&each.join("state_0.1500.xyz")),
        without_command(&last.join("state_0.1500.xyz"))
    );
    // The other files are those of a sweep without --xyz.
    let plain = dir.path("plain");
    let mut args = vec!["sweep", s(&start)];
    args.extend(grid);
    args.extend(["-o", s(&plain)]);
    ok(&args);
    for phi in ["0.1700", "0.1600", "0.1500"] {
        let name = format!("state_{phi}.json");
        let strip = |p: &Path| {
            let mut v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            v.as_object_mut().unwrap().remove("command");
            v
        };
        assert_eq!(
            strip(&each.join(&name)),
            strip(&plain.join(&name)),
            "{name}"
        );
    }
}

/// A two-member ensemble (`common::small_ensemble`) with a snapshot at 0.155.
const SETTINGS: [&str; 8] = [
    "--generate-at",
    "0.25",
    "--compress-step",
    "0.03",
    "--snapshot",
    "0.155",
    "--seed",
    "5",
];

#[test]
fn an_ensemble_writes_the_members_final_states_as_xyz() {
    let dir = Scratch::new("ensemble");
    let out = dir.path("ens");
    let ensemble = |out: &Path, extra: &[&str]| {
        let mut args = vec!["ensemble"];
        args.extend(small_ensemble("2"));
        args.extend(SETTINGS);
        args.extend(["-o", s(out)]);
        args.extend(extra);
        ok(&args);
    };
    ensemble(&out, &["--xyz", "each"]);
    for k in 0..2 {
        let m = out.join(format!("member_{k}"));
        same_state(&m.join("final.json"));
        same_state(&m.join("state_0.1550.json"));
    }
    // Resumed with --xyz final: complete members are skipped, their final state is written.
    let out2 = dir.path("ens2");
    ensemble(&out2, &[]);
    assert!(!out2.join("member_0/final.xyz").exists());
    ensemble(&out2, &["--xyz", "final"]);
    for k in 0..2 {
        let m = out2.join(format!("member_{k}"));
        assert!(!m.join("state_0.1550.xyz").exists());
        assert_eq!(
            without_command(&m.join("final.xyz")),
            without_command(&out.join(format!("member_{k}/final.xyz")))
        );
    }
}
