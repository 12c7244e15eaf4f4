//! The command line: subcommands, flags and the help text that teaches them.

use clap::{Args, Parser, Subcommand};
use mwfoam::solver::Scheme;
use std::path::PathBuf;

/// Which relaxed states of a sweep or ensemble are also written as extended XYZ (`--xyz`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum XyzStates {
    /// Beside every JSON state written (sweep: each `state_<phi>.json`; ensemble: the
    /// snapshot and `final.json` of every member).
    Each,
    /// Only the last state (sweep: the last step's; ensemble: every member's `final.json`).
    Final,
}

const UNITS: &str = "\
Units: line tension γ = 1; lengths in units of the mean bubble radius R0 (so forces are in γ
and the box is given in R0). Liquid fraction φ = 1 − Σ π R_i² / (Lx Ly): the fraction of the
box not covered by the undeformed disks. Packing fraction = 1 − φ. Polydispersity = the
coefficient of variation std(R)/⟨R⟩ of the radii; the paper's printed formula
sqrt(⟨R²⟩/⟨R⟩²) − 1 is reported beside it.";

const ABOUT: &str = "\
Equilibrium structure of wet 2D foams and emulsions with the Morse–Witten theory
(Dunne, Winkelmann, Weaire, Hutzler, Phil. Mag. 2019): polydisperse bubbles in a periodic box,
relaxed until every bubble obeys the force–deformation law and force balance.

Typical session:
  mwfoam generate --n 100 --polydispersity 0.2 --phi 0.18 --seed 1 -o start.xyz
  mwfoam relax start.xyz --phi 0.14 -o relaxed.json
  mwfoam sweep start.xyz --from 0.18 --to 0.12 --step 0.001 -o sweep_out
  mwfoam render sweep_out/state_0.1300.json -o foam.svg
  mwfoam ensemble --members 64 --n 100 --polydispersity 0.21 --seed 1 -o ens
  mwfoam analyse ens -o ens_analysis
  mwfoam hexagonal -o hex;  mwfoam two-bubble -o two
  mwfoam demo -o results

On a cluster: run `mwfoam ensemble ... --shard I/N -o part_I` as array job I of N, then
`mwfoam merge part_* -o all`.

Logs and progress go to stderr, data to files (each written atomically: a file is either
the old one or the new one, never half written). On an error the exit code is non-zero
(1: bad input or failed run; 2: bad command line) and stderr carries
one line naming the problem. A closed stderr (a log pipe whose reader has gone) loses the
log, never the run.

Outputs (-o): a regular file or a missing path is replaced atomically; a symbolic link is
followed (the link stays, its target is replaced); a character device or FIFO (/dev/null,
/dev/stdout, a named pipe) is written through; a directory, block device, socket or a link
to a missing file is refused before any work. The extension of an output file chooses its
format; any other is refused. An output directory is locked (DIR/.mwfoam.lock) while a
command writes into it: a second run into it is refused, naming the first.

Inputs are regular files of at most 4 GiB (a device or FIFO is refused). Sizes are checked
before anything is allocated: --n at most what this machine's memory holds (about 6 kB per
bubble), --members ≤ 10⁶, --force-bins ≤ 10⁵; --threads above the cores is clamped to them.

Interrupting: `sweep`, `ensemble` and `demo` stop cleanly on SIGINT (Ctrl-C) or SIGTERM and
at their --max-walltime: the relaxation in progress stops at its next iteration and its step
is abandoned (an ensemble member in progress too), no new work starts, stderr says what is
finished and how to resume, and the exit code is 130 (SIGINT), 143 (SIGTERM) or 124
(--max-walltime). A second signal ends the process at once, and so does a first one that
no loop sees within a second (while reading, writing or analysing; in the other commands at
once). Rerunning the same command into
the same -o DIR resumes where it stopped, to results byte-identical to an uninterrupted run
(except wall-time columns). `relax` stops the same way and writes the state it reached
(converged = false, stop = interrupted), from which a new `relax` continues; `generate
--packed` writes the centres it reached to an .xyz output (soft_disk_complete=false), from
which the same command resumes.

Progress: `relax` and `sweep` print a line to stderr every 15 s of a long relaxation
(iterations so far, the φ being relaxed while `relax` continues in φ itself, and the
largest net force against the tolerance).";

#[derive(Debug, Parser)]
#[command(
    name = "mwfoam",
    version,
    about = "Relax wet 2D foams with the Morse–Witten theory",
    long_about = format!("{ABOUT}\n\n{UNITS}"),
    propagate_version = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    Generate(GenerateArgs),
    Relax(RelaxArgs),
    Sweep(SweepArgs),
    Ensemble(EnsembleArgs),
    Merge(MergeArgs),
    Analyse(AnalyseArgs),
    Render(RenderArgs),
    Hexagonal(HexagonalArgs),
    TwoBubble(TwoBubbleArgs),
    Demo(DemoArgs),
    Bench(BenchArgs),
}

/// A liquid fraction strictly inside (0, 1).
fn liquid_fraction(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(format!(
            "liquid fraction {v} is outside (0, 1) (φ = 1 − Σπr²/(Lx Ly))"
        ))
    }
}

/// A finite number > 0.
fn positive(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} must be a finite number > 0"))
    }
}

/// A polydispersity (coefficient of variation) in [0, 1).
fn polydispersity(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if (0.0..1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "polydispersity {v} is outside [0, 1) (it is the coefficient of variation of R)"
        ))
    }
}

/// An output path whose extension is one of `exts` (case-insensitive): the extension chooses
/// the format, so any other is refused rather than written in a format it does not name. A
/// character device or FIFO (`/dev/null`, `/dev/stdout`, a named pipe) is written through
/// in the first format ([`mwfoam::io::write_atomic`]) if `through_ok`.
fn output_with(s: &str, exts: &[&str], what: &str, through_ok: bool) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
    let through = through_ok
        && matches!(
            mwfoam::io::output_target(&p),
            Ok(mwfoam::io::OutputTarget::WriteThrough(_))
        );
    if through || exts.iter().any(|x| ext.eq_ignore_ascii_case(x)) {
        Ok(p)
    } else {
        let list: Vec<String> = exts.iter().map(|x| format!(".{x}")).collect();
        Err(format!(
            "{s:?}: the extension chooses the format; {what} is written as {}",
            list.join(" or ")
        ))
    }
}

/// `relax -o`: a JSON state or extended XYZ.
fn state_output(s: &str) -> Result<PathBuf, String> {
    output_with(
        s,
        &["json", "xyz", "extxyz"],
        "the relaxed state (an mwfoam JSON state, or extended XYZ for OVITO and ASE)",
        true,
    )
}

