//! Regressions found by the fuzz targets in `fuzz/` (and the property tests), minimised and
//! written as ordinary tests. Each names the target that found it.
//!
//! Sections 1–3 (coincidence grid, wrap, huge stored force, the extreme image shift and the
//! null bubble energies) are fixed: all run in the suite (`cargo test --test
//! fuzz_regressions`) and the comments say what the bug was. A test for a bug that is
//! reported but not yet fixed is marked `#[ignore = "bug: ..."]` (run them with
//! `cargo test --test fuzz_regressions -- --ignored`; none at present); remove the `ignore`
//! with the fix.

use mwfoam::io::{read_state, read_text, read_xyz, IoError, Loaded};
use mwfoam::math::Real;
use mwfoam::solver::{relax, SolverParams};
use std::path::{Path, PathBuf};

mod common;
use common::Scratch;

/// What the fuzz targets check on every accepted foam (fuzz/fuzz_targets/common.rs).
fn assert_inside(l: &Loaded) {
    let bx = l.foam.periodic_box();
    for (b, p) in l.foam.positions().iter().enumerate() {
        assert!(
            p.x >= 0.0 && p.x < bx.lx() && p.y >= 0.0 && p.y < bx.ly(),
            "bubble {b} at {p:?} is outside the {} × {} box after reading (the readers promise \
             positions wrapped into the box)",
            bx.lx(),
            bx.ly()
        );
    }
}

/// Either an error that names the file first, or a foam inside its box.
fn assert_sane(path: &Path, r: &Result<Loaded, IoError>) {
    match r {
        Ok(l) => assert_inside(l),
        Err(e) => assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{e}"
        ),
    }
}

// ---------------------------------------------------------------------------------------
// 1. Coincident-centre check overflows its cell index (found by `read_text`, box 1e300).
//
// io/mod.rs `check_coincident` bins wrapped centres into cells of h = 1e-9 R0 with
// `(p.x / h).floor() as i64`, which saturates at i64::MAX once x > 9.2e9 R0 (a centre, or
// the periodic image of one at x = Lx, so any box side above ~9.2e9 R0); the neighbour loop
// then computes `cx + dx` and overflows ("attempt to add with overflow", io/mod.rs:616) in
// any build with overflow checks (the dev/test profile, the fuzz build); in release it wraps
// silently. A box of 1e12 R0 with a bubble 1e10 R0 from the origin is enough, in any of the
// three formats. (Fixed in 5b4e8d5.)
// ---------------------------------------------------------------------------------------

#[test]
fn huge_box_does_not_overflow_the_coincidence_grid_text() {
    let s = Scratch::new("huge-text");
    let p = s.file("huge.txt", "0 0 1\n1e10 0 1\n");
    let r = read_text(&p, 1e12, 1e12);
    assert_sane(&p, &r);
}

#[test]
fn huge_box_does_not_overflow_the_coincidence_grid_json() {
    let s = Scratch::new("huge-json");
    let p = s.file(
        "huge.json",
        r#"{"box": [1e12, 1e12], "radii": [1, 1], "positions": [[0, 0], [1e10, 0]]}"#,
    );
    let r = read_state(&p);
    assert_sane(&p, &r);
}

#[test]
fn huge_box_does_not_overflow_the_coincidence_grid_xyz() {
    let s = Scratch::new("huge-xyz");
    let p = s.file(
        "huge.xyz",
        "2\nLattice=\"1e12 0 0 0 1e12 0 0 0 1\" Properties=species:S:1:pos:R:2:radius:R:1\n\
         B 0 0 1\nB 1e10 0 1\n",
    );
    let r = read_xyz(&p);
    assert_sane(&p, &r);
}

/// Just below the saturation point the check works and still finds coincident centres.
#[test]
fn large_box_below_the_overflow_still_reads_and_finds_coincident_centres() {
    let s = Scratch::new("large");
    let p = s.file("large.txt", "0 0 1\n9e8 0 1\n");
    let l = read_text(&p, 1e9, 1e9).expect("a large but valid box");
    assert_inside(&l);
    let p = s.file("coincident.txt", "5e8 5e8 1\n5e8 5e8 1\n");
    let e = read_text(&p, 1e9, 1e9).unwrap_err();
    assert!(matches!(e, IoError::CoincidentCentres { .. }), "{e}");
}

