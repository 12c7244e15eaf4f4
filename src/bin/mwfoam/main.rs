//! `mwfoam`: the command-line tool over the Morse–Witten engine.
//!
//! First cut of the command-line contract of issue 3: `generate`, `relax`, `sweep` and `demo`.
//! Logs and progress go to stderr, data to files (written atomically through `mwfoam::io`).
//! Errors end the process with a non-zero exit code and one line on stderr naming the
//! problem: 1 for bad input or a failed run, 2 for a bad command line or a feature that is
//! not implemented yet.

mod cli;
mod demo;
mod fit;
mod generate;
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
        Command::Demo(a) => demo::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mwfoam: error: {}", util::single_line(&e.to_string()));
            ExitCode::from(e.exit_code())
        }
    }
}
