//! One relaxation of a study ([`Step`]) and its row of a sweep table ([`SweepRow`]): the
//! typed form in which steps pass between the sweep, the ensemble, the merge and the
//! analysis, and the one place that writes and reads the columns of `sweep.csv`.

use super::StudyError;
use crate::analysis::{self, Coordination};
use crate::foam::Foam;
use crate::io::fmt_real;
use crate::jamming::SweepPoint;
use crate::solver::{self, Control, Progress, SolveReport, SolverParams};
use std::time::Instant;

/// The columns of `sweep.csv`: the contract's eleven first, then extras.
pub const SWEEP_COLUMNS: [&str; 15] = [
    "phi",
    "converged",
    "iterations",
    "max_net_force",
    "energy_per_bubble",
    "z",
    "z_nonrattler",
    "contacts",
    "added",
    "removed",
    "wall_s",
    "z_isostatic",
    "n_rattlers",
    "stop",
    "reason",
];

/// Where `wall_s`, the one column that depends on the machine, sits in [`SWEEP_COLUMNS`].
const WALL_COLUMN: usize = 10;

/// The columns of a row without `wall_s` (a merged ensemble's `members.csv`).
pub fn deterministic_columns() -> Vec<&'static str> {
    SWEEP_COLUMNS
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != WALL_COLUMN)
        .map(|(_, c)| *c)
        .collect()
}

/// What one relaxation at one φ produced.
#[derive(Debug, Clone)]
pub struct Step {
    /// The φ asked for (the grid value).
    pub phi: f64,
    /// The solver's report.
    pub report: SolveReport,
    /// ε of eq. (18) per bubble of the relaxed foam.
    pub energy: f64,
    /// Z, Z without rattlers, Z_c and the contact count of the relaxed foam.
    pub coord: Coordination,
    /// Bubbles in the foam.
    pub n_bubbles: usize,
    /// Wall time of the step (s).
    pub wall_s: f64,
}

impl Step {
    /// Set φ (affine rescaling at fixed radii), relax with `observe` seeing every iteration
    /// (its [`Control::Stop`] interrupts the relaxation), measure.
    pub fn run(
        foam: &mut Foam,
        phi: f64,
        params: &SolverParams,
        observe: &mut dyn FnMut(&Progress) -> Control,
    ) -> Result<Self, StudyError> {
        let t = Instant::now();
        foam.set_liquid_fraction(phi).map_err(|e| {
            StudyError::Invalid(format!("cannot set the liquid fraction to {phi}: {e}"))
        })?;
        let report = solver::relax_observed(foam, params, observe);
        let wall_s = t.elapsed().as_secs_f64();
        Ok(Self {
            phi,
            energy: analysis::energy_per_bubble(foam),
            coord: analysis::coordination(foam),
            n_bubbles: foam.len(),
            report,
            wall_s,
        })
    }

    /// The step's row of `sweep.csv`.
    pub fn row(&self) -> SweepRow {
        let r = &self.report;
        let c = &self.coord;
        SweepRow {
            phi: self.phi,
            converged: r.converged,
            iterations: r.iterations,
            max_net_force: r.max_net_force,
            energy_per_bubble: self.energy,
            z: c.z,
            z_nonrattler: c.z_nonrattler,
            contacts: c.contacts,
            added: r.contacts_added,
            removed: r.contacts_removed,
            wall_s: Some(self.wall_s),
            z_isostatic: c.z_isostatic,
            n_rattlers: self.n_bubbles - c.nonrattlers,
            stop: r.stop.code().to_string(),
            reason: if r.converged {
                String::new()
            } else {
                r.stop.to_string()
            },
        }
    }
}

/// One row of a sweep table ([`SWEEP_COLUMNS`]), typed. Every number is written as the
/// shortest text that reads back to the same value ([`fmt_real`]; `wall_s` to 4
/// decimals), so a row read back and written again is the same bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// Liquid fraction φ of the step.
    pub phi: f64,
    /// Whether every equilibrium condition held.
    pub converged: bool,
    /// Iterations of the relaxation.
    pub iterations: usize,
    /// Largest net force |eq. 13| at the end (γ).
    pub max_net_force: f64,
    /// ε of eq. (18) per bubble.
    pub energy_per_bubble: f64,
    /// Z over all bubbles.
    pub z: f64,
    /// Z over non-rattlers.
    pub z_nonrattler: f64,
    /// Contacts of the final network.
    pub contacts: usize,
    /// Contacts created during the relaxation.
    pub added: usize,
    /// Contacts removed during the relaxation.
    pub removed: usize,
    /// Wall time of the step (s); None where unknown (a merged ensemble without
    /// `wall_times.csv`).
    pub wall_s: Option<f64>,
    /// Z_c = 4 (1 − 1/N') of the non-rattlers.
    pub z_isostatic: f64,
    /// Bubbles with fewer than 3 contacts once the other rattlers are removed.
    pub n_rattlers: usize,
    /// The stop reason's code (`converged`, `max_iterations`, ...).
    pub stop: String,
    /// The stop reason in words when not converged (empty when converged).
    pub reason: String,
}

impl SweepRow {
    /// The fields in [`SWEEP_COLUMNS`] order.
    pub fn fields(&self) -> Vec<String> {
        let mut f = self.deterministic_fields();
        f.insert(WALL_COLUMN, self.wall_text());
        f
    }

