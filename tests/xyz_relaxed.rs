//! Extended XYZ of a relaxed state (`mwfoam::io::write_state_xyz`): read back by our reader
//! exactly (box, positions, radii to the printed precision, which is exact), every
//! per-bubble column equal to the observable it names, the header carrying the outcome of
//! the solve and the command; and files of the previous layout (species `B`, columns
//! `energy` and `coordination`) still read.

use mwfoam::analysis;
use mwfoam::foam::Foam;
use mwfoam::generate::random_unjammed;
use mwfoam::io::{self, xyz::XYZ_PROPERTIES};
use mwfoam::solver::{relax, SolveReport, SolverParams};

mod common;
use common::Scratch;

/// A 30-bubble foam compressed from φ = 0.25 to 0.15 in steps of 0.02, each step relaxed
/// from the previous one; returns the last report.
fn relaxed_foam(params: &SolverParams) -> (Foam, SolveReport) {
    let mut foam = random_unjammed(30, 0.15, 0.25, 4).expect("unjammed start");
    let mut report = None;
    for phi in [0.23, 0.21, 0.19, 0.17, 0.15] {
        foam.set_liquid_fraction(phi).unwrap();
        report = Some(relax(&mut foam, params));
    }
    (foam, report.unwrap())
}

/// The value of `key=` in a comment line written by us (quoted values unescaped).
fn header_value(comment: &str, key: &str) -> Option<String> {
    let at = comment.find(&format!(" {key}="))? + key.len() + 2;
    let rest = &comment[at..];
    match rest.strip_prefix('"') {
        Some(q) => Some(q[..q.find('"')?].to_string()),
        None => Some(rest.split_whitespace().next()?.to_string()),
    }
}

/// The columns of every bubble line: (species, x, y, z, radius, bubble_energy, forces (3),
/// rattler, coordination), parsed as the Properties= layout declares them.
struct Row {
    species: String,
    pos: [f64; 3],
    radius: f64,
    bubble_energy: f64,
    forces: [f64; 3],
    rattler: bool,
    coordination: usize,
}

fn rows(text: &str) -> Vec<Row> {
    text.lines()
        .skip(2)
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(f.len(), 11, "line {l:?}");
            let r = |k: usize| f[k].parse::<f64>().unwrap();
            Row {
                species: f[0].to_string(),
                pos: [r(1), r(2), r(3)],
                radius: r(4),
                bubble_energy: r(5),
                forces: [r(6), r(7), r(8)],
                rattler: match f[9] {
                    "T" => true,
                    "F" => false,
                    other => panic!("rattler flag {other:?}"),
                },
                coordination: f[10].parse().unwrap(),
            }
        })
        .collect()
}

#[test]
fn relaxed_state_round_trips_with_its_columns_and_header() {
    let s = Scratch::new("relaxed");
    let (foam, report) = relaxed_foam(&SolverParams::default());
    assert!(report.converged, "{}", report.stop);
    assert!(
        foam.contacts().len() > foam.len(),
        "a jammed state has contacts"
    );
    let path = s.path("relaxed.xyz");
    let command = "mwfoam relax start.xyz --phi 0.15 -o \"my relaxed.xyz\"";
    io::write_state_xyz(
        &path,
        &foam,
        Some(&report),
        &[("seed", "4".into()), ("command", command.into())],
    )
    .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().next().unwrap(), "30");

    // Our reader: box, positions and radii exact.
    let loaded = io::read_xyz(&path).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    assert_eq!(loaded.wrapped, 0);
    let mut w = foam.clone();
    w.wrap_positions();
    assert_eq!(loaded.foam.periodic_box(), w.periodic_box());
    assert_eq!(loaded.foam.positions(), w.positions());
    assert_eq!(loaded.foam.radii(), w.radii());

    // Header.
    let comment = text.lines().nth(1).unwrap();
    let (lx, ly) = (w.periodic_box().lx(), w.periodic_box().ly());
    assert!(comment.starts_with(&format!("Lattice=\"{lx:?} 0 0 0 {ly:?} 0 0 0 1\" ")));
    assert_eq!(header_value(comment, "Properties").unwrap(), XYZ_PROPERTIES);
    assert_eq!(header_value(comment, "pbc").unwrap(), "T T F");
    assert_eq!(header_value(comment, "Origin").unwrap(), "0 0 0");
    assert_eq!(header_value(comment, "converged").unwrap(), "T");
    assert_eq!(header_value(comment, "stop").unwrap(), "converged");
    assert_eq!(header_value(comment, "reason"), None);
    assert_eq!(
        header_value(comment, "iterations").unwrap(),
        report.iterations.to_string()
    );
    let num = |k: &str| header_value(comment, k).unwrap().parse::<f64>().unwrap();
    assert_eq!(num("phi"), w.liquid_fraction());
    assert_eq!(num("energy_per_bubble"), analysis::energy_per_bubble(&w));
    let coord = analysis::coordination(&w);
    assert_eq!(num("z"), coord.z);
    assert_eq!(num("z_nonrattler"), coord.z_nonrattler);
    assert_eq!(num("n_contacts"), w.contacts().len() as f64);
    assert!(header_value(comment, "units").unwrap().contains("R0"));
    assert_eq!(header_value(comment, "seed").unwrap(), "4");
    assert!(
        comment.contains("command=\"mwfoam relax start.xyz --phi 0.15 -o \\\"my relaxed.xyz\\\"\"")
    );
    // No key ASE takes as a calculator result.
    for reserved in ["energy", "free_energy", "stress", "virial", "magmom"] {
        assert_eq!(header_value(comment, reserved), None, "{reserved}");
    }

    // Every column is the observable it names.
    let energy = analysis::bubble_energies(&w);
    let net = w.net_forces();
    let rattler = analysis::rattlers(&w);
    let z = analysis::contact_numbers(&w);
    let rows = rows(&text);
    assert_eq!(rows.len(), w.len());
    for (b, row) in rows.iter().enumerate() {
        assert_eq!(row.species, "X");
        assert_eq!(row.pos, [w.positions()[b].x, w.positions()[b].y, 0.0]);
        assert_eq!(row.radius, w.radii()[b]);
        assert_eq!(row.bubble_energy, energy[b], "bubble {b}");
        assert_eq!(row.forces, [net[b].x, net[b].y, 0.0], "bubble {b}");
        assert_eq!(row.rattler, rattler[b], "bubble {b}");
        assert_eq!(row.coordination, z[b], "bubble {b}");
    }
    assert!(
        energy.iter().any(|e| *e > 0.0),
        "a compressed foam stores energy"
    );
    let max_net = net.iter().map(|v| v.length()).fold(0.0, f64::max);
    assert_eq!(num("max_net_force"), max_net);
    assert!(max_net <= SolverParams::default().tolerances.net_force);
    assert_eq!(
        num("n_rattlers"),
        rattler.iter().filter(|r| **r).count() as f64
    );
}

