//! Shared set-up of the mwfoam benchmarks: sizes, quick mode, workloads with fixed seeds.
//!
//! Environment variables (all optional):
//!
//! - `MWFOAM_BENCH_QUICK=1`: quick mode for CI. N is limited to ≤ 10^4, criterion takes 10
//!   samples with a short warm-up and measurement time.
//! - `MWFOAM_BENCH_MAX_N=<n>`: drop sizes above `n` (e.g. to skip 10^6 on a busy machine).
//! - `MWFOAM_BENCH_DISORDERED_MAX_N=<n>`: largest disordered jammed state the iteration and
//!   relaxation benchmarks build (default 10^4, 10^3 in quick mode): building one means
//!   relaxing a compression ladder, minutes at 10^4.
//! - `MWFOAM_BENCH_THREADS=<t>`: rayon threads (default 1: the "one core" numbers).
//! - `MWFOAM_BENCH_CLOCK=cpu`: measure the CPU time of the whole process (all threads,
//!   `CLOCK_PROCESS_CPUTIME_ID`, Linux only) instead of wall time. On a machine shared
//!   with other work this is close to what the wall time would be on an idle one, for a
//!   single-threaded run; a parallel run adds up the time of all its threads.
//! - `MWFOAM_BENCH_CACHE=<dir>`: keep the jammed states the iteration and relaxation
//!   benchmarks start from as JSON state files in `<dir>`, so a second run does not relax
//!   them again. Off by default (states are then built once per process). A cached state
//!   comes from whatever solver built it: delete the directory after changing the solver.
//!
//! Every workload is deterministic: fixed seeds, ChaCha8. The benchmarks build a workload and
//! run its probe calls only for ids criterion's filter selects ([`selected`]), so
//! `cargo bench --bench relax -- sweep` does not first relax every other group's foams.

#![allow(dead_code)] // each bench binary uses a different part of this module

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{BenchmarkGroup, Criterion, SamplingMode, Throughput};
use mwfoam::contacts::ContactStore;
use mwfoam::foam::Foam;
use mwfoam::generate;
use mwfoam::grid::CellGrid;
use mwfoam::math::{Real, Vec2};
use mwfoam::solver::forces::{ForceSolveSettings, ForceSolver};
use mwfoam::solver::{self, SolveReport, SolverParams};
use mwfoam::space::PeriodicBox;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The seed of every random workload.
pub const SEED: u64 = 1;
/// Polydispersity (coefficient of variation of the radii) of every random workload.
pub const CV: Real = 0.2;
/// Liquid fraction of the unjammed start the jammed states are compressed from.
pub const PHI_UNJAMMED: Real = 0.25;
/// Liquid fraction of the jammed states of the iteration benchmark.
pub const PHI_JAMMED: Real = 0.14;
/// Amplitude of the perturbation of relaxed centres (R0; uniform in [−a, a] per axis).
pub const PERTURBATION: Real = 1e-3;

/// The clock of every benchmark: wall time (default) or process CPU time
/// (`MWFOAM_BENCH_CLOCK=cpu`), chosen at run time. Values are durations either way.
pub struct Clock {
    cpu: bool,
    wall: WallTime,
}

/// A point in time on a [`Clock`].
pub enum Stamp {
    Wall(Instant),
    Cpu(u64),
}

impl Clock {
    pub fn from_env() -> Self {
        let cpu = std::env::var("MWFOAM_BENCH_CLOCK").is_ok_and(|v| v.eq_ignore_ascii_case("cpu"));
        if cpu && process_cpu_ns().is_none() {
            eprintln!("MWFOAM_BENCH_CLOCK=cpu: no process CPU clock here, using wall time");
            return Self {
                cpu: false,
                wall: WallTime,
            };
        }
        Self {
            cpu,
            wall: WallTime,
        }
    }

    pub fn name(&self) -> &'static str {
        if self.cpu {
            "process CPU time"
        } else {
            "wall time"
        }
    }

    /// Time `f` on this clock (for one-off timings outside criterion).
    pub fn time<R>(&self, f: impl FnOnce() -> R) -> (R, Duration) {
        let s = self.start();
        let r = f();
        (r, self.end(s))
    }
}

