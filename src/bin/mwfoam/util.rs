//! Errors, the recorded command line, thread pools and small file helpers.

use mwfoam::io::IoError;
use std::fmt;
use std::path::Path;

/// Why a command failed. Displays as one sentence naming the problem.
#[derive(Debug)]
pub enum CliError {
    /// A file could not be read or written (the message names file, line, value).
    Io(IoError),
    /// Bad input or settings (exit code 1).
    Input(String),
    /// A feature that is accepted on the command line but not implemented yet (exit code 2).
    NotImplemented(String),
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Io(_) | CliError::Input(_) => 1,
            CliError::NotImplemented(_) => 2,
        }
    }
}

impl CliError {
    /// An input error prefixed with the file it concerns (other errors name their file).
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            CliError::Input(s) => CliError::Input(format!("{}: {s}", path.display())),
            e => e,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Io(e) => write!(f, "{e}"),
            CliError::Input(s) => f.write_str(s),
            CliError::NotImplemented(s) => write!(f, "not implemented yet: {s}"),
        }
    }
}

impl From<IoError> for CliError {
    fn from(e: IoError) -> Self {
        CliError::Io(e)
    }
}

/// `s` on one line: line breaks and runs of whitespace become single spaces.
pub fn single_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A clap parse error as one line: its message paragraphs (without the usage block and the
/// "for more information" line) joined, then a pointer to `--help`.
pub fn one_line_clap_error(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let parts: Vec<String> = text
        .split("\n\n")
        .map(single_line)
        .filter(|p| !p.is_empty() && !p.starts_with("Usage:") && !p.starts_with("For more"))
        .collect();
    format!("{} (see --help)", parts.join("; "))
}

/// The command line of this process, as a shell would read it back (`mwfoam` first).
pub fn command_line() -> String {
    let mut words = vec!["mwfoam".to_string()];
    words.extend(std::env::args().skip(1).map(|a| shell_quote(&a)));
    words.join(" ")
}

fn shell_quote(a: &str) -> String {
    let plain = !a.is_empty()
        && a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', r"'\''"))
    }
}

/// A rayon pool with `threads` workers (all cores if None).
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    if threads == Some(0) {
        return Err(CliError::Input(
            "--threads 0: need at least one thread".into(),
        ));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Input(format!("cannot start the thread pool: {e}")))
}

/// Create `dir` (and parents) if needed.
pub fn ensure_dir(dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        CliError::Input(format!(
            "{}: cannot create the output directory: {e}",
            dir.display()
        ))
    })
}

/// The `seed=` value of an extended XYZ comment line (line 2), if any (as `generate` writes).
pub fn xyz_seed(path: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    let comment = text.lines().nth(1)?;
    comment.split_whitespace().find_map(|w| {
        let (k, v) = w.split_once('=')?;
        if k.eq_ignore_ascii_case("seed") {
            v.trim_matches('"').parse().ok()
        } else {
            None
        }
    })
}

/// Print the readers' warnings on stderr.
pub fn print_warnings(warnings: &[String]) {
    for w in warnings {
        eprintln!("mwfoam: warning: {}", single_line(w));
    }
}

/// A CSV table read back: header and rows of fields (RFC 4180 quoting, as
/// `mwfoam::io::csv_row` writes it; `#` comment lines before the header are skipped).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvText {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl CsvText {
    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

/// Parse CSV text; `what` names the file in errors.
pub fn parse_csv(text: &str, what: &str) -> Result<CsvText, CliError> {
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
        return Err(CliError::Input(format!(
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
        .ok_or_else(|| CliError::Input(format!("{what}: empty CSV file (no header)")))?;
    let rows: Vec<Vec<String>> = it.collect();
    for (k, r) in rows.iter().enumerate() {
        if r.len() != header.len() {
            return Err(CliError::Input(format!(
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
pub fn read_csv(path: &Path) -> Result<CsvText, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("{}: cannot read: {e}", path.display())))?;
    parse_csv(&text, &path.display().to_string())
}

/// Read and parse a JSON file.
pub fn read_json(path: &Path) -> Result<serde_json::Value, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("{}: cannot read: {e}", path.display())))?;
    serde_json::from_str(&text)
        .map_err(|e| CliError::Input(format!("{}: not valid JSON: {e}", path.display())))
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
        let mut t = mwfoam::io::CsvTable::new(&["h1", "h2", "h3"]);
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
}
