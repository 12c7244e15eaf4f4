//! Errors, the recorded command line, clean stops (signals and the wall-time limit wired to
//! the library's stop token), progress lines of long relaxations, thread pools and small file
//! helpers.

use mwfoam::io::IoError;
use mwfoam::solver::{Control, Progress, SolverParams};
pub use mwfoam::study::StopCause;
use mwfoam::study::{self, StudyError};
use std::fmt;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

/// Why a command failed. Displays as one sentence naming the problem.
#[derive(Debug)]
pub enum CliError {
    /// A file could not be read or written (the message names file, line, value).
    Io(IoError),
    /// Bad input or settings (exit code 1).
    Input(String),
    /// The run stopped cleanly before its end (a signal or `--max-walltime`): everything
    /// finished is on disk and a rerun resumes. `message` says what was finished and how to
    /// resume (empty until the command fills it in).
    Stopped { cause: StopCause, message: String },
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Io(_) | CliError::Input(_) => 1,
            CliError::Stopped { cause, .. } => cause.exit_code(),
        }
    }
}

/// How long a first SIGINT/SIGTERM waits for a loop that polls a [`Stop`] to see it before
/// the process exits at once.
pub const SIGNAL_GRACE: Duration = Duration::from_secs(1);

/// The process's signal state, shared by the handlers (installed once by
/// [`install_signal_handlers`]) and the watchdog of [`Stop::install`].
struct Signals {
    /// The signal received (0: none).
    received: Arc<AtomicUsize>,
    /// While true, the next SIGINT/SIGTERM ends the process at once (exit 128 + signal):
    /// true until a command that polls a [`Stop`] starts ([`Stop::install`]), and again
    /// after the first signal, so that a second one always ends the process.
    exit_now: Arc<AtomicBool>,
}

static SIGNALS: OnceLock<Signals> = OnceLock::new();

/// Install the handlers of SIGINT and SIGTERM, once, before any command runs. The one signal
/// design of the binary:
///
/// - in a command without a loop that can stop cleanly (`generate` except `--packed`,
///   `merge`, `analyse`, `render`, `hexagonal`, `two-bubble`, `bench`) the first signal ends
///   the process at once, with exit code 130 (SIGINT) or 143 (SIGTERM);
/// - in one with such a loop (`relax`, `sweep`, `ensemble`, `demo`, `generate --packed`, which
///   call [`Stop::install`]) the first signal fires the library's stop token, which the loop
///   polls, so the work in progress stops cleanly; if no loop has seen it within
///   [`SIGNAL_GRACE`] (the process is reading input, starting threads, writing or
///   analysing), the process exits then;
/// - a second signal always ends the process at once.
///
/// An exit at once leaves every output whole: each is written to a temporary file and renamed
/// ([`mwfoam::io::write_atomic`]), so at most a `*.tmp` file of the write in progress remains.
pub fn install_signal_handlers() -> Result<(), CliError> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    static INSTALLED: AtomicBool = AtomicBool::new(false);
    let signals = SIGNALS.get_or_init(|| Signals {
        received: Arc::new(AtomicUsize::new(0)),
        exit_now: Arc::new(AtomicBool::new(true)),
    });
    if INSTALLED.swap(true, Ordering::SeqCst) {
        return Ok(());
    }
    for sig in [SIGINT, SIGTERM] {
        // Order matters: the shutdown action runs first, so that the signal that sets
        // `exit_now` (the first one) does not exit by it.
        let registered = signal_hook::flag::register_conditional_shutdown(
            sig,
            128 + sig,
            Arc::clone(&signals.exit_now),
        )
        .and_then(|_| signal_hook::flag::register(sig, Arc::clone(&signals.exit_now)))
        .and_then(|_| {
            signal_hook::flag::register_usize(sig, Arc::clone(&signals.received), sig as usize)
        });
        registered.map_err(|e| {
            CliError::Input(format!("cannot install the handler of signal {sig}: {e}"))
        })?;
    }
    Ok(())
}

