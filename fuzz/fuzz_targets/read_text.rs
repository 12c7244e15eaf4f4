//! `mwfoam::io::parse_text` (what `read_text` does with plain `x y r`, box given separately)
//! on arbitrary bytes.
//!
//! The box comes from the first byte: odd → the next 16 bytes are Lx and Ly as raw f64
//! (NaN, infinities, subnormals, negatives, ...); even → one of a table of boxes, ordinary and
//! extreme. The rest is the file.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

const BOXES: [(f64, f64); 12] = [
    (10.0, 10.0),
    (5.0, 7.0),
    (4.0, 4.0),
    (100.0, 0.5),
    (1e-300, 1e-300),
    (1e12, 1e12),
    (1e300, 1e300),
    (f64::MAX, f64::MAX),
    (0.0, 10.0),
    (-1.0, 1.0),
    (f64::NAN, 1.0),
    (f64::INFINITY, f64::INFINITY),
];

fuzz_target!(|data: &[u8]| {
    let Some((&head, rest)) = data.split_first() else {
        return;
    };
    let (lx, ly, text) = if head & 1 == 1 && rest.len() >= 16 {
        let lx = f64::from_le_bytes(rest[..8].try_into().unwrap());
        let ly = f64::from_le_bytes(rest[8..16].try_into().unwrap());
        (lx, ly, &rest[16..])
    } else {
        let (lx, ly) = BOXES[(head as usize >> 1) % BOXES.len()];
        (lx, ly, rest)
    };
    let Some(text) = common::text(text) else {
        return;
    };
    let path = std::path::Path::new("fuzz/foam.txt");
    let r = mwfoam::io::parse_text(text, path, lx, ly);
    common::check(path, &r);
    if let Ok(l) = &r {
        assert_eq!(l.foam.periodic_box().lx(), lx);
        assert_eq!(l.foam.periodic_box().ly(), ly);
    }
});
