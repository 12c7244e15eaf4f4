//! Errors, the recorded command line, clean stops (signals, wall-time limit), progress lines
//! of long relaxations, thread pools, settings comparison and small file helpers.

use mwfoam::io::IoError;
use mwfoam::solver::{Control, Progress, SolverParams};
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

/// Exit code of a run stopped by SIGINT (128 + 2, as a shell reports a process killed by it).
pub const EXIT_SIGINT: u8 = 130;
/// Exit code of a run stopped by SIGTERM (128 + 15).
pub const EXIT_SIGTERM: u8 = 143;
/// Exit code of a run stopped by `--max-walltime` (as `timeout(1)` exits).
pub const EXIT_WALLTIME: u8 = 124;

/// Why a run stopped before its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCause {
    /// SIGINT (Ctrl-C).
    Interrupt,
    /// SIGTERM (`kill`, a batch system ending the job).
    Terminate,
    /// The `--max-walltime` limit was reached.
    Walltime(Duration),
}

impl StopCause {
    pub fn exit_code(&self) -> u8 {
        match self {
            StopCause::Interrupt => EXIT_SIGINT,
            StopCause::Terminate => EXIT_SIGTERM,
            StopCause::Walltime(_) => EXIT_WALLTIME,
        }
    }
}

impl fmt::Display for StopCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopCause::Interrupt => f.write_str("stopped by SIGINT"),
            StopCause::Terminate => f.write_str("stopped by SIGTERM"),
            StopCause::Walltime(d) => write!(
                f,
                "stopped at the --max-walltime limit of {}",
                fmt_duration(*d)
            ),
        }
    }
}

/// How long a first SIGINT/SIGTERM waits for a loop that polls a [`Stop`] to see it before
/// the process exits at once.
pub const SIGNAL_GRACE: Duration = Duration::from_secs(1);

/// The process's signal state, shared by the handlers (installed once by
/// [`install_signal_handlers`]) and every [`Stop`].
struct Signals {
    /// The signal received (0: none).
    received: Arc<AtomicUsize>,
    /// While true, the next SIGINT/SIGTERM ends the process at once (exit 128 + signal):
    /// true until a command that polls a [`Stop`] starts ([`Stop::install`]), and again
    /// after the first signal, so that a second one always ends the process.
    exit_now: Arc<AtomicBool>,
    /// A loop has seen the signal through [`Stop::cause`] and is stopping cleanly.
    seen: Arc<AtomicBool>,
}

static SIGNALS: OnceLock<Signals> = OnceLock::new();

/// Install the handlers of SIGINT and SIGTERM, once, before any command runs. The one signal
/// design of the binary:
///
/// - in a command without a loop that can stop cleanly (`generate` except `--packed`,
///   `merge`, `analyse`, `render`, `hexagonal`, `two-bubble`) the first signal ends the
///   process at once, with exit code 130 (SIGINT) or 143 (SIGTERM);
/// - in one with such a loop (`relax`, `sweep`, `ensemble`, `demo`, `generate --packed`, which
///   call [`Stop::install`]) the first signal sets a flag that the loop polls, so the work in
///   progress stops cleanly; if no loop has seen it within [`SIGNAL_GRACE`] (the process is
///   reading input, starting threads, writing or analysing), the process exits then;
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
        seen: Arc::new(AtomicBool::new(false)),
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