/// `generate -o`: extended XYZ or a JSON state.
fn configuration_output(s: &str) -> Result<PathBuf, String> {
    output_with(
        s,
        &["xyz", "extxyz", "json"],
        "a configuration (extended XYZ, or an mwfoam JSON state)",
        true,
    )
}

/// `render -o`: an SVG picture (a regular file: its two CSV files are written beside it).
fn picture_output(s: &str) -> Result<PathBuf, String> {
    output_with(s, &["svg"], "the picture", false)
}

impl Command {
    /// The checks that involve several flags (each flag alone is checked by its value
    /// parser): a failure is a bad command line (exit code 2).
    pub fn check(&self) -> Result<(), String> {
        match self {
            Command::Hexagonal(a) => {
                crate::limits::check_bubbles(a.cols as u128 * a.rows as u128)
                    .map_err(|e| format!("--cols {} × --rows {}: {e}", a.cols, a.rows))?;
            }
            Command::Sweep(a) => {
                check_step(a.from, a.to, a.step)?;
                let phis = mwfoam::study::phi_grid(a.from, a.to, a.step).map_err(text)?;
                mwfoam::study::sweep::check_state_names(&phis, a.step).map_err(text)?;
                check_input_outside(&a.input.input, &a.output)?;
            }
            Command::Ensemble(a) => {
                check_step(a.from, a.to, a.step)?;
                let st =
                    mwfoam::study::EnsembleSettings::new(&crate::ensemble::request_from_args(a))
                        .map_err(text)?;
                if let Some(phi) = a.snapshot {
                    check_on_grid(phi, &st.phis, a.from, a.to, a.step)?;
                }
                if let Some(s) = a.shard.filter(|s| a.analyse && s.count > 1) {
                    return Err(format!(
                        "--analyse with --shard {}/{}: a shard is not the whole ensemble; run \
                         `mwfoam merge` on all the shards instead (it analyses the joined \
                         ensemble)",
                        s.index, s.count
                    ));
                }
                a.analysis.check()?;
            }
            Command::Merge(a) => a.analysis.check()?,
            Command::Analyse(a) => a.analysis.check()?,
            _ => {}
        }
        Ok(())
    }
}

/// A library error as the sentence [`Command::check`] reports.
fn text(e: mwfoam::study::StudyError) -> String {
    e.to_string()
}

/// A sweep from `from` to `to` (different) needs a step no longer than the range: a longer
/// one would do the first φ only.
fn check_step(from: f64, to: f64, step: f64) -> Result<(), String> {
    let span = (to - from).abs();
    if span > 0.0 && step > span * (1.0 + 1e-9) {
        return Err(format!(
            "--step {step} is longer than the range --from {from} --to {to} ({}): the sweep \
             would do only φ = {from}; give a step of at most {}",
            crate::util::round_text(span),
            crate::util::round_text(span)
        ));
    }
    Ok(())
}

/// An explicit `--snapshot φ` must be a φ of the sweep grid: off it, no state would be kept.
fn check_on_grid(phi: f64, phis: &[f64], from: f64, to: f64, step: f64) -> Result<(), String> {
    if phis.iter().any(|p| (p - phi).abs() < 1e-9) {
        return Ok(());
    }
    let nearest = phis
        .iter()
        .copied()
        .min_by(|a, b| (a - phi).abs().total_cmp(&(b - phi).abs()))
        .expect("a grid has at least one φ");
    Err(format!(
        "--snapshot {phi} is not on the sweep grid --from {from} --to {to} --step {step} ({} \
         values): no state would be kept there; the nearest grid φ is {}",
        phis.len(),
        crate::util::round_text(nearest)
    ))
}

/// A sweep's input must not be one of the files it writes into its output directory
/// (`state_<φ>.json`, `sweep.json`, `sweep.csv`): it would be overwritten, and a rerun
/// could no longer resume.
fn check_input_outside(input: &std::path::Path, dir: &std::path::Path) -> Result<(), String> {
    let (Ok(input_abs), Ok(dir_abs)) = (std::fs::canonicalize(input), std::fs::canonicalize(dir))
    else {
        return Ok(());
    };
    let name = input_abs.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let written = name.starts_with("state_") || name == "sweep.json" || name == "sweep.csv";
    if input_abs.parent() == Some(dir_abs.as_path()) && written {
        return Err(format!(
            "the input {} is a file this sweep writes into -o {}: copy it out of the \
             directory first, or give another -o DIR",
            input.display(),
            dir.display()
        ));
    }
    Ok(())
}

impl AnalysisArgs {
    /// The power-law fit range must not be empty.
    fn check(&self) -> Result<(), String> {
        if let (Some(lo), Some(hi)) = (self.fit_min, self.fit_max) {
            if lo >= hi {
                return Err(format!(
                    "--fit-min {lo} is not below --fit-max {hi}: the fit range is empty"
                ));
            }
        }
        Ok(())
    }
}

fn scheme(s: &str) -> Result<Scheme, String> {
    s.parse()
}

/// Solver options shared by `relax` and `sweep`.
#[derive(Debug, Clone, Args)]
pub struct SolveArgs {
    /// Relaxation scheme: `fire` (default: exact contact forces at fixed centres, centres moved
    /// by FIRE), `newton` (the same with Newton steps on the contact network wherever they
    /// work: fewer iterations, faster at tolerances ≤ 1e-7, slower at the default 1e-4),
    /// `lbfgs` (the same after an L-BFGS descent of the energy of the solved forces: about
    /// half FIRE's iterations from a packing such as `generate --packed` gives, possibly
    /// another equilibrium of about the same energy; no gain for a foam already near
    /// equilibrium) or `paper` (the paper's fixed-step iteration of section 4, as published;
    /// it does not settle jammed disordered foams).
    #[arg(long, default_value = "fire", value_parser = scheme)]
    pub scheme: Scheme,
    /// Convergence criterion: largest net force on any bubble, in γ (the paper's 1e-4).
    /// The other equilibrium conditions (eqs. 10, 11, 17, F ≥ 0) are checked as well.
    #[arg(long, default_value_t = 1e-4, value_parser = positive, value_name = "T")]
    pub tolerance: f64,
    /// Iteration cap per relaxation (FIRE steps or paper iterations).
    #[arg(long, default_value_t = 200_000, value_name = "K")]
    pub max_iterations: usize,
    /// FIRE in regions of about M bubbles (schemes `fire`, `newton` and `lbfgs`): the box is cut into
    /// the cells of a coarse grid, each with its own power test, time step, mixing and
    /// restarts, so a rearrangement in one part of a large foam does not stop the motion
    /// everywhere. 0 (the default) is FIRE over the whole foam; a foam of fewer than 2M
    /// bubbles is one region. BENCHMARKS.md, "Large jammed foams", has the measurements.
    #[arg(long, default_value_t = 0, value_name = "M")]
    pub fire_regions: usize,
    /// Worker threads (default: all cores; more than the cores are clamped to them). A
    /// relaxation of 16 384 bubbles or more shares
    /// them (the per-bubble blocks of eq. 10 are built and applied in parallel); a smaller
    /// one runs on one thread, where a second core costs more than it gives (BENCHMARKS.md,
    /// "Threads"). Results never depend on this number.
    #[arg(long, value_name = "T", value_parser = crate::limits::threads)]
    pub threads: Option<usize>,
}

