//! Extended XYZ, as OVITO and ASE read and write it (docs/formats.md, "Extended XYZ").
//!
//! # Written
//!
//! ```text
//! 3
//! Lattice="9.5 0 0 0 9.5 0 0 0 1" Origin="0 0 0" Properties=species:S:1:pos:R:3:radius:R:1:bubble_energy:R:1:forces:R:3:rattler:L:1:coordination:I:1 pbc="T T F" phi=0.13 energy_per_bubble=0.0012 converged=T stop=converged iterations=52 max_net_force=3e-5 n_bubbles=3 n_contacts=2 n_rattlers=3 z=1.333 z_nonrattler=0.0 z_isostatic=0.0 units="length: R0 (mean radius), …" mwfoam_version=0.1.0 command="mwfoam relax …"
//! X 1.25 2.5 0 1.02 0.0013 1e-5 -2e-5 0 T 2
//! X 3.5 2.25 0 0.97 0.0011 0.0 3e-5 0 T 1
//! X 6.0 7.5 0 1.01 0.0010 -1e-5 0.0 0 T 1
//! ```
//!
//! Line 1 is the number of bubbles N; line 2 the box (`Lattice=`, three cell vectors; the
//! third is a unit z vector, `Origin=` the lower left corner), the column layout
//! ([`XYZ_PROPERTIES`]), the periodicity, the observables of the state, the outcome of the
//! solve ([`write_state_xyz`] given a report: `converged`, `stop`, `reason` when not
//! converged, `iterations`; `stop=not_solved` without one) and the units, followed by the
//! caller's key=value fields (settings, seed, command); then one line per bubble: species
//! [`XYZ_SPECIES`] (`X`, ASE's dummy element), the centre (z = 0, wrapped into the box), the
//! radius, the bubble energy ε_i of eq. (18) (`bubble_energy`: not `energy`, which ASE takes
//! as a total energy), the net force of eq. (13) (`forces`, z = 0: ASE's forces and OVITO's
//! `Force`), the rattler flag and the number of contacts. Numbers are written in the
//! shortest form that reads back to the same `f64`. The contact network is not stored (use
//! the JSON state for that).
//!
//! # Read
//!
//! The reader follows the extended XYZ conventions generally: key=value pairs on the comment
//! line in any order, values in double quotes (with `\"` escapes) or bare, keys matched
//! case-insensitively, bare words as flags; `Lattice=` with 9 numbers describing a
//! rectangular box in the xy plane (a sheared box is refused); an optional `Origin=`
//! subtracted from the positions; `Properties=` naming the columns, of which `pos` (2 or 3
//! columns) and `radius` (or `Radius`; a `diameter` column is halved, with a warning) are used
//! and every other column is skipped by its declared width (default layout
//! `species:S:1:pos:R:3`), so files with other columns read too, among them the layout
//! earlier builds of mwfoam wrote (species `B`, columns `energy` and `coordination`). Tabs,
//! repeated spaces, trailing spaces, CRLF line ends and blank trailing lines are accepted. A
//! file with fewer bubble lines than announced is truncated (the error names expected and
//! found); more lines (a second frame) are refused.

use super::{
    build, fields, fmt_real, numbered_lines, parse_real, read_to_string, strip_bom, write_atomic,
    IoError, Loaded, Location, Raw,
};
use crate::analysis;
use crate::foam::Foam;
use crate::math::{Real, Vec2};
use crate::solver::SolveReport;
use std::fmt::Write as _;
use std::path::Path;

/// The `Properties=` layout written by [`write_state_xyz`] and [`write_xyz`].
pub const XYZ_PROPERTIES: &str = "species:S:1:pos:R:3:radius:R:1:bubble_energy:R:1:forces:R:3:\
     rattler:L:1:coordination:I:1";

/// The species symbol of every bubble: ASE's dummy element (atomic number 0), not a
/// chemical element.
pub const XYZ_SPECIES: &str = "X";

/// The `units=` value of the comment line.
pub const XYZ_UNITS: &str = "length: R0 (mean radius), force: gamma (line tension), \
     bubble_energy and energy_per_bubble: dimensionless (eq. 18)";