/// Ends the process [`SIGNAL_GRACE`] after a first signal that no loop has seen on `token`.
fn watchdog(signals: &'static Signals, token: study::Stop) {
    let tick = Duration::from_millis(50);
    let sig = loop {
        match signals.received.load(Ordering::SeqCst) {
            0 => std::thread::sleep(tick),
            s => break s,
        }
    };
    let start = Instant::now();
    while start.elapsed() < SIGNAL_GRACE {
        if token.seen() {
            return;
        }
        std::thread::sleep(tick);
    }
    log_line(format_args!(
        "mwfoam: signal {sig} outside a loop that can stop cleanly: exiting at once (every \
         file already written is whole; rerun the same command to resume)"
    ));
    signal_hook::low_level::exit(128 + sig as i32);
}

/// When to stop starting new work: after SIGINT or SIGTERM, or past a wall-time limit: the
/// library's stop token ([`mwfoam::study::Stop`]) with the signals wired to it.
///
/// The loops of `relax`, `sweep`, `ensemble` and `generate --packed` poll the token before
/// every iteration and step, so the step in progress (and the atomic writes) finish; see
/// [`install_signal_handlers`] for what happens when no loop polls within a second, and on
/// a second signal.
#[derive(Debug, Clone)]
pub struct Stop {
    token: study::Stop,
}

impl Stop {
    /// Stop at the first SIGINT or SIGTERM (handlers installed by
    /// [`install_signal_handlers`]) and at the wall-time `limit` from now (if any). Called once
    /// per process, by the command that polls it.
    pub fn install(limit: Option<Duration>) -> Result<Self, CliError> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        install_signal_handlers()?;
        let signals = SIGNALS.get().expect("handlers installed");
        let token = limit.map_or_else(study::Stop::new, study::Stop::with_walltime);
        for (sig, cause) in [
            (SIGINT, StopCause::Interrupt),
            (SIGTERM, StopCause::Terminate),
        ] {
            let (flag, value) = token.handler_flag(cause).expect("a signal's cause");
            signal_hook::flag::register_usize(sig, flag, value).map_err(|e| {
                CliError::Input(format!("cannot install the handler of signal {sig}: {e}"))
            })?;
        }
        let watched = token.clone();
        std::thread::Builder::new()
            .name("signal-watchdog".into())
            .spawn(move || watchdog(signals, watched))
            .map_err(|e| CliError::Input(format!("cannot start the signal watchdog: {e}")))?;
        match signals.received.load(Ordering::SeqCst) {
            // A signal before this point: the token fires at once (and the process still
            // exits at a second one).
            0 => signals.exit_now.store(false, Ordering::SeqCst),
            s if s == SIGTERM as usize => token.terminate(),
            _ => token.interrupt(),
        }
        Ok(Self { token })
    }

    /// Why the run must stop now, if it must.
    pub fn cause(&self) -> Option<StopCause> {
        self.token.cause()
    }

    /// The library's token, for the study functions.
    pub fn token(&self) -> &study::Stop {
        &self.token
    }
}

/// A wall-time limit: seconds as a plain number (`90`, `1.5`), or numbers with units `s`,
/// `m`, `h`, `d`, also combined (`90s`, `30m`, `2h`, `1h30m`).
pub fn parse_duration(s: &str) -> Result<Duration, String> {
    let t = s.trim();
    let bad = || {
        format!(
            "{s:?} is not a duration: give seconds (90, 1.5) or a number with a unit s, m, h or d (90s, 30m, 2h, 1h30m)"
        )
    };
    if t.is_empty() {
        return Err(bad());
    }
    let mut total = 0.0;
    let mut rest = t;
    while !rest.is_empty() {
        let end = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(rest.len());
        let (num, tail) = rest.split_at(end);
        let v: f64 = num.parse().map_err(|_| bad())?;
        let unit_end = tail
            .find(|c: char| c.is_ascii_digit() || c == '.')
            .unwrap_or(tail.len());
        let (unit, next) = tail.split_at(unit_end);
        let scale = match unit.trim() {
            "" if next.is_empty() && rest.len() == t.len() => 1.0,
            "s" | "sec" => 1.0,
            "m" | "min" => 60.0,
            "h" => 3600.0,
            "d" => 86400.0,
            _ => return Err(bad()),
        };
        total += v * scale;
        rest = next;
    }
    Duration::try_from_secs_f64(total).map_err(|_| bad())
}

