//! The command line: subcommands, flags and the help text that teaches them.

use clap::{Args, Parser, Subcommand};
use mwfoam::solver::Scheme;
use std::path::PathBuf;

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
  mwfoam demo -o results

Logs and progress go to stderr, data to files. On an error the exit code is non-zero
(1: bad input or failed run; 2: bad command line or not implemented yet) and stderr carries
one line naming the problem.";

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
    Demo(DemoArgs),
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

fn scheme(s: &str) -> Result<Scheme, String> {
    s.parse()
}

/// Solver options shared by `relax` and `sweep`.
#[derive(Debug, Clone, Args)]
pub struct SolveArgs {
    /// Relaxation scheme: `fire` (default: exact contact forces at fixed centres + FIRE on the
    /// centres) or `paper` (the paper's fixed-step iteration of section 4, as published).
    #[arg(long, default_value = "fire", value_parser = scheme)]
    pub scheme: Scheme,
    /// Convergence criterion: largest net force on any bubble, in γ (the paper's 1e-4).
    /// The other equilibrium conditions (eqs. 10, 11, 17, F ≥ 0) are checked as well.
    #[arg(long, default_value_t = 1e-4, value_parser = positive, value_name = "T")]
    pub tolerance: f64,
    /// Iteration cap per relaxation (FIRE steps or paper iterations).
    #[arg(long, default_value_t = 200_000, value_name = "K")]
    pub max_iterations: usize,
    /// Worker threads (default: all cores). A single relaxation runs on one thread; results
    /// never depend on this number.
    #[arg(long, value_name = "T")]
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

#[derive(Debug, Args)]
#[command(
    about = "Generate a random overlap-free polydisperse foam (extended XYZ)",
    long_about = format!("\
Generate a random, unjammed, overlap-free configuration of N bubbles at liquid fraction φ
and write it as extended XYZ (OVITO opens it with the box and radii; a `.json` output path
writes an mwfoam state instead).

Radii: log-normal, shifted and scaled so that the sample has mean exactly 1 (= R0) and
coefficient of variation exactly P. Centres: uniformly random in a square box at φ = 0.5,
compressed affinely to the target φ in ten steps, each followed by a soft-disk relaxation
(FIRE) until every pair is at least 1e-3 R0 apart. Works for φ comfortably above jamming
(φ ≳ 0.17); deterministic for a seed. Reports N, the box, the CV and the paper's
polydispersity formula on stderr.

--jammed (a hard-disk packing exactly at the jamming point, O'Hern et al. 2003) and
--aspect other than 1 are accepted but not implemented yet: they exit with code 2.

{UNITS}

Example:
  mwfoam generate --n 100 --polydispersity 0.2 --phi 0.18 --seed 1 -o start.xyz")
)]
pub struct GenerateArgs {
    /// Number of bubbles N (≥ 2).
    #[arg(long, value_name = "N")]
    pub n: usize,
    /// Target polydispersity P = std(R)/⟨R⟩ (coefficient of variation), in [0, 1).
    #[arg(long, value_name = "P", value_parser = polydispersity)]
    pub polydispersity: f64,
    /// Target liquid fraction φ = 1 − Σπr²/(Lx Ly), in (0, 1); ≳ 0.17 for an unjammed start.
    #[arg(long, value_name = "PHI", value_parser = liquid_fraction, required_unless_present = "jammed")]
    pub phi: Option<f64>,
    /// Random seed (the configuration is a deterministic function of it).
    #[arg(long, value_name = "S")]
    pub seed: u64,
    /// Box aspect ratio Lx/Ly. Only 1 (square) is implemented yet.
    #[arg(long, value_name = "A", default_value_t = 1.0, value_parser = positive)]
    pub aspect: f64,
    /// Produce a jammed hard-disk packing at the jamming point instead (NOT IMPLEMENTED YET:
    /// exits with code 2).
    #[arg(long)]
    pub jammed: bool,
    /// Output file: extended XYZ (`.xyz`), or an mwfoam JSON state (`.json`).
    #[arg(short = 'o', long = "output", value_name = "OUT.xyz")]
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

Not converging is a result, not an error: the file says why (reason), and the exit code is 0.
Bad input exits with 1 and one line naming the file, line and value.

{UNITS}

Example:
  mwfoam relax start.xyz --phi 0.14 -o relaxed.json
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
    /// Output JSON state.
    #[arg(short = 'o', long = "output", value_name = "OUT.json")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Sweep the liquid fraction, each step from the previous equilibrium (CSV + states)",
    long_about = format!("\
Sweep the liquid fraction from --from to --to in steps of --step (either direction; default
0.18 → 0.12 by 0.001, the paper's protocol): at each step the box and centres are rescaled
affinely to the new φ, keeping the contacts and forces of the previous equilibrium, and the
foam is relaxed again.

Writes into DIR (created if needed), each file atomically:
  sweep.csv            one row per step: phi, converged, iterations, max_net_force,
                       energy_per_bubble, z, z_nonrattler, contacts, added, removed, wall_s,
                       then z_isostatic, n_rattlers, stop, reason (rewritten after every
                       step, so it is always complete on disk)
  state_<phi>.json     the JSON state of every step (phi with 4 decimals)
  sweep.json           the settings, seed and command line of the run
Progress: one line per step on stderr. A step that does not converge is recorded (converged =
false, stop, reason) and the sweep goes on from the state it reached.

{UNITS}

Example:
  mwfoam sweep start.xyz --from 0.18 --to 0.12 --step 0.001 -o sweep_out")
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
    /// Output directory.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
#[command(
    about = "Run the built-in demo: a small ensemble swept through jamming, with a report",
    long_about = format!("\
The README's main job, with built-in defaults and no input files: generate 4 foams of 100
bubbles (polydispersity CV 0.2, seeds 1..4) unjammed at φ = 0.25, relax them down through
φ = 0.19 in steps of 0.01, then sweep φ = 0.18 → 0.12 in steps of 0.002. Members run in
parallel (rayon); each is independent and deterministic, so results do not depend on the
thread count.

For every member it estimates the jamming point φc by the paper's fit: a straight line through
sqrt(ε) of the eight converged points nearest jamming with ε above 1e-4, extrapolated to ε = 0.
It is reported as liquid fraction φc and as packing fraction 1 − φc, next to the paper's
0.843 ± 0.003.

Writes into DIR:
  member_<k>/sweep.csv     the sweep table of member k (columns as `mwfoam sweep`)
  member_<k>/compress.csv  the steps 0.25 → 0.19 before the sweep
  member_<k>/sweep.json    settings, seed and command
  member_<k>/start.xyz     the generated configuration; member_<k>/final.json the last state
  summary.csv              per φ: mean ε, mean Z without rattlers, fraction converged
  demo.json                the settings, seeds and command line
  report.md                a short report with the numbers
Takes well under a minute in a release build on 2 cores.

{UNITS}

Example:
  mwfoam demo -o results")
)]
pub struct DemoArgs {
    /// Output directory.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
    /// Number of ensemble members (foams); member k uses seed k.
    #[arg(long, default_value_t = 4, value_name = "M")]
    pub members: usize,
    /// Bubbles per foam.
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub n: usize,
    /// Polydispersity (coefficient of variation of R).
    #[arg(long, default_value_t = 0.2, value_name = "P", value_parser = polydispersity)]
    pub polydispersity: f64,
    /// Worker threads (default: all cores); results do not depend on it.
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
}