// ---------------------------------------------------------------------------------------
// 2. Positions far outside the box are not wrapped into it (found by `read_text`).
//
// The readers wrap every centre with PeriodicBox::wrap (space.rs), x − floor(x/L)·L, which
// cancels catastrophically once x/L is large: in a 10 × 10 box, y = 1028874795239854924
// comes back as −128 (another fuzz input came back at x = −9.6e52). The foam is accepted with bubbles far outside
// the box, which the solver's grid then handles with saturated image shifts. (The property
// tests found the same wrap returning small negative values near far lattice lines and for
// negative subnormals: tests/properties.rs.) Either wrapping exactly (`rem_euclid`) or
// refusing coordinates too far from the box to wrap would do. (Fixed in 5b4e8d5.)
// ---------------------------------------------------------------------------------------

#[test]
fn far_coordinates_are_wrapped_into_the_box_text() {
    let s = Scratch::new("far-text");
    let p = s.file("far.txt", "1 1 1\n7.4 1028874795239854924 1\n");
    let r = read_text(&p, 10.0, 10.0);
    assert_sane(&p, &r);
}

#[test]
fn far_coordinates_are_wrapped_into_the_box_json_and_xyz() {
    let s = Scratch::new("far-json");
    let p = s.file(
        "far.json",
        r#"{"box": [10, 10], "radii": [1, 1], "positions": [[1, 1], [5, 1028874795239854924]]}"#,
    );
    assert_sane(&p, &read_state(&p));
    let p = s.file(
        "far.xyz",
        "2\nLattice=\"10 0 0 0 10 0 0 0 1\"\nB 1 1 0\nB 5 1028874795239854924 0\n",
    );
    // (no radius column: refused either way; with one it is the same as JSON)
    assert!(read_xyz(&p).is_err());
    let p = s.file(
        "far2.xyz",
        "2\nLattice=\"10 0 0 0 10 0 0 0 1\" Properties=species:S:1:pos:R:2:radius:R:1\n\
         B 1 1 1\nB 5 1028874795239854924 1\n",
    );
    assert_sane(&p, &read_xyz(&p));
}

#[test]
fn negative_subnormal_coordinate_is_wrapped_into_the_box() {
    let s = Scratch::new("subnormal");
    let p = s.file("sub.txt", "1 -5e-324 1\n5 5 1\n");
    assert_sane(&p, &read_text(&p, 10.0, 10.0));
}

/// A foam read with a coordinate far outside the box must still relax without a panic or a
/// NaN (before 5b4e8d5 the reader left the bubble at y = −128 and the solver coped).
#[test]
fn foam_with_a_far_coordinate_relaxes_without_panic() {
    let s = Scratch::new("far-relax");
    let p = s.file("far.txt", "1 1 1\n5 1028874795239854924 1\n5 8 1\n");
    let mut foam = read_text(&p, 10.0, 10.0).expect("accepted").foam;
    let r = relax(&mut foam, &SolverParams::default());
    assert!(r.max_net_force.is_finite(), "{r:?}");
    assert!(foam.positions().iter().all(|q| q.is_finite()));
    assert!(r.converged || !r.stop.to_string().is_empty());
}

/// The exact inputs the fuzzer saved, as a table: each must give an error naming the file
/// or a foam inside its box. (Box index as in fuzz/fuzz_targets/read_text.rs.)
#[test]
fn saved_read_text_crashes() {
    let cases: [(&str, Real, Real); 4] = [
        // crash-…9dabdd482d06: check_coincident overflow (box from raw bits)
        (
            "713024 4.726968894271686 07085073846\n5.69105048717636 6.236414111028088 0.859834033\n",
            5.492160661626974e241,
            8.673113471414138e140,
        ),
        // crash-…1752b7bd5f07: y = 4.67e21 wraps to a position outside the box
        (
            "# =\n.015864355496965 4666666666676666823553 0.8380589192\n3.348451846 1.2112221693225487 1.287407879158453\n",
            10.0,
            10.0,
        ),
        // crash-…8bf403d0152a: x = 3.5e16 wraps to −4
        (
            "#- x y rP\u{0}\u{0}\u{0}43 y r\n5.400180379142928 3.6309504701404802 1.057814\n35215196913004707 89 1\n",
            10.0,
            10.0,
        ),
        // crash-…a65d6cfad4f7: box f64::MAX
        (
            "# x y r\n5.4001803791428932 .6309504701404802 1.0338427816157814\n3.62887 33187589 0.7281474053044504733495262\n2.2104 940.06768670482370543 0.822627603042\n",
            Real::MAX,
            Real::MAX,
        ),
    ];
    let s = Scratch::new("saved");
    for (k, (text, lx, ly)) in cases.iter().enumerate() {
        let p = s.file(&format!("case{k}.txt"), text);
        assert_sane(&p, &read_text(&p, *lx, *ly));
    }
}

// ---------------------------------------------------------------------------------------
// 3. What an accepted state file may still do downstream (by hand, from the fuzz targets'
//    invariants): huge but finite forces, extreme image shifts.
// ---------------------------------------------------------------------------------------