/// CPU time of the whole process (all threads) so far, in ns: `clock_gettime` with
/// `CLOCK_PROCESS_CPUTIME_ID`, which the kernel brings up to date on every call (unlike
/// `/proc/*/schedstat`, which only advances at scheduler ticks). 64-bit Linux only.
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
pub fn process_cpu_ns() -> Option<u64> {
    #[repr(C)]
    struct Timespec {
        tv_sec: std::ffi::c_long,
        tv_nsec: std::ffi::c_long,
    }
    extern "C" {
        fn clock_gettime(clock: std::ffi::c_int, tp: *mut Timespec) -> std::ffi::c_int;
    }
    const CLOCK_PROCESS_CPUTIME_ID: std::ffi::c_int = 2;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec (on 64-bit Linux both of its fields are a C
    // long); CLOCK_PROCESS_CPUTIME_ID is 2 in every Linux C library.
    let rc = unsafe { clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    (rc == 0).then(|| t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64)
}

#[cfg(not(all(target_os = "linux", target_pointer_width = "64")))]
pub fn process_cpu_ns() -> Option<u64> {
    None
}

impl Measurement for Clock {
    type Intermediate = Stamp;
    type Value = Duration;

    fn start(&self) -> Stamp {
        if self.cpu {
            Stamp::Cpu(process_cpu_ns().unwrap_or(0))
        } else {
            Stamp::Wall(Instant::now())
        }
    }
    fn end(&self, i: Stamp) -> Duration {
        match i {
            Stamp::Wall(t) => t.elapsed(),
            Stamp::Cpu(ns) => {
                Duration::from_nanos(process_cpu_ns().unwrap_or(ns).saturating_sub(ns))
            }
        }
    }
    fn add(&self, v1: &Duration, v2: &Duration) -> Duration {
        *v1 + *v2
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, value: &Duration) -> f64 {
        value.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        self.wall.formatter()
    }
}

/// The criterion configuration of every mwfoam benchmark binary.
pub fn criterion() -> Criterion<Clock> {
    let clock = Clock::from_env();
    let threads = env_usize("MWFOAM_BENCH_THREADS").unwrap_or(1).max(1);
    if let Err(e) = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
    {
        eprintln!("[mwfoam bench] could not set {threads} rayon threads: {e}");
    }
    eprintln!(
        "[mwfoam bench] clock: {}; rayon threads: {threads}; quick mode: {}; largest N: {}",
        clock.name(),
        quick(),
        match max_n() {
            usize::MAX => "unlimited".to_string(),
            n => n.to_string(),
        }
    );
    Criterion::default().with_measurement(clock)
}

/// Criterion's options that take a value (criterion 0.8 `configure_from_args`): the word
/// after one of them is not the filter.
const VALUE_OPTIONS: [&str; 15] = [
    "--color",
    "--save-baseline",
    "--baseline",
    "--baseline-lenient",
    "--format",
    "--profile-time",
    "--load-baseline",
    "--sample-size",
    "--warm-up-time",
    "--measurement-time",
    "--nresamples",
    "--noise-threshold",
    "--confidence-level",
    "--significance-level",
    "--plotting-backend",
];

/// What criterion's command line selects: everything (no FILTER), nothing (`--ignored`),
/// the ids its FILTER matches as a regular expression, or with `--exact` that one id.
enum Filter {
    All,
    Nothing,
    Regex(regex::Regex),
    Exact(String),
}

impl Filter {
    fn from_args() -> Self {
        let args: Vec<String> = std::env::args().skip(1).collect();
        if args.iter().any(|a| a == "--ignored") {
            return Filter::Nothing;
        }
        let exact = args.iter().any(|a| a == "--exact");
        let mut words = args.iter();
        while let Some(a) = words.next() {
            if VALUE_OPTIONS.contains(&a.as_str()) {
                words.next();
            } else if !a.starts_with('-') {
                return if exact {
                    Filter::Exact(a.clone())
                } else {
                    Filter::Regex(regex::Regex::new(a).expect("criterion refuses a bad filter too"))
                };
            }
        }
        Filter::All
    }
}

/// Whether criterion's filter on the command line selects the benchmark `id`
/// ("group/function/parameter"): its FILTER argument as a regular expression, or the exact
/// id with `--exact`; everything without a filter, nothing with `--ignored`. Criterion keeps
/// its own filter private, so this reads the arguments the same way (once per process).
pub fn selected(id: &str) -> bool {
    static FILTER: OnceLock<Filter> = OnceLock::new();
    match FILTER.get_or_init(Filter::from_args) {
        Filter::All => true,
        Filter::Nothing => false,
        Filter::Regex(re) => re.is_match(id),
        Filter::Exact(exact) => exact == id,
    }
}

/// [`selected`] for the benchmark `group/function/parameter`, criterion's id of
/// `BenchmarkId::new(function, parameter)` in `group`.
pub fn selected_at(group: &str, function: &str, parameter: impl std::fmt::Display) -> bool {
    selected(&format!("{group}/{function}/{parameter}"))
}

/// Throughput of a benchmark over `n` bubbles.
pub fn bubbles(n: usize) -> Throughput {
    Throughput::Elements(n as u64)
}

/// True when `MWFOAM_BENCH_QUICK` is set to anything but `0` or the empty string.
pub fn quick() -> bool {
    std::env::var("MWFOAM_BENCH_QUICK").is_ok_and(|v| !v.is_empty() && v != "0")
}

/// The largest N benchmarked: 10^4 in quick mode, else `MWFOAM_BENCH_MAX_N` or unlimited.
pub fn max_n() -> usize {
    let env = env_usize("MWFOAM_BENCH_MAX_N").unwrap_or(usize::MAX);
    if quick() {
        env.min(10_000)
    } else {
        env
    }
}

fn env_usize(name: &str) -> Option<usize> {
    std::env::var(name)
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .map(|v| v as usize)
}

/// The largest disordered jammed state built (see the module docs).
pub fn disordered_max_n() -> usize {
    env_usize("MWFOAM_BENCH_DISORDERED_MAX_N").unwrap_or(if quick() { 1_000 } else { 10_000 })
}

/// The sizes of `all` that this run benchmarks.
pub fn sizes(all: &[usize]) -> Vec<usize> {
    let cap = max_n();
    all.iter().copied().filter(|&n| n <= cap).collect()
}

/// Tune `group` for the next benchmarks, given one iteration takes about `estimate`.
///
/// Quick mode: 10 samples, 0.3 s warm-up, 1 s measurement (or 13 iterations' worth). Otherwise: 50 samples over 5 s for fast iterations; for
/// iterations above 20 ms, flat sampling with 10–30 samples of one iteration each.
pub fn tune(group: &mut BenchmarkGroup<'_, Clock>, estimate: Duration) {
    let secs = estimate.as_secs_f64();
    let slow = secs > 0.02;
    group.sampling_mode(if slow {
        SamplingMode::Flat
    } else {
        SamplingMode::Auto
    });
    if quick() {
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(300));
        group.measurement_time(Duration::from_secs_f64((13.0 * secs).max(1.0)));
    } else if slow {
        let samples = (10.0 / secs).clamp(10.0, 30.0) as usize;
        group.sample_size(samples);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs_f64(1.1 * secs * samples as f64));
    } else {
        group.sample_size(50);
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(5));
    }
}

