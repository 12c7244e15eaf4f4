//! Two bubbles pressed together (Figure 3; docs/physics.md, Reference 1): the change in
//! separation 1 − Δ12/2R0 from overlapping the drawn outlines ([`crate::two_bubble`])
//! against eq. (9) and its linear part 3f/4π, for R1 = 1 + ΔR, R2 = 1 − ΔR at
//! ΔR ∈ [`TWO_BUBBLE_DELTA_R`]. [`run_two_bubble`] writes `two_bubble_table.csv`,
//! `two_bubble.md` and the plots `two_bubble.svg`, `two_bubble_error.svg` with their data
//! (docs/formats.md, "CSV tables").

use super::files::create_dir;
use super::report::write_plot;
use super::StudyError;
use crate::io::{self, fmt_real, CsvTable};
use crate::morse_witten::two_bubble_separation_change;
use crate::render::{Plot, Series, Style};
use crate::two_bubble::{two_bubble_table, TwoBubbleResult, MAX_FORCE};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

/// ΔR/R0 of Figure 3.
pub const TWO_BUBBLE_DELTA_R: [f64; 3] = [0.0, 0.2, 0.4];

/// What to compute: `points` forces evenly spaced up to `max_force`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoBubbleSpec {
    /// Largest force f = F/γ (below [`MAX_FORCE`], where the profile self-intersects).
    pub max_force: f64,
    /// Forces per ΔR (1 to 200).
    pub points: usize,
}

impl TwoBubbleSpec {
    /// The forces max_force k/points, k = 1 … points; refuses a `max_force` at or past
    /// [`MAX_FORCE`] and `points` outside 1 to 200.
    pub fn forces(&self) -> Result<Vec<f64>, StudyError> {
        if self.max_force >= MAX_FORCE {
            return Err(StudyError::Invalid(format!(
                "--max-force {}: the profile self-intersects beyond f = {MAX_FORCE:.3}",
                self.max_force
            )));
        }
        if self.points == 0 || self.points > 200 {
            return Err(StudyError::Invalid(format!(
                "--points {}: need 1 to 200 forces",
                self.points
            )));
        }
        Ok((1..=self.points)
            .map(|k| self.max_force * k as f64 / self.points as f64)
            .collect())
    }
}

/// The linear part of eq. (9), 3f/4π.
fn linear(force: f64) -> f64 {
    3.0 * force / (4.0 * PI)
}

/// The rows of the two-bubble comparison and what they show.
#[derive(Debug, Clone)]
pub struct TwoBubbleOutcome {
    /// Every (ΔR, f), ΔR outer.
    pub rows: Vec<TwoBubbleResult>,
}

impl TwoBubbleOutcome {
    /// The comparison of `spec` (the geometric overlaps are the expensive part).
    pub fn compute(spec: &TwoBubbleSpec) -> Result<Self, StudyError> {
        Ok(Self {
            rows: two_bubble_table(&spec.forces()?, &TWO_BUBBLE_DELTA_R),
        })
    }

    /// The largest |relative error| of eq. (9) against the geometric result.
    pub fn worst_error(&self) -> f64 {
        self.rows
            .iter()
            .fold(0.0, |w: f64, r| w.max(r.eq9_relative_error.abs()))
    }

    /// `two_bubble_table.csv`.
    pub fn table(&self) -> CsvTable {
        let mut table = CsvTable::new(&[
            "delta_r",
            "force",
            "geometric",
            "eq9",
            "eq9_relative_error",
            "linear",
            "linear_relative_error",
        ]);
        for r in &self.rows {
            table.push(&[
                fmt_real(r.delta_r),
                fmt_real(r.force),
                fmt_real(r.separation_change),
                fmt_real(r.eq9),
                fmt_real(r.eq9_relative_error),
                fmt_real(linear(r.force)),
                fmt_real(r.linear_relative_error),
            ]);
        }
        table
    }

