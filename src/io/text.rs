//! Plain text: one bubble per line as `x y r`, the box given separately (on the command line;
//! docs/formats.md, "Plain `x y r` text").
//!
//! ```text
//! # exported from Surface Evolver, box 10 x 10
//! 1.25   2.5    1.02
//! 3.5 2.25 0.97     # tabs, runs of spaces and trailing comments are fine
//!
//! 11.0   7.5    1.01   # outside the box: wrapped to x = 1.0
//! ```
//!
//! `#` starts a comment (whole line or trailing); blank lines are ignored; fields are
//! separated by any whitespace; CRLF line ends are accepted. A line with other than three
//! fields is an error naming the line. Bubbles are numbered in file order from 0.

use super::{
    build, fields, numbered_lines, parse_real, read_to_string, strip_bom, IoError, Loaded,
    Location, Raw,
};
use crate::math::{Real, Vec2};
use std::path::Path;

/// Read `x y r` lines into a foam in the box `lx × ly`.
pub fn read_text(path: &Path, lx: Real, ly: Real) -> Result<Loaded, IoError> {
    parse_text(&read_to_string(path)?, path, lx, ly)
}

/// What [`read_text`] does with the file's text (a leading UTF-8 byte-order mark is
/// skipped); `path` names the file in errors and is not opened.
pub fn parse_text(text: &str, path: &Path, lx: Real, ly: Real) -> Result<Loaded, IoError> {
    let text = strip_bom(text);
    let mut positions = Vec::new();
    let mut radii = Vec::new();
    let mut bubble_at = Vec::new();
    for (l, line) in numbered_lines(text) {
        let content = line.split('#').next().unwrap_or("");
        let f = fields(content);
        if f.is_empty() {
            continue;
        }
        let at = || Location::line(path, l);
        if f.len() != 3 {
            return Err(IoError::Columns {
                at: at().into(),
                expected: 3,
                found: f.len(),
                layout: "x y r".into(),
            });
        }
        let x = parse_real(f[0], at, "x")?;
        let y = parse_real(f[1], at, "y")?;
        let r = parse_real(f[2], at, "r")?;
        positions.push(Vec2::new(x, y));
        radii.push(r);
        bubble_at.push(at());
    }
    build(
        path,
        Raw {
            lx,
            ly,
            box_at: Location::field(path, "box (given separately)"),
            positions,
            radii,
            bubble_at,
            contacts: None,
            warnings: Vec::new(),
        },
    )
}