/// Input options shared by `relax` and `sweep`.
#[derive(Debug, Clone, Args)]
pub struct InputArgs {
    /// Starting configuration, read by its extension: `.xyz`/`.extxyz` extended XYZ (OVITO:
    /// `Lattice=` box and a `radius` column), `.json` an mwfoam state (contacts and forces
    /// kept), anything else plain text with one `x y r` bubble per line (needs --box).
    pub input: PathBuf,
    /// Box sides Lx Ly in R0, for a plain `x y r` text input (refused for .xyz and .json,
    /// which carry their own box).
    #[arg(long = "box", num_args = 2, value_names = ["LX", "LY"], value_parser = positive)]
    pub box_sides: Option<Vec<f64>>,
}

/// When a long run stops by itself (shared by `relax`, `sweep` and `ensemble`).
#[derive(Debug, Clone, Args)]
pub struct StopArgs {
    /// Stop after this wall time: seconds (`90`, `1.5`) or with units (`90s`, `30m`, `2h`,
    /// `1h30m`). The run then stops as on SIGINT, with exit code 124: `relax` writes the state
    /// it reached, which a relax of that file continues; a sweep or an ensemble starts no new
    /// step or member and resumes when the same command is run again. Results of a sweep or
    /// an ensemble do not depend on it.
    #[arg(long, value_name = "TIME", value_parser = crate::util::parse_duration)]
    pub max_walltime: Option<std::time::Duration>,
}

