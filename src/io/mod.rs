//! Files: the JSON state, extended XYZ, plain `x y r` text, CSV tables.
//!
//! | format (section of docs/formats.md) | read | write | keeps contacts |
//! |---|---|---|---|
//! | JSON state ([`state`], schema `mwfoam-state/1`; "JSON state") | [`read_state`], [`read_state_record`] | [`write_state`] | yes: shifts, forces, x_ij, x_ji, exactly |
//! | extended XYZ ([`xyz`], OVITO/ASE; "Extended XYZ") | [`read_xyz`] | [`write_state_xyz`], [`write_state_file_xyz`], [`write_xyz`] | no (per-bubble energy, net force, rattler flag and contact count are written) |
//! | plain text ([`text`], `x y r` per line, box given separately; "Plain `x y r` text") | [`read_text`] | — | no |
//! | CSV tables ("CSV tables") | — | [`write_csv`], [`CsvTable`] | — |
//!
//! Units everywhere: lengths in R0 (the mean radius), forces in γ (docs/formats.md, "Units
//! and conventions common to all files").
//!
//! [`read_input`] picks the reader from the file extension (`.json`, `.xyz`/`.extxyz`,
//! anything else is plain text and needs the box). Each reader is a thin wrapper: it reads
//! the file and hands its text to [`parse_state`] (or [`parse_state_record`]),
//! [`parse_xyz`] or [`parse_text`], which take the text and a path that only names the file
//! in messages (for text that never was a file, e.g. from a fuzzer or a network).
//!
//! # Validation
//!
//! Every reader checks its input and fails with an [`IoError`] whose message names the file,
//! the line (1-based) or JSON field, and the bubble or contact at fault: non-finite or
//! non-positive radii, non-finite coordinates, a non-positive box, fewer than 2 bubbles,
//! two centres closer than 1e-9 R0 after wrapping (R0 the mean radius; both bubbles are
//! named), a bubble diameter above half the shorter box side
//! ([`crate::foam::FoamError::BubbleTooLarge`]), truncated or malformed files, wrong column
//! counts, unparsable numbers, duplicate or inconsistent header counts.
//!
//! What is suspicious but readable is returned as data in [`Loaded::warnings`] (the library
//! never prints): above all a radius column that is really a diameter. A foam's disks cover
//! the fraction 1 − φ < 1 of the box, so when Σ π r² / (Lx Ly) > 1 the column cannot hold
//! radii; with r/2 the coverage would be a quarter of that. Positions outside the box are
//! wrapped into it and counted in [`Loaded::wrapped`] (contact image shifts are adjusted so
//! every contact joins the same two bubble images).
//!
//! # Writing
//!
//! Every writer goes through [`write_atomic`]: the bytes go to `<path>.tmp` in the same
//! directory, are synced, and the temporary file is renamed over `<path>`, so an interrupted
//! run leaves either the old file or the new one, never half a file. A symbolic link is
//! followed (the link stays, its target is replaced); character devices and FIFOs
//! (`/dev/null`, a named pipe) are written through; directories, block devices and sockets
//! are refused ([`output_target`]). Every reader goes through [`read_to_string`]: regular
//! files of at most [`MAX_INPUT_BYTES`] only.

pub mod state;
pub mod text;
pub mod xyz;

pub use state::{
    parse_state, parse_state_record, read_state, read_state_record, write_state, ContactDetail,
    ParamsRecord, StateRecord, MAX_IMAGE_SHIFT, STATE_SCHEMA,
};
pub use text::{parse_text, read_text};
pub use xyz::{
    format_state_xyz, format_xyz, parse_xyz, parse_xyz_key, parse_xyz_seed, read_xyz,
    read_xyz_seed, write_state_file_xyz, write_state_xyz, write_xyz,
};