impl CliError {
    /// An input error prefixed with the file it concerns (other errors name their file).
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            CliError::Input(s) => CliError::Input(format!("{}: {s}", path.display())),
            e => e,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Io(e) => write!(f, "{e}"),
            CliError::Input(s) => f.write_str(s),
            CliError::Stopped { cause, message } if message.is_empty() => write!(f, "{cause}"),
            CliError::Stopped { cause, message } => write!(f, "{cause}: {message}"),
        }
    }
}

impl From<IoError> for CliError {
    fn from(e: IoError) -> Self {
        CliError::Io(e)
    }
}

impl From<StudyError> for CliError {
    fn from(e: StudyError) -> Self {
        match e {
            StudyError::Io(e) => CliError::Io(e),
            StudyError::Invalid(s) => CliError::Input(s),
            StudyError::Stopped(cause) => CliError::Stopped {
                cause,
                message: String::new(),
            },
        }
    }
}

/// A difference of liquid fractions as text without rounding noise (`0.01`, not
/// `0.009999999999999981`): 12 significant decimals, trailing zeros dropped.
pub fn round_text(x: f64) -> String {
    let t = format!("{:.12}", x);
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// `s` on one line: line breaks and runs of whitespace become single spaces.
pub fn single_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A clap parse error as one line: its message paragraphs (without the usage block and the
/// "for more information" line) joined, then a pointer to `--help`.
pub fn one_line_clap_error(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let parts: Vec<String> = text
        .split("\n\n")
        .map(single_line)
        .filter(|p| !p.is_empty() && !p.starts_with("Usage:") && !p.starts_with("For more"))
        .collect();
    format!("{} (see --help)", parts.join("; "))
}

/// The command line of this process, as a shell would read it back (`mwfoam` first).
pub fn command_line() -> String {
    let mut words = vec!["mwfoam".to_string()];
    words.extend(std::env::args().skip(1).map(|a| shell_quote(&a)));
    words.join(" ")
}

/// [`command_line`] without the options that do not change any result (`--threads`,
/// `--max-walltime`): what a state file records as the command that made it, so that a run
/// resumed with other such options writes the same bytes.
pub fn reproducible_command_line() -> String {
    let mut words = vec!["mwfoam".to_string()];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if RUN_OPTIONS.contains(&a.as_str()) {
            args.next();
            continue;
        }
        if RUN_OPTIONS.iter().any(|o| a.starts_with(&format!("{o}="))) {
            continue;
        }
        words.push(shell_quote(&a));
    }
    words.join(" ")
}

/// Options that change how a run is carried out but not what it computes.
const RUN_OPTIONS: [&str; 2] = ["--threads", "--max-walltime"];

/// The sentence a run stopped by `cause` ends with: how to carry on.
pub fn resume_hint(cause: StopCause) -> String {
    let limit = match cause {
        StopCause::Walltime(_) => " (it goes on for another --max-walltime)",
        _ => "",
    };
    format!(
        "rerun the same command to resume{limit}: {}",
        command_line()
    )
}

fn shell_quote(a: &str) -> String {
    let plain = !a.is_empty()
        && a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', r"'\''"))
    }
}

/// Seconds between two progress lines of one long relaxation (the first after as long).
const PROGRESS_EVERY_S: f64 = 15.0;

/// Watches one relaxation: stops it as soon as `stop` fires, and, if `label` is given,
/// prints a progress line to stderr every [`PROGRESS_EVERY_S`] seconds while it runs.
pub struct Watch<'a> {
    label: Option<String>,
    stop: Option<&'a Stop>,
    start: Instant,
    next_line_s: f64,
    tolerance: f64,
    /// What the iterations are and the unit of the force, for the progress line.
    steps: &'static str,
    unit: &'static str,
}

impl<'a> Watch<'a> {
    /// A relaxation by `params`: iterations, net force in γ against its tolerance.
    pub fn new(label: Option<String>, stop: Option<&'a Stop>, params: &SolverParams) -> Self {
        Self {
            label,
            stop,
            start: Instant::now(),
            next_line_s: PROGRESS_EVERY_S,
            tolerance: params.tolerances.net_force,
            steps: "iterations",
            unit: " γ",
        }
    }