#[derive(Debug, Args)]
#[command(
    about = "Generate a random overlap-free polydisperse foam, a packing at the jamming point, or a jammed start at a given φ (extended XYZ)",
    long_about = format!("\
Generate a random, unjammed, overlap-free configuration of N bubbles at liquid fraction φ
(or, with --jammed, a packing at the jamming point) and write it as extended XYZ (OVITO opens
it with the box and radii; a `.json` output path writes an mwfoam state instead).

Radii: log-normal, shifted and scaled so that the sample has mean exactly 1 (= R0) and
coefficient of variation exactly P. Box: Lx/Ly = A (--aspect, in [0.1, 10]), Lx = √(A·area),
Ly = √(area/A), area = Σπr²/(1 − φ). Centres: uniformly random at φ = 0.5, compressed
affinely to the target φ in ten steps, each followed by a soft-disk relaxation (FIRE) until
every pair is at least 1e-3 R0 apart. Works for φ comfortably above jamming (φ ≳ 0.17);
deterministic for a seed. Reports N, the box, the CV and the paper's polydispersity formula
on stderr.

--packed (with --phi): a jammed start, below the reach of the unjammed one. The same radii
and box; the centres are uniformly random at φ and the soft-disk energy
V = Σ ½ (1 − d/(R_i + R_j))² is minimised by FIRE until the largest net force is below 1e-5.
The disks overlap, so this is not yet a foam in equilibrium: `mwfoam relax start.xyz --phi φ`
makes one, far faster than a sweep down from 0.17 through the jamming point (a 10⁴-bubble
foam at 0.14: 11 088 soft-disk steps and 5903 FIRE steps, BENCHMARKS.md \"What to expect\").
Below φ ≈ 0.13 a soft-disk overlap can exceed the Morse–Witten validity limit at the packing's
own φ; `relax` then relaxes the packing wetter first (at φ + 0.01, or + 0.02, + 0.04, …: the
first that has an equilibrium) and steps back down to φ, and says so.
Reports the soft-disk steps, contacts, rattlers and largest overlap on stderr and in the XYZ
comment (soft_disk_fire_steps, soft_disk_max_force, soft_disk_contacts, soft_disk_rattlers,
soft_disk_max_overlap, soft_disk_complete). Large packings take minutes to hours (10⁵
bubbles: 44 645 steps, 4 min; 10⁶: hours): a progress line every 15 s. On SIGINT, SIGTERM or
at --max-walltime the minimisation stops (exit code 130, 143 or 124) and an .xyz output holds
the centres reached, with soft_disk_complete=false; the same command run again resumes from
them (FIRE restarts at rest, so the packing is a minimum of the same disks, not bit for bit
the uninterrupted one). A .json output writes nothing on a stop.

--jammed (no --phi): the protocol of O'Hern, Silbert, Liu & Nagel, PRE 68, 011306 (2003).
Soft disks with pair energy V = ½ (1 − d/(R_i + R_j))² start at random positions at packing
fraction 0.5; the energy is minimised (FIRE), and the packing is compressed while the
minimum has V/N ≤ 1e-16 and decompressed while V/N > 1e-16 (jammed), starting with steps of
0.01 and halving the step at every switch, until the step is below 1e-6. The result is the
barely jammed packing (overlaps ~1e-7 of a diameter): its packing fraction φ_J = Σπr²/(Lx Ly)
is known to ~1e-6; its liquid fraction 1 − φ_J is the `phi` of the output. Reports φ_J,
1 − φ_J, the contacts and rattlers on stderr and in the XYZ comment (packing_fraction,
packing_unjammed, soft_disk_energy_per_particle, soft_disk_contacts, soft_disk_rattlers).
For CV 0.2 the mean φ_J is 0.835 (N = 64) and 0.841 (N = 256), in 0.2 s and 2 s per packing
(docs/generate.md).

{UNITS}

Examples:
  mwfoam generate --n 100 --polydispersity 0.2 --phi 0.18 --seed 1 -o start.xyz
  mwfoam generate --n 100 --polydispersity 0.2 --phi 0.18 --aspect 2 --seed 1 -o wide.xyz
  mwfoam generate --n 256 --polydispersity 0.2 --jammed --seed 1 -o jammed.xyz
  mwfoam generate --n 10000 --polydispersity 0.2 --phi 0.14 --packed --seed 1 -o packed.xyz
  mwfoam generate --n 1000000 --polydispersity 0.2 --phi 0.14 --packed --seed 1 --max-walltime 2h -o big.xyz
                                                            (again to go on)")
)]
pub struct GenerateArgs {
    /// Number of bubbles N (≥ 2, and at most what this machine's memory holds at about 6 kB
    /// per bubble).
    #[arg(long, value_name = "N", value_parser = crate::limits::bubbles)]
    pub n: usize,
    /// Target polydispersity P = std(R)/⟨R⟩ (coefficient of variation), in [0, 1).
    #[arg(long, value_name = "P", value_parser = polydispersity)]
    pub polydispersity: f64,
    /// Target liquid fraction φ = 1 − Σπr²/(Lx Ly), in (0, 1); ≳ 0.17 for an unjammed start,
    /// below that with --packed. Not with --jammed (the jamming point sets φ).
    #[arg(long, value_name = "PHI", value_parser = liquid_fraction, required_unless_present = "jammed", conflicts_with = "jammed")]
    pub phi: Option<f64>,
    /// Random seed (the configuration is a deterministic function of it).
    #[arg(long, value_name = "S")]
    pub seed: u64,
    /// Box aspect ratio Lx/Ly, in [0.1, 10].
    #[arg(long, value_name = "A", default_value_t = 1.0, value_parser = positive)]
    pub aspect: f64,
    /// Produce a packing at the jamming point (O'Hern et al. 2003) instead: φ_J is found by
    /// compressing and decompressing soft disks, so --phi is not given.
    #[arg(long)]
    pub jammed: bool,
    /// Produce a soft-disk packing at --phi instead of an overlap-free foam: the start for a
    /// jammed foam at φ (relax it at the same φ), without sweeping down from 0.17.
    #[arg(long, requires = "phi", conflicts_with = "jammed")]
    pub packed: bool,
    /// With --packed: stop the soft-disk minimisation after this wall time (`90`, `30m`,
    /// `2h`), as on SIGINT, with exit code 124. An .xyz output then holds the centres reached
    /// (soft_disk_complete=false), and the same command run again resumes from them.
    #[arg(long, value_name = "TIME", value_parser = crate::util::parse_duration, requires = "packed")]
    pub max_walltime: Option<std::time::Duration>,
    /// Output file: extended XYZ (`.xyz`, `.extxyz`), or an mwfoam JSON state (`.json`); any
    /// other extension is refused.
    #[arg(short = 'o', long = "output", value_name = "OUT.xyz", value_parser = configuration_output)]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Relax a foam to equilibrium at one liquid fraction (JSON state out)",
    long_about = format!("\
Relax a foam to the Morse–Witten equilibrium at liquid fraction φ: the box and the centres are
rescaled affinely to φ (radii fixed), then the solver moves the centres and finds the contact
forces until every bubble obeys the force–deformation law (eq. 10), every contact eq. 11,
every bubble force balance (eq. 13, largest net force below --tolerance), every force ≥ 0 and
no non-contacting pair overlaps (eq. 17).

Writes the JSON state (schema mwfoam-state/1): phi, energy_per_bubble (ε of eq. 18 per bubble,
in units of 4π R0 γ), converged, reason (when not converged), iterations, max_net_force, z,
z_nonrattler, z_isostatic, contacts as [i, j, force] with i < j, the full contact details, the
solver parameters, the seed (if the input records one) and this command line. A JSON state can
be read back by relax and sweep.

With `-o OUT.xyz` the relaxed state is written as extended XYZ instead (docs/formats.md): the
same numbers per bubble, readable by OVITO and ASE, but not by relax and sweep as a state with
contacts (they read its centres and radii).

A φ far below the input's is reached by continuation when one affine step would exceed the
validity limit of eq. (10): the input is compressed in steps of 0.01 (halved down to 1e-5
where a step exceeds the limit), each relaxed to the tolerance, as `sweep --step 0.01` would;
the path is printed. An input that exceeds the limit at its own φ (a `generate --packed`
start below φ ≈ 0.13 can) is first relaxed wetter, at its φ + 0.01 (or + 0.02, + 0.04, … up to
+ 0.32: the first that has an equilibrium), and walked back from there. Only a foam that
exceeds the limit at the smallest step is reported as past it, naming the contact.

Not converging is a result, not an error: the file says why (reason), and the exit code is 0.
When no state at φ can be solved at all (the first force solve fails even after the
overlap-separating steps, as past the validity limit), no file is written (an existing -o
file is untouched), stderr says so, and the exit code is 0 as well.
Bad input exits with 1 and one line naming the file, line and value. The relaxation is one
solve: on SIGINT or SIGTERM, or at --max-walltime (e.g. 30m, for a batch job's time
slot), it stops at the next iteration and writes the state it reached (converged = false,
stop = interrupted, exit code 130, 143 or 124); relaxing that file again continues from it,
to resume. A second signal ends the process at once. Every 15 s of a long relaxation a
progress line goes to stderr.

{UNITS}

Example:
  mwfoam relax start.xyz --phi 0.14 -o relaxed.json
  mwfoam relax start.xyz --phi 0.14 -o relaxed.xyz      (for OVITO and ASE)
  mwfoam relax bubbles.txt --box 20 20 --phi 0.14 --scheme paper -o relaxed.json")
)]
pub struct RelaxArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Liquid fraction φ = 1 − Σπr²/(Lx Ly) to relax at, in (0, 1).
    #[arg(long, value_name = "PHI", value_parser = liquid_fraction)]
    pub phi: f64,
    #[command(flatten)]
    pub solve: SolveArgs,
    #[command(flatten)]
    pub stop: StopArgs,
    /// Output: the JSON state (`.json`), or extended XYZ (`.xyz`, `.extxyz`: radii, per-bubble
    /// energies, net forces, contact counts and rattlers, for OVITO and ASE; docs/formats.md);
    /// any other extension is refused.
    #[arg(short = 'o', long = "output", value_name = "OUT.json", value_parser = state_output)]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Sweep the liquid fraction, each step from the previous equilibrium (CSV + states)",
    long_about = format!("\
Sweep the liquid fraction from --from to --to in steps of --step (either direction; default
0.18 → 0.12 by 0.001, the paper's protocol): at each step the box and centres are rescaled
affinely to the new φ, keeping the contacts and forces of the previous equilibrium, and the
foam is relaxed again. Until a step has reached a state, the input is no equilibrium to start
from, so those steps are relaxed as `relax` relaxes: in steps of 0.01 in φ where one affine
step exceeds the validity limit, and an input past the limit at its own φ (a `generate
--packed` start below φ ≈ 0.13 can be) wetter first; the row counts every relaxation made.

Writes into DIR (created if needed), each file atomically:
  sweep.csv            one row per step: phi, converged, iterations, max_net_force,
                       energy_per_bubble, z, z_nonrattler, contacts, added, removed, wall_s,
                       then z_isostatic, n_rattlers, stop, reason (rewritten after every
                       step, so it is always complete on disk); the measured cells are
                       empty for a step that reached no state
  state_<phi>.json     the JSON state of every step that reached one (phi with 4 decimals)
  state_<phi>.xyz      with --xyz each (every state) or --xyz final (the last step's): the
                       state as extended XYZ for OVITO and ASE
  sweep.json           the settings, input fingerprint, seed and command line of the run
Progress: one line per step on stderr, and every 15 s within a long step. A step that does not converge is recorded (converged =
false, stop, reason) and the sweep goes on from the state it reached; a step that reached no
state (past the validity limit) writes none and the next step starts from the last state
reached (docs/formats.md, sweep.csv). Every step starts
from the state exactly as written in its state_<phi>.json.

Interrupting and resuming: on SIGINT (Ctrl-C), SIGTERM or at --max-walltime the relaxation
in progress stops at its next iteration and its step is abandoned (not written; a rerun
redoes it from the last finished state), no new step starts, stderr names the last finished φ and
the command to resume, and the exit code is 130 (SIGINT), 143 (SIGTERM) or 124
(--max-walltime); a second signal ends the process at once (files already written stay
whole). A step is finished when its row is in sweep.csv (its state is written before the
row). Rerunning the same command into the same DIR skips the finished steps and goes on from
the last finished state; sweep.csv and the states then equal, byte for byte, those of an
uninterrupted run, except the wall_s column (a timing). --threads and --max-walltime may
differ between the runs; other settings (grid, solver options, input file contents) must
agree, otherwise the rerun is refused.

{UNITS}

Examples:
  mwfoam sweep start.xyz --from 0.18 --to 0.12 --step 0.001 -o sweep_out
  mwfoam sweep start.xyz --max-walltime 2h -o sweep_out     (again to go on)")
)]
pub struct SweepArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// First liquid fraction of the sweep.
    #[arg(long, value_name = "A", default_value_t = 0.18, value_parser = liquid_fraction)]
    pub from: f64,
    /// Last liquid fraction of the sweep (included when it lies on the grid).
    #[arg(long, value_name = "B", default_value_t = 0.12, value_parser = liquid_fraction)]
    pub to: f64,
    /// Step size |Δφ| (> 0; at least 1e-4 so state file names stay distinct).
    #[arg(long, value_name = "S", default_value_t = 0.001, value_parser = positive)]
    pub step: f64,
    #[command(flatten)]
    pub solve: SolveArgs,
    #[command(flatten)]
    pub stop: StopArgs,
    /// Also write states as extended XYZ for OVITO and ASE, `state_<phi>.xyz` beside
    /// `state_<phi>.json`: `each` state, or only the `final` one (docs/formats.md).
    #[arg(long, value_name = "WHICH")]
    pub xyz: Option<XyzStates>,
    /// Output directory (a rerun into it with the same settings resumes).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