use crate::bubbles::Bubbles;
use crate::contacts::ContactStore;
use crate::foam::{Foam, FoamError};
use crate::math::{Real, Vec2};
use crate::space::PeriodicBox;
use std::collections::HashMap;
use std::fmt;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Where in a file something went wrong: the file, and when known the line (1-based),
/// column and JSON field. Displays as `foam.xyz, line 7` or `state.json, field radii[3]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The file (or, for text that never was a file, the name given to the parser).
    pub path: PathBuf,
    /// The line, 1-based (text formats).
    pub line: Option<usize>,
    /// The column, 1-based (a JSON syntax error).
    pub column: Option<usize>,
    /// The JSON field, e.g. `radii[3]` or `contact_details[2].shift`.
    pub field: Option<String>,
}

impl Location {
    /// The whole file.
    pub fn file(path: &Path) -> Self {
        Self {
            path: path.to_path_buf(),
            line: None,
            column: None,
            field: None,
        }
    }

    /// A line of the file (1-based).
    pub fn line(path: &Path, line: usize) -> Self {
        Self {
            line: Some(line),
            ..Self::file(path)
        }
    }

    /// A field of a JSON file, e.g. `radii[3]`.
    pub fn field(path: &Path, field: impl Into<String>) -> Self {
        Self {
            field: Some(field.into()),
            ..Self::file(path)
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(l) = self.line {
            write!(f, ", line {l}")?;
        }
        if let Some(c) = self.column {
            write!(f, ", column {c}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ", field {field}")?;
        }
        Ok(())
    }
}

/// A number in a message: as Rust prints it between 1e-4 and 1e15 (`0.5`, `-1`), in
/// scientific notation outside (`1e-300`, not three hundred digits).
pub fn number(x: Real) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn line_note(line: &Option<usize>) -> String {
    match line {
        Some(l) => format!(" (line {l})"),
        None => String::new(),
    }
}

/// Why a file could not be read or written. Every message starts with the [`Location`]
/// (boxed to keep the error small).
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system refused a read, write, rename or directory creation.
    #[error("{at}: cannot {action}: {source}")]
    Io {
        /// The file.
        at: Box<Location>,
        /// What was attempted, as a verb phrase (`read`, `create`, `rename into place`).
        action: &'static str,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A JSON state that is not valid JSON or does not have the state's keys and types
    /// (docs/formats.md, "JSON state").
    #[error("{at}: malformed JSON: {message}")]
    Json {
        /// The file, with line and column of a syntax error.
        at: Box<Location>,
        /// serde_json's description.
        message: String,
    },
    /// The file ends before what its header or syntax announced (fewer bubble lines than
    /// the XYZ count, a JSON document cut off).
    #[error("{at}: the file is truncated: {detail}")]
    Truncated {
        /// The file (and the line where it ends).
        at: Box<Location>,
        /// What was missing.
        detail: String,
    },
    #[error(
        "{at}: unexpected line after the {expected} bubbles announced on line 1 (only \
         single-frame files are read; is the count on line 1 right?)"
    )]
    /// An extended XYZ file with lines after its frame (docs/formats.md, "Extended XYZ":
    /// one frame only).
    ExtraLines {
        /// The first extra line.
        at: Box<Location>,
        /// The bubble count of line 1.
        expected: usize,
    },
    #[error("{at}: expected {expected} columns ({layout}), found {found}")]
    /// A bubble line of an XYZ or plain text file with the wrong number of columns.
    Columns {
        /// The line.
        at: Box<Location>,
        /// Columns the format (or the XYZ `Properties=`) asks for.
        expected: usize,
        /// Columns on the line.
        found: usize,
        /// The expected columns by name (e.g. `x y r`).
        layout: String,
    },
    #[error("{at}: cannot parse {field} {text:?} as a number")]
    /// A value of a text format (extended XYZ, plain text) that does not parse as a number.
    Number {
        /// The line or field.
        at: Box<Location>,
        /// What the value is (a column name, the bubble count, a `Lattice=` entry).
        field: String,
        /// The text found.
        text: String,
    },
    #[error(
        "{at}: the comment line has no Lattice=\"Lx 0 0 0 Ly 0 0 0 Lz\" (the periodic box); \
         add it, or read the file as plain `x y r` text with the box given separately"
    )]
    /// An extended XYZ comment line without `Lattice=` (the box; docs/formats.md,
    /// "Extended XYZ").
    MissingLattice {
        /// The comment line (line 2).
        at: Box<Location>,
    },
    #[error("{at}: Properties={properties} has no {column} column")]
    /// An extended XYZ `Properties=` without a column the reader needs (`pos`, `radius`).
    MissingColumn {
        /// The comment line.
        at: Box<Location>,
        /// The missing column.
        column: String,
        /// The `Properties=` value found.
        properties: String,
    },
    /// A malformed header: the XYZ count line or comment line (unbalanced quotes, a
    /// `Lattice=` that is not a diagonal 2D box, an unreadable `Properties=`).
    #[error("{at}: {detail}")]
    BadHeader {
        /// The header line.
        at: Box<Location>,
        /// What is wrong, as a sentence.
        detail: String,
    },
    #[error("{at}: duplicate header key {key:?}")]
    /// An extended XYZ comment line that gives a key twice.
    DuplicateKey {
        /// The comment line.
        at: Box<Location>,
        /// The key.
        key: String,
    },
    #[error("{at}: {what} is {declared} but {found} found")]
    /// Lists of a JSON state whose lengths disagree: `positions` or `bubble_energy` against
    /// `radii`, `n_bubbles` or `n_contacts` against the lists, `contacts` against
    /// `contact_details`.
    CountMismatch {
        /// The field.
        at: Box<Location>,
        /// What is counted.
        what: String,
        /// The count the file declares.
        declared: usize,
        /// The count of the data.
        found: usize,
    },
    #[error("{at}: bubble {bubble}: radius {} is not finite and positive", number(*.radius))]
    /// A radius that is not finite and positive.
    BadRadius {
        /// The line or field.
        at: Box<Location>,
        /// The bubble (0-based).
        bubble: usize,
        /// The radius read (R0).
        radius: Real,
    },
    #[error("{at}: bubble {bubble}: {axis} coordinate {} is not finite", number(*.value))]
    /// A centre coordinate that is not finite.
    BadCoordinate {
        /// The line or field.
        at: Box<Location>,
        /// The bubble (0-based).
        bubble: usize,
        /// `x` or `y`.
        axis: char,
        /// The coordinate read (R0).
        value: Real,
    },
    #[error(
        "{at}: box sides must be finite and positive, got Lx = {}, Ly = {}",
        number(*.lx),
        number(*.ly)
    )]
    /// Box sides that are not finite and positive.
    BadBox {
        /// Where the box was read (`box`, `Lattice=`, or the caller's box for plain text).
        at: Box<Location>,
        /// Side along x (R0).
        lx: Real,
        /// Side along y (R0).
        ly: Real,
    },
    #[error("{at}: a foam needs at least 2 bubbles, found {found}")]
    /// Fewer than 2 bubbles.
    TooFewBubbles {
        /// The file.
        at: Box<Location>,
        /// Bubbles found.
        found: usize,
    },
    #[error(
        "{at}: bubbles {first}{} and {second}{} have coincident centres: distance {distance:e} \
         after wrapping into the box, below 1e-9 R0", line_note(.first_line), line_note(.second_line)
    )]
    /// Two centres closer than 1e-9 R0 after wrapping into the box.
    CoincidentCentres {
        /// The file.
        at: Box<Location>,
        /// The first bubble (0-based).
        first: usize,
        /// The second bubble (0-based).
        second: usize,
        /// The line of the first bubble (text formats).
        first_line: Option<usize>,
        /// The line of the second bubble (text formats).
        second_line: Option<usize>,
        /// Their minimum-image distance (R0).
        distance: Real,
    },
    /// A foam-level check failed, above all [`FoamError::BubbleTooLarge`].
    #[error("{at}: {source}{hint}")]
    Foam {
        /// The file.
        at: Box<Location>,
        /// The foam's check that failed.
        #[source]
        source: FoamError,
        /// Extra advice (e.g. "is the radius column a diameter?"), empty if none.
        hint: String,
    },
    #[error("{at}: contact {contact}: {detail}")]
    /// A contact of a JSON state that is not one: a bubble index out of range or the same
    /// bubble twice, a non-finite force or deformation, an image shift beyond
    /// [`MAX_IMAGE_SHIFT`], an entry of `contacts` that disagrees with `contact_details`.
    BadContact {
        /// The field.
        at: Box<Location>,
        /// The contact (0-based, in the file's order).
        contact: usize,
        /// What is wrong, as a sentence.
        detail: String,
    },
    #[error(
        "{at}: unsupported schema {found:?} (this mwfoam reads {})",
        state::STATE_SCHEMA
    )]
    /// A JSON state whose `schema` is not [`STATE_SCHEMA`].
    Schema {
        /// The `schema` field.
        at: Box<Location>,
        /// The schema found.
        found: String,
    },
    /// A path or argument a reader or writer cannot take: a box given for a file that
    /// carries its own, an input that is not a regular file or is larger than
    /// [`MAX_INPUT_BYTES`], an output that is a directory, block device or socket
    /// ([`output_target`]).
    #[error("{at}: {detail}")]
    BadParameter {
        /// The field.
        at: Box<Location>,
        /// What is wrong, as a sentence.
        detail: String,
    },
    #[error(
        "{at}: a plain `x y r` file does not carry the box: give it (Lx Ly), or use extended \
         XYZ with Lattice= or a JSON state"
    )]
    /// A plain `x y r` file read without a box (docs/formats.md, "Plain `x y r` text").
    NeedBox {
        /// The file.
        at: Box<Location>,
    },
    #[error(
        "{at}: extended XYZ comment key {key:?} must be non-empty, without spaces, quotes or '='"
    )]
    /// A key for an extended XYZ comment line that cannot be written so that readers parse
    /// it back (empty, or with spaces, quotes or `=`).
    BadCommentKey {
        /// The file being written.
        at: Box<Location>,
        /// The key.
        key: String,
    },
}

