//! Stress tests of issue 5, point 4 (fast versions; the full ones are `#[ignore]`d with the
//! command that runs them, and `examples/stress.rs` runs each case in release with a table).
//! For every foam: no panic, no NaN, a reason for every non-converged foam, and where the
//! grid is concerned, every pair the brute force finds. Results: STRESS.md.

#[path = "../examples/stress.rs"]
mod stress;

use stress::{Problems, Row};

fn assert_clean(case: &str, rows: &[Row], problems: &Problems) {
    for r in rows {
        println!("{case}: {:<44} {}", r.label, r.outcome);
        assert!(!r.outcome.is_empty(), "{case}: {} has no outcome", r.label);
        assert!(
            !r.outcome.contains("NaN"),
            "{case}: {}: {}",
            r.label,
            r.outcome
        );
    }
    assert!(problems.is_empty(), "{case}: {problems:#?}");
}

/// N = 2 and 3: apart, touching, overlapping, deeply overlapping, across the edge, as dense
/// as the minimum image allows. A symmetric ring of three overlapping bubbles stops with
/// ValidityExceeded (the overlap cannot be relieved by symmetry), everything else converges.
#[test]
fn two_and_three_bubbles() {
    let mut problems = Problems::new();
    let rows = stress::case_small_n(&mut problems);
    assert_clean("small-n", &rows, &problems);
    assert!(rows
        .iter()
        .any(|r| r.label.contains("collinear") && r.outcome.contains("validity")));
}

/// Radius ratios above 10 (10.5 : 1, 10.5 : 2 : 0.7, 6 : 0.5), built by hand and compressed
/// to φ = 0.12: the cell grid finds exactly the brute-force pairs, and no non-contacting pair
/// overlaps by eq. (17) in a brute-force check.
#[test]
fn radius_ratios_above_ten() {
    let mut problems = Problems::new();
    let rows = stress::case_ratio(1, false, &mut problems);
    assert_clean("ratio", &rows, &problems);
    assert_eq!(rows.len(), 3);
}

/// Log-normal polydispersity 0.5, 40 bubbles, compressed to φ = 0.14.
#[test]
fn polydispersity_one_half() {
    let mut problems = Problems::new();
    let rows = stress::case_polydisperse(40, &[0.5], false, &mut problems);
    assert_clean("polydisperse", &rows, &problems);
}

/// A 30-bubble jammed foam kicked by 1e-2 R0 and re-relaxed 5 times.
#[test]
fn a_few_kicks() {
    let mut problems = Problems::new();
    let rows = stress::case_kicks(30, 5, false, &mut problems);
    assert_clean("kicks", &rows, &problems);
}

/// One 30-bubble foam driven down to φ = 0.08: it converges, or stops with a reason
/// (ValidityExceeded somewhere below 0.12 for most foams).
#[test]
fn liquid_fraction_down_to_0_08_small() {
    let mut problems = Problems::new();
    let rows = stress::case_phi_down(&[30], &[0.2], &[1], 0.08, false, false, &mut problems);
    assert_clean("phi-down", &rows, &problems);
}

/// The full liquid-fraction case: N = 30 and 100, CV 0.12 and 0.2, seeds 1–3, and the 12 × 12
/// hexagonal foam. `cargo run --release --example stress -- phi-down`, or
/// `cargo test --release --test stress -- --ignored phi_down_full --nocapture`.
#[test]
#[ignore = "minutes: cargo run --release --example stress -- phi-down"]
fn phi_down_full() {
    let mut problems = Problems::new();
    let rows = stress::case_phi_down(
        &[30, 100],
        &[0.12, 0.2],
        &[1, 2, 3],
        0.08,
        true,
        false,
        &mut problems,
    );
    assert_clean("phi-down", &rows, &problems);
}

/// Polydispersity 0.3, 0.4, 0.5 at N = 100; radius ratios with 4× the small bubbles.
/// `cargo run --release --example stress -- polydisperse` and `-- ratio`.
#[test]
#[ignore = "minutes: cargo run --release --example stress -- polydisperse / ratio"]
fn polydisperse_and_ratio_full() {
    let mut problems = Problems::new();
    let mut rows = stress::case_polydisperse(100, &[0.3, 0.4, 0.5], false, &mut problems);
    rows.extend(stress::case_ratio(4, false, &mut problems));
    assert_clean("polydisperse/ratio", &rows, &problems);
}

/// 50 kicks of a 100-bubble foam. `cargo run --release --example stress -- kicks`.
#[test]
#[ignore = "minutes: cargo run --release --example stress -- kicks"]
fn kicks_full() {
    let mut problems = Problems::new();
    let rows = stress::case_kicks(100, 50, false, &mut problems);
    assert_clean("kicks", &rows, &problems);
}

/// N = 10^5 compressed to φ = 0.14: hours on two cores.
/// `nohup cargo run --release --example stress -- huge > huge.log &`.
#[test]
#[ignore = "hours: cargo run --release --example stress -- huge"]
fn hundred_thousand_bubbles() {
    let mut problems = Problems::new();
    let rows = stress::case_huge(100_000, &mut problems);
    assert_clean("huge", &rows, &problems);
}