const TWO_BUBBLES: &str = r#""box": [10, 10], "radii": [1, 1], "positions": [[1, 1], [2.9, 1]]"#;

fn state_with_contact(s: &Scratch, name: &str, detail: &str) -> PathBuf {
    s.file(
        name,
        &format!(r#"{{{TWO_BUBBLES}, "contact_details": [{detail}]}}"#),
    )
}

/// A contact force of 1e300 is finite and accepted by the reader; relaxing from it must
/// report, not panic. Before 5b4e8d5 it ran the machine out of memory (23.8 GB, then the
/// OOM killer): fire::relax takes the bulge bound 0.1 R F from the stored force as the
/// candidate margin, the cell grid falls back to brute force (fewer than 3 cells), and
/// `brute_force_pairs` visits ceil(cutoff / L) = i32::MAX images per axis, every one
/// within the (infinite when squared) cutoff, and pushes them all. Any stored force whose
/// bulge exceeds a few box lengths (F ≳ 1e4 in a 10 × 10 box) blew up the same way. Now the
/// starting forces are capped at the eq. (7) turning force.
#[test]
fn relax_from_a_huge_stored_force_does_not_panic() {
    let s = Scratch::new("hugeforce");
    let p = state_with_contact(
        &s,
        "f.json",
        r#"{"i": 0, "j": 1, "shift": [0, 0], "force": 1e300, "x_ij": 0, "x_ji": 0}"#,
    );
    let mut foam = read_state(&p).expect("finite force is accepted").foam;
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        relax(&mut foam, &SolverParams::default())
    }));
    let r = r.expect("relax panicked on a state with a stored force of 1e300");
    assert!(r.max_net_force.is_finite() || !r.converged, "{r:?}");
}

/// A stored contact with i > j and shift i32::MIN used to be accepted, and writing the state
/// back (which flips it to i < j and negates the shift) panicked "attempt to negate with
/// overflow" in `StateRecord::new` (io/state.rs) in builds with overflow checks
/// (`initial_forces` in solver/fire.rs and `contact_keys` in solver/mod.rs negate the same
/// way). A shift beyond ±2^20 boxes is no contact: the reader now refuses it, naming the
/// contact and the shift. (fuzz/README.md, bug 4.)
#[test]
fn a_contact_with_an_extreme_shift_is_refused_naming_the_contact() {
    let s = Scratch::new("shift");
    for (shift, at) in [
        ("[-2147483648, 0]", "-2147483648, 0"),
        ("[0, 2147483647]", "0, 2147483647"),
        ("[1048577, 0]", "1048577, 0"),
    ] {
        let p = state_with_contact(
            &s,
            "s.json",
            &format!(
                r#"{{"i": 1, "j": 0, "shift": {shift}, "force": 0.01, "x_ij": 0, "x_ji": 0}}"#
            ),
        );
        let e = read_state(&p).unwrap_err();
        assert!(
            matches!(e, IoError::BadContact { contact: 0, .. }),
            "{shift}: {e}"
        );
        let msg = e.to_string();
        assert!(
            msg.starts_with(&p.display().to_string())
                && msg.contains("contact_details[0]")
                && msg.contains(&format!("[{at}]"))
                && msg.contains("1048576"),
            "{msg}"
        );
    }
    // The largest shift allowed reads, and writes back (flipped to i < j) without overflow.
    let p = state_with_contact(
        &s,
        "ok.json",
        r#"{"i": 1, "j": 0, "shift": [-1048576, 1048576], "force": 0.01, "x_ij": 0, "x_ji": 0}"#,
    );
    let l = read_state(&p).expect("a shift of 2^20 boxes is still read");
    let rec = mwfoam::io::StateRecord::new(&l.foam, None, &SolverParams::default(), None, None);
    assert_eq!(rec.contact_details[0].shift, [1048576, -1048576]);
    assert_eq!((rec.contact_details[0].i, rec.contact_details[0].j), (0, 1));
}