impl IoError {
    /// Where the error happened.
    pub fn location(&self) -> &Location {
        match self {
            IoError::Io { at, .. }
            | IoError::Json { at, .. }
            | IoError::Truncated { at, .. }
            | IoError::ExtraLines { at, .. }
            | IoError::Columns { at, .. }
            | IoError::Number { at, .. }
            | IoError::MissingLattice { at }
            | IoError::MissingColumn { at, .. }
            | IoError::BadHeader { at, .. }
            | IoError::DuplicateKey { at, .. }
            | IoError::CountMismatch { at, .. }
            | IoError::BadRadius { at, .. }
            | IoError::BadCoordinate { at, .. }
            | IoError::BadBox { at, .. }
            | IoError::TooFewBubbles { at, .. }
            | IoError::CoincidentCentres { at, .. }
            | IoError::Foam { at, .. }
            | IoError::BadContact { at, .. }
            | IoError::Schema { at, .. }
            | IoError::BadParameter { at, .. }
            | IoError::NeedBox { at }
            | IoError::BadCommentKey { at, .. } => at,
        }
    }
}

/// A foam read from a file, with what the reader noticed.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// The foam, positions wrapped into the box (contacts only from a JSON state).
    pub foam: Foam,
    /// Suspicious but readable things, one sentence each (e.g. radius vs diameter).
    pub warnings: Vec<String>,
    /// How many bubble centres lay outside the box and were wrapped into it.
    pub wrapped: usize,
}

