//! `mwfoam generate`: a random unjammed configuration, a packing at the jamming point, or a
//! soft-disk packing at a given φ, written as extended XYZ or a state.

use crate::cli::GenerateArgs;
use crate::util::{command_line, CliError, Stop, Watch};
use mwfoam::generate::{
    jammed_packing, random_unjammed_in, soft_disk_packing_observed, GenerateError, JammingProtocol,
    PACKING_FORCE_TOLERANCE,
};
use mwfoam::io::fmt_real;
use mwfoam::study::files::write_generated;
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
    eprintln!(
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
/// 15 s; SIGINT or SIGTERM stops the minimisation and writes nothing.
fn run_packed(a: &GenerateArgs, phi: f64) -> Result<(), CliError> {
    let start = Instant::now();
    let stop = Stop::install(None)?;
    let mut watch = Watch::soft_disks("generate --packed".into(), &stop, PACKING_FORCE_TOLERANCE);
    let packing =
        soft_disk_packing_observed(a.n, a.polydispersity, phi, a.aspect, a.seed, &mut |p| {
            watch.observe(p)
        });
    let p = match packing {
        Ok(p) => p,
        Err(GenerateError::Interrupted { fire_steps }) => {
            return Err(CliError::Stopped {
                cause: stop.cause().expect("only a stop interrupts"),
                message: format!(
                    "generate --packed stopped after {fire_steps} soft-disk FIRE steps; nothing \
                     was written"
                ),
            })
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
    let extra = vec![
        ("generator", "soft_disk_packing".to_string()),
        ("soft_disk_fire_steps", m.fire_steps.to_string()),
        ("soft_disk_max_force", fmt_real(m.max_force)),
        ("soft_disk_contacts", p.contacts.to_string()),
        ("soft_disk_rattlers", p.rattlers.to_string()),
        ("soft_disk_max_overlap", fmt_real(p.max_overlap)),
    ];
    write_generated(
        &a.output,
        &p.foam,
        a.seed,
        a.polydispersity,
        command_line(),
        extra,
    )?;
    let bx = p.foam.periodic_box();
    let b = p.foam.bubbles();
    eprintln!(
        "generate --packed: N = {}, box {:.4} × {:.4} R0, φ = {:.4}, soft disks minimised in {} \
         FIRE steps to a largest net force {:.2e} ({} contacts, {} rattlers, largest overlap \
         {:.2e} of R_i + R_j), polydispersity CV = {:.4} (paper's formula {:.4}), {:.1} s, \
         seed {} → {}; relax it at φ = {phi} to make the foam",
        p.foam.len(),
        bx.lx(),
        bx.ly(),
        p.foam.liquid_fraction(),
        m.fire_steps,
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
