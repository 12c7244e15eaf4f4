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
    /// ε and Z of the state the relaxation reached; None when it reached none
    /// ([`SolveReport::kept_start`]: the overlaps at this φ could not be solved, so the foam
    /// holds no state of this φ and nothing of it is measured).
    pub reached: Option<Reached>,
    /// Bubbles in the foam.
    pub n_bubbles: usize,
    /// Wall time of the step (s).
    pub wall_s: f64,
}

/// What is measured of a state a step reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reached {
    /// ε of eq. (18) per bubble.
    pub energy: f64,
    /// Z, Z without rattlers, Z_c and the contact count.
    pub coord: Coordination,
}

impl Step {
    /// Set φ (affine rescaling at fixed radii), relax with `observe` seeing every iteration
    /// (its [`Control::Stop`] interrupts the relaxation), measure the state reached.
    /// `continued`: through [`solver::relax_at`] instead of one relaxation, so that where one
    /// affine step to φ exceeds the validity limit the foam is walked there in steps of φ,
    /// and a foam past the limit at its own φ is relaxed wetter first; the report then counts
    /// every relaxation made, and a walk that stops before φ (not converged on the way)
    /// reaches no state of this φ.
    pub fn run(
        foam: &mut Foam,
        phi: f64,
        params: &SolverParams,
        continued: bool,
        observe: &mut dyn FnMut(&Progress) -> Control,
    ) -> Result<Self, StudyError> {
        let t = Instant::now();
        let invalid =
            |e| StudyError::Invalid(format!("cannot set the liquid fraction to {phi}: {e}"));
        if !continued {
            foam.set_liquid_fraction(phi).map_err(invalid)?;
            let report = solver::relax_observed(foam, params, observe);
            return Ok(Self::measured(foam, phi, report, true, t));
        }
        let walk = solver::relax_at(foam, phi, params, observe).map_err(invalid)?;
        let report = SolveReport {
            iterations: walk.iterations,
            force_work: walk.force_work,
            ..walk.report
        };
        Ok(Self::measured(foam, phi, report, walk.phi == phi, t))
    }

    /// The step of a relaxation at `phi` that left `foam` (at `phi` where `at_phi`) with
    /// `report`, started at `t`.
    fn measured(foam: &Foam, phi: f64, report: SolveReport, at_phi: bool, t: Instant) -> Self {
        let wall_s = t.elapsed().as_secs_f64();
        let reached = (at_phi && !report.kept_start).then(|| Reached {
            energy: analysis::energy_per_bubble(foam),
            coord: analysis::coordination(foam),
        });
        Self {
            phi,
            reached,
            n_bubbles: foam.len(),
            report,
            wall_s,
        }
    }

    /// The step's row of `sweep.csv`.
    pub fn row(&self) -> SweepRow {
        let r = &self.report;
        SweepRow {
            phi: self.phi,
            converged: r.converged,
            iterations: r.iterations,
            state: self.reached.map(|m| RowState {
                max_net_force: r.max_net_force,
                energy_per_bubble: m.energy,
                z: m.coord.z,
                z_nonrattler: m.coord.z_nonrattler,
                contacts: m.coord.contacts,
                added: r.contacts_added,
                removed: r.contacts_removed,
                z_isostatic: m.coord.z_isostatic,
                n_rattlers: self.n_bubbles - m.coord.nonrattlers,
            }),
            wall_s: Some(self.wall_s),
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
/// decimals), so a row read back and written again is the same bytes. A step that reached
/// no state has no [`RowState`]: its nine measured cells are written empty.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// Liquid fraction φ of the step.
    pub phi: f64,
    /// Whether every equilibrium condition held.
    pub converged: bool,
    /// Iterations of the relaxation (overlap-separating steps included).
    pub iterations: usize,
    /// What was measured of the state the step reached; None when it reached none (its
    /// relaxation could not solve a single iterate at this φ: [`SolveReport::kept_start`]).
    /// Always present in a converged row.
    pub state: Option<RowState>,
    /// Wall time of the step (s); None where unknown (a merged ensemble without
    /// `wall_times.csv`).
    pub wall_s: Option<f64>,
    /// The stop reason's code (`converged`, `max_iterations`, ...).
    pub stop: String,
    /// The stop reason in words when not converged (empty when converged).
    pub reason: String,
}

/// The measured columns of a [`SweepRow`]: all of the state the step reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowState {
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
    /// Z_c = 4 (1 − 1/N') of the non-rattlers.
    pub z_isostatic: f64,
    /// Bubbles with fewer than 3 contacts once the other rattlers are removed.
    pub n_rattlers: usize,
}

/// Where the measured cells sit among the [`deterministic_columns`]: `max_net_force` to
/// `removed`, then `z_isostatic` and `n_rattlers`.
const MEASURED_FIELDS: [usize; 9] = [3, 4, 5, 6, 7, 8, 9, 10, 11];

impl SweepRow {
    /// The fields in [`SWEEP_COLUMNS`] order.
    pub fn fields(&self) -> Vec<String> {
        let mut f = self.deterministic_fields();
        f.insert(WALL_COLUMN, self.wall_text());
        f
    }