/// Read any supported input: `.json` as a JSON state, `.xyz`/`.extxyz` as extended XYZ,
/// anything else as plain `x y r` text, which needs `box_sides` = (Lx, Ly). A box given
/// for a JSON or XYZ file is refused (the file carries its own).
pub fn read_input(path: &Path, box_sides: Option<(Real, Real)>) -> Result<Loaded, IoError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let own_box = |what: &str| IoError::BadParameter {
        at: Location::file(path).into(),
        detail: format!("{what} carries its own box; do not give one"),
    };
    match ext.as_deref() {
        Some("json") => match box_sides {
            None => read_state(path),
            Some(_) => Err(own_box("a JSON state")),
        },
        Some("xyz") | Some("extxyz") => match box_sides {
            None => read_xyz(path),
            Some(_) => Err(own_box("an extended XYZ file")),
        },
        _ => match box_sides {
            Some((lx, ly)) => read_text(path, lx, ly),
            None => Err(IoError::NeedBox {
                at: Location::file(path).into(),
            }),
        },
    }
}

/// Write `bytes` to `path`, the one place every output goes through. What happens depends on
/// what `path` is (see [`output_target`]):
///
/// - a missing path or a regular file: written atomically, to `<path>.tmp` in the same
///   directory, synced, then renamed over `path`; on failure the temporary file is removed
///   and `path` is untouched;
/// - a symbolic link: followed (to the end of a chain); the link stays, and its target is
///   treated as above (a regular target is replaced atomically in its own directory);
/// - a character device or a FIFO (`/dev/null`, `/dev/stdout`, a named pipe): written
///   through, in place (not atomic: there is nothing to rename);
/// - anything else (a directory, a block device, a socket, a link to a missing file): refused,
///   and nothing is written.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let io_err = |action: &'static str, source: std::io::Error| IoError::Io {
        at: Location::file(path).into(),
        action,
        source,
    };
    let target = match output_target(path)? {
        OutputTarget::WriteThrough(target) => {
            let mut f = fs::OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(|e| io_err("open", e))?;
            return f.write_all(bytes).map_err(|e| io_err("write", e));
        }
        OutputTarget::Replace(target) => target,
    };
    let tmp = tmp_path(&target);
    let result = (|| {
        let mut f = fs::File::create(&tmp).map_err(|e| io_err("create the temporary file", e))?;
        f.write_all(bytes).map_err(|e| io_err("write", e))?;
        f.sync_all().map_err(|e| io_err("sync", e))?;
        drop(f);
        fs::rename(&tmp, &target).map_err(|e| io_err("rename the temporary file over", e))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// How [`write_atomic`] writes an output path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputTarget {
    /// A regular file or a missing path (a symbolic link resolved to it): replaced
    /// atomically.
    Replace(PathBuf),
    /// A character device or a FIFO: written in place.
    WriteThrough(PathBuf),
}

/// What [`write_atomic`] would do with `path`, or why it refuses it; nothing is written.
/// Commands call it before their work to refuse an output they could not write.
pub fn output_target(path: &Path) -> Result<OutputTarget, IoError> {
    use std::os::unix::fs::FileTypeExt;
    let refuse = |detail: String| IoError::BadParameter {
        at: Location::file(path).into(),
        detail,
    };
    let meta = match fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(OutputTarget::Replace(path.to_path_buf()))
        }
        Err(source) => {
            return Err(IoError::Io {
                at: Location::file(path).into(),
                action: "look at the output path",
                source,
            })
        }
    };
    let (target, kind) = if meta.file_type().is_symlink() {
        // The type of what the link leads to (`/dev/stdout` leads to a pipe, which has no
        // path to canonicalize: it is opened through the link).
        let dangling = || {
            refuse(
                "is a symbolic link to a missing file (or a loop): not written; remove the \
                 link or give its target"
                    .into(),
            )
        };
        let kind = fs::metadata(path).map_err(|_| dangling())?.file_type();
        if kind.is_file() {
            (fs::canonicalize(path).map_err(|_| dangling())?, kind)
        } else {
            (path.to_path_buf(), kind)
        }
    } else {
        (path.to_path_buf(), meta.file_type())
    };
    if kind.is_file() {
        Ok(OutputTarget::Replace(target))
    } else if kind.is_char_device() || kind.is_fifo() {
        Ok(OutputTarget::WriteThrough(target))
    } else {
        let what = if kind.is_dir() {
            "a directory"
        } else if kind.is_block_device() {
            "a block device"
        } else if kind.is_socket() {
            "a socket"
        } else {
            "not a regular file"
        };
        Err(refuse(format!(
            "is {what}: not written (outputs are regular files, or character devices and              FIFOs written through)"
        )))
    }
}

