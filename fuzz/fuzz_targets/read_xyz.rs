//! `mwfoam::io::parse_xyz` (what `read_xyz` does with extended XYZ) on arbitrary bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Some(text) = common::text(data) else {
        return;
    };
    let path = std::path::Path::new("fuzz/foam.xyz");
    let r = mwfoam::io::parse_xyz(text, path);
    common::check(path, &r);
});