    /// The fields in [`deterministic_columns`] order (without `wall_s`).
    pub fn deterministic_fields(&self) -> Vec<String> {
        let measured = match &self.state {
            Some(s) => vec![
                fmt_real(s.max_net_force),
                fmt_real(s.energy_per_bubble),
                fmt_real(s.z),
                fmt_real(s.z_nonrattler),
                s.contacts.to_string(),
                s.added.to_string(),
                s.removed.to_string(),
                fmt_real(s.z_isostatic),
                s.n_rattlers.to_string(),
            ],
            None => vec![String::new(); MEASURED_FIELDS.len()],
        };
        let mut f = vec![
            fmt_real(self.phi),
            self.converged.to_string(),
            self.iterations.to_string(),
        ];
        f.extend(measured);
        f.push(self.stop.clone());
        f.push(self.reason.clone());
        f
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

    /// A row from fields in [`deterministic_columns`] order (`wall_s` unknown). The
    /// measured cells are all filled or all empty (a step that reached no state), and a
    /// converged row has them filled.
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
        let empty = MEASURED_FIELDS
            .iter()
            .filter(|&&k| fields[k].is_empty())
            .count();
        let state = match empty {
            0 => Some(RowState {
                max_net_force: real(3)?,
                energy_per_bubble: real(4)?,
                z: real(5)?,
                z_nonrattler: real(6)?,
                contacts: count(7)?,
                added: count(8)?,
                removed: count(9)?,
                z_isostatic: real(10)?,
                n_rattlers: count(11)?,
            }),
            n if n == MEASURED_FIELDS.len() && !converged => None,
            n if n == MEASURED_FIELDS.len() => {
                return Err(StudyError::Invalid(format!(
                    "{what}: a converged row (φ = {}) has empty cells from max_net_force to \
                     n_rattlers",
                    fields[0]
                )))
            }
            _ => {
                return Err(StudyError::Invalid(format!(
                    "{what}: the row of φ = {} has some of its cells from max_net_force to \
                     n_rattlers empty and not all (all are empty only for a step that \
                     reached no state)",
                    fields[0]
                )))
            }
        };
        Ok(Self {
            phi: real(0)?,
            converged,
            iterations: count(2)?,
            state,
            wall_s: None,
            stop: fields[12].clone(),
            reason: fields[13].clone(),
        })
    }

    /// The row as the analysis needs it. A row without a state is never converged, and the
    /// analysis reads the values of converged rows only: they are NaN there.
    pub fn point(&self) -> SweepPoint {
        let s = self.state;
        SweepPoint {
            phi: self.phi,
            converged: self.converged,
            energy_per_bubble: s.map_or(f64::NAN, |s| s.energy_per_bubble),
            z_nonrattler: s.map_or(f64::NAN, |s| s.z_nonrattler),
            z_isostatic: s.map_or(f64::NAN, |s| s.z_isostatic),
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
            state: Some(RowState {
                max_net_force: 3.0e-5,
                energy_per_bubble: 1.234_567_890_123e-7,
                z: 4.02,
                z_nonrattler: 4.3,
                contacts: 201,
                added: 3,
                removed: 1,
                z_isostatic: 3.95,
                n_rattlers: 7,
            }),
            wall_s: Some(0.123_456),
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

    /// A step that reached no state: its measured cells are empty, they read back as no
    /// state, and a row with only some of them empty, or a converged row without them, is
    /// refused.
    #[test]
    fn a_row_without_a_state_has_empty_measured_cells() {
        let row = SweepRow {
            phi: 0.09,
            converged: false,
            iterations: 400,
            state: None,
            wall_s: Some(0.02),
            stop: "validity_exceeded".into(),
            reason: "Morse-Witten validity exceeded".into(),
        };
        let fields = row.fields();
        let line = crate::io::csv_row(&fields);
        assert_eq!(
            line.trim_end(),
            "0.09,false,400,,,,,,,,0.0200,,,validity_exceeded,Morse-Witten validity exceeded"
        );
        let back = SweepRow::parse(&fields, "t").unwrap();
        assert_eq!(
            back,
            SweepRow {
                wall_s: Some(0.02),
                ..row.clone()
            }
        );
        let p = back.point();
        assert!(!p.converged && p.energy_per_bubble.is_nan());
        let mut partial = fields.clone();
        partial[4] = "0.001".into();
        let e = SweepRow::parse(&partial, "t").unwrap_err().to_string();
        assert!(e.contains("some of its cells"), "{e}");
        let mut converged = fields;
        converged[1] = "true".into();
        let e = SweepRow::parse(&converged, "t").unwrap_err().to_string();
        assert!(e.contains("a converged row"), "{e}");
    }
}