/// A contact rebuilt from the `[i, j, F]` list (no contact_details) takes the minimum-image
/// shift of the centres as written; a centre 1e300 R0 from the box saturates it at i32::MAX.
/// The reader refuses that too (after wrapping), naming the contact and both bubbles.
#[test]
fn a_rebuilt_contact_between_far_centres_is_refused_naming_the_contact() {
    let s = Scratch::new("farcontact");
    let p = s.file(
        "far.json",
        r#"{"box": [10, 10], "radii": [1, 1], "positions": [[1, 1], [1e300, 1]],
            "contacts": [[0, 1, 0.01]]}"#,
    );
    let e = read_state(&p).unwrap_err();
    assert!(matches!(e, IoError::BadContact { contact: 0, .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("contacts[0]")
            && msg.contains("image shift")
            && msg.contains("bubbles 0 and 1"),
        "{msg}"
    );
}

/// Deformations and forces of 1e200 are finite, so accepted; their product, the bubble
/// energy, is not: `write_state` writes it as `null` (as every non-finite summary number),
/// and `read_state` used to refuse its own file ("invalid type: null, expected f64":
/// bubble_energy was a plain `Vec<f64>`). Null energies now read back as NaN (they are
/// derived numbers, never read into the foam). (fuzz/README.md, bug 5.)
#[test]
fn a_state_written_from_huge_accepted_values_reads_back() {
    let s = Scratch::new("energy");
    let p = state_with_contact(
        &s,
        "e.json",
        r#"{"i": 0, "j": 1, "shift": [0, 0], "force": 1e200, "x_ij": 1e200, "x_ji": 1e200}"#,
    );
    let l = read_state(&p).expect("finite values are accepted");
    let rec = mwfoam::io::StateRecord::new(&l.foam, None, &SolverParams::default(), None, None);
    assert!(rec.bubble_energy.iter().all(|e| !e.is_finite()));
    let out = s.0.join("back.json");
    mwfoam::io::write_state(&out, &rec).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("\"bubble_energy\": [null, null]"), "{text}");
    let (back, back_rec) = match mwfoam::io::read_state_record(&out) {
        Ok(b) => b,
        Err(e) => panic!("read_state refuses what write_state wrote: {e}"),
    };
    assert_eq!(back.foam, l.foam);
    assert!(back_rec.bubble_energy.len() == 2 && back_rec.bubble_energy.iter().all(|e| e.is_nan()));
    // Finite energies still read back exactly.
    let p = state_with_contact(
        &s,
        "f.json",
        r#"{"i": 0, "j": 1, "shift": [0, 0], "force": 0.02, "x_ij": 0.003, "x_ji": 0.004}"#,
    );
    let l = read_state(&p).unwrap();
    let rec = mwfoam::io::StateRecord::new(&l.foam, None, &SolverParams::default(), None, None);
    mwfoam::io::write_state(&out, &rec).unwrap();
    let (_, back_rec) = mwfoam::io::read_state_record(&out).unwrap();
    assert!(rec.bubble_energy.iter().all(|e| e.is_finite() && *e > 0.0));
    assert_eq!(back_rec.bubble_energy, rec.bubble_energy);
}

// ---------------------------------------------------------------------------------------
// 4. The `parse_*` entry points (what the fuzz targets call) are the readers without the
//    file: same foam, same errors, same byte-order-mark handling.
// ---------------------------------------------------------------------------------------

#[test]
fn parse_functions_agree_with_the_readers() {
    let s = Scratch::new("parse");
    let state = format!(
        "\u{feff}{{{TWO_BUBBLES}, \"contact_details\": [{{\"i\": 0, \"j\": 1, \"shift\": [0, 0], \
         \"force\": 0.01, \"x_ij\": 0.001, \"x_ji\": 0.002}}]}}"
    );
    let xyz = "2\nLattice=\"10 0 0 0 10 0 0 0 1\" Properties=species:S:1:pos:R:2:radius:R:1\n\
               B 1 1 1\nB 13.5 5 1\n";
    let text = "1 1 1\n5 5 1.5\n";
    let p = s.file("a.json", &state);
    assert_eq!(
        mwfoam::io::parse_state(&state, &p).unwrap(),
        read_state(&p).unwrap()
    );
    let p = s.file("a.xyz", xyz);
    let parsed = mwfoam::io::parse_xyz(xyz, &p).unwrap();
    assert_eq!(parsed, read_xyz(&p).unwrap());
    assert_eq!(parsed.wrapped, 1);
    let p = s.file("a.txt", text);
    assert_eq!(
        mwfoam::io::parse_text(text, &p, 10.0, 10.0).unwrap(),
        read_text(&p, 10.0, 10.0).unwrap()
    );
    // The path only names the file: it need not exist, and errors start with it.
    let nowhere = Path::new("/nonexistent/dir/input.txt");
    let e = mwfoam::io::parse_text("1 1\n", nowhere, 10.0, 10.0).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/nonexistent/dir/input.txt, line 1"),
        "{e}"
    );
    let e = mwfoam::io::parse_state("{", nowhere).unwrap_err();
    assert!(matches!(e, IoError::Truncated { .. }), "{e}");
    let e = mwfoam::io::parse_xyz("3\n", nowhere).unwrap_err();
    assert!(
        e.to_string().starts_with("/nonexistent/dir/input.txt"),
        "{e}"
    );
}
