//! Cooperative stop of a study: a token the caller fires (a signal handler, a GUI button,
//! Python's Ctrl-C) or that fires itself past a wall-time limit. The study loops poll it
//! before every step and the relaxation in progress polls it every iteration.

use std::fmt;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Why a study stopped before its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCause {
    /// An interrupt: SIGINT (Ctrl-C) or [`Stop::interrupt`].
    Interrupt,
    /// A request to terminate: SIGTERM (`kill`, a batch system ending the job) or
    /// [`Stop::terminate`].
    Terminate,
    /// The wall-time limit of [`Stop::with_walltime`] was reached.
    Walltime(Duration),
}

/// Exit code of a program stopped by SIGINT (128 + 2, as a shell reports a process killed by it).
pub const EXIT_SIGINT: u8 = 130;
/// Exit code of a program stopped by SIGTERM (128 + 15).
pub const EXIT_SIGTERM: u8 = 143;
/// Exit code of a program stopped at its wall-time limit (as `timeout(1)` exits).
pub const EXIT_WALLTIME: u8 = 124;

impl StopCause {
    /// The exit code a command-line program stopped this way ends with: [`EXIT_SIGINT`],
    /// [`EXIT_SIGTERM`] or [`EXIT_WALLTIME`].
    pub fn exit_code(&self) -> u8 {
        match self {
            StopCause::Interrupt => EXIT_SIGINT,
            StopCause::Terminate => EXIT_SIGTERM,
            StopCause::Walltime(_) => EXIT_WALLTIME,
        }
    }
}

/// The text the study files record (`"stopped"` of sweep.json and ensemble.json).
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

/// Flag values of [`Stop`]'s cause (0: none).
const INTERRUPTED: usize = 1;
const TERMINATED: usize = 2;

/// When to stop starting new work: once [`Stop::interrupt`] or [`Stop::terminate`] was
/// called (from any thread, or a signal handler through [`Stop::handler_flag`]), or past a
/// wall-time limit. Clones share the flag.
#[derive(Debug, Clone, Default)]
pub struct Stop {
    flag: Arc<AtomicUsize>,
    deadline: Option<(Instant, Duration)>,
}

impl Stop {
    /// A token that stops only when asked to.
    pub fn new() -> Self {
        Self::default()
    }

    /// A token that also stops once `limit` has passed from now.
    pub fn with_walltime(limit: Duration) -> Self {
        Self {
            deadline: Some((Instant::now(), limit)),
            ..Self::default()
        }
    }

    /// Stop as after SIGINT (Ctrl-C).
    pub fn interrupt(&self) {
        self.flag.store(INTERRUPTED, Ordering::SeqCst);
    }

    /// Stop as after SIGTERM.
    pub fn terminate(&self) {
        self.flag.store(TERMINATED, Ordering::SeqCst);
    }

    /// The atomic and the value that a signal handler (which may only store to an atomic,
    /// e.g. `signal_hook::flag::register_usize`) stores to stop this token with `cause`;
    /// None for [`StopCause::Walltime`], which only the clock fires.
    pub fn handler_flag(&self, cause: StopCause) -> Option<(Arc<AtomicUsize>, usize)> {
        let value = match cause {
            StopCause::Interrupt => INTERRUPTED,
            StopCause::Terminate => TERMINATED,
            StopCause::Walltime(_) => return None,
        };
        Some((Arc::clone(&self.flag), value))
    }

    /// Why the study must stop now, if it must (a request before the wall-time limit).
    pub fn cause(&self) -> Option<StopCause> {
        match self.flag.load(Ordering::SeqCst) {
            0 => {}
            TERMINATED => return Some(StopCause::Terminate),
            _ => return Some(StopCause::Interrupt),
        }
        match self.deadline {
            Some((start, limit)) if start.elapsed() >= limit => Some(StopCause::Walltime(limit)),
            _ => None,
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_fires_when_asked_or_past_its_limit() {
        assert_eq!(Stop::new().cause(), None);
        let s = Stop::with_walltime(Duration::ZERO);
        assert_eq!(s.cause(), Some(StopCause::Walltime(Duration::ZERO)));
        assert_eq!(s.cause().unwrap().exit_code(), EXIT_WALLTIME);
        let s = Stop::new();
        let c = s.clone();
        c.terminate();
        assert_eq!(s.cause(), Some(StopCause::Terminate));
        s.interrupt();
        assert_eq!(c.cause(), Some(StopCause::Interrupt));
        let (flag, v) = Stop::new().handler_flag(StopCause::Terminate).unwrap();
        assert_eq!(v, TERMINATED);
        assert_eq!(flag.load(Ordering::SeqCst), 0);
        assert!(s
            .handler_flag(StopCause::Walltime(Duration::ZERO))
            .is_none());
    }

    #[test]
    fn durations_print_as_people_write_them() {
        assert_eq!(fmt_duration(Duration::from_secs(90)), "1 min 30 s");
        assert_eq!(fmt_duration(Duration::from_secs(7200)), "2 h");
        assert_eq!(fmt_duration(Duration::from_millis(1500)), "1.5 s");
    }
}
