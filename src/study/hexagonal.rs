//! The hexagonal foam stepped down from its wet limit (Figure 6a; docs/physics.md,
//! Reference 2): a monodisperse lattice relaxed at Δφ = step, 2 step, … below
//! φc = 1 − π/(2√3), each step from the previous one, every step compared with the analytic
//! Morse–Witten solution, Princen's exact result and eq. (20) ([`crate::reference`]).
//!
//! [`hexagonal_steps`] is the loop alone, returning typed rows ([`HexagonalRow`]);
//! [`run_hexagonal`] runs it and writes `hexagonal.csv`, `hexagonal.md`,
//! `eps_hexagonal.svg` and `eps_hexagonal.csv` (docs/formats.md, "Tables (CSV)").
//! A step that did not converge has no equilibrium: its force and ε are `None` (blank in
//! the CSV, "—" in the report), never the previous step's numbers.

use super::files::create_dir;
use super::report::write_plot;
use super::rows::Step;
use super::{Stop, StudyError};
use crate::foam::Foam;
use crate::generate::hexagonal;
use crate::io::{self, fmt_real, CsvTable};
use crate::jamming::log_spaced;
use crate::reference::{eq20, hexagonal_energy, hexagonal_force, hexagonal_wet_limit, princen};
use crate::render::{Plot, Series, Style};
use crate::solver::{Control, Progress, SolverParams, StopReason};
use std::fmt::Write as _;
use std::path::Path;

/// What to run: a `cols` × `rows` lattice stepped down by `step` in Δφ up to `to`.
#[derive(Debug, Clone)]
pub struct HexagonalSpec {
    /// Lattice columns.
    pub cols: usize,
    /// Lattice rows (even, so that the lattice is periodic).
    pub rows: usize,
    /// Step in Δφ = φc − φ.
    pub step: f64,
    /// Largest Δφ (below φc; the equations have no solution past Δφ ≈ 0.02937).
    pub to: f64,
    /// How every step is relaxed.
    pub params: SolverParams,
}

impl Default for HexagonalSpec {
    /// The `mwfoam hexagonal` defaults: 6 × 6, Δφ = 0.001 to 0.03, the default solver.
    fn default() -> Self {
        Self {
            cols: 6,
            rows: 6,
            step: 0.001,
            to: 0.03,
            params: SolverParams::default(),
        }
    }
}

impl HexagonalSpec {
    /// The Δφ of every step: step, 2 step, … ≤ `to` (rounded to 12 decimals); refuses a
    /// `to` at or past φc and a grid of no step or more than 100 000.
    pub fn dphis(&self) -> Result<Vec<f64>, StudyError> {
        let phi_c = hexagonal_wet_limit();
        if self.to >= phi_c {
            return Err(StudyError::Invalid(format!(
                "--to {}: Δφ must stay below the wet limit φc = {phi_c:.6} (φ = φc − Δφ > 0)",
                self.to
            )));
        }
        let count = (self.to / self.step + 1e-9).floor() as usize;
        if count == 0 || count > 100_000 {
            return Err(StudyError::Invalid(format!(
                "--to {} --step {}: makes {count} steps (need 1 to 100000)",
                self.to, self.step
            )));
        }
        Ok((1..=count)
            .map(|s| ((s as f64 * self.step) * 1e12).round() / 1e12)
            .collect())
    }

    /// The lattice at the wet limit, where the study starts (an error for an odd `rows` or
    /// an empty lattice).
    pub fn lattice(&self) -> Result<Foam, StudyError> {
        hexagonal(self.cols, self.rows, hexagonal_wet_limit()).map_err(|e| {
            StudyError::Invalid(format!("--cols {} --rows {}: {e}", self.cols, self.rows))
        })
    }

    /// Refuse settings that cannot run ([`HexagonalSpec::dphis`], [`HexagonalSpec::lattice`])
    /// before any work.
    pub fn check(&self) -> Result<(), StudyError> {
        self.dphis()?;
        self.lattice().map(|_| ())
    }
}

