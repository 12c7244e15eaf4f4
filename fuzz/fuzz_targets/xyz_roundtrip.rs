//! Whatever `parse_xyz` accepts must survive `format_xyz` (the text `write_xyz` writes) →
//! `parse_xyz` unchanged: same box, radii and (wrapped) positions bit for bit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mwfoam::foam::Foam;
use mwfoam::io::{format_xyz, parse_xyz};
use std::path::Path;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Some(text) = common::text(data) else {
        return;
    };
    let Ok(first) = parse_xyz(text, Path::new("fuzz/rt-in.xyz")) else {
        return;
    };
    let out = Path::new("fuzz/rt-out.xyz");
    let written = format_xyz(
        &first.foam,
        &[
            ("seed", "7".into()),
            ("command", "mwfoam fuzz \"x\"".into()),
        ],
        out,
    )
    .expect("format_xyz");
    let second = match parse_xyz(&written, out) {
        Ok(s) => s,
        Err(e) => panic!("parse_xyz refuses what write_xyz writes: {e}\n{written}"),
    };
    let (a, b) = (&first.foam, &second.foam);
    assert_eq!(a.periodic_box(), b.periodic_box());
    let bits = |f: &Foam| {
        f.positions()
            .iter()
            .zip(f.radii())
            .map(|(p, r)| (p.x.to_bits(), p.y.to_bits(), r.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(a), bits(b), "bubbles changed in the round trip");
});