/// `<path>.tmp`, the temporary file of [`write_atomic`].
pub fn tmp_path(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".tmp");
    path.with_file_name(name)
}

/// The largest input file read, in bytes (4 GiB: a relaxed JSON state with its contacts
/// takes about 490 bytes per bubble, so about 8 million bubbles).
pub const MAX_INPUT_BYTES: u64 = 4 << 30;

/// The file as text, the one place every input is read: only a regular file (a symbolic
/// link to one is followed) of at most [`MAX_INPUT_BYTES`]; a device (`/dev/zero`), a FIFO
/// or a directory is refused before anything is read (the `parse_*` functions skip a
/// leading UTF-8 byte-order mark).
pub fn read_to_string(path: &Path) -> Result<String, IoError> {
    use std::io::Read;
    let io_err = |action: &'static str, source: std::io::Error| IoError::Io {
        at: Location::file(path).into(),
        action,
        source,
    };
    let too_large = |size: String| IoError::BadParameter {
        at: Location::file(path).into(),
        detail: format!(
            "{size} is more than the {} GiB an input may have",
            MAX_INPUT_BYTES >> 30
        ),
    };
    let meta = fs::metadata(path).map_err(|e| io_err("read", e))?;
    if !meta.is_file() {
        return Err(IoError::BadParameter {
            at: Location::file(path).into(),
            detail: "is not a regular file (a device, FIFO, socket or directory): inputs are                      read from regular files only"
                .into(),
        });
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(too_large(format!("its size of {} bytes", meta.len())));
    }
    let f = fs::File::open(path).map_err(|e| io_err("read", e))?;
    let mut text = String::new();
    // The size may grow after the check (a file being written, /proc): read one byte more.
    f.take(MAX_INPUT_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| io_err("read", e))?;
    if text.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_large("the file".into()));
    }
    Ok(text)
}

