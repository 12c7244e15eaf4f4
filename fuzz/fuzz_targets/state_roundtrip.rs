//! Whatever `parse_state` accepts must survive `StateRecord::new` → `to_json` (the text
//! `write_state` writes) → `parse_state` unchanged: same box, radii and positions bit for
//! bit, the same contacts (up to which end is called i) with the same forces and deformations.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mwfoam::foam::Foam;
use mwfoam::io::{parse_state, StateRecord};
use mwfoam::solver::SolverParams;

#[path = "common.rs"]
mod common;

/// Contacts as (i < j, shift, force, x of i, x of j) bit patterns, sorted.
fn contacts(f: &Foam) -> Vec<(u32, u32, i64, i64, u64, u64, u64)> {
    let cs = f.contacts();
    let mut v: Vec<_> = (0..cs.len())
        .map(|c| {
            let (i, j, s) = (cs.i[c], cs.j[c], cs.shift[c]);
            if i < j {
                (
                    i,
                    j,
                    s.x as i64,
                    s.y as i64,
                    cs.force[c].to_bits(),
                    cs.x_ij[c].to_bits(),
                    cs.x_ji[c].to_bits(),
                )
            } else {
                (
                    j,
                    i,
                    -(s.x as i64),
                    -(s.y as i64),
                    cs.force[c].to_bits(),
                    cs.x_ji[c].to_bits(),
                    cs.x_ij[c].to_bits(),
                )
            }
        })
        .collect();
    v.sort_unstable();
    v
}

fuzz_target!(|data: &[u8]| {
    let Some(text) = common::text(data) else {
        return;
    };
    let Ok(first) = parse_state(text, std::path::Path::new("fuzz/rt-in.json")) else {
        return;
    };
    let record = StateRecord::new(
        &first.foam,
        None,
        &SolverParams::default(),
        Some(1),
        Some("fuzz".into()),
    );
    let written = record.to_json();
    let second = match parse_state(&written, std::path::Path::new("fuzz/rt-out.json")) {
        Ok(s) => s,
        Err(e) => panic!("parse_state refuses what write_state writes: {e}\n{written}"),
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
    assert_eq!(
        contacts(a),
        contacts(b),
        "contacts changed in the round trip"
    );
});