/// Ends the process [`SIGNAL_GRACE`] after a first signal that no loop has seen.
fn watchdog(signals: &'static Signals) {
    let tick = Duration::from_millis(50);
    let sig = loop {
        match signals.received.load(Ordering::SeqCst) {
            0 => std::thread::sleep(tick),
            s => break s,
        }
    };
    let start = Instant::now();
    while start.elapsed() < SIGNAL_GRACE {
        if signals.seen.load(Ordering::SeqCst) {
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

/// When to stop starting new work: after SIGINT or SIGTERM, or past a wall-time limit.
///
/// [`Stop::install`] turns the first SIGINT or SIGTERM into a flag that the loops of `relax`,
/// `sweep`, `ensemble` and `generate --packed` poll before every iteration and step, so the
/// step in progress (and the atomic writes) finish; see [`install_signal_handlers`] for what
/// happens when no loop polls within a second, and on a second signal.
#[derive(Debug, Clone)]
pub struct Stop {
    /// The signal number received (0: none).
    signal: Arc<AtomicUsize>,
    /// Set when [`Stop::cause`] reports the signal (a loop is stopping cleanly).
    seen: Arc<AtomicBool>,
    deadline: Option<(Instant, Duration)>,
}

impl Stop {
    /// Never stops (no handlers, no limit).
    #[cfg(test)]
    pub fn never() -> Self {
        Self {
            signal: Arc::new(AtomicUsize::new(0)),
            seen: Arc::new(AtomicBool::new(false)),
            deadline: None,
        }
    }

    /// Stop at the first SIGINT or SIGTERM (polled; handlers installed by
    /// [`install_signal_handlers`]) and at the wall-time `limit` from now (if any).
    pub fn install(limit: Option<Duration>) -> Result<Self, CliError> {
        install_signal_handlers()?;
        let signals = SIGNALS.get().expect("handlers installed");
        static WATCHDOG: std::sync::Once = std::sync::Once::new();
        let mut spawned = Ok(());
        WATCHDOG.call_once(|| {
            spawned = std::thread::Builder::new()
                .name("signal-watchdog".into())
                .spawn(move || watchdog(signals))
                .map(|_| ());
        });
        spawned.map_err(|e| CliError::Input(format!("cannot start the signal watchdog: {e}")))?;
        if signals.received.load(Ordering::SeqCst) == 0 {
            signals.exit_now.store(false, Ordering::SeqCst);
        }
        Ok(Self {
            signal: Arc::clone(&signals.received),
            seen: Arc::clone(&signals.seen),
            deadline: limit.map(|d| (Instant::now(), d)),
        })
    }

    /// Why the run must stop now, if it must.
    pub fn cause(&self) -> Option<StopCause> {
        match self.signal.load(Ordering::SeqCst) {
            0 => {}
            s => {
                self.seen.store(true, Ordering::SeqCst);
                return Some(if s == signal_hook::consts::SIGTERM as usize {
                    StopCause::Terminate
                } else {
                    StopCause::Interrupt
                });
            }
        }
        match self.deadline {
            Some((start, limit)) if start.elapsed() >= limit => Some(StopCause::Walltime(limit)),
            _ => None,
        }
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

/// A duration as people write it: `90 s`, `30 min`, `2 h 15 min`.
pub fn fmt_duration(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s < 60.0 {
        return format!("{} s", (s * 1000.0).round() / 1000.0);
    }
    let whole = d.as_secs();
    let (h, m, sec) = (whole / 3600, (whole % 3600) / 60, whole % 60);
    let mut parts = Vec::new();
    if h > 0 {
        parts.push(format!("{h} h"));
    }
    if m > 0 {
        parts.push(format!("{m} min"));
    }
    if sec > 0 {
        parts.push(format!("{sec} s"));
    }
    parts.join(" ")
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

/// The 64-bit FNV-1a hash of `bytes` (a fingerprint of an input file, not a security hash).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The first key (in sorted order, recursing into objects) where two settings differ, as
/// "key = a vs b".
pub fn first_difference(a: &serde_json::Value, b: &serde_json::Value) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => {
                        if let Some(d) = first_difference(u, v) {
                            return Some(if d.starts_with('=') {
                                format!("{k} {d}")
                            } else {
                                format!("{k}.{d}")
                            });
                        }
                    }
                    (u, v) => return Some(format!("{k} = {} vs {}", short(u), short(v))),
                }
            }
            None
        }
        _ if a == b => None,
        _ => Some(format!("= {} vs {}", short(Some(a)), short(Some(b)))),
    }
}

fn short(v: Option<&serde_json::Value>) -> String {
    match v {
        None => "(absent)".into(),
        Some(v) => {
            let s = v.to_string();
            if s.chars().count() > 60 {
                format!("{}…", s.chars().take(60).collect::<String>())
            } else {
                s
            }
        }
    }
}

/// The refusal to resume into `dir`, which holds a `what` made with other settings.
pub fn different_settings(dir: &Path, what: &str, difference: &str) -> CliError {
    CliError::Input(format!(
        "{}: already holds {what} made with different settings ({difference}, there vs now); \
         use another -o DIR, or the same settings to resume",
        dir.display()
    ))
}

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
                log!(
                    "{label}: {} {}, max net force {:.3e}{} (tolerance {:.1e}), {t:.0} s",
                    p.iterations,
                    self.steps,
                    p.max_net_force,
                    self.unit,
                    self.tolerance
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

/// The `seed=` value of an extended XYZ comment line (line 2), if any (as `generate` writes).
pub fn xyz_seed(path: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    let comment = text.lines().nth(1)?;
    comment.split_whitespace().find_map(|w| {
        let (k, v) = w.split_once('=')?;
        if k.eq_ignore_ascii_case("seed") {
            v.trim_matches('"').parse().ok()
        } else {
            None
        }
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

/// A CSV table read back: header and rows of fields (RFC 4180 quoting, as
/// `mwfoam::io::csv_row` writes it; `#` comment lines before the header are skipped).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvText {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl CsvText {
    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

/// Parse CSV text; `what` names the file in errors.
pub fn parse_csv(text: &str, what: &str) -> Result<CsvText, CliError> {
    let mut records: Vec<Vec<String>> = Vec::new();
    let mut field = String::new();
    let mut record: Vec<String> = Vec::new();
    let mut quoted = false;
    let mut line = 1;
    let mut chars = text.chars().peekable();
    // Skip comment lines before the header.
    while chars.peek() == Some(&'#') {
        for c in chars.by_ref() {
            if c == '\n' {
                line += 1;
                break;
            }
        }
    }
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                '"' => quoted = false,
                '\n' => {
                    line += 1;
                    field.push(c);
                }
                _ => field.push(c),
            }
            continue;
        }
        match c {
            '"' if field.is_empty() => quoted = true,
            ',' => record.push(std::mem::take(&mut field)),
            '\r' => {}
            '\n' => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
                line += 1;
            }
            _ => field.push(c),
        }
    }
    if quoted {
        return Err(CliError::Input(format!(
            "{what}: unterminated quoted field at line {line}"
        )));
    }
    if !field.is_empty() || !record.is_empty() {
        record.push(field);
        records.push(record);
    }
    let mut it = records.into_iter();
    let header = it
        .next()
        .ok_or_else(|| CliError::Input(format!("{what}: empty CSV file (no header)")))?;
    let rows: Vec<Vec<String>> = it.collect();
    for (k, r) in rows.iter().enumerate() {
        if r.len() != header.len() {
            return Err(CliError::Input(format!(
                "{what}: row {} has {} fields, the header {}",
                k + 1,
                r.len(),
                header.len()
            )));
        }
    }
    Ok(CsvText { header, rows })
}

/// Read and parse a CSV file.
pub fn read_csv(path: &Path) -> Result<CsvText, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("{}: cannot read: {e}", path.display())))?;
    parse_csv(&text, &path.display().to_string())
}

