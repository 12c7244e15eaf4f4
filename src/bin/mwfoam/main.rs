//! `mwfoam`: the command-line tool over the Morse–Witten engine.
//!
//! The commands: `generate`, `relax`, `sweep`, `ensemble`, `merge`, `analyse`, `render`,
//! `hexagonal`, `two-bubble`, `demo` and `bench`, each a short composition of library calls.
//! Logs and progress go to stderr, data to files (written atomically through `mwfoam::io`).
//! Errors end the process with a non-zero exit code and one line on stderr naming the
//! problem: 1 for bad input or a failed run, 2 for a bad command line. A `sweep`, `ensemble` or `demo` stopped cleanly (everything finished
//! is on disk, a rerun resumes) ends with one line saying what was finished and how to resume,
//! and exit code 130 (SIGINT), 143 (SIGTERM) or 124 (`--max-walltime`): see [`util::Stop`].

/// A line on stderr, as `eprintln!` writes it, except that a closed or full stderr (a log
/// pipe whose reader went away, EPIPE) loses the line instead of stopping the run: every log
/// and progress line of the binary goes through [`util::log_line`].
macro_rules! log {
    ($($arg:tt)*) => {
        $crate::util::log_line(format_args!($($arg)*))
    };
}

mod analyse;
mod bench;
mod cli;
mod demo;
mod ensemble;
mod figures;
mod generate;
mod limits;
mod lock;
mod merge;
mod sweep;
mod util;

use clap::error::ErrorKind;
use clap::Parser;
use cli::{Cli, Command};
use std::process::ExitCode;

fn main() -> ExitCode {
    if let Err(e) = util::install_signal_handlers() {
        log!("mwfoam: error: {e}");
        return ExitCode::from(1);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => match e.kind() {
            ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
            _ => {
                log!("mwfoam: {}", util::one_line_clap_error(&e));
                return ExitCode::from(2);
            }
        },
    };
    if let Err(e) = cli.command.check() {
        log!("mwfoam: error: {e} (see --help)");
        return ExitCode::from(2);
    }
    let lock = match prepare_output(&cli.command) {
        Ok(lock) => lock,
        Err(e) => {
            log!("mwfoam: error: {}", util::single_line(&e.to_string()));
            return ExitCode::from(e.exit_code());
        }
    };
    let result = match cli.command {
        Command::Generate(a) => generate::run(&a),
        Command::Relax(a) => sweep::run_relax(&a),
        Command::Sweep(a) => sweep::run_sweep_command(&a),
        Command::Ensemble(a) => ensemble::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Analyse(a) => analyse::run(&a),
        Command::Render(a) => figures::run_render(&a),
        Command::Hexagonal(a) => figures::run_hexagonal(&a),
        Command::TwoBubble(a) => figures::run_two_bubble(&a),
        Command::Demo(a) => demo::run(&a),
        Command::Bench(a) => bench::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(lock) = lock {
                lock.discard_if_unused();
            }
            let kind = match e {
                util::CliError::Stopped { .. } => "",
                _ => "error: ",
            };
            log!("mwfoam: {kind}{}", util::single_line(&e.to_string()));
            ExitCode::from(e.exit_code())
        }
    }
}

/// Before any work: lock the output directory of a command that has one (created if
/// needed, [`lock::DirLock`]); for a command that writes one file, create its directory and
/// check that the file can be written ([`mwfoam::io::output_target`], and a trial temporary
/// file beside it), so that no run computes a result it then cannot write.
fn prepare_output(command: &Command) -> Result<Option<lock::DirLock>, util::CliError> {
    let file = match command {
        Command::Sweep(a) => return lock::DirLock::acquire(&a.output).map(Some),
        Command::Ensemble(a) => return lock::DirLock::acquire(&a.output).map(Some),
        Command::Demo(a) => return lock::DirLock::acquire(&a.output).map(Some),
        Command::Merge(a) => return lock::DirLock::acquire(&a.output).map(Some),
        Command::Analyse(a) => return lock::DirLock::acquire(&a.output).map(Some),
        Command::Hexagonal(a) => return lock::DirLock::acquire(&a.output).map(Some),
        Command::TwoBubble(a) => return lock::DirLock::acquire(&a.output).map(Some),
        Command::Bench(a) => return lock::DirLock::acquire(&a.output).map(Some),
        Command::Generate(a) => &a.output,
        Command::Relax(a) => &a.output,
        Command::Render(a) => &a.output,
    };
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        util::ensure_dir(dir)?;
    }
    if let mwfoam::io::OutputTarget::Replace(target) = mwfoam::io::output_target(file)? {
        let trial = mwfoam::io::tmp_path(&target);
        let existed = trial.exists();
        std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(&trial)
            .map_err(|e| {
                util::CliError::Input(format!(
                    "{}: cannot write the output here: {e}",
                    file.display()
                ))
            })?;
        if !existed {
            let _ = std::fs::remove_file(&trial);
        }
    }
    Ok(None)
}