/// The columns of `hexagonal.csv`, in [`HexagonalRow::fields`] order.
pub const HEXAGONAL_COLUMNS: [&str; 15] = [
    "dphi",
    "phi",
    "converged",
    "stop",
    "iterations",
    "contacts",
    "force",
    "force_spread",
    "energy_per_bubble",
    "force_analytic",
    "energy_morse_witten",
    "energy_princen",
    "energy_eq20",
    "rel_dev_morse_witten",
    "rel_dev_princen",
];

/// One step of the hexagonal study: the simulated lattice and the references at its Δφ.
#[derive(Debug, Clone, PartialEq)]
pub struct HexagonalRow {
    /// Δφ = φc − φ.
    pub dphi: f64,
    /// Liquid fraction φ = φc − Δφ.
    pub phi: f64,
    /// Whether every equilibrium condition held at the end of the relaxation.
    pub converged: bool,
    /// Why the relaxation stopped.
    pub stop: StopReason,
    /// Iterations of the relaxation.
    pub iterations: usize,
    /// Contacts of the lattice's network when the relaxation stopped; None when it reached
    /// no state at this Δφ (the overlaps could not be solved).
    pub contacts: Option<usize>,
    /// Mean contact force of the equilibrium (γ); None when the step did not converge.
    pub force: Option<f64>,
    /// Largest − smallest contact force of the equilibrium (γ; 0 in an exact lattice);
    /// None when the step did not converge.
    pub force_spread: Option<f64>,
    /// ε of eq. (18) per bubble of the equilibrium; None when the step did not converge.
    pub energy_per_bubble: Option<f64>,
    /// The analytic Morse–Witten force ([`hexagonal_force`]); None past the validity limit,
    /// where x/R = k f − f²/8 has no root.
    pub force_analytic: Option<f64>,
    /// The analytic Morse–Witten ε ([`hexagonal_energy`]); None past the validity limit.
    pub energy_morse_witten: Option<f64>,
    /// Princen's exact ε at φ ([`princen`]).
    pub energy_princen: f64,
    /// ε of eq. (20) ([`eq20`]).
    pub energy_eq20: f64,
}

/// A number, or None where it is not finite.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// (simulated − reference)/reference.
fn relative_deviation(simulated: Option<f64>, reference: Option<f64>) -> Option<f64> {
    simulated
        .zip(reference)
        .and_then(|(s, r)| finite((s - r) / r))
}

impl HexagonalRow {
    /// The row of a finished `step` at `dphi`, whose relaxed lattice has contact forces
    /// `forces`.
    pub fn new(dphi: f64, step: &Step, forces: &[f64]) -> Self {
        let converged = step.report.converged;
        let (force, force_spread) = if !converged {
            (None, None)
        } else if forces.is_empty() {
            (Some(0.0), Some(0.0))
        } else {
            let mean = forces.iter().sum::<f64>() / forces.len() as f64;
            let lo = forces.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = forces.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (Some(mean), Some(hi - lo))
        };
        Self {
            dphi,
            phi: step.phi,
            converged,
            stop: step.report.stop.clone(),
            iterations: step.report.iterations,
            contacts: step.reached.map(|r| r.coord.contacts),
            force,
            force_spread,
            energy_per_bubble: step.reached.filter(|_| converged).map(|r| r.energy),
            force_analytic: finite(hexagonal_force(dphi)),
            energy_morse_witten: finite(hexagonal_energy(dphi)),
            energy_princen: princen(step.phi),
            energy_eq20: eq20(dphi),
        }
    }

    /// (simulated − analytic Morse–Witten)/analytic ε; None without both.
    pub fn rel_dev_morse_witten(&self) -> Option<f64> {
        relative_deviation(self.energy_per_bubble, self.energy_morse_witten)
    }

    /// (simulated − Princen)/Princen ε; None when the step did not converge.
    pub fn rel_dev_princen(&self) -> Option<f64> {
        relative_deviation(self.energy_per_bubble, finite(self.energy_princen))
    }

