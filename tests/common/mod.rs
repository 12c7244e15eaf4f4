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

/// A path as a command-line argument (the scratch paths are UTF-8).
pub fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The stderr of a finished run, as text.
pub fn stderr_text(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
