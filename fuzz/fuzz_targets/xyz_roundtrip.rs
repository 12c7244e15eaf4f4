//! Whatever `read_xyz` accepts must survive `write_xyz` → `read_xyz` unchanged: same box,
//! radii and (wrapped) positions bit for bit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mwfoam::foam::Foam;
use mwfoam::io::{read_xyz, write_xyz};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let path = common::put("rt-in.xyz", data);
    let Ok(first) = read_xyz(&path) else {
        return;
    };
    let out = common::scratch("rt-out.xyz");
    write_xyz(
        &out,
        &first.foam,
        &[
            ("seed", "7".into()),
            ("command", "mwfoam fuzz \"x\"".into()),
        ],
    )
    .expect("write_xyz");
    let second = match read_xyz(&out) {
        Ok(s) => s,
        Err(e) => panic!(
            "read_xyz refuses what write_xyz wrote: {e}\n{}",
            std::fs::read_to_string(&out).unwrap_or_default()
        ),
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