    /// The fields in [`HEXAGONAL_COLUMNS`] order: numbers as [`fmt_real`], None empty.
    pub fn fields(&self) -> Vec<String> {
        let opt = |x: Option<f64>| x.map_or(String::new(), fmt_real);
        vec![
            fmt_real(self.dphi),
            fmt_real(self.phi),
            self.converged.to_string(),
            self.stop.code().to_string(),
            self.iterations.to_string(),
            self.contacts.map_or(String::new(), |c| c.to_string()),
            opt(self.force),
            opt(self.force_spread),
            opt(self.energy_per_bubble),
            opt(self.force_analytic),
            opt(self.energy_morse_witten),
            fmt_real(self.energy_princen),
            fmt_real(self.energy_eq20),
            opt(self.rel_dev_morse_witten()),
            opt(self.rel_dev_princen()),
        ]
    }
}

/// What a caller sees of a running hexagonal study (the default methods show nothing).
pub trait HexagonalObserver {
    /// Every iteration of the relaxation at `dphi`.
    fn iteration(&mut self, _dphi: f64, _progress: &Progress) {}
    /// A finished step.
    fn step(&mut self, _row: &HexagonalRow) {}
}

impl HexagonalObserver for () {}

/// Relax the lattice of `spec` at every Δφ of [`HexagonalSpec::dphis`] in turn, starting
/// from the lattice at the wet limit. When `stop` fires the relaxation in progress stops at
/// its next iteration and [`StudyError::Stopped`] is returned. Runs on the caller's rayon
/// pool.
pub fn hexagonal_steps(
    spec: &HexagonalSpec,
    stop: &Stop,
    observer: &mut dyn HexagonalObserver,
) -> Result<Vec<HexagonalRow>, StudyError> {
    let dphis = spec.dphis()?;
    let phi_c = hexagonal_wet_limit();
    let mut foam = spec.lattice()?;
    let mut rows = Vec::with_capacity(dphis.len());
    for dphi in dphis {
        if let Some(cause) = stop.cause() {
            return Err(StudyError::Stopped(cause));
        }
        let step = Step::run(&mut foam, phi_c - dphi, &spec.params, false, &mut |p| {
            observer.iteration(dphi, p);
            if stop.cause().is_some() {
                Control::Stop
            } else {
                Control::Continue
            }
        })?;
        if step.report.stop == StopReason::Interrupted {
            let cause = stop.cause().expect("only a stop interrupts");
            return Err(StudyError::Stopped(cause));
        }
        let row = HexagonalRow::new(dphi, &step, &foam.contacts().force);
        observer.step(&row);
        rows.push(row);
    }
    Ok(rows)
}

/// The rows of a hexagonal study and what they show.
#[derive(Debug, Clone)]
pub struct HexagonalOutcome {
    /// Every step, in order.
    pub rows: Vec<HexagonalRow>,
}

impl HexagonalOutcome {
    /// The Δφ of the steps that did not converge.
    pub fn failed(&self) -> Vec<f64> {
        self.rows
            .iter()
            .filter(|r| !r.converged)
            .map(|r| r.dphi)
            .collect()
    }

    /// The largest |relative deviation| of ε from the analytic Morse–Witten ε over the
    /// converged steps (0 when there is none).
    pub fn worst_deviation(&self) -> f64 {
        self.rows
            .iter()
            .filter_map(HexagonalRow::rel_dev_morse_witten)
            .fold(0.0, |w, d| w.max(d.abs()))
    }

    /// `hexagonal.csv`.
    pub fn table(&self) -> CsvTable {
        let mut table = CsvTable::new(&HEXAGONAL_COLUMNS);
        for r in &self.rows {
            table.push(&r.fields());
        }
        table
    }

