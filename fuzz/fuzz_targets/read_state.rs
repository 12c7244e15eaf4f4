//! `mwfoam::io::parse_state` (what `read_state` does with a JSON state, schema
//! mwfoam-state/1) on arbitrary bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Some(text) = common::text(data) else {
        return;
    };
    let path = std::path::Path::new("fuzz/state.json");
    let r = mwfoam::io::parse_state(text, path);
    common::check(path, &r);
});
