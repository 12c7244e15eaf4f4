//! Shared by the fuzz targets: the input as text (the readers' `parse_*` entry points take
//! text and a path that only names the file, so no scratch files), and the invariants every
//! reader promises.

#![allow(dead_code)]

use mwfoam::foam::Foam;
use mwfoam::io::{IoError, Loaded};
use std::path::Path;

/// The bytes as text, or None when they are not UTF-8 (`read_*` refuse those in
/// `std::fs::read_to_string` before any parser of ours sees them).
pub fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// What every reader promises about a foam it returns.
pub fn check_loaded(loaded: &Loaded) {
    let foam: &Foam = &loaded.foam;
    assert!(
        foam.len() >= 2,
        "a foam of {} bubbles was accepted",
        foam.len()
    );
    let bx = foam.periodic_box();
    assert!(bx.lx().is_finite() && bx.lx() > 0.0 && bx.ly().is_finite() && bx.ly() > 0.0);
    for (b, (p, r)) in foam.positions().iter().zip(foam.radii()).enumerate() {
        assert!(r.is_finite() && *r > 0.0, "bubble {b}: radius {r}");
        assert!(
            p.x >= 0.0 && p.x < bx.lx() && p.y >= 0.0 && p.y < bx.ly(),
            "bubble {b}: position {p:?} outside the box {} x {} after reading",
            bx.lx(),
            bx.ly()
        );
        assert!(
            4.0 * r < bx.lx().min(bx.ly()),
            "bubble {b}: diameter {} not below half the box",
            2.0 * r
        );
    }
    let cs = foam.contacts();
    for c in 0..cs.len() {
        assert!((cs.i[c] as usize) < foam.len() && (cs.j[c] as usize) < foam.len());
        assert_ne!(cs.i[c], cs.j[c]);
        assert!(cs.force[c].is_finite() && cs.x_ij[c].is_finite() && cs.x_ji[c].is_finite());
    }
    assert!(loaded.wrapped <= foam.len());
}

/// What every reader promises about an error: the message starts with the file.
pub fn check_error(path: &Path, e: &IoError) {
    let msg = e.to_string();
    let shown = path.display().to_string();
    assert!(
        msg.starts_with(&shown),
        "error does not name the file first: {msg}"
    );
    assert_eq!(e.location().path, path);
    assert!(msg.len() > shown.len() + 2, "error says nothing: {msg}");
}

/// The result of a reader, checked either way.
pub fn check(path: &Path, r: &Result<Loaded, IoError>) {
    match r {
        Ok(l) => check_loaded(l),
        Err(e) => check_error(path, e),
    }
}