/// `I/N`: shard I of N (0 ≤ I < N).
fn shard(s: &str) -> Result<Shard, String> {
    let (i, n) = s
        .trim()
        .split_once('/')
        .ok_or_else(|| format!("{s:?} is not of the form I/N (e.g. 0/4)"))?;
    let i: usize = i
        .trim()
        .parse()
        .map_err(|_| format!("shard index {i:?} in {s:?} is not a whole number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("shard count {n:?} in {s:?} is not a whole number"))?;
    if n == 0 || i >= n {
        return Err(format!(
            "shard {i}/{n}: need 0 ≤ I < N (shards are numbered from 0)"
        ));
    }
    Ok(Shard { index: i, count: n })
}

pub use mwfoam::study::Shard;

/// A non-negative finite number.
fn non_negative(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} must be a finite number ≥ 0"))
    }
}

/// A fraction in [0, 1].
fn fraction(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number"))?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} must lie in [0, 1]"))
    }
}

/// How an ensemble is analysed (shared by `analyse`, `merge`, `ensemble` and `demo`).
#[derive(Debug, Clone, Args)]
pub struct AnalysisArgs {
    /// Bin width in Δφ = φc − φ for averaging the shifted curves (the paper's 0.001).
    #[arg(long, default_value_t = 0.001, value_parser = positive, value_name = "W")]
    pub bin_width: f64,
    /// Smallest mean Δφ of a bin in the power-law fits (default: one bin width, leaving out
    /// the bin [0, w) that the error of each member's φc dominates).
    #[arg(long, value_parser = non_negative, value_name = "DPHI")]
    pub fit_min: Option<f64>,
    /// Largest mean Δφ of a bin in the power-law fits (default: no limit).
    #[arg(long, value_parser = positive, value_name = "DPHI")]
    pub fit_max: Option<f64>,
    /// Leave bins with fewer points than this fraction of the fullest bin out of the fits
    /// (at the largest Δφ only the members with the highest φc contribute).
    #[arg(long, default_value_t = 0.5, value_parser = fraction, value_name = "F")]
    pub min_bin_fraction: f64,
    /// Bins of the contact-force histogram (1 to 10⁵).
    #[arg(long, default_value_t = 30, value_name = "B", value_parser = crate::limits::force_bins)]
    pub force_bins: usize,
}

impl Default for AnalysisArgs {
    fn default() -> Self {
        Self {
            bin_width: 0.001,
            fit_min: None,
            fit_max: None,
            min_bin_fraction: 0.5,
            force_bins: 30,
        }
    }
}

