//! `mwfoam generate`: a random unjammed configuration, written as extended XYZ or a state.

use crate::cli::GenerateArgs;
use crate::util::{command_line, CliError};
use mwfoam::foam::Foam;
use mwfoam::generate::random_unjammed;
use mwfoam::io::{self, fmt_real, StateRecord};
use mwfoam::solver::SolverParams;
use std::path::Path;

pub fn run(a: &GenerateArgs) -> Result<(), CliError> {
    if a.jammed {
        return Err(CliError::NotImplemented(
            "--jammed (a hard-disk packing at the jamming point, O'Hern et al. 2003); generate \
             an unjammed foam with --phi instead"
                .into(),
        ));
    }
    if a.aspect != 1.0 {
        return Err(CliError::NotImplemented(format!(
            "--aspect {}: only square boxes (--aspect 1) are generated so far",
            a.aspect
        )));
    }
    if a.n < 2 {
        return Err(CliError::Input(format!(
            "--n {}: a foam needs at least 2 bubbles",
            a.n
        )));
    }
    let phi = a.phi.expect("clap requires --phi without --jammed");
    let foam = random_unjammed(a.n, a.polydispersity, phi, a.seed).map_err(|e| {
        CliError::Input(format!(
            "cannot generate {} bubbles at φ = {phi} with polydispersity {} (seed {}): {e}",
            a.n, a.polydispersity, a.seed
        ))
    })?;
    write_configuration(&a.output, &foam, a.seed, a.polydispersity, command_line())?;
    let bx = foam.periodic_box();
    let b = foam.bubbles();
    eprintln!(
        "generate: N = {}, box {:.4} × {:.4} R0, φ = {:.4}, polydispersity CV = {:.4} (paper's \
         formula sqrt(<R²>/<R>²) − 1 = {:.4}), seed {} → {}",
        foam.len(),
        bx.lx(),
        bx.ly(),
        foam.liquid_fraction(),
        b.polydispersity_cv(),
        b.polydispersity_paper(),
        a.seed,
        a.output.display()
    );
    Ok(())
}

/// Write a generated foam: a JSON state for `.json`, extended XYZ otherwise, recording the
/// generator, its settings, the seed and `command` (the command line that made it).
pub fn write_configuration(
    path: &Path,
    foam: &Foam,
    seed: u64,
    target_cv: f64,
    command: String,
) -> Result<(), CliError> {
    let is_json = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if is_json {
        let rec = StateRecord::new(
            foam,
            None,
            &SolverParams::default(),
            Some(seed),
            Some(command),
        );
        io::write_state(path, &rec)?;
    } else {
        let b = foam.bubbles();
        let extra = [
            ("generator", "random_unjammed".to_string()),
            ("radius_distribution", "lognormal".to_string()),
            ("polydispersity_target", fmt_real(target_cv)),
            ("polydispersity_cv", fmt_real(b.polydispersity_cv())),
            ("polydispersity_paper", fmt_real(b.polydispersity_paper())),
            ("seed", seed.to_string()),
            ("command", command),
        ];
        io::write_xyz(path, foam, &extra)?;
    }
    Ok(())
}
