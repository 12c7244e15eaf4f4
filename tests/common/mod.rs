//! Helpers shared by the integration tests (each test binary uses part of them).

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// A scratch directory `<tmp>/mwfoam-<test binary>-<tag>-<pid>`, emptied on creation and
/// removed on drop. `tag` keeps the tests of one binary (run in parallel threads of one
/// process) apart.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!(
            "mwfoam-{}-{tag}-{}",
            env!("CARGO_CRATE_NAME"),
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    /// The path of `name` inside the directory (not created).
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    /// Write `contents` to `name` inside the directory and return its path.
    pub fn file(&self, name: &str, contents: &str) -> PathBuf {
        let p = self.path(name);
        std::fs::write(&p, contents).unwrap();
        p
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The contents of `p` (panics naming the file).
pub fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A CSV with its `wall_s` column (the one non-deterministic field) removed. The tables
/// mwfoam writes have no quoted commas before `wall_s`.
pub fn without_wall(csv: &str) -> String {
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let wall = header.iter().position(|h| *h == "wall_s").unwrap();
    csv.lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let mut kept: Vec<&str> = f[..wall].to_vec();
            kept.extend(&f[wall + 1..]);
            kept.join(",") + "\n"
        })
        .collect()
}

/// Run the mwfoam binary of this build with `args`, collecting its output.
pub fn run_mwfoam(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_mwfoam"))
        .args(args)
        .output()
        .expect("run mwfoam")
}

/// Run the mwfoam binary with `args` in the directory `cwd`, collecting its output.
pub fn run_mwfoam_in(cwd: &Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_mwfoam"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run mwfoam")
}

/// Run mwfoam with `args` and expect success; returns its stderr.
pub fn ok(args: &[&str]) -> String {
    succeeded(args, run_mwfoam(args))
}

/// Run mwfoam with `args` in `cwd` and expect success; returns its stderr.
pub fn ok_in(cwd: &Path, args: &[&str]) -> String {
    succeeded(args, run_mwfoam_in(cwd, args))
}

fn succeeded(args: &[&str], o: std::process::Output) -> String {
    let err = stderr_text(&o);
    assert!(o.status.success(), "mwfoam {args:?} failed: {err}");
    err
}

/// Run mwfoam with `args` and expect failure with exactly one stderr line containing every
/// one of `parts`; returns the exit code.
pub fn fails(args: &[&str], parts: &[&str]) -> i32 {
    let o = run_mwfoam(args);
    let err = stderr_text(&o);
    assert!(!o.status.success(), "mwfoam {args:?} succeeded: {err}");
    assert_eq!(
        err.lines().count(),
        1,
        "mwfoam {args:?}: not one line: {err:?}"
    );
    for p in parts {
        assert!(
            err.contains(p),
            "mwfoam {args:?}: {err:?} does not name {p:?}"
        );
    }
    o.status.code().unwrap()
}

/// `generate --n N --polydispersity 0.2 --phi PHI --seed SEED -o OUT`: a random unjammed
/// start, the one most CLI tests begin with.
pub fn generate_args<'a>(n: &'a str, phi: &'a str, seed: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "generate",
        "--n",
        n,
        "--polydispersity",
        "0.2",
        "--phi",
        phi,
        "--seed",
        seed,
        "-o",
        out,
    ]
}

/// [`generate_args`] with `--packed` (before `--seed`): a soft-disk packing at PHI.
pub fn packed_args<'a>(n: &'a str, phi: &'a str, seed: &'a str, out: &'a str) -> Vec<&'a str> {
    let mut args = generate_args(n, phi, seed, out);
    args.insert(7, "--packed");
    args
}

/// A path as a command-line argument (the scratch paths are UTF-8).
pub fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The stderr of a finished run, as text.
pub fn stderr_text(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The small ensemble of the CLI tests, without the command word: `members` members of 12
/// bubbles (CV 0.2), each swept φ 0.16 → 0.15 by 0.005.
pub fn small_ensemble(members: &str) -> [&str; 12] {
    [
        "--members",
        members,
        "--n",
        "12",
        "--polydispersity",
        "0.2",
        "--from",
        "0.16",
        "--to",
        "0.15",
        "--step",
        "0.005",
    ]
}