/// `text` without a leading UTF-8 byte-order mark.
pub(crate) fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// One CSV record: fields joined by commas, quoted (RFC 4180) when they contain a comma,
/// a quote or a line break; no line terminator.
pub fn csv_row<S: AsRef<str>>(fields: &[S]) -> String {
    let mut out = String::new();
    for (k, f) in fields.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        let f = f.as_ref();
        if f.contains([',', '"', '\n', '\r']) {
            out.push('"');
            out.push_str(&f.replace('"', "\"\""));
            out.push('"');
        } else {
            out.push_str(f);
        }
    }
    out
}

/// A number as a CSV/XYZ field: the shortest text that reads back to the same f64
/// (`1.0`, `0.1`, `1e-7`, `NaN`, `inf`).
pub fn fmt_real(x: Real) -> String {
    format!("{x:?}")
}

/// Write a CSV table (header line, then one line per row, `\n` endings) atomically.
pub fn write_csv<S: AsRef<str>>(
    path: &Path,
    header: &[&str],
    rows: &[Vec<S>],
) -> Result<(), IoError> {
    let mut t = CsvTable::new(header);
    for r in rows {
        t.push(r);
    }
    t.write(path)
}

/// A CSV table (docs/formats.md, "CSV tables") built row by row and written atomically (rewrite the whole table after each
/// row for a table that is always complete on disk).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsvTable {
    /// Lines written before the header as `# ...` (settings, seed, command); empty by default.
    pub comments: Vec<String>,
    /// The column names.
    pub header: Vec<String>,
    /// The rows, each a list of fields as written (quoted on output where needed).
    pub rows: Vec<Vec<String>>,
}