/// A comment-line value, quoted when it contains whitespace, quotes or `=` (or is empty).
fn quote(v: &str) -> String {
    if !v.is_empty()
        && !v.contains(|c: char| c.is_whitespace() || c == '"' || c == '=' || c == '\\')
    {
        return v.to_string();
    }
    let mut out = String::from("\"");
    for c in v.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' | '\r' => out.push(' '),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Write `foam` as extended XYZ (atomically), as [`write_state_xyz`] without a solve: a
/// starting configuration (`stop=not_solved`). `extra` key=value pairs are appended to the
/// comment line (the settings, seed and command that produced the foam); keys must be
/// non-empty words without quotes or `=`.
pub fn write_xyz(path: &Path, foam: &Foam, extra: &[(&str, String)]) -> Result<(), IoError> {
    write_state_xyz(path, foam, None, extra)
}

/// The text [`write_xyz`] writes; `path` only names the file in the error about a bad key.
pub fn format_xyz(foam: &Foam, extra: &[(&str, String)], path: &Path) -> Result<String, IoError> {
    format_state_xyz(foam, None, extra, path)
}

/// Write a state, relaxed or not, as extended XYZ (atomically): the per-bubble columns of
/// [`XYZ_PROPERTIES`] and a comment line with the box, the observables and, given the
/// `report` of the solve that produced the foam, `converged`, `stop` (and `reason` when not
/// converged) and `iterations`. `extra` key=value pairs follow (the command, seed and
/// settings: e.g. `("command", …)`); keys must be non-empty words without quotes or `=`.
pub fn write_state_xyz(
    path: &Path,
    foam: &Foam,
    report: Option<&SolveReport>,
    extra: &[(&str, String)],
) -> Result<(), IoError> {
    let text = format_state_xyz(foam, report, extra, path)?;
    write_atomic(path, text.as_bytes())
}

/// The text [`write_state_xyz`] writes; `path` only names the file in the error about a bad
/// key.
pub fn format_state_xyz(
    foam: &Foam,
    report: Option<&SolveReport>,
    extra: &[(&str, String)],
    path: &Path,
) -> Result<String, IoError> {
    let outcome = report.map(|r| Outcome {
        converged: r.converged,
        stop: r.stop.code().to_string(),
        reason: r.stop.to_string(),
        iterations: r.iterations,
    });
    format_outcome_xyz(foam, outcome.as_ref(), extra, path)
}

/// Write the JSON state at `state` as extended XYZ at `path` (atomically): the text
/// [`write_state_xyz`] writes of the foam and report that produced the state, from what
/// the state records (the foam as stored; `converged`, `stop`, `reason`, `iterations`; then
/// `command` and `seed` when recorded).
pub fn write_state_file_xyz(state: &Path, path: &Path) -> Result<(), IoError> {
    let (loaded, rec) = super::read_state_record(state)?;
    let outcome = rec.converged.map(|converged| Outcome {
        converged,
        stop: rec.stop.clone().unwrap_or_default(),
        reason: rec.reason.clone().unwrap_or_default(),
        iterations: rec.iterations,
    });
    let mut extra: Vec<(&str, String)> =
        rec.command.iter().map(|c| ("command", c.clone())).collect();
    extra.extend(rec.seed.map(|s| ("seed", s.to_string())));
    let text = format_outcome_xyz(&loaded.foam, outcome.as_ref(), &extra, path)?;
    write_atomic(path, text.as_bytes())
}

/// The outcome of a solve as the comment line records it.
struct Outcome {
    converged: bool,
    /// [`crate::solver::StopReason::code`].
    stop: String,
    /// The stop reason in words (written only when not converged).
    reason: String,
    iterations: usize,
}

fn format_outcome_xyz(
    foam: &Foam,
    outcome: Option<&Outcome>,
    extra: &[(&str, String)],
    path: &Path,
) -> Result<String, IoError> {
    for (key, _) in extra {
        if key.is_empty() || key.contains(|c: char| c.is_whitespace() || c == '"' || c == '=') {
            return Err(IoError::BadCommentKey {
                at: Location::file(path).into(),
                key: key.to_string(),
            });
        }
    }
    let mut f = foam.clone();
    f.wrap_positions();
    let bx = f.periodic_box();
    let energy = analysis::bubble_energies(&f);
    let z = analysis::contact_numbers(&f);
    let rattler = analysis::rattlers(&f);
    let net = f.net_forces();
    let coord = analysis::coordination(&f);
    let mut out = String::with_capacity(96 * (f.len() + 2));
    let _ = writeln!(out, "{}", f.len());
    let _ = write!(
        out,
        "Lattice=\"{} 0 0 0 {} 0 0 0 1\" Origin=\"0 0 0\" Properties={XYZ_PROPERTIES} \
         pbc=\"T T F\" phi={} energy_per_bubble={}",
        fmt_real(bx.lx()),
        fmt_real(bx.ly()),
        fmt_real(f.liquid_fraction()),
        fmt_real(analysis::energy_per_bubble(&f)),
    );
    match outcome {
        Some(r) => {
            let _ = write!(
                out,
                " converged={} stop={}",
                if r.converged { "T" } else { "F" },
                r.stop
            );
            if !r.converged {
                let _ = write!(out, " reason={}", quote(&r.reason));
            }
            let _ = write!(out, " iterations={}", r.iterations);
        }
        None => out.push_str(" stop=not_solved"),
    }
    let max_net_force = net.iter().map(|v| v.length()).fold(0.0, Real::max);
    let _ = write!(
        out,
        " max_net_force={} n_bubbles={} n_contacts={} n_rattlers={} z={} z_nonrattler={} \
         z_isostatic={} units={} mwfoam_version={}",
        fmt_real(max_net_force),
        f.len(),
        f.contacts.len(),
        f.len() - coord.nonrattlers,
        fmt_real(coord.z),
        fmt_real(coord.z_nonrattler),
        fmt_real(coord.z_isostatic),
        quote(XYZ_UNITS),
        env!("CARGO_PKG_VERSION"),
    );
    for (key, value) in extra {
        let _ = write!(out, " {key}={}", quote(value));
    }
    out.push('\n');
    for (b, (p, r)) in f.positions().iter().zip(f.radii()).enumerate() {
        let _ = writeln!(
            out,
            "{XYZ_SPECIES} {} {} 0 {} {} {} {} 0 {} {}",
            fmt_real(p.x),
            fmt_real(p.y),
            fmt_real(*r),
            fmt_real(energy[b]),
            fmt_real(net[b].x),
            fmt_real(net[b].y),
            if rattler[b] { "T" } else { "F" },
            z[b]
        );
    }
    Ok(out)
}

/// The `seed=` value of an extended XYZ file's comment line (line 2), as `mwfoam generate`
/// writes it: None without one (or with one that is not an unsigned integer). The comment
/// line is read as [`read_xyz`] reads it (keys case-insensitive, values bare or quoted).
pub fn read_xyz_seed(path: &Path) -> Result<Option<u64>, IoError> {
    parse_xyz_seed(&read_to_string(path)?, path)
}

/// What [`read_xyz_seed`] does with the file's text; `path` names the file in errors.
pub fn parse_xyz_seed(text: &str, path: &Path) -> Result<Option<u64>, IoError> {
    Ok(parse_xyz_key(text, path, "seed")?.and_then(|v| v.parse().ok()))
}

/// The value of `key` (case-insensitive) on the comment line of an extended XYZ text, read
/// as [`read_xyz`] reads it; None without one. `path` names the file in errors.
pub fn parse_xyz_key(text: &str, path: &Path, key: &str) -> Result<Option<String>, IoError> {
    let Some((line, comment)) = numbered_lines(strip_bom(text)).nth(1) else {
        return Ok(None);
    };
    let pairs = comment_pairs(comment, &Location::line(path, line))?;
    Ok(pairs
        .into_iter()
        .find_map(|(k, v)| if k.eq_ignore_ascii_case(key) { v } else { None }))
}

/// The key=value pairs of a comment line (bare words have no value).
fn comment_pairs(line: &str, at: &Location) -> Result<Vec<(String, Option<String>)>, IoError> {
    let chars: Vec<char> = line.chars().collect();
    let mut k = 0;
    let mut out = Vec::new();
    let bad = |detail: String| IoError::BadHeader {
        at: at.clone().into(),
        detail,
    };
    let read_value = |k: &mut usize| -> Result<String, IoError> {
        let mut v = String::new();
        match chars.get(*k) {
            Some('"') => {
                *k += 1;
                loop {
                    match chars.get(*k) {
                        None => {
                            return Err(bad(format!(
                                "unterminated quote in comment line: {line:?}"
                            )))
                        }
                        Some('\\') if *k + 1 < chars.len() => {
                            v.push(chars[*k + 1]);
                            *k += 2;
                        }
                        Some('"') => {
                            *k += 1;
                            return Ok(v);
                        }
                        Some(&c) => {
                            v.push(c);
                            *k += 1;
                        }
                    }
                }
            }
            Some('{') => {
                *k += 1;
                loop {
                    match chars.get(*k) {
                        None => {
                            return Err(bad(format!("unterminated '{{' in comment line: {line:?}")))
                        }
                        Some('}') => {
                            *k += 1;
                            return Ok(v);
                        }
                        Some(&c) => {
                            v.push(c);
                            *k += 1;
                        }
                    }
                }
            }
            _ => {
                while let Some(&c) = chars.get(*k) {
                    if c.is_whitespace() {
                        break;
                    }
                    v.push(c);
                    *k += 1;
                }
                Ok(v)
            }
        }
    };
    loop {
        while chars.get(k).is_some_and(|c| c.is_whitespace()) {
            k += 1;
        }
        if k >= chars.len() {
            return Ok(out);
        }
        let key = if chars[k] == '"' {
            read_value(&mut k)?
        } else {
            let mut key = String::new();
            while let Some(&c) = chars.get(k) {
                if c.is_whitespace() || c == '=' {
                    break;
                }
                key.push(c);
                k += 1;
            }
            key
        };
        // Allow spaces around '='.
        let mut m = k;
        while chars.get(m).is_some_and(|c| c.is_whitespace()) {
            m += 1;
        }
        if chars.get(m) == Some(&'=') {
            k = m + 1;
            while chars.get(k).is_some_and(|c| c.is_whitespace()) {
                k += 1;
            }
            let value = read_value(&mut k)?;
            out.push((key, Some(value)));
        } else {
            out.push((key, None));
        }
    }
}

/// One declared column group of `Properties=`.
struct Property {
    name: String,
    kind: char,
    width: usize,
    offset: usize,
}

fn parse_properties(spec: &str, at: &Location) -> Result<Vec<Property>, IoError> {
    let parts: Vec<&str> = spec.split(':').collect();
    let bad = |detail: String| IoError::BadHeader {
        at: at.clone().into(),
        detail,
    };
    if !parts.len().is_multiple_of(3) || parts.iter().any(|p| p.is_empty()) {
        return Err(bad(format!(
            "Properties={spec} is not a list of name:type:columns triples"
        )));
    }
    let mut out = Vec::new();
    let mut offset = 0;
    for t in parts.chunks(3) {
        let kind = t[1].to_ascii_uppercase();
        let kind = match kind.as_str() {
            "S" | "R" | "I" | "L" => kind.chars().next().unwrap_or('S'),
            _ => {
                return Err(bad(format!(
                    "Properties={spec}: column {} has type {:?} (expected S, R, I or L)",
                    t[0], t[1]
                )))
            }
        };
        let width: usize = match t[2].parse() {
            Ok(w) if w >= 1 => w,
            _ => {
                return Err(bad(format!(
                    "Properties={spec}: column {} has width {:?} (expected a positive integer)",
                    t[0], t[2]
                )))
            }
        };
        out.push(Property {
            name: t[0].to_string(),
            kind,
            width,
            offset,
        });
        offset += width;
    }
    Ok(out)
}

/// Read an extended XYZ file (single frame) into a foam without contacts.
pub fn read_xyz(path: &Path) -> Result<Loaded, IoError> {
    parse_xyz(&read_to_string(path)?, path)
}

/// What [`read_xyz`] does with the file's text (a leading UTF-8 byte-order mark is skipped);
/// `path` names the file in errors and warnings and is not opened.
pub fn parse_xyz(text: &str, path: &Path) -> Result<Loaded, IoError> {
    let text = strip_bom(text);
    let mut lines: Vec<(usize, &str)> = numbered_lines(text).collect();
    while lines.last().is_some_and(|(_, l)| l.trim().is_empty()) {
        lines.pop();
    }
    let line_at = |l: usize| Location::line(path, l);
    let Some(&(_, count_line)) = lines.first() else {
        return Err(IoError::Truncated {
            at: Location::file(path).into(),
            detail: "the file is empty (expected the number of bubbles on line 1)".into(),
        });
    };
    let count_text = count_line.trim();
    let n: usize = count_text.parse().map_err(|_| IoError::Number {
        at: line_at(1).into(),
        field: "bubble count".into(),
        text: count_text.to_string(),
    })?;
    if n < 2 {
        return Err(IoError::TooFewBubbles {
            at: line_at(1).into(),
            found: n,
        });
    }
    let Some(&(_, comment)) = lines.get(1) else {
        return Err(IoError::Truncated {
            at: line_at(1).into(),
            detail: format!("line 1 announces {n} bubbles but the comment line 2 is missing"),
        });
    };
    let header_at = line_at(2);
    let pairs = comment_pairs(comment, &header_at)?;
    let mut warnings = Vec::new();
    let mut lattice = None;
    let mut properties = None;
    let mut origin = None;
    let mut pbc = None;
    let mut seen: Vec<String> = Vec::new();
    for (key, value) in &pairs {
        let lower = key.to_ascii_lowercase();
        if seen.contains(&lower) {
            if matches!(lower.as_str(), "lattice" | "properties" | "origin" | "pbc") {
                return Err(IoError::DuplicateKey {
                    at: header_at.clone().into(),
                    key: key.clone(),
                });
            }
            warnings.push(format!(
                "{}: comment key {key:?} appears more than once; the last value is ignored",
                header_at
            ));
            continue;
        }
        seen.push(lower.clone());
        let slot = match lower.as_str() {
            "lattice" => &mut lattice,
            "properties" => &mut properties,
            "origin" => &mut origin,
            "pbc" => &mut pbc,
            _ => continue,
        };
        match value {
            Some(v) => *slot = Some(v.clone()),
            None => {
                return Err(IoError::BadHeader {
                    at: header_at.clone().into(),
                    detail: format!("{key} has no value (expected {key}=\"...\")"),
                })
            }
        }
    }
    let numbers = |v: &str, key: &str, want: usize| -> Result<Vec<Real>, IoError> {
        let toks = fields(v);
        if toks.len() != want {
            return Err(IoError::BadHeader {
                at: header_at.clone().into(),
                detail: format!("{key}=\"{v}\" needs {want} numbers, found {}", toks.len()),
            });
        }
        toks.iter()
            .map(|t| parse_real(t, || header_at.clone(), key))
            .collect()
    };
    let Some(lattice) = lattice else {
        return Err(IoError::MissingLattice {
            at: header_at.into(),
        });
    };
    let cell = numbers(&lattice, "Lattice", 9)?;
    let (lx, ly) = (cell[0], cell[4]);
    let tol = 1e-9 * lx.abs().max(ly.abs());
    let off_diagonal = [cell[1], cell[2], cell[3], cell[5]];
    if off_diagonal.iter().any(|v| v.is_nan() || v.abs() > tol) {
        return Err(IoError::BadHeader {
            at: header_at.clone().into(),
            detail: format!(
                "Lattice=\"{lattice}\" is not a rectangular box in the xy plane (cell vectors \
                 a = ({}, {}, {}), b = ({}, {}, {})): only rectangular periodic boxes are supported",
                cell[0], cell[1], cell[2], cell[3], cell[4], cell[5]
            ),
        });
    }
    let origin = match origin {
        Some(o) => {
            let o = numbers(&o, "Origin", 3)?;
            Vec2::new(o[0], o[1])
        }
        None => Vec2::ZERO,
    };
    if let Some(p) = &pbc {
        let flags = fields(p);
        let periodic = |k: usize| {
            flags
                .get(k)
                .is_some_and(|f| matches!(f.to_ascii_uppercase().as_str(), "T" | "TRUE" | "1"))
        };
        if !(periodic(0) && periodic(1)) {
            warnings.push(format!(
                "{header_at}: pbc=\"{p}\" says the box is not periodic in x and y; it is treated \
                 as periodic"
            ));
        }
    }
    let spec = properties.unwrap_or_else(|| "species:S:1:pos:R:3".to_string());
    let props = parse_properties(&spec, &header_at)?;
    let find = |names: &[&str]| {
        props
            .iter()
            .find(|p| names.contains(&p.name.to_ascii_lowercase().as_str()))
    };
    let pos = find(&["pos", "position", "positions"]).ok_or_else(|| IoError::MissingColumn {
        at: header_at.clone().into(),
        column: "pos".into(),
        properties: spec.clone(),
    })?;
    if !(pos.width == 2 || pos.width == 3) || !matches!(pos.kind, 'R' | 'I') {
        return Err(IoError::BadHeader {
            at: header_at.clone().into(),
            detail: format!(
                "Properties={spec}: {} must be numeric with 2 or 3 columns",
                pos.name
            ),
        });
    }
    let (radius, halve) = match find(&["radius", "radii"]) {
        Some(r) => (r, false),
        None => match find(&["diameter"]) {
            Some(d) => {
                warnings.push(format!(
                    "{header_at}: no radius column; radii taken as half the {} column",
                    d.name
                ));
                (d, true)
            }
            None => {
                return Err(IoError::MissingColumn {
                    at: header_at.clone().into(),
                    column: "radius".into(),
                    properties: spec.clone(),
                })
            }
        },
    };
    if radius.width != 1 || !matches!(radius.kind, 'R' | 'I') {
        return Err(IoError::BadHeader {
            at: header_at.clone().into(),
            detail: format!(
                "Properties={spec}: {} must be one numeric column",
                radius.name
            ),
        });
    }
    let total: usize = props.iter().map(|p| p.width).sum();
    let layout = props
        .iter()
        .map(|p| {
            if p.width == 1 {
                p.name.clone()
            } else {
                format!("{}×{}", p.name, p.width)
            }
        })
        .collect::<Vec<_>>()
        .join(" ");
    let atoms = &lines[2..];
    if atoms.len() < n {
        let last = lines.last().map_or(2, |(l, _)| *l);
        return Err(IoError::Truncated {
            at: Location::line(path, last).into(),
            detail: format!(
                "line 1 announces {n} bubbles but only {} bubble lines follow (file ends at line {last})",
                atoms.len()
            ),
        });
    }
    if atoms.len() > n {
        return Err(IoError::ExtraLines {
            at: line_at(atoms[n].0).into(),
            expected: n,
        });
    }
    let mut positions = Vec::with_capacity(n);
    let mut radii = Vec::with_capacity(n);
    let mut bubble_at = Vec::with_capacity(n);
    let mut nonzero_z = 0usize;
    for &(l, line) in atoms {
        let at = || line_at(l);
        let f = fields(line);
        if f.len() != total {
            return Err(IoError::Columns {
                at: at().into(),
                expected: total,
                found: f.len(),
                layout: layout.clone(),
            });
        }
        let x = parse_real(f[pos.offset], at, "x")?;
        let y = parse_real(f[pos.offset + 1], at, "y")?;
        if pos.width == 3 {
            let z = parse_real(f[pos.offset + 2], at, "z")?;
            if z != 0.0 {
                nonzero_z += 1;
            }
        }
        let r = parse_real(f[radius.offset], at, &radius.name)?;
        positions.push(Vec2::new(x, y) - origin);
        radii.push(if halve { 0.5 * r } else { r });
        bubble_at.push(at());
    }
    if nonzero_z > 0 {
        warnings.push(format!(
            "{}: {nonzero_z} bubbles have a non-zero z coordinate; z is ignored (2D foam)",
            path.display()
        ));
    }
    build(
        path,
        Raw {
            lx,
            ly,
            box_at: header_at,
            positions,
            radii,
            bubble_at,
            contacts: None,
            warnings,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_of_the_comment_line_bare_quoted_or_absent() {
        let p = Path::new("t.xyz");
        let seed = |comment: &str| parse_xyz_seed(&format!("1\n{comment}\nX 0 0 0 1\n"), p);
        assert_eq!(seed("pbc=\"T T F\" seed=42 phi=0.1").unwrap(), Some(42));
        assert_eq!(seed("SEED=\"7\"").unwrap(), Some(7));
        // A `seed=` inside another quoted value is not the file's seed.
        assert_eq!(seed("command=\"x seed=5\"").unwrap(), None);
        assert_eq!(seed("seed=-3 phi=0.1").unwrap(), None);
        assert_eq!(parse_xyz_seed("1\n", p).unwrap(), None);
        assert!(seed("command=\"unterminated").is_err());
    }
}