    /// `two_bubble.md`: the table and the largest error of eq. (9) for f ≤ `spec.max_force`.
    pub fn report(&self, spec: &TwoBubbleSpec) -> String {
        let mut md = String::new();
        let _ = writeln!(
            md,
            "# Two bubbles (Figure 3)\n\nR1 = 1 + ΔR, R2 = 1 − ΔR pressed together by a point \
             force f: 1 − Δ12/2R0 from overlapping the drawn outlines (geometric) against eq. \
             (9) and its linear part 3f/4π; relative errors are (theory − geometric)/geometric.\n"
        );
        let _ = writeln!(
            md,
            "| ΔR | f | geometric 1 − Δ12/2R0 | eq. (9) | eq. (9) rel. error | linear-only rel. error |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|");
        for r in &self.rows {
            let _ = writeln!(
                md,
                "| {:.1} | {:.3} | {:.6} | {:.6} | {:+.4} | {:+.3} |",
                r.delta_r,
                r.force,
                r.separation_change,
                r.eq9,
                r.eq9_relative_error,
                r.linear_relative_error
            );
        }
        let _ = writeln!(
            md,
            "\nLargest |relative error| of eq. (9) for f ≤ {}: {:.2} % (the paper: below 2 % for \
             f < 0.5).\n\nFiles: two_bubble_table.csv (this table), two_bubble.svg and \
             two_bubble_error.svg with their data beside them (.csv).",
            spec.max_force,
            100.0 * self.worst_error()
        );
        md
    }

    /// Figure 3: the geometric points and eq. (9) for every ΔR, and the linear part.
    pub fn plot(&self, spec: &TwoBubbleSpec) -> Plot {
        let fine: Vec<f64> = (0..=50).map(|k| spec.max_force * k as f64 / 50.0).collect();
        let mut series = Vec::new();
        for &dr in &TWO_BUBBLE_DELTA_R {
            series.push(Series::new(
                format!("geometric, ΔR = {dr}"),
                self.rows
                    .iter()
                    .filter(|r| r.delta_r == dr)
                    .map(|r| (r.force, r.separation_change))
                    .collect(),
                Style::Points,
            ));
            series.push(Series::new(
                format!("eq. (9), ΔR = {dr}"),
                fine.iter()
                    .map(|&f| (f, two_bubble_separation_change(f, dr)))
                    .collect(),
                Style::Line,
            ));
        }
        series.push(Series::new(
            "linear part 3f/4π",
            fine.iter().map(|&f| (f, linear(f))).collect(),
            Style::Dashed,
        ));
        Plot {
            title: "Figure 3: two bubbles, change in separation vs force".into(),
            x_label: "f = F/γ".into(),
            y_label: "1 − Δ12/(2R0)".into(),
            log_x: false,
            log_y: false,
            series,
        }
    }

    /// The relative error of eq. (9) (per cent) against f for every ΔR.
    pub fn error_plot(&self) -> Plot {
        Plot {
            title: "Figure 3: relative error of eq. (9)".into(),
            x_label: "f = F/γ".into(),
            y_label: "(eq. 9 − geometric)/geometric (%)".into(),
            log_x: false,
            log_y: false,
            series: TWO_BUBBLE_DELTA_R
                .iter()
                .map(|&dr| {
                    Series::new(
                        format!("ΔR = {dr}"),
                        self.rows
                            .iter()
                            .filter(|r| r.delta_r == dr)
                            .map(|r| (r.force, 100.0 * r.eq9_relative_error))
                            .collect(),
                        Style::Line,
                    )
                })
                .collect(),
        }
    }
}

/// Compute the comparison of `spec` and write into `dir` (created if missing)
/// `two_bubble_table.csv`, `two_bubble.md`, `two_bubble.svg` and `two_bubble_error.svg`
/// with their data (`.csv` beside them).
pub fn run_two_bubble(spec: &TwoBubbleSpec, dir: &Path) -> Result<TwoBubbleOutcome, StudyError> {
    spec.forces()?;
    create_dir(dir)?;
    let outcome = TwoBubbleOutcome::compute(spec)?;
    outcome.table().write(&dir.join("two_bubble_table.csv"))?;
    io::write_atomic(&dir.join("two_bubble.md"), outcome.report(spec).as_bytes())?;
    write_plot(dir, "two_bubble", &outcome.plot(spec))?;
    write_plot(dir, "two_bubble_error", &outcome.error_plot())?;
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_forces_are_evenly_spaced_and_bad_settings_are_refused() {
        let spec = TwoBubbleSpec {
            max_force: 0.5,
            points: 4,
        };
        assert_eq!(spec.forces().unwrap(), [0.125, 0.25, 0.375, 0.5]);
        let past = TwoBubbleSpec {
            max_force: MAX_FORCE,
            ..spec
        };
        assert!(
            matches!(past.forces(), Err(StudyError::Invalid(m)) if m.contains("self-intersects"))
        );
        let none = TwoBubbleSpec { points: 0, ..spec };
        assert!(matches!(none.forces(), Err(StudyError::Invalid(m)) if m.contains("1 to 200")));
    }
}