/// Wall time of one call of `f` (to tune the sampling before benchmarking it).
pub fn time_once<R>(f: impl FnOnce() -> R) -> (R, Duration) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed())
}

/// A random polydisperse configuration for the pair-search benchmarks: `n` log-normal radii
/// (mean 1, CV 0.2) and uniformly random centres in a square box at packing fraction 0.85
/// (liquid fraction 0.15). Overlapping, not relaxed: the pair search does not care.
pub fn random_configuration(n: usize, seed: u64) -> (PeriodicBox, Vec<Vec2>, Vec<Real>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let radii = generate::lognormal_radii(n, CV, &mut rng).expect("log-normal radii");
    let area: Real = radii.iter().map(|r| std::f64::consts::PI * r * r).sum();
    let side = (area / 0.85).sqrt();
    let bx = PeriodicBox::new(side, side).expect("box");
    let positions = (0..n)
        .map(|_| Vec2::new(rng.random::<Real>() * side, rng.random::<Real>() * side))
        .collect();
    (bx, positions, radii)
}

/// The configuration with its bubbles renumbered in row-major order of square cells of side
/// about `side`: spatial neighbours become near neighbours in memory. (Generated and relaxed
/// foams number their bubbles in random spatial order.)
pub fn sorted_by_cell(
    bx: &PeriodicBox,
    positions: &[Vec2],
    radii: &[Real],
    side: Real,
) -> (Vec<Vec2>, Vec<Real>) {
    let order = mwfoam::grid::cell_order(bx, positions, side);
    (
        order.iter().map(|&i| positions[i as usize]).collect(),
        order.iter().map(|&i| radii[i as usize]).collect(),
    )
}