#[test]
fn unconverged_state_says_why_it_stopped() {
    let s = Scratch::new("unconverged");
    let params = SolverParams {
        max_iterations: 3,
        ..SolverParams::default()
    };
    let (foam, report) = relaxed_foam(&params);
    assert!(!report.converged);
    let path = s.path("capped.xyz");
    io::write_state_xyz(&path, &foam, Some(&report), &[]).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let comment = text.lines().nth(1).unwrap();
    assert_eq!(header_value(comment, "converged").unwrap(), "F");
    assert_eq!(header_value(comment, "stop").unwrap(), report.stop.code());
    assert_eq!(
        header_value(comment, "reason").unwrap(),
        report.stop.to_string()
    );
    let loaded = io::read_xyz(&path).unwrap();
    let mut w = foam.clone();
    w.wrap_positions();
    assert_eq!(loaded.foam.positions(), w.positions());
    assert_eq!(loaded.foam.radii(), w.radii());
}

#[test]
fn starting_configuration_has_no_solve_outcome() {
    let s = Scratch::new("start");
    let foam = random_unjammed(12, 0.1, 0.3, 1).unwrap();
    let path = s.path("start.xyz");
    io::write_xyz(&path, &foam, &[]).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text, io::format_state_xyz(&foam, None, &[], &path).unwrap());
    let comment = text.lines().nth(1).unwrap();
    assert_eq!(header_value(comment, "stop").unwrap(), "not_solved");
    assert_eq!(header_value(comment, "converged"), None);
    assert_eq!(header_value(comment, "iterations"), None);
    assert_eq!(rows(&text).len(), 12);
    assert_eq!(io::read_xyz(&path).unwrap().foam.radii(), foam.radii());
}

#[test]
fn files_of_the_previous_layout_still_read() {
    let s = Scratch::new("old");
    // The layout `generate` wrote before the relaxed-state columns (species B, per-bubble
    // `energy` and `coordination`).
    let old = "3\n\
        Lattice=\"9.5 0 0 0 9.5 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1:energy:R:1:coordination:I:1 pbc=\"T T F\" phi=0.13 energy_per_bubble=0.0012 n_bubbles=3 n_contacts=2 z=1.333 mwfoam_version=0.1.0 seed=7\n\
        B 1.25 2.5 0 1.02 0.0013 2\n\
        B 3.5 2.25 0 0.97 0.0011 1\n\
        B 6.0 7.5 0 1.01 0.0010 1\n";
    let loaded = io::read_xyz(&s.file("old.xyz", old)).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    assert_eq!(loaded.foam.radii(), &[1.02, 0.97, 1.01]);
    let p: Vec<(f64, f64)> = loaded.foam.positions().iter().map(|p| (p.x, p.y)).collect();
    assert_eq!(p, [(1.25, 2.5), (3.5, 2.25), (6.0, 7.5)]);
    assert_eq!(loaded.foam.periodic_box().lx(), 9.5);
}
