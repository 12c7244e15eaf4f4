//! `mwfoam::io::read_xyz` (extended XYZ) on arbitrary bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let path = common::put("foam.xyz", data);
    let r = mwfoam::io::read_xyz(&path);
    common::check(&path, &r);
});