impl CsvTable {
    /// An empty table with these columns.
    pub fn new(header: &[&str]) -> Self {
        Self {
            comments: Vec::new(),
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Append a row (its length should match the header's).
    pub fn push<S: AsRef<str>>(&mut self, row: &[S]) {
        self.rows
            .push(row.iter().map(|s| s.as_ref().to_string()).collect());
    }

    /// The table as CSV text.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        for c in &self.comments {
            for line in c.lines() {
                out.push_str("# ");
                out.push_str(line);
                out.push('\n');
            }
        }
        out.push_str(&csv_row(&self.header));
        out.push('\n');
        for r in &self.rows {
            out.push_str(&csv_row(r));
            out.push('\n');
        }
        out
    }

    /// Write the table to `path` ([`CsvTable::to_csv`], atomically through [`write_atomic`]).
    pub fn write(&self, path: &Path) -> Result<(), IoError> {
        write_atomic(path, self.to_csv().as_bytes())
    }
}

// ---------------------------------------------------------------------------------------
// Shared validation of what a reader found.
// ---------------------------------------------------------------------------------------

/// What a reader parsed, before validation.
pub(crate) struct Raw {
    pub lx: Real,
    pub ly: Real,
    /// Where the box came from (for errors).
    pub box_at: Location,
    pub positions: Vec<Vec2>,
    pub radii: Vec<Real>,
    /// Where bubble b came from (its line or JSON field).
    pub bubble_at: Vec<Location>,
    pub contacts: Option<ContactStore>,
    pub warnings: Vec<String>,
}

/// Σ π r² / (Lx Ly).
fn coverage(radii: &[Real], lx: Real, ly: Real) -> Real {
    radii
        .iter()
        .map(|r| std::f64::consts::PI * r * r)
        .sum::<Real>()
        / (lx * ly)
}

/// Validate and build the foam: box, count, radii, coordinates, size against box,
/// coincident centres; wrap positions; add the radius-vs-diameter warning.
pub(crate) fn build(path: &Path, raw: Raw) -> Result<Loaded, IoError> {
    let Raw {
        lx,
        ly,
        box_at,
        positions,
        radii,
        bubble_at,
        contacts,
        mut warnings,
    } = raw;
    let bx = PeriodicBox::new(lx, ly).map_err(|_| IoError::BadBox {
        at: box_at.into(),
        lx,
        ly,
    })?;
    let n = radii.len();
    if n < 2 {
        return Err(IoError::TooFewBubbles {
            at: Location::file(path).into(),
            found: n,
        });
    }
    debug_assert_eq!(positions.len(), n);
    for b in 0..n {
        let r = radii[b];
        if !(r.is_finite() && r > 0.0) {
            return Err(IoError::BadRadius {
                at: bubble_at[b].clone().into(),
                bubble: b,
                radius: r,
            });
        }
        for (axis, value) in [('x', positions[b].x), ('y', positions[b].y)] {
            if !value.is_finite() {
                return Err(IoError::BadCoordinate {
                    at: bubble_at[b].clone().into(),
                    bubble: b,
                    axis,
                    value,
                });
            }
        }
    }
    let cover = coverage(&radii, lx, ly);
    let diameter_hint = cover > 1.0;
    let wrapped_pos: Vec<Vec2> = positions.iter().map(|p| bx.wrap(*p)).collect();
    let wrapped = positions
        .iter()
        .zip(&wrapped_pos)
        .filter(|(a, b)| a != b)
        .count();
    let bubbles = Bubbles::new(positions, radii).map_err(|e| IoError::Foam {
        at: Location::file(path).into(),
        source: e.into(),
        hint: String::new(),
    })?;
    let foam_err = |e: FoamError| {
        let at = match &e {
            FoamError::BubbleTooLarge { index, .. } => bubble_at[*index].clone(),
            _ => Location::file(path),
        };
        let hint = if diameter_hint {
            format!(
                " (the disks cover {cover:.3} times the box area, which no foam can: is the \
                 radius column a diameter?)"
            )
        } else {
            String::new()
        };
        IoError::Foam {
            at: at.into(),
            source: e,
            hint,
        }
    };
    let mut foam = match contacts {
        Some(cs) => Foam::with_contacts(bx, bubbles, cs).map_err(foam_err)?,
        None => Foam::new(bx, bubbles).map_err(foam_err)?,
    };
    check_coincident(
        path,
        &bx,
        &wrapped_pos,
        foam.bubbles().mean_radius(),
        &bubble_at,
    )?;
    if wrapped > 0 {
        foam.wrap_positions();
    }
    if diameter_hint {
        let quarter = cover / 4.0;
        let plausible = if quarter < 1.0 {
            format!(
                "with r/2 they would cover {quarter:.3} (liquid fraction {:.3}), a plausible \
                 foam",
                1.0 - quarter
            )
        } else {
            format!("even with r/2 they would cover {quarter:.3}: check the units")
        };
        warnings.push(format!(
            "{}: the radius column may hold diameters: the disks cover Σπr²/(Lx Ly) = {cover:.3} \
             of the box, more than 1, which no foam can (a foam's disks cover 1 − φ < 1); {plausible}. \
             How to tell: with radii the nearest-neighbour centre distance is about r_i + r_j, \
             with diameters about half that; if so, halve the column",
            path.display()
        ));
    }
    Ok(Loaded {
        foam,
        warnings,
        wrapped,
    })
}

/// Refuse two centres closer than 1e-9 R0 (minimum image, wrapped positions). Hash grid of
/// cell size h = 1e-9 R0: O(N).
fn check_coincident(
    path: &Path,
    bx: &PeriodicBox,
    pos: &[Vec2],
    r0: Real,
    bubble_at: &[Location],
) -> Result<(), IoError> {
    let h = 1e-9 * r0;
    if !(h > 0.0 && h.is_finite()) {
        return Ok(());
    }
    let cell = |p: Vec2| ((p.x / h).floor() as i64, (p.y / h).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::with_capacity(pos.len());
    let (lx, ly) = (bx.lx(), bx.ly());
    for (b, &p) in pos.iter().enumerate() {
        // Images of p that may come within h of a point of the box.
        for sx in -1..=1 {
            for sy in -1..=1 {
                let q = p + Vec2::new(sx as Real * lx, sy as Real * ly);
                if q.x < -h || q.x > lx + h || q.y < -h || q.y > ly + h {
                    continue;
                }
                let (cx, cy) = cell(q);
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        let Some(list) = grid.get(&(cx.saturating_add(dx), cy.saturating_add(dy)))
                        else {
                            continue;
                        };
                        for &other in list {
                            let d = bx.min_image(pos[other], p).length();
                            if d < h {
                                return Err(IoError::CoincidentCentres {
                                    at: Location::file(path).into(),
                                    first: other,
                                    second: b,
                                    first_line: bubble_at[other].line,
                                    second_line: bubble_at[b].line,
                                    distance: d,
                                });
                            }
                        }
                    }
                }
            }
        }
        grid.entry(cell(p)).or_default().push(b);
    }
    Ok(())
}