/// Read and parse a JSON file.
pub fn read_json(path: &Path) -> Result<serde_json::Value, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("{}: cannot read: {e}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| CliError::Input(format!("{}: not valid JSON: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_quoted_fields() {
        let rows = [
            vec!["a".to_string(), "b, c".to_string(), "say \"x\"".to_string()],
            vec!["1".to_string(), String::new(), "2".to_string()],
        ];
        let mut t = mwfoam::io::CsvTable::new(&["h1", "h2", "h3"]);
        t.comments.push("settings".into());
        for r in &rows {
            t.push(r);
        }
        let back = parse_csv(&t.to_csv(), "test").unwrap();
        assert_eq!(back.header, vec!["h1", "h2", "h3"]);
        assert_eq!(back.rows, rows.to_vec());
        assert_eq!(back.column("h2"), Some(1));
        assert!(parse_csv("a,b\n1\n", "t").is_err());
        assert!(parse_csv("", "t").is_err());
    }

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
        assert_eq!(fmt_duration(Duration::from_secs(90)), "1 min 30 s");
        assert_eq!(fmt_duration(Duration::from_secs(7200)), "2 h");
        assert_eq!(fmt_duration(Duration::from_millis(1500)), "1.5 s");
    }

    #[test]
    fn fnv1a64_matches_the_reference_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn first_difference_names_the_key() {
        let a = serde_json::json!({"n": 1, "p": {"x": 1.0, "y": 2}, "z": [1, 2]});
        let b = serde_json::json!({"n": 1, "p": {"x": 1.5, "y": 2}, "z": [1, 2]});
        assert_eq!(first_difference(&a, &a), None);
        assert_eq!(first_difference(&a, &b).unwrap(), "p.x = 1.0 vs 1.5");
        let c = serde_json::json!({"n": 2});
        assert!(first_difference(&a, &c).unwrap().starts_with("n = 1 vs 2"));
    }

    #[test]
    fn a_stop_without_signal_or_limit_never_fires_and_a_zero_limit_fires_at_once() {
        assert_eq!(Stop::never().cause(), None);
        let s = Stop {
            deadline: Some((Instant::now(), Duration::ZERO)),
            ..Stop::never()
        };
        assert_eq!(s.cause(), Some(StopCause::Walltime(Duration::ZERO)));
        assert_eq!(s.cause().unwrap().exit_code(), EXIT_WALLTIME);
        let s = Stop::never();
        s.signal
            .store(signal_hook::consts::SIGTERM as usize, Ordering::SeqCst);
        assert_eq!(s.cause(), Some(StopCause::Terminate));
        s.signal
            .store(signal_hook::consts::SIGINT as usize, Ordering::SeqCst);
        assert_eq!(s.cause(), Some(StopCause::Interrupt));
    }
}