    /// `hexagonal.md`: the settings, a table of every step against the references, the
    /// largest deviation and the steps that failed.
    pub fn report(&self, spec: &HexagonalSpec) -> String {
        let phi_c = hexagonal_wet_limit();
        let mut md = String::new();
        let _ = writeln!(
            md,
            "# Hexagonal foam (Figure 6a)\n\n{} × {} monodisperse bubbles stepped down from the \
             wet limit φc = 1 − π/(2√3) = {phi_c:.7}, scheme `{}`, net-force tolerance {:e} γ. \
             Simulated ε against the analytic Morse–Witten solution, Princen's exact result and \
             eq. (20). Relative deviations are (simulated − reference)/reference.\n",
            spec.cols, spec.rows, spec.params.scheme, spec.params.tolerances.net_force
        );
        let _ = writeln!(
            md,
            "| Δφ | converged | f (mwfoam) | f (analytic) | ε (mwfoam) | ε Morse–Witten | ε Princen | ε eq. 20 | vs MW | vs Princen |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
        let dash = || "—".to_string();
        let num = |v: Option<f64>| v.map_or_else(dash, |v| format!("{v:.6e}"));
        for r in &self.rows {
            let _ = writeln!(
                md,
                "| {:.3} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.dphi,
                if r.converged { "yes" } else { r.stop.code() },
                r.force.map_or_else(dash, |f| format!("{f:.6}")),
                r.force_analytic
                    .map_or_else(|| "none".into(), |f| format!("{f:.6}")),
                num(r.energy_per_bubble),
                num(r.energy_morse_witten),
                num(finite(r.energy_princen)),
                num(finite(r.energy_eq20)),
                r.rel_dev_morse_witten()
                    .map_or_else(dash, |d| format!("{d:+.1e}")),
                r.rel_dev_princen()
                    .map_or_else(dash, |d| format!("{d:+.2e}")),
            );
        }
        let failed = self.failed();
        let _ = writeln!(
            md,
            "\nLargest |relative deviation| from the analytic Morse–Witten ε over the converged \
             steps: {:.1e}. {}\n\nThe hexagonal Morse–Witten equations have no solution past \
             x/R = 2k² (f = 4k = 0.35562, Δφ ≈ 0.02937).\n\nFiles: hexagonal.csv (this table), \
             eps_hexagonal.svg with its data eps_hexagonal.csv.",
            self.worst_deviation(),
            if failed.is_empty() {
                "Every step converged.".to_string()
            } else {
                format!(
                    "Not converged at Δφ = {}.",
                    failed
                        .iter()
                        .map(|d| format!("{d:.3}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        );
        md
    }

    /// Figure 6a: the converged steps' ε against Δφ with the three references.
    pub fn plot(&self, spec: &HexagonalSpec) -> Plot {
        let phi_c = hexagonal_wet_limit();
        let limit: f64 = 0.0293;
        let grid = log_spaced(spec.step.min(5e-4), limit.min(spec.to), 80);
        Plot {
            title: format!(
                "Figure 6a: hexagonal foam ({} × {}), ε vs Δφ",
                spec.cols, spec.rows
            ),
            x_label: "Δφ = φc − φ".into(),
            y_label: "ε (eq. 18, per bubble)".into(),
            log_x: true,
            log_y: true,
            series: vec![
                Series::new(
                    "mwfoam (simulation)",
                    self.rows
                        .iter()
                        .filter_map(|r| r.energy_per_bubble.map(|e| (r.dphi, e)))
                        .collect(),
                    Style::Points,
                ),
                Series::new(
                    "Morse–Witten, analytic",
                    grid.iter().map(|&d| (d, hexagonal_energy(d))).collect(),
                    Style::Dashed,
                ),
                Series::new(
                    "Princen (exact)",
                    grid.iter().map(|&d| (d, princen(phi_c - d))).collect(),
                    Style::Line,
                ),
                Series::new(
                    "eq. (20)",
                    grid.iter().map(|&d| (d, eq20(d))).collect(),
                    Style::Dashed,
                ),
            ],
        }
    }
}

/// Run the hexagonal study of `spec` ([`hexagonal_steps`]) and write into `dir` (created
/// if missing) `hexagonal.csv`, `hexagonal.md` and the plot `eps_hexagonal.svg` with its data
/// `eps_hexagonal.csv`. Nothing is written when `stop` fires first.
pub fn run_hexagonal(
    spec: &HexagonalSpec,
    dir: &Path,
    stop: &Stop,
    observer: &mut dyn HexagonalObserver,
) -> Result<HexagonalOutcome, StudyError> {
    spec.check()?;
    create_dir(dir)?;
    let outcome = HexagonalOutcome {
        rows: hexagonal_steps(spec, stop, observer)?,
    };
    outcome.table().write(&dir.join("hexagonal.csv"))?;
    io::write_atomic(&dir.join("hexagonal.md"), outcome.report(spec).as_bytes())?;
    write_plot(dir, "eps_hexagonal", &outcome.plot(spec))?;
    Ok(outcome)
}
