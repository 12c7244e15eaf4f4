//! `mwfoam generate`: a random unjammed configuration, a packing at the jamming point, or a
//! soft-disk packing at a given φ, written as extended XYZ or a state.

use crate::cli::GenerateArgs;
use crate::util::{command_line, resume_hint, CliError, Stop, Watch};
use mwfoam::foam::Foam;
use mwfoam::generate::{
    jammed_packing, random_unjammed_in, soft_disk_packing_resumed, GenerateError, JammingProtocol,
    SoftDiskStop, PACKING_FORCE_TOLERANCE,
};
use mwfoam::io::{fmt_real, parse_xyz, parse_xyz_key};
use mwfoam::solver::Progress;
use mwfoam::study::files::write_generated;
use std::path::Path;
use std::time::Instant;

pub fn run(a: &GenerateArgs) -> Result<(), CliError> {
    if a.n < 2 {
        return Err(CliError::Input(format!(
            "--n {}: a foam needs at least 2 bubbles",
            a.n
        )));
    }
    if a.jammed {
        return run_jammed(a);
    }
    let phi = a.phi.expect("clap requires --phi without --jammed");
    if a.packed {
        return run_packed(a, phi);
    }
    let foam = random_unjammed_in(a.n, a.polydispersity, phi, a.aspect, a.seed).map_err(|e| {
        let hint = if matches!(e, GenerateError::Jammed(_)) {
            "; --packed makes a jammed start at this φ"
        } else {
            ""
        };
        CliError::Input(format!(
            "cannot generate {} bubbles at φ = {phi} with polydispersity {}, aspect {} (seed \
             {}): {e}{hint}",
            a.n, a.polydispersity, a.aspect, a.seed
        ))
    })?;
    write_generated(
        &a.output,
        &foam,
        a.seed,
        a.polydispersity,
        command_line(),
        vec![("generator", "random_unjammed".to_string())],
    )?;
    let bx = foam.periodic_box();
    let b = foam.bubbles();
    log!(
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

/// `--jammed`: the O'Hern et al. (2003) protocol with its default settings.
fn run_jammed(a: &GenerateArgs) -> Result<(), CliError> {
    let start = Instant::now();
    let protocol = JammingProtocol::default();
    let j = jammed_packing(a.n, a.polydispersity, a.aspect, a.seed, &protocol).map_err(|e| {
        CliError::Input(format!(
            "cannot generate a jammed packing of {} bubbles with polydispersity {}, aspect {} \
             (seed {}): {e}",
            a.n, a.polydispersity, a.aspect, a.seed
        ))
    })?;
    let s = &j.stats;
    let extra = vec![
        ("generator", "jammed_ohern2003".to_string()),
        ("packing_fraction", fmt_real(s.packing_fraction)),
        ("packing_unjammed", fmt_real(s.packing_unjammed)),
        (
            "soft_disk_energy_per_particle",
            fmt_real(s.energy_per_particle),
        ),
        ("soft_disk_contacts", s.contacts.to_string()),
        ("soft_disk_rattlers", s.rattlers.to_string()),
    ];
    write_generated(
        &a.output,
        &j.foam,
        a.seed,
        a.polydispersity,
        command_line(),
        extra,
    )?;
    let bx = j.foam.periodic_box();
    let b = j.foam.bubbles();
    let live = a.n - s.rattlers;
    log!(
        "generate --jammed: N = {}, box {:.4} × {:.4} R0, packing fraction φ_J = {:.7} (last \
         unjammed {:.7}), liquid fraction 1 − φ_J = {:.7}, soft-disk V/N = {:.2e}, {} contacts \
         ({} among {} non-rattlers, {} rattlers), polydispersity CV = {:.4} (paper's formula \
         {:.4}), {} compression steps, {} FIRE steps, {:.1} s, seed {} → {}",
        j.foam.len(),
        bx.lx(),
        bx.ly(),
        s.packing_fraction,
        s.packing_unjammed,
        j.foam.liquid_fraction(),
        s.energy_per_particle,
        s.contacts,
        s.contacts_nonrattler,
        live,
        s.rattlers,
        b.polydispersity_cv(),
        b.polydispersity_paper(),
        s.steps,
        s.fire_steps,
        start.elapsed().as_secs_f64(),
        a.seed,
        a.output.display()
    );
    Ok(())
}

/// `--packed`: soft disks minimised at φ, the start of a jammed foam. A progress line every
/// 15 s. On SIGINT, SIGTERM or at --max-walltime the minimisation stops; an XYZ output then
/// holds the centres reached (`soft_disk_complete=false`), from which the same command
/// resumes.
fn run_packed(a: &GenerateArgs, phi: f64) -> Result<(), CliError> {
    let start = Instant::now();
    let stop = Stop::install(a.max_walltime)?;
    let xyz_output = !a
        .output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let resume = if xyz_output {
        unfinished_packing(&a.output)
    } else {
        None
    };
    let before = resume.as_ref().map_or(0, |r| r.fire_steps);
    // Said at the first step, once the packing is known to be this command's.
    let mut resuming = resume.is_some();
    let mut watch = Watch::soft_disks("generate --packed".into(), &stop, PACKING_FORCE_TOLERANCE);
    let packing = soft_disk_packing_resumed(
        a.n,
        a.polydispersity,
        phi,
        a.aspect,
        a.seed,
        resume.as_ref().map(|r| &r.foam),
        &mut |p| {
            if resuming {
                log!(
                    "generate --packed: resuming from {} ({before} soft-disk FIRE steps so far)",
                    a.output.display()
                );
                resuming = false;
            }
            watch.observe(&Progress {
                iterations: before + p.iterations,
                ..*p
            })
        },
    );
    let p = match packing {
        Ok(p) => p,
        Err(GenerateError::NotThisPacking(detail)) => {
            return Err(CliError::Input(format!(
                "{} holds an unfinished packing that is not this command's: it {detail}; \
                 finish it with the command that began it (its `command` key), or remove the \
                 file",
                a.output.display()
            )))
        }
        Err(e) => {
            return Err(CliError::Input(format!(
                "cannot generate a soft-disk packing of {} bubbles at φ = {phi} with \
                 polydispersity {}, aspect {} (seed {}): {e}",
                a.n, a.polydispersity, a.aspect, a.seed
            )))
        }
    };
    let m = &p.minimum;
    let fire_steps = before + m.fire_steps;
    let complete = m.stop != SoftDiskStop::Interrupted;
    if !complete && !xyz_output {
        return Err(CliError::Stopped {
            cause: stop.cause().expect("only a stop interrupts"),
            message: format!(
                "generate --packed stopped after {fire_steps} soft-disk FIRE steps; nothing \
                 was written (an .xyz output keeps the centres reached, to resume from)"
            ),
        });
    }
    let extra = vec![
        ("generator", "soft_disk_packing".to_string()),
        ("soft_disk_fire_steps", fire_steps.to_string()),
        ("soft_disk_max_force", fmt_real(m.max_force)),
        ("soft_disk_contacts", p.contacts.to_string()),
        ("soft_disk_rattlers", p.rattlers.to_string()),
        ("soft_disk_max_overlap", fmt_real(p.max_overlap)),
        ("soft_disk_complete", complete.to_string()),
    ];
    write_generated(
        &a.output,
        &p.foam,
        a.seed,
        a.polydispersity,
        command_line(),
        extra,
    )?;
    if !complete {
        let cause = stop.cause().expect("only a stop interrupts");
        return Err(CliError::Stopped {
            cause,
            message: format!(
                "generate --packed stopped after {fire_steps} soft-disk FIRE steps (largest net \
                 force {:.2e}, tolerance {PACKING_FORCE_TOLERANCE:.0e}); {} holds the centres \
                 reached (soft_disk_complete=false); {}",
                m.max_force,
                a.output.display(),
                resume_hint(cause)
            ),
        });
    }
    let bx = p.foam.periodic_box();
    let b = p.foam.bubbles();
    log!(
        "generate --packed: N = {}, box {:.4} × {:.4} R0, φ = {:.4}, soft disks minimised in {} \
         FIRE steps to a largest net force {:.2e} ({} contacts, {} rattlers, largest overlap \
         {:.2e} of R_i + R_j), polydispersity CV = {:.4} (paper's formula {:.4}), {:.1} s, \
         seed {} → {}; relax it at φ = {phi} to make the foam",
        p.foam.len(),
        bx.lx(),
        bx.ly(),
        p.foam.liquid_fraction(),
        fire_steps,
        m.max_force,
        p.contacts,
        p.rattlers,
        p.max_overlap,
        b.polydispersity_cv(),
        b.polydispersity_paper(),
        start.elapsed().as_secs_f64(),
        a.seed,
        a.output.display()
    );
    Ok(())
}

/// A packing that an interrupted `generate --packed` left in its output.
struct Unfinished {
    foam: Foam,
    fire_steps: usize,
}

/// The unfinished packing in `path`: a regular file that reads as extended XYZ with
/// `generator=soft_disk_packing` and `soft_disk_complete=false`, read as every input is
/// ([`mwfoam::io::read_to_string`]: at most 4 GiB). Anything else (no file, a finished
/// packing, another file, a special file, a larger one) is None, and the run starts afresh
/// and overwrites it, as it always has.
fn unfinished_packing(path: &Path) -> Option<Unfinished> {
    let text = mwfoam::io::read_to_string(path).ok()?;
    let key = |k: &str| parse_xyz_key(&text, path, k).ok().flatten();
    if key("generator")? != "soft_disk_packing" || key("soft_disk_complete")? != "false" {
        return None;
    }
    let fire_steps = key("soft_disk_fire_steps")?.parse().ok()?;
    let foam = parse_xyz(&text, path).ok()?.foam;
    Some(Unfinished { foam, fire_steps })
}
