//! `mwfoam::io::read_state` (JSON state, schema mwfoam-state/1) on arbitrary bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let path = common::put("state.json", data);
    let r = mwfoam::io::read_state(&path);
    common::check(&path, &r);
});