    /// The fields in [`deterministic_columns`] order (without `wall_s`).
    pub fn deterministic_fields(&self) -> Vec<String> {
        vec![
            fmt_real(self.phi),
            self.converged.to_string(),
            self.iterations.to_string(),
            fmt_real(self.max_net_force),
            fmt_real(self.energy_per_bubble),
            fmt_real(self.z),
            fmt_real(self.z_nonrattler),
            self.contacts.to_string(),
            self.added.to_string(),
            self.removed.to_string(),
            fmt_real(self.z_isostatic),
            self.n_rattlers.to_string(),
            self.stop.clone(),
            self.reason.clone(),
        ]
    }

    /// `wall_s` as written: 4 decimals, empty when unknown.
    pub fn wall_text(&self) -> String {
        self.wall_s.map_or(String::new(), |w| format!("{w:.4}"))
    }

    /// A row from fields in [`SWEEP_COLUMNS`] order; `what` names the file in errors.
    pub fn parse(fields: &[String], what: &str) -> Result<Self, StudyError> {
        if fields.len() != SWEEP_COLUMNS.len() {
            return Err(StudyError::Invalid(format!(
                "{what}: a sweep row has {} fields, not {}",
                fields.len(),
                SWEEP_COLUMNS.len()
            )));
        }
        let mut rest = fields.to_vec();
        let wall = rest.remove(WALL_COLUMN);
        let mut row = Self::parse_deterministic(&rest, what)?;
        row.wall_s = parse_wall(&wall, what)?;
        Ok(row)
    }

    /// A row from fields in [`deterministic_columns`] order (`wall_s` unknown).
    pub fn parse_deterministic(fields: &[String], what: &str) -> Result<Self, StudyError> {
        if fields.len() != SWEEP_COLUMNS.len() - 1 {
            return Err(StudyError::Invalid(format!(
                "{what}: a sweep row without wall_s has {} fields, not {}",
                fields.len(),
                SWEEP_COLUMNS.len() - 1
            )));
        }
        let real = |k: usize| parse_real(&fields[k], what);
        let count = |k: usize| parse_count(&fields[k], what);
        let converged = match fields[1].as_str() {
            "true" => true,
            "false" => false,
            other => {
                return Err(StudyError::Invalid(format!(
                    "{what}: converged {other:?} is neither true nor false"
                )))
            }
        };
        Ok(Self {
            phi: real(0)?,
            converged,
            iterations: count(2)?,
            max_net_force: real(3)?,
            energy_per_bubble: real(4)?,
            z: real(5)?,
            z_nonrattler: real(6)?,
            contacts: count(7)?,
            added: count(8)?,
            removed: count(9)?,
            wall_s: None,
            z_isostatic: real(10)?,
            n_rattlers: count(11)?,
            stop: fields[12].clone(),
            reason: fields[13].clone(),
        })
    }

    /// The row as the analysis needs it.
    pub fn point(&self) -> SweepPoint {
        SweepPoint {
            phi: self.phi,
            converged: self.converged,
            energy_per_bubble: self.energy_per_bubble,
            z_nonrattler: self.z_nonrattler,
            z_isostatic: self.z_isostatic,
        }
    }
}

fn parse_real(s: &str, what: &str) -> Result<f64, StudyError> {
    s.trim()
        .parse()
        .map_err(|_| StudyError::Invalid(format!("{what}: {s:?} is not a number")))
}

fn parse_count(s: &str, what: &str) -> Result<usize, StudyError> {
    s.trim()
        .parse()
        .map_err(|_| StudyError::Invalid(format!("{what}: {s:?} is not a whole number")))
}

/// `wall_s` read back: empty is unknown.
pub(crate) fn parse_wall(s: &str, what: &str) -> Result<Option<f64>, StudyError> {
    if s.is_empty() {
        Ok(None)
    } else {
        parse_real(s, what).map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_read_back_writes_the_same_fields() {
        let row = SweepRow {
            phi: 0.12,
            converged: false,
            iterations: 20_000,
            max_net_force: 3.0e-5,
            energy_per_bubble: 1.234_567_890_123e-7,
            z: 4.02,
            z_nonrattler: 4.3,
            contacts: 201,
            added: 3,
            removed: 1,
            wall_s: Some(0.123_456),
            z_isostatic: 3.95,
            n_rattlers: 7,
            stop: "max_iterations".into(),
            reason: "20000 iterations, \"capped\", not converged".into(),
        };
        let fields = row.fields();
        assert_eq!(fields.len(), SWEEP_COLUMNS.len());
        assert_eq!(fields[WALL_COLUMN], "0.1235");
        let back = SweepRow::parse(&fields, "t").unwrap();
        assert_eq!(back.fields(), fields);
        assert_eq!(back.wall_s, Some(0.1235));
        let det = SweepRow::parse_deterministic(&row.deterministic_fields(), "t").unwrap();
        assert_eq!(det.deterministic_fields(), row.deterministic_fields());
        assert_eq!(det.wall_s, None);
        assert_eq!(det.wall_text(), "");
        assert_eq!(deterministic_columns().len(), SWEEP_COLUMNS.len() - 1);
        assert!(!deterministic_columns().contains(&"wall_s"));
        let mut bad = fields.clone();
        bad[1] = "yes".into();
        assert!(SweepRow::parse(&bad, "t").is_err());
        assert!(SweepRow::parse(&fields[1..], "t").is_err());
    }
}
