//! `mwfoam`: the command-line tool over the Morse–Witten engine.
//!
//! The command-line contract of issue 3: `generate`, `relax`, `sweep`, `ensemble`, `merge`,
//! `analyse`, `render`, `hexagonal`, `two-bubble` and `demo`.
//! Logs and progress go to stderr, data to files (written atomically through `mwfoam::io`).
//! Errors end the process with a non-zero exit code and one line on stderr naming the
//! problem: 1 for bad input or a failed run, 2 for a bad command line. A `sweep`, `ensemble` or `demo` stopped cleanly (everything finished
//! is on disk, a rerun resumes) ends with one line saying what was finished and how to resume,
//! and exit code 130 (SIGINT), 143 (SIGTERM) or 124 (`--max-walltime`): see [`util::Stop`].

mod analyse;
mod cli;
mod demo;
mod ensemble;
mod figures;
mod generate;
mod merge;
mod sweep;
mod util;

use clap::error::ErrorKind;
use clap::Parser;
use cli::{Cli, Command};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => match e.kind() {
            ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
            _ => {
                eprintln!("mwfoam: {}", util::one_line_clap_error(&e));
                return ExitCode::from(2);
            }
        },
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
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let kind = match e {
                util::CliError::Stopped { .. } => "",
                _ => "error: ",
            };
            eprintln!("mwfoam: {kind}{}", util::single_line(&e.to_string()));
            ExitCode::from(e.exit_code())
        }
    }
}