/// Split a line into whitespace-separated fields (spaces, tabs, a trailing `\r`).
pub(crate) fn fields(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

/// Parse a number of a line, naming the field on failure.
pub(crate) fn parse_real(
    text: &str,
    at: impl FnOnce() -> Location,
    field: &str,
) -> Result<Real, IoError> {
    text.parse::<Real>().map_err(|_| IoError::Number {
        at: at().into(),
        field: field.to_string(),
        text: excerpt(text),
    })
}

/// Characters of a file's text quoted in an error message; longer text is cut there.
pub const EXCERPT_CHARS: usize = 40;

/// `text` as quoted in an error message: at most [`EXCERPT_CHARS`] characters, then `…` and
/// the full length (a line of 5000 NUL bytes must not make a 10 kB error line).
pub(crate) fn excerpt(text: &str) -> String {
    let n = text.chars().count();
    if n <= EXCERPT_CHARS {
        text.to_string()
    } else {
        let head: String = text.chars().take(EXCERPT_CHARS).collect();
        format!("{head}… ({n} characters)")
    }
}

/// Lines of a text file with their 1-based numbers, `\r` stripped.
pub(crate) fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.split('\n')
        .enumerate()
        .map(|(k, l)| (k + 1, l.strip_suffix('\r').unwrap_or(l)))
}