/// `foam` with every centre moved by a uniform random vector in [−a, a]² (fixed seed).
pub fn perturbed(foam: &Foam, amplitude: Real, seed: u64) -> Foam {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let positions: Vec<Vec2> = foam
        .positions()
        .iter()
        .map(|p| {
            *p + amplitude
                * Vec2::new(
                    rng.random::<Real>() * 2.0 - 1.0,
                    rng.random::<Real>() * 2.0 - 1.0,
                )
        })
        .collect();
    let mut f = foam.clone();
    f.set_positions(&positions);
    f
}

/// How a prepared state was made (printed to stderr and quoted in BENCHMARKS.md).
#[derive(Debug, Clone)]
pub struct Prepared {
    pub foam: Foam,
    pub description: String,
}

type Cache = Mutex<HashMap<String, Arc<Prepared>>>;

fn cache() -> &'static Cache {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

fn disk_path(key: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("MWFOAM_BENCH_CACHE")?;
    Some(PathBuf::from(dir).join(format!("{key}.json")))
}

/// Build (or fetch from the in-process cache, or from the disk cache if `persist`) the state
/// named `key`.
fn prepared(key: &str, persist: bool, build: impl FnOnce() -> (Foam, String)) -> Arc<Prepared> {
    if let Some(p) = cache().lock().unwrap().get(key) {
        return p.clone();
    }
    let path = disk_path(key).filter(|_| persist);
    let from_disk = path.as_ref().filter(|p| p.exists()).and_then(|p| {
        let state = mwfoam::io::state::read_state(p).ok()?;
        Some(Prepared {
            foam: state.foam,
            description: format!("{key}: read from {}", p.display()),
        })
    });
    let p = Arc::new(from_disk.unwrap_or_else(|| {
        let t = Instant::now();
        let (foam, what) = build();
        let description = format!(
            "{key}: {what}; built in {:.1} s (with any state it starts from)",
            t.elapsed().as_secs_f64()
        );
        if let Some(path) = &path {
            if let Some(dir) = path.parent() {
                let _ = std::fs::create_dir_all(dir);
            }
            let record = mwfoam::io::state::StateRecord::new(
                &foam,
                None,
                &SolverParams::default(),
                Some(SEED),
                Some(description.clone()),
            );
            if let Err(e) = mwfoam::io::state::write_state(path, &record) {
                eprintln!("bench cache: could not write {}: {e}", path.display());
            }
        }
        Prepared { foam, description }
    }));
    eprintln!("[prepared] {}", p.description);
    cache().lock().unwrap().insert(key.to_string(), p.clone());
    p
}

/// The unjammed random foam of `n` bubbles at φ = 0.25 (`generate::random_unjammed`).
pub fn unjammed(n: usize) -> Arc<Prepared> {
    prepared(
        &format!("unjammed-n{n}-cv{CV}-phi{PHI_UNJAMMED}-seed{SEED}"),
        true,
        || {
            let foam = generate::random_unjammed(n, CV, PHI_UNJAMMED, SEED).expect("unjammed foam");
            (
                foam,
                format!("random_unjammed({n}, {CV}, {PHI_UNJAMMED}, {SEED})"),
            )
        },
    )
}

/// Liquid-fraction step of the compression from the unjammed start to a jammed state.
pub const COMPRESSION_STEP: Real = 0.01;

/// A jammed state: the unjammed foam at φ = 0.25 compressed affinely in steps of 0.01 down
/// to `phi`, relaxed with the default scheme and default parameters (1e-4 γ) after every
/// step; each state of the ladder is cached, so `jammed(n, 0.13)` starts from
/// `jammed(n, 0.14)`. (A single jump from 0.25 to 0.14 starts beyond the Morse–Witten
/// validity limit for N ≥ 1000.) `phi` is rounded to 0.001.
pub fn jammed(n: usize, phi: Real) -> Arc<Prepared> {
    let milli = (phi * 1000.0).round() as i64;
    let start = (PHI_UNJAMMED * 1000.0).round() as i64;
    let step = (COMPRESSION_STEP * 1000.0).round() as i64;
    if milli >= start {
        return unjammed(n);
    }
    let phi = milli as Real / 1000.0;
    prepared(
        &format!("jammed-n{n}-cv{CV}-phi{phi:.3}-seed{SEED}"),
        true,
        || {
            let previous = jammed(n, ((milli + step).min(start)) as Real / 1000.0);
            let mut foam = previous.foam.clone();
            let from = foam.liquid_fraction();
            foam.set_liquid_fraction(phi).expect("liquid fraction");
            let r = solver::relax(&mut foam, &SolverParams::default());
            if !r.converged {
                eprintln!(
                    "[prepared] warning: N = {n}, φ = {phi:.3}: {}",
                    describe(&r)
                );
            }
            (
                foam,
                format!(
                    "random_unjammed({n}, {CV}, {PHI_UNJAMMED}, {SEED}) compressed by \
                 {COMPRESSION_STEP} per step, fire relaxation per step; this step \
                 φ = {from:.3} -> {phi:.3}: {}",
                    describe(&r)
                ),
            )
        },
    )
}