const ANALYSIS_FILES: &str = "\
  analysis.md            the numbers next to the paper's, in words
  analysis.json          the same, machine-readable (φc statistics, fitted exponents with
                         standard errors, fit ranges, paper values)
  per_member.csv         member, seed, φc (liquid fraction), packing 1 − φc, fit points, ...
  shifted.csv            every converged state of every member with a φc: member, φ,
                         Δφ = φc − φ, ε, Z − Z_c (Z over non-rattlers, Z_c = 4(1 − 1/N'))
  eps_binned.csv         ε averaged in bins of Δφ (lo, hi, mean Δφ, mean, std, sem, count,
                         in_fit); dz_binned.csv the same for Z − Z_c
  fraction_converged.csv per φ: members, converged, fraction
  eps_vs_dphi.svg        Figure 6b: ⟨ε⟩ vs Δφ, log–log, with the fitted power law
  dz_vs_dphi.svg         Figure 7: ⟨Z − Z_c⟩ vs Δφ, log–log, with the fitted power law
  converged_vs_phi.svg   fraction of members converged at each φ
  force_distribution.svg Figure 8 (right): density of f/⟨f⟩ over the final states (each
                         state's forces divided by its own mean force)
  foam.svg               Figure 8 (left): the lowest-numbered member at the snapshot φ
                         (0.13 by default; its final state if there is none)
  every picture has its plotted data as CSV beside it (same name, .csv); foam.csv lists the
  bubbles and foam_contacts.csv the force network";

#[derive(Debug, Args)]
#[command(
    about = "Sweep an ensemble of random foams through jamming, in parallel (resumable, shardable)",
    long_about = format!("\
Generate M random foams of N bubbles and sweep each through jamming: member k gets its own
seed, generated unjammed at φ = --generate-at (0.25), relaxed down in steps of
--compress-step (0.01) to just above --from, then swept --from → --to by --step (default the
paper's: 0.18 → 0.12 by 0.001), each step from the previous equilibrium. Defaults are the
paper's ensemble: 1000 foams × 100 bubbles, polydispersity (CV of R) 0.21.

Seeds: member k (k = 0 … M−1) uses seed_k = the (k+1)-th output of SplitMix64 seeded with
the master seed S, i.e. seed_k = mix(S + (k+1) · 0x9E3779B97F4A7C15) with SplitMix64's
finaliser mix(z) = z ⊕ (z ≫ 31) after z ← (z ⊕ (z ≫ 30)) · 0xBF58476D1CE4E5B9,
z ← (z ⊕ (z ≫ 27)) · 0x94D049BB133111EB. A member's result depends only on S, k and the
settings: never on --threads or --shard.

Members run in parallel on --threads workers (default: all cores), one member per worker.
Progress: a bar on a terminal, otherwise a line every few members (at most ~20 lines, or
one a minute).

--shard I/N runs only the members k with k % N == I (for cluster array jobs, each into its
own DIR); join the parts with `mwfoam merge`.

Resumable: a member's files are written when it is finished, sweep.csv last (atomically),
so a member whose sweep.csv lists every step is complete and is skipped when the command is
run again with the same settings; an interrupted member is redone from scratch. The results
are byte-identical to an uninterrupted run, except the wall_s column of sweep.csv (the only
non-deterministic field; merged tables leave it out and keep it in wall_times.csv). Running
again into DIR with different settings is refused (--threads and --max-walltime may differ).

Interrupting: on SIGINT (Ctrl-C), SIGTERM or at --max-walltime no new member starts, the
members in progress stop at their next step and are abandoned (they are redone from scratch
on resume; finished members are never touched), stderr says how many members are complete
and the command to resume, and the exit code is 130 (SIGINT), 143 (SIGTERM) or 124
(--max-walltime). A second signal ends the process at once (files already written stay
whole). For a batch job, give --max-walltime somewhat below the job's limit.

Writes into DIR:
  ensemble.json            settings, seed rule, shard, version, command, threads, timing
  member_<k>/sweep.csv     the sweep table (columns as `mwfoam sweep`)
  member_<k>/compress.csv  the steps from --generate-at down to the sweep
  member_<k>/member.json   member, seed, polydispersity (CV and the paper's formula), box
  member_<k>/start.xyz     the generated configuration
  member_<k>/state_<φ>.json the state at the --snapshot φ (the default 0.13 only if on the
                           grid)
  member_<k>/final.json    the state at the last φ
  member_<k>/*.xyz         with --xyz each: state_<φ>.xyz and final.xyz; --xyz final:
                           final.xyz (extended XYZ for OVITO and ASE)
With --analyse, also the analysis of `mwfoam analyse` (all members must be present).

{UNITS}

Examples:
  mwfoam ensemble --members 64 --n 100 --polydispersity 0.21 --seed 1 --threads 2 -o ens
  mwfoam ensemble --seed 1 --shard 3/10 -o part_3      (array job 3 of 10, paper defaults)
  mwfoam ensemble --seed 1 --max-walltime 23h30m -o ens (again to go on)")
)]
pub struct EnsembleArgs {
    /// Number of members M (foams; 1 to 10⁶).
    #[arg(long, default_value_t = 1000, value_name = "M", value_parser = crate::limits::members)]
    pub members: usize,
    /// Bubbles per foam N.
    #[arg(long, default_value_t = 100, value_name = "N", value_parser = crate::limits::bubbles)]
    pub n: usize,
    /// Polydispersity P = std(R)/⟨R⟩ (coefficient of variation).
    #[arg(long, default_value_t = 0.21, value_name = "P", value_parser = polydispersity)]
    pub polydispersity: f64,
    /// Master seed S (member seeds derive from it; see above).
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// First liquid fraction of the sweep.
    #[arg(long, value_name = "A", default_value_t = 0.18, value_parser = liquid_fraction)]
    pub from: f64,
    /// Last liquid fraction of the sweep (included when on the grid).
    #[arg(long, value_name = "B", default_value_t = 0.12, value_parser = liquid_fraction)]
    pub to: f64,
    /// Step |Δφ| of the sweep (≥ 1e-4).
    #[arg(long, value_name = "S", default_value_t = 0.001, value_parser = positive)]
    pub step: f64,
    /// Liquid fraction at which members are generated (unjammed, overlap-free).
    #[arg(long, value_name = "PHI", default_value_t = 0.25, value_parser = liquid_fraction)]
    pub generate_at: f64,
    /// Step of the relaxation from --generate-at down to the sweep's start.
    #[arg(long, value_name = "S", default_value_t = 0.01, value_parser = positive)]
    pub compress_step: f64,
    /// Keep the state at this φ of every member, besides the final one; it must be on the
    /// sweep grid. Default: 0.13 (Figure 8), kept when on the grid (a note on stderr when not).
    #[arg(long, value_name = "PHI", value_parser = liquid_fraction)]
    pub snapshot: Option<f64>,
    /// Run only the members k with k % N == I.
    #[arg(long, value_name = "I/N", value_parser = shard)]
    pub shard: Option<Shard>,
    /// Analyse the ensemble when it is complete (as `mwfoam analyse DIR -o DIR`).
    #[arg(long)]
    pub analyse: bool,
    #[command(flatten)]
    pub solve: SolveArgs,
    #[command(flatten)]
    pub stop: StopArgs,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    /// Also write members' states as extended XYZ for OVITO and ASE, beside the JSON:
    /// `each` (the snapshot and `final.xyz`) or only `final` (`final.xyz`).
    #[arg(long, value_name = "WHICH")]
    pub xyz: Option<XyzStates>,
    /// Output directory (a rerun into it with the same settings resumes).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Join the shards of an ensemble and analyse it",
    long_about = format!("\
Join ensemble directories (the shards of `mwfoam ensemble --shard I/N`, or merged
directories) into one. Refuses, with one line naming the problem: directories made with
different settings (any setting, the version included), a member present in two directories
(duplicate), and members missing from all of them (gaps). Incomplete members (no complete
sweep.csv) count as missing.

Writes into DIR (which must not be one of the inputs):
  ensemble.json     schema mwfoam-merged/1: the settings, the sources and their shards
  members.csv       every member's sweep table: member, seed, then the sweep columns without
                    wall_s (deterministic: identical for any threads, shards or restarts)
  wall_times.csv    member, phi, wall_s (the non-deterministic part)
  final_forces.csv  member, i, j, force of every member's final state
  snapshot.json     the state drawn in foam.svg
and the analysis of `mwfoam analyse`:
{ANALYSIS_FILES}

Example:
  mwfoam merge part_0 part_1 part_2 -o all")
)]
pub struct MergeArgs {
    /// Ensemble directories to join.
    #[arg(required = true, value_name = "DIR")]
    pub inputs: Vec<PathBuf>,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    /// Output directory.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Analyse an ensemble as in section 5: φc, ε(Δφ), Z − Z_c(Δφ), forces, pictures",
    long_about = format!("\
Analyse one or more ensemble directories (from `mwfoam ensemble` or `mwfoam merge`; several
are joined as by merge, with the same refusals) as in section 5 of the paper:

- φc per member by the paper's fit: a straight line through sqrt(ε) of the eight converged
  states nearest jamming (largest φ) with ε > 1e-4, extrapolated to ε = 0. The threshold is
  read as one on ε: states relaxed to 1e-4 γ keep a noise floor ε ~ 1e-8 (sqrt(ε) ~ 1e-4).
  The points come from one branch of ε(φ): where ε drops as φ decreases (a rearrangement) a
  new branch starts, and the first branch with at least 3 points above 1e-4 is used.
  Reported as liquid fraction φc and as packing fraction 1 − φc (the paper: 0.843 ± 0.003).
- Every member's converged states shifted by its own φc, Δφ = φc − φ, and ε and Z − Z_c
  averaged in bins of Δφ (--bin-width, the paper's 0.001); members without a φc are left out.
- Power laws ⟨ε⟩ ∝ Δφ^β (paper 2.2) and ⟨Z − Z_c⟩ ∝ Δφ^β (paper 0.52): least squares on
  log–log axes through the bin means in the fit range, with the standard errors of exponent
  and prefactor (statistical only: they do not cover the choice of fit range).
- The fraction of members converged at each φ, and the density of normalised contact
  forces f/⟨f⟩ over the final states.

Writes into OUTDIR (created if needed; it may be the ensemble directory itself):
{ANALYSIS_FILES}

Example:
  mwfoam analyse ens -o ens_analysis")
)]
pub struct AnalyseArgs {
    /// Ensemble directories.
    #[arg(required = true, value_name = "DIR")]
    pub inputs: Vec<PathBuf>,
    /// Analyse the complete members found even if some are missing (a running or partial
    /// ensemble); duplicates and mixed settings are still refused.
    #[arg(long)]
    pub partial: bool,
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    /// Output directory.
    #[arg(short = 'o', long = "output", value_name = "OUTDIR")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Draw a foam state as SVG (deformed outlines, force network, energies) + CSV",
    long_about = format!("\
Draw a foam (Figure 8, left): every bubble as its deformed Morse–Witten outline ρ(θ)
(eqs. 1–2) with the periodic images clipped to the box, shaded by its excess energy ε_i,
and the contact-force network with line width proportional to the force.

Writes PICTURE.svg and beside it PICTURE.csv (one row per bubble: index, x, y, radius,
energy, contacts) and PICTURE_contacts.csv (one row per contact: i, j, image shift, force,
the segment drawn). The input is read as by `relax` (a JSON state carries its contacts and
forces; an .xyz or x y r file has none, so only the circles are drawn).

Example:
  mwfoam render sweep_out/state_0.1300.json -o foam.svg")
)]
pub struct RenderArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Picture width in pixels (at most 10⁵).
    #[arg(long, default_value_t = 800.0, value_parser = crate::limits::width, value_name = "PX")]
    pub width: f64,
    /// Do not draw the contact-force network.
    #[arg(long)]
    pub no_forces: bool,
    /// Do not shade bubbles by their excess energy.
    #[arg(long)]
    pub no_energy: bool,
    /// Title line (default: "Morse–Witten foam" for a state the input records as relaxed,
    /// "Bubble configuration (not relaxed)" otherwise; the line below always says which).
    #[arg(long, value_name = "TEXT")]
    pub title: Option<String>,
    /// Output SVG (`.svg`; any other extension is refused).
    #[arg(short = 'o', long = "output", value_name = "PICTURE.svg", value_parser = picture_output)]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Figure 6a: the hexagonal foam vs the analytic Morse–Witten solution, Princen and eq. 20",
    long_about = format!("\
The ordered monodisperse hexagonal foam (Figure 6a): a lattice of --cols × --rows bubbles
(R = 1) stepped down from the wet limit φc = 1 − π/(2√3) ≈ 0.0931 in steps of --step in
Δφ = φc − φ, each step from the previous equilibrium, with the solver options below (the
default solver unless --scheme paper). Compared at every step with
- the analytic Morse–Witten solution: x/R = k f − f²/8 = 1 − sqrt(φh/(φh + Δφ)),
  k = (6 − √3π)/(2π), ε = (3/2π)(x/R) f;
- Princen's exact result: with c = 2√3 − π, u = sqrt(2√3 φ/c),
  ε = (4√3 − 2cu) / (2 sqrt(π(2√3 − c u²))) − 1;
- eq. (20): ε = (3/√(2π) · Δφ/(Δφ + φh))², φh = π/(2√3).
Past Δφ ≈ 0.02937 the hexagonal Morse–Witten equations have no solution; a step there is
recorded as not converged (validity exceeded).

Writes into DIR:
  hexagonal.csv           per Δφ: φ, converged, f and ε simulated (of the state the solver
                          stopped in, if not converged), analytic f and ε, Princen, eq. 20,
                          relative deviations (NaN when not converged)
  hexagonal.md            the same as a table
  eps_hexagonal.svg       ε vs Δφ (log–log): simulation, Morse–Witten, Princen, eq. 20
  eps_hexagonal.csv       the plotted data

Example:
  mwfoam hexagonal -o hex")
)]
pub struct HexagonalArgs {
    /// Lattice columns.
    #[arg(long, default_value_t = 6, value_name = "C", value_parser = crate::limits::lattice_side)]
    pub cols: usize,
    /// Lattice rows (even).
    #[arg(long, default_value_t = 6, value_name = "R", value_parser = crate::limits::lattice_side)]
    pub rows: usize,
    /// Step in Δφ.
    #[arg(long, default_value_t = 0.001, value_parser = positive, value_name = "S")]
    pub step: f64,
    /// Largest Δφ (the equations have no solution past ≈ 0.02937).
    #[arg(long, default_value_t = 0.03, value_parser = positive, value_name = "DPHI")]
    pub to: f64,
    #[command(flatten)]
    pub solve: SolveArgs,
    /// Output directory.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Figure 3: two bubbles pressed together, geometric overlap test vs eq. 9",
    long_about = format!("\
The geometric two-bubble test of Figure 3: bubbles of radii 1 ± ΔR drawn with the profile of
eqs. (1)–(2) for a point force f are moved apart until their outlines (polygons of 4096
vertices, overlap areas by parry2d-f64) no longer overlap; 1 − Δ12/2R0 is compared with
eq. (9), 3f/4π − (f²/8)(1 − ΔR²), and with its linear part 3f/4π. ΔR ∈ {{0, 0.2, 0.4}},
f = f_max/K, 2 f_max/K, …, f_max.

Writes into DIR:
  two_bubble_table.csv    ΔR, f, geometric 1 − Δ12/2R0, eq. 9, relative errors of eq. 9 and
                          of the linear part
  two_bubble.md           the same as a table
  two_bubble.svg          1 − Δ12/2R0 vs f: geometric points, eq. 9 lines, linear part
  two_bubble_error.svg    relative error of eq. 9 vs f (the paper: below 2 % for f < 0.5)
  and the plotted data beside each picture (.csv)

Example:
  mwfoam two-bubble -o two")
)]
pub struct TwoBubbleArgs {
    /// Largest force f_max (γ); at most 4.
    #[arg(long, default_value_t = 0.5, value_parser = positive, value_name = "F")]
    pub max_force: f64,
    /// Forces K per size difference.
    #[arg(long, default_value_t = 10, value_name = "K", value_parser = crate::limits::points)]
    pub points: usize,
    /// Output directory.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Run the built-in demo: a small ensemble swept through jamming, analysed, with a report",
    long_about = format!("\
The README's main job, with built-in defaults and no input files: `mwfoam ensemble` with 16
foams × 100 bubbles, polydispersity (CV of R) 0.21, master seed 1, the paper's sweep
0.18 → 0.12 by 0.001, then `mwfoam analyse` of it, then report.md comparing with the paper
(φc ≈ 0.843 ± 0.003 as packing fraction, ε ∝ Δφ^2.2, Z − Z_c ∝ Δφ^0.52). Members run in
parallel; results do not depend on the thread count. Rerunning into the same DIR reuses the
finished members. SIGINT or SIGTERM stops it as it stops `mwfoam ensemble` (exit code 130 or
143; rerun to resume).

Writes into DIR: the ensemble (ensemble.json, member_<k>/…, see `mwfoam ensemble --help`),
the analysis:
{ANALYSIS_FILES}
and demo.json (settings) and report.md. About a minute in a release build on 2 cores.

{UNITS}

Example:
  mwfoam demo -o results")
)]
pub struct DemoArgs {
    /// Output directory.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
    /// Number of ensemble members (foams; 1 to 10⁶).
    #[arg(long, default_value_t = 16, value_name = "M", value_parser = crate::limits::members)]
    pub members: usize,
    /// Bubbles per foam.
    #[arg(long, default_value_t = 100, value_name = "N", value_parser = crate::limits::bubbles)]
    pub n: usize,
    /// Polydispersity (coefficient of variation of R).
    #[arg(long, default_value_t = 0.21, value_name = "P", value_parser = polydispersity)]
    pub polydispersity: f64,
    /// Master seed.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// Sweep step |Δφ| (0.18 → 0.12).
    #[arg(long, value_name = "S", default_value_t = 0.001, value_parser = positive)]
    pub step: f64,
    /// Worker threads (default: all cores; more are clamped to the cores); results do not
    /// depend on it.
    #[arg(long, value_name = "T", value_parser = crate::limits::threads)]
    pub threads: Option<usize>,
}

#[derive(Debug, Args)]
#[command(
    about = "Run the fixed, seeded benchmark suite: run time against error, as JSON for dashboards",
    long_about = "\
Run a fixed, seeded suite of whole relaxations and a sweep, through the same library calls as
relax and sweep, and record for each case the wall time, the process CPU time, the iterations,
the final residuals (eq. 13 net force, eq. 10/11) and, where an exact answer exists, the error
against it:

  hexagonal/SCHEME/TOL   the 12 × 12 hexagonal foam at Δφ = 0.01, centres perturbed by up to
                         1e-3 R0 (seed 1), relaxed at net-force tolerances 1e-2 … 1e-8 by each
                         scheme; error = largest relative deviation of a contact force from
                         the analytic Morse–Witten force (docs/physics.md, Reference 2)
  packed/N/SCHEME/TOL    CV 0.2, seed 1, packed at φ = 0.14 (generate --packed) and relaxed
                         there: N = 100 and 1000 (and 10⁴ with --full); fire at 1e-2 … 1e-8
                         for N = 1000; each scheme at 1e-4 (paper capped at 20 000 iterations)
  sweep/100/fire/1e-4    100 bubbles, CV 0.2, 0.18 → 0.12 by 0.001 (61 relaxations)

Writes DIR/benchmark.json, a list of {name, unit, value} records, every one smaller-is-better
(github-action-benchmark's customSmallerIsBetter input; bencher reads it too), and
DIR/records.json (schema mwfoam-bench/1: one record per case with N, scheme, tolerance, wall
and CPU time, iterations, residuals, error, ε, plus the commit and the machine). Time it on an
otherwise idle machine: docs/benchmarks.md says how to chart it across commits.

The quick suite takes about a minute on 2 cores; --full adds the 10⁴-bubble relaxations and
the paper's scheme at N = 1000 (several minutes). A signal ends it at once (no files).

Example:
  mwfoam bench -o bench
  mwfoam bench --full --threads 1 -o bench-full
  mwfoam bench --large --only packed/100000/ -o bench-large
  mwfoam bench --only hexagonal/ -o bench-hexagonal"
)]
pub struct BenchArgs {
    /// The full suite (adds 10⁴-bubble relaxations and the paper's scheme at N = 1000).
    #[arg(long)]
    pub full: bool,
    /// Add the 10⁵-bubble jammed relaxation (fire, 1e-4 γ, from the packed start): a long
    /// run, about half an hour on 2 cores.
    #[arg(long)]
    pub large: bool,
    /// Only the cases whose name contains TEXT (e.g. `hexagonal/fire`, `packed/1000/`).
    #[arg(long, value_name = "TEXT")]
    pub only: Option<String>,
    /// Worker threads (default: all cores; more than the cores are clamped to them).
    #[arg(long, value_name = "T", value_parser = crate::limits::threads)]
    pub threads: Option<usize>,
    /// Output directory for benchmark.json and records.json (created if missing).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}
