//! The small file formats of a study directory read back: CSV tables (as
//! [`crate::io::CsvTable`] writes them) and JSON settings; the settings comparison that
//! decides whether a directory can be resumed; the fingerprint of an input file.

use super::StudyError;
use crate::foam::Foam;
use crate::io::{self, fmt_real, StateRecord};
use crate::solver::SolverParams;
use std::path::Path;

/// A CSV table read back: header and rows of fields (RFC 4180 quoting, as
/// [`crate::io::csv_row`] writes it; `#` comment lines before the header are skipped).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvText {
    /// The column names.
    pub header: Vec<String>,
    /// The records, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl CsvText {
    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

/// Parse CSV text; `what` names the file in errors.
pub fn parse_csv(text: &str, what: &str) -> Result<CsvText, StudyError> {
    let mut records: Vec<Vec<String>> = Vec::new();
    let mut field = String::new();
    let mut record: Vec<String> = Vec::new();
    let mut quoted = false;
    let mut line = 1;
    let mut chars = text.chars().peekable();
    // Skip comment lines before the header.
    while chars.peek() == Some(&'#') {
        for c in chars.by_ref() {
            if c == '\n' {
                line += 1;
                break;
            }
        }
    }
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                '"' => quoted = false,
                '\n' => {
                    line += 1;
                    field.push(c);
                }
                _ => field.push(c),
            }
            continue;
        }
        match c {
            '"' if field.is_empty() => quoted = true,
            ',' => record.push(std::mem::take(&mut field)),
            '\r' => {}
            '\n' => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
                line += 1;
            }
            _ => field.push(c),
        }
    }
    if quoted {
        return Err(StudyError::Invalid(format!(
            "{what}: unterminated quoted field at line {line}"
        )));
    }
    if !field.is_empty() || !record.is_empty() {
        record.push(field);
        records.push(record);
    }
    let mut it = records.into_iter();
    let header = it
        .next()
        .ok_or_else(|| StudyError::Invalid(format!("{what}: empty CSV file (no header)")))?;
    let rows: Vec<Vec<String>> = it.collect();
    for (k, r) in rows.iter().enumerate() {
        if r.len() != header.len() {
            return Err(StudyError::Invalid(format!(
                "{what}: row {} has {} fields, the header {}",
                k + 1,
                r.len(),
                header.len()
            )));
        }
    }
    Ok(CsvText { header, rows })
}

/// Read and parse a CSV file.
pub fn read_csv(path: &Path) -> Result<CsvText, StudyError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| StudyError::Invalid(format!("{}: cannot read: {e}", path.display())))?;
    parse_csv(&text, &path.display().to_string())
}

/// Read and parse a JSON file.
pub fn read_json(path: &Path) -> Result<serde_json::Value, StudyError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| StudyError::Invalid(format!("{}: cannot read: {e}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| StudyError::Invalid(format!("{}: not valid JSON: {e}", path.display())))
}

/// Write a JSON value atomically, pretty-printed, with a final line break.
pub fn write_json(path: &Path, v: &serde_json::Value) -> Result<(), StudyError> {
    let mut text = serde_json::to_string_pretty(v).expect("a JSON value serialises");
    text.push('\n');
    io::write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// Create `dir` (and parents) if needed.
pub(crate) fn create_dir(dir: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        StudyError::Invalid(format!(
            "{}: cannot create the output directory: {e}",
            dir.display()
        ))
    })
}

/// The 64-bit FNV-1a hash of `bytes` (a fingerprint of an input file, not a security hash).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The first key (in sorted order, recursing into objects) where two settings differ, as
/// "key = a vs b".
pub fn first_difference(a: &serde_json::Value, b: &serde_json::Value) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => {
                        if let Some(d) = first_difference(u, v) {
                            return Some(if d.starts_with('=') {
                                format!("{k} {d}")
                            } else {
                                format!("{k}.{d}")
                            });
                        }
                    }
                    (u, v) => return Some(format!("{k} = {} vs {}", short(u), short(v))),
                }
            }
            None
        }
        _ if a == b => None,
        _ => Some(format!("= {} vs {}", short(Some(a)), short(Some(b)))),
    }
}

fn short(v: Option<&serde_json::Value>) -> String {
    match v {
        None => "(absent)".into(),
        Some(v) => {
            let s = v.to_string();
            if s.chars().count() > 60 {
                format!("{}…", s.chars().take(60).collect::<String>())
            } else {
                s
            }
        }
    }
}

/// The refusal to resume into `dir`, which holds a `what` made with other settings.
pub(crate) fn different_settings(dir: &Path, what: &str, difference: &str) -> StudyError {
    StudyError::Invalid(format!(
        "{}: already holds {what} made with different settings ({difference}, there vs now); \
         use another -o DIR, or the same settings to resume",
        dir.display()
    ))
}

/// Write a generated foam: a JSON state for `.json`, extended XYZ otherwise, recording
/// `generator` and the generator's own comment fields `extra`, the radius distribution, the
/// target and measured polydispersity, the seed and `command` (what made it) in the XYZ
/// comment line (a JSON state records the seed and the command; its box gives φ).
pub fn write_generated(
    path: &Path,
    foam: &Foam,
    seed: u64,
    target_cv: f64,
    command: String,
    mut extra: Vec<(&str, String)>,
) -> Result<(), StudyError> {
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
        extra.extend([
            ("radius_distribution", "lognormal".to_string()),
            ("polydispersity_target", fmt_real(target_cv)),
            ("polydispersity_cv", fmt_real(b.polydispersity_cv())),
            ("polydispersity_paper", fmt_real(b.polydispersity_paper())),
            ("seed", seed.to_string()),
            ("command", command),
        ]);
        io::write_xyz(path, foam, &extra)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_quoted_fields() {
        let rows = [
            vec!["a".to_string(), "b, c".to_string(), "say \"x\"".to_string()],
            vec!["1".to_string(), String::new(), "2".to_string()],
        ];
        let mut t = crate::io::CsvTable::new(&["h1", "h2", "h3"]);
        t.comments.push("settings".into());
        for r in &rows {
            t.push(r);
        }
        let back = parse_csv(&t.to_csv(), "test").unwrap();
        assert_eq!(back.header, vec!["h1", "h2", "h3"]);
        assert_eq!(back.rows, rows.to_vec());
        assert_eq!(back.column("h2"), Some(1));
        assert!(parse_csv("a,b\n1\n", "t").is_err());
        assert!(parse_csv("", "t").is_err());
    }

    #[test]
    fn fnv1a64_matches_the_reference_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn first_difference_names_the_key() {
        let a = serde_json::json!({"n": 1, "p": {"x": 1.0, "y": 2}, "z": [1, 2]});
        let b = serde_json::json!({"n": 1, "p": {"x": 1.5, "y": 2}, "z": [1, 2]});
        assert_eq!(first_difference(&a, &a), None);
        assert_eq!(first_difference(&a, &b).unwrap(), "p.x = 1.0 vs 1.5");
        let c = serde_json::json!({"n": 2});
        assert!(first_difference(&a, &c).unwrap().starts_with("n = 1 vs 2"));
    }
}