    /// A soft-disk minimisation (`generate --packed`): FIRE steps, the soft-disk net force
    /// (units of the pair energy) against `tolerance`.
    pub fn soft_disks(label: String, stop: &'a Stop, tolerance: f64) -> Self {
        Self {
            label: Some(label),
            stop: Some(stop),
            start: Instant::now(),
            next_line_s: PROGRESS_EVERY_S,
            tolerance,
            steps: "soft-disk FIRE steps",
            unit: "",
        }
    }

    pub fn observe(&mut self, p: &Progress) -> Control {
        if self.stop.and_then(Stop::cause).is_some() {
            return Control::Stop;
        }
        if let Some(label) = &self.label {
            let t = self.start.elapsed().as_secs_f64();
            if t >= self.next_line_s {
                self.next_line_s = t + PROGRESS_EVERY_S;
                let at = p
                    .phi
                    .map(|phi| format!(" at φ = {phi}"))
                    .unwrap_or_default();
                let state = if p.max_net_force.is_finite() {
                    format!(
                        "max net force {:.3e}{} (tolerance {:.1e})",
                        p.max_net_force, self.unit, self.tolerance
                    )
                } else {
                    "pushing overlapping disks apart (the start is beyond the validity limit \
                     of eq. 10)"
                        .to_string()
                };
                log!(
                    "{label}: {} {}{at}, {state}, {t:.0} s",
                    p.iterations,
                    self.steps
                );
            }
        }
        Control::Continue
    }
}

/// A rayon pool with `threads` workers (if None, rayon's default: every core). More threads than the cores this
/// process may use (`std::thread::available_parallelism`, which counts CPU affinity and
/// cgroup quotas) are clamped to the cores, with a note on stderr: extra threads cannot make
/// a run faster, only slower to start and to stop, and results never depend on the number.
/// `--threads 0` is refused by the command line ([`crate::limits::threads`]).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = match threads {
        Some(t) if t > cores => {
            log!("mwfoam: note: --threads {t}: this machine gives the process {cores} cores; using {cores} threads");
            cores
        }
        Some(t) => t.max(1),
        // rayon's default: RAYON_NUM_THREADS if set, else every core.
        None => 0,
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(workers)
        .build()
        .map_err(|e| CliError::Input(format!("cannot start the thread pool: {e}")))
}

/// Create `dir` (and parents) if needed.
pub fn ensure_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        CliError::Input(format!(
            "{}: cannot create the output directory: {e}",
            dir.display()
        ))
    })
}

/// Write one line to stderr. Errors are ignored: with stderr a pipe whose reader has gone
/// (`mwfoam … 2>&1 | head`: EPIPE, since Rust ignores SIGPIPE), a full disk or a closed
/// descriptor there is nowhere left to report them, and a lost log line must never stop or
/// crash the computation (data files are written and checked separately, by `mwfoam::io`).
pub fn log_line(args: fmt::Arguments) {
    use std::io::Write;
    let mut line = args.to_string();
    line.push('\n');
    let _ = std::io::stderr().lock().write_all(line.as_bytes());
}

/// Print the readers' warnings on stderr.
pub fn print_warnings(warnings: &[String]) {
    for w in warnings {
        log!("mwfoam: warning: {}", single_line(w));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_read_with_and_without_units() {
        let secs = |s: &str| parse_duration(s).unwrap().as_secs_f64();
        assert_eq!(secs("90"), 90.0);
        assert_eq!(secs("1.5"), 1.5);
        assert_eq!(secs("0"), 0.0);
        assert_eq!(secs("90s"), 90.0);
        assert_eq!(secs("30m"), 1800.0);
        assert_eq!(secs("2h"), 7200.0);
        assert_eq!(secs("1h30m"), 5400.0);
        assert_eq!(secs("1d"), 86400.0);
        assert_eq!(secs(" 45 s "), 45.0);
        for bad in ["", "x", "-5", "5 parsecs", "1h30", "inf", "1e3"] {
            assert!(parse_duration(bad).is_err(), "{bad:?} was accepted");
        }
    }

    #[test]
    fn a_stop_without_signal_or_limit_never_fires_and_its_token_is_shared() {
        let s = Stop {
            token: study::Stop::new(),
        };
        assert_eq!(s.cause(), None);
        s.clone().token().terminate();
        assert_eq!(s.cause(), Some(StopCause::Terminate));
        assert_eq!(
            s.cause().unwrap().exit_code(),
            mwfoam::study::stop::EXIT_SIGTERM
        );
    }
}