/// The hexagonal lattice of exactly `n` bubbles at `phi`: `rows` the even divisor of `n`
/// that makes the box closest to square (Ly / Lx = rows √3/2 / cols), `cols = n / rows`.
pub fn hexagonal(n: usize, phi: Real) -> Foam {
    let aspect = |rows: usize| {
        (rows as Real * 3f64.sqrt() / 2.0 / (n / rows) as Real)
            .ln()
            .abs()
    };
    let rows = (2..=n / 2)
        .step_by(2)
        .filter(|&r| n.is_multiple_of(r))
        .min_by(|&a, &b| aspect(a).total_cmp(&aspect(b)))
        .expect("n must have an even divisor ≥ 2 with n / divisor ≥ 2");
    generate::hexagonal(n / rows, rows, phi).expect("hexagonal foam")
}

/// KKT tolerance (R0) of the force solve that equilibrates the hexagonal workloads.
pub const HEX_SOLVE_TOLERANCE: Real = 1e-6;

/// The hexagonal lattice of `n` bubbles at `phi` with its equilibrium contact network: the
/// perfect lattice is in force balance by symmetry, so one force solve at fixed centres
/// (`ForceSolver`, KKT tolerance [`HEX_SOLVE_TOLERANCE`]) gives its equilibrium — the large-N
/// stand-in for a disordered jammed state. (Not `relax`: at this commit its first, tight
/// force solve does not converge for N = 10^6; see BENCHMARKS.md.)
pub fn hexagonal_equilibrium(n: usize, phi: Real) -> Arc<Prepared> {
    // Cheap to build (one force solve): never written to the disk cache.
    prepared(&format!("hexagonal-n{n}-phi{phi}"), false, || {
        let foam = hexagonal(n, phi);
        let (bx, pos, radii) = (*foam.periodic_box(), foam.positions(), foam.radii());
        let mut pairs = Vec::new();
        // Undeformed disks: the candidates are the overlapping pairs plus a small skin.
        CellGrid::new().candidate_pairs(&bx, pos, radii, 0.02, &mut pairs);
        let mut cs = ContactStore::new();
        for p in &pairs {
            cs.push(p.i, p.j, p.shift, 0.0);
        }
        cs.refresh_geometry(&bx, pos);
        cs.index(foam.len());
        let settings = ForceSolveSettings {
            tolerance: HEX_SOLVE_TOLERANCE,
            ..ForceSolveSettings::default()
        };
        let mut solver = ForceSolver::new();
        solver.prepare(&cs, radii);
        let stats = solver
            .solve(&mut cs, &settings)
            .expect("force solve of the hexagonal lattice");
        cs.retain(|cs, c| cs.force[c] > 0.0);
        let m = cs.len();
        let foam = Foam::with_contacts(bx, foam.bubbles().clone(), cs).expect("hexagonal foam");
        let net = foam
            .net_forces()
            .iter()
            .map(|f| f.length())
            .fold(0.0, Real::max);
        (
            foam,
            format!(
                "hexagonal lattice of {n} bubbles at φ = {phi}, one force solve ({} Newton / {} \
                 CG iterations, KKT residual {:.1e}): {m} contacts, max net force {net:.1e}",
                stats.newton_iterations, stats.cg_iterations, stats.residual
            ),
        )
    })
}

/// One line about a solve, for stderr.
pub fn describe(report: &SolveReport) -> String {
    format!(
        "{}: {} after {} iterations, max net force {:.3e}",
        report.scheme, report.stop, report.iterations, report.max_net_force
    )
}
