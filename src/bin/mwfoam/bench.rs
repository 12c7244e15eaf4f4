//! `mwfoam bench`: the benchmark suite of `mwfoam::study::bench`, run on a thread pool with
//! the process CPU clock (`CLOCK_PROCESS_CPUTIME_ID`, every thread), its records logged and
//! written to `DIR/benchmark.json` (dashboard records) and `DIR/records.json` (one rich record
//! per case, with the commit and the machine; see docs/benchmarks.md).

use crate::cli::BenchArgs;
use crate::util::{ensure_dir, thread_pool, CliError};
use mwfoam::io;
use mwfoam::study::bench::{dashboard_json, records_json, run_bench, BenchSpec};
use std::time::Instant;

/// Process CPU time (s): every thread of the process.
fn cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    if rc != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

/// What the records were measured on.
fn machine() -> serde_json::Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    serde_json::json!({"cpu": cpu, "cores": cores, "os": std::env::consts::OS})
}

/// The commit of the source tree this binary was built from, if that tree is still a git
/// checkout here ("+dirty" with uncommitted changes).
fn commit() -> String {
    let dir = env!("CARGO_MANIFEST_DIR");
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(dir)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "HEAD"]) {
        Some(hash) => match git(&["status", "--porcelain", "--untracked-files=no"]) {
            Some(s) if !s.is_empty() => format!("{hash}+dirty"),
            _ => hash,
        },
        None => "unknown".into(),
    }
}

pub fn run(a: &BenchArgs) -> Result<(), CliError> {
    ensure_dir(&a.output)?;
    let pool = thread_pool(a.threads)?;
    let spec = BenchSpec {
        full: a.full,
        large: a.large,
        only: a.only.clone(),
    };
    let suite = spec.suite();
    let t = Instant::now();
    let records = pool.install(|| run_bench(&spec, &cpu_seconds))?;
    if records.is_empty() {
        return Err(CliError::Input(format!(
            "--only {:?}: no case of the {suite} suite has that in its name (`mwfoam bench \
             --help` lists them)",
            a.only.as_deref().unwrap_or("")
        )));
    }
    for r in &records {
        log!(
            "  {:<28} {:>9.3} s wall {:>9.3} s cpu {:>7} iterations, max net force {:.2e} γ{}",
            r.name,
            r.wall_s,
            r.cpu_s,
            r.iterations,
            r.max_net_force,
            r.error
                .map_or(String::new(), |e| format!(", error {e:.2e}"))
        );
    }
    let board = dashboard_json(&records);
    let rich = records_json(
        &spec,
        &records,
        &commit(),
        machine(),
        pool.current_num_threads(),
    );
    let text = |v: &serde_json::Value| serde_json::to_string_pretty(v).expect("JSON of numbers");
    io::write_atomic(&a.output.join("benchmark.json"), text(&board).as_bytes())?;
    io::write_atomic(&a.output.join("records.json"), text(&rich).as_bytes())?;
    log!(
        "bench: {} cases of the {suite} suite on {} threads in {:.1} s → {}/benchmark.json, \
         {}/records.json",
        records.len(),
        pool.current_num_threads(),
        t.elapsed().as_secs_f64(),
        a.output.display(),
        a.output.display()
    );
    Ok(())
}
