//! The file formats of `mwfoam::io`: exact round trips (JSON state, extended XYZ), readers on
//! files with comments, CRLF, tabs, extra spaces and bubbles across the box edges, and one
//! test per bad input asserting the error kind and that the message names the culprit.

use mwfoam::bubbles::Bubbles;
use mwfoam::contacts::ContactStore;
use mwfoam::foam::{Foam, FoamError};
use mwfoam::io::{self, IoError, Loaded, StateRecord};
use mwfoam::math::{IVec2, Real, Vec2};
use mwfoam::solver::SolverParams;
use mwfoam::space::PeriodicBox;
use std::path::Path;

mod common;
use common::Scratch;

/// The error's message contains every part (file name, line, bubble...).
fn assert_names(e: &IoError, parts: &[&str]) {
    let msg = e.to_string();
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not name {p:?}");
    }
}

fn name(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}

/// A deterministic stream of awkward f64s in [0, 1) with full 17-digit mantissas.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> Real {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as Real / (1u64 << 53) as Real
    }
}

/// A hand-made foam: 5 bubbles in a 10 × 8 box with contacts across both box edges.
fn small_foam() -> Foam {
    let bx = PeriodicBox::new(10.0, 8.0).unwrap();
    let pos = vec![
        Vec2::new(0.5, 4.0),
        Vec2::new(9.6, 4.1),
        Vec2::new(2.4, 4.0),
        Vec2::new(5.0, 7.6),
        Vec2::new(5.0, 0.3),
    ];
    let radii = vec![1.0, 0.9, 1.1, 1.05, 0.95];
    let mut cs = ContactStore::new();
    cs.push(0, 1, IVec2::new(-1, 0), 0.1 + 0.2);
    cs.push(0, 2, IVec2::ZERO, 1.0 / 3.0);
    cs.push(3, 4, IVec2::new(0, 1), std::f64::consts::PI * 1e-5);
    cs.x_ij = vec![1e-3 / 7.0, 2.0f64.sqrt() * 1e-4, 1e-300];
    cs.x_ji = vec![0.1f64.powi(5), 3.0f64.ln() * 1e-2, 5e-324];
    Foam::with_contacts(bx, Bubbles::new(pos, radii).unwrap(), cs).unwrap()
}

/// 100 bubbles with full-precision coordinates, radii, forces and deformations.
fn awkward_foam() -> Foam {
    let mut g = Lcg(42);
    let bx = PeriodicBox::new(40.0 + g.next(), 40.0 + g.next()).unwrap();
    let mut pos = Vec::new();
    let mut radii = Vec::new();
    for a in 0..10 {
        for b in 0..10 {
            pos.push(Vec2::new(
                4.0 * a as Real + g.next(),
                4.0 * b as Real + g.next(),
            ));
            radii.push(0.8 + 0.4 * g.next());
        }
    }
    let mut cs = ContactStore::new();
    for a in 0..10u32 {
        for b in 0..10u32 {
            // Bubble 10a + b touches 10a + b + 1; the last of a column touches the first
            // across the y edge (lower index first, as the solver stores them).
            if b < 9 {
                cs.push(10 * a + b, 10 * a + b + 1, IVec2::ZERO, g.next() * 1e-2);
            } else {
                cs.push(10 * a, 10 * a + 9, IVec2::new(0, -1), g.next() * 1e-2);
            }
        }
    }
    cs.x_ij = (0..cs.len()).map(|_| g.next() * 1e-3).collect();
    cs.x_ji = (0..cs.len()).map(|_| g.next() * 1e-3).collect();
    Foam::with_contacts(bx, Bubbles::new(pos, radii).unwrap(), cs).unwrap()
}

fn wrapped(foam: &Foam) -> Foam {
    let mut f = foam.clone();
    f.wrap_positions();
    f
}

fn assert_same_foam(a: &Foam, b: &Foam) {
    assert_eq!(a.periodic_box(), b.periodic_box());
    assert_eq!(a.radii(), b.radii());
    assert_eq!(a.positions(), b.positions());
    let (ca, cb) = (a.contacts(), b.contacts());
    assert_eq!(ca.i, cb.i);
    assert_eq!(ca.j, cb.j);
    assert_eq!(ca.shift, cb.shift);
    let bits = |v: &[Real]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&ca.force), bits(&cb.force));
    assert_eq!(bits(&ca.x_ij), bits(&cb.x_ij));
    assert_eq!(bits(&ca.x_ji), bits(&cb.x_ji));
    assert_eq!(a, b);
}

// ---------------------------------------------------------------------------------------
// Round trips
// ---------------------------------------------------------------------------------------

#[test]
fn state_round_trip_loses_nothing() {
    let s = Scratch::new("state-rt");
    for (k, foam) in [small_foam(), awkward_foam()].into_iter().enumerate() {
        let params = SolverParams::default();
        let rec = StateRecord::new(&foam, None, &params, Some(17), Some("mwfoam test".into()));
        let path = s.path(&format!("state{k}.json"));
        io::write_state(&path, &rec).unwrap();
        let (loaded, rec2) = io::read_state_record(&path).unwrap();
        assert_eq!(loaded.wrapped, 0);
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
        assert_same_foam(&loaded.foam, &wrapped(&foam));
        assert_eq!(rec2, rec);
        // Writing the state read back gives the same bytes.
        let again = StateRecord::new(
            &loaded.foam,
            None,
            &params,
            Some(17),
            Some("mwfoam test".into()),
        );
        assert_eq!(again.to_json(), std::fs::read_to_string(&path).unwrap());
        assert!(!io::tmp_path(&path).exists());
    }
}

#[test]
fn state_of_relaxed_foam_has_the_contract_keys_and_restarts() {
    let s = Scratch::new("state-relaxed");
    // An unjammed start at φ = 0.25 compressed to 0.13 in steps of 0.01, each step relaxed.
    let mut foam = mwfoam::generate::random_unjammed(20, 0.2, 0.25, 1).unwrap();
    let params = SolverParams::default();
    let mut report = mwfoam::solver::relax(&mut foam, &params);
    for k in 1..=12 {
        foam.set_liquid_fraction(0.25 - 0.01 * k as Real).unwrap();
        report = mwfoam::solver::relax(&mut foam, &params);
    }
    // Whatever the solve did (converged or not), its state round-trips and says so.
    let rec = StateRecord::new(
        &foam,
        Some(&report),
        &params,
        Some(1),
        Some("mwfoam relax in.xyz --phi 0.13 -o out.json".into()),
    );
    let path = s.path("relaxed.json");
    io::write_state(&path, &rec).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    for key in [
        "schema",
        "mwfoam_version",
        "phi",
        "energy_per_bubble",
        "converged",
        "iterations",
        "max_net_force",
        "z",
        "z_nonrattler",
        "z_isostatic",
        "n_bubbles",
        "polydispersity_cv",
        "polydispersity_paper",
        "box",
        "radii",
        "positions",
        "contacts",
        "contact_details",
        "bubble_energy",
        "scheme",
        "parameters",
        "seed",
        "command",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["schema"], io::STATE_SCHEMA);
    assert_eq!(v["converged"], report.converged);
    assert_eq!(v.get("reason").is_some(), !report.converged);
    assert!((v["phi"].as_f64().unwrap() - 0.13).abs() < 1e-12);
    assert_eq!(v["seed"], 1);
    let contacts = v["contacts"].as_array().unwrap();
    assert_eq!(contacts.len(), foam.contacts().len());
    for c in contacts {
        let c = c.as_array().unwrap();
        assert!(c[0].as_u64().unwrap() < c[1].as_u64().unwrap());
        assert!(c[2].as_f64().unwrap() > 0.0);
    }
    assert_eq!(v["parameters"]["max_iterations"], params.max_iterations);
    let (loaded, rec2) = io::read_state_record(&path).unwrap();
    assert_same_foam(&loaded.foam, &wrapped(&foam));
    assert_eq!(rec2.solver_params().unwrap(), params);
    assert_eq!(rec2, rec);
    // Restart: already at equilibrium, so the solve converges with the same contacts.
    if report.converged {
        let mut again = loaded.foam.clone();
        let r2 = mwfoam::solver::relax(&mut again, &params);
        assert!(r2.converged, "{}", r2.stop);
        assert_eq!(r2.contacts_added + r2.contacts_removed, 0);
    } else {
        assert_eq!(v["reason"], report.stop.to_string());
    }
}

#[test]
fn contacts_are_written_lower_index_first() {
    let s = Scratch::new("state-order");
    let bx = PeriodicBox::new(10.0, 10.0).unwrap();
    let pos = vec![
        Vec2::new(1.0, 1.0),
        Vec2::new(5.0, 5.0),
        Vec2::new(9.5, 1.0),
    ];
    let b = Bubbles::new(pos, vec![1.0; 3]).unwrap();
    let mut cs = ContactStore::new();
    cs.push(2, 0, IVec2::new(1, 0), 0.25);
    cs.x_ij = vec![0.01];
    cs.x_ji = vec![0.02];
    let foam = Foam::with_contacts(bx, b, cs).unwrap();
    let rec = StateRecord::new(&foam, None, &SolverParams::default(), None, None);
    assert_eq!(rec.contacts, vec![(0, 2, 0.25)]);
    let d = &rec.contact_details[0];
    assert_eq!(
        (d.i, d.j, d.shift, d.x_ij, d.x_ji),
        (0, 2, [-1, 0], 0.02, 0.01)
    );
    let path = s.path("order.json");
    io::write_state(&path, &rec).unwrap();
    let loaded = io::read_state(&path).unwrap();
    let c = loaded.foam.contacts();
    assert!((c.distance[0] - 1.5).abs() < 1e-12);
    assert!((c.normal[0] + foam.contacts().normal[0]).length() < 1e-15);
    assert_eq!(c.x_ij[0], 0.02);
}

#[test]
fn state_positions_outside_the_box_are_wrapped_keeping_contacts() {
    let s = Scratch::new("state-wrap");
    let foam = small_foam();
    let rec = StateRecord::new(&foam, None, &SolverParams::default(), None, None);
    let mut v: serde_json::Value = serde_json::from_str(&rec.to_json()).unwrap();
    // Move bubble 1 one box length to the right and bubble 4 one box down, with the image
    // shifts of their contacts changed to match (the same two bubble images touch).
    v["positions"][1][0] = serde_json::json!(9.6 + 10.0);
    v["contact_details"][0]["shift"] = serde_json::json!([-2, 0]);
    v["positions"][4][1] = serde_json::json!(0.3 - 8.0);
    v["contact_details"][2]["shift"] = serde_json::json!([0, 2]);
    let path = s.file("moved.json", &serde_json::to_string_pretty(&v).unwrap());
    let loaded = io::read_state(&path).unwrap();
    assert_eq!(loaded.wrapped, 2);
    let w = wrapped(&foam);
    let (a, b) = (loaded.foam.contacts(), w.contacts());
    assert_eq!(a.shift, b.shift);
    assert_eq!(a.shift[0], IVec2::new(-1, 0));
    assert_eq!(a.shift[2], IVec2::new(0, 1));
    for c in 0..a.len() {
        assert!((a.distance[c] - b.distance[c]).abs() < 1e-12, "contact {c}");
        assert!((a.normal[c] - b.normal[c]).length() < 1e-12, "contact {c}");
    }
    for p in loaded.foam.positions() {
        assert!(p.x >= 0.0 && p.x < 10.0 && p.y >= 0.0 && p.y < 8.0);
    }
}

#[test]
fn minimal_hand_written_state_is_read() {
    let s = Scratch::new("state-min");
    let path = s.file(
        "min.json",
        r#"{"box": [10, 10], "radii": [1, 1.2, 0.9],
            "positions": [[1, 1], [3.1, 1], [9.5, 1]],
            "contacts": [[0, 1, 0.01], [0, 2, 0.02]]}"#,
    );
    let loaded = io::read_state(&path).unwrap();
    assert_eq!(loaded.foam.len(), 3);
    assert_eq!(loaded.foam.contacts().len(), 2);
    // Bubble 2 is reached across the x edge.
    assert_eq!(loaded.foam.contacts().shift[1], IVec2::new(-1, 0));
    assert!((loaded.foam.contacts().distance[1] - 1.5).abs() < 1e-12);
    assert_eq!(loaded.warnings.len(), 1);
    assert!(loaded.warnings[0].contains("contact_details"));
}

#[test]
fn xyz_round_trip_is_exact() {
    let s = Scratch::new("xyz-rt");
    for (k, foam) in [small_foam(), awkward_foam()].into_iter().enumerate() {
        let path = s.path(&format!("foam{k}.xyz"));
        let extra = [
            ("seed", "17".to_string()),
            (
                "command",
                "mwfoam generate --n 5 -o \"my foam.xyz\"".to_string(),
            ),
        ];
        io::write_xyz(&path, &foam, &extra).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let comment = text.lines().nth(1).unwrap();
        assert!(comment.starts_with("Lattice=\""));
        assert!(comment.contains(&format!("Properties={}", io::xyz::XYZ_PROPERTIES)));
        assert!(comment.contains("pbc=\"T T F\""));
        assert!(comment.contains("seed=17"));
        let loaded = io::read_xyz(&path).unwrap();
        assert_eq!(loaded.wrapped, 0);
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
        let w = wrapped(&foam);
        assert_eq!(loaded.foam.periodic_box(), w.periodic_box());
        assert_eq!(loaded.foam.radii(), w.radii());
        assert_eq!(loaded.foam.positions(), w.positions());
        // Per-bubble coordination is written.
        let z: Vec<usize> = text
            .lines()
            .skip(2)
            .map(|l| l.split_whitespace().last().unwrap().parse().unwrap())
            .collect();
        assert_eq!(z, mwfoam::analysis::contact_numbers(&foam));
    }
}

#[test]
fn xyz_reader_takes_ovito_files_with_odd_whitespace_and_edges() {
    let s = Scratch::new("xyz-odd");
    let text = "  4  \r\n\
        Time=3 Properties=id:I:1:species:S:1:pos:R:2:Color:R:3:Radius:R:1 \tlattice=\"10.0 0 0  0 8.0 0 0 0 2\" Origin=\"-1 0 0\" note=\"a \\\"quoted\\\" word\" flag \r\n\
        1\tB   0.5  4.0 \t 1 0 0  1.0   \r\n\
        2 B -0.5 4.0 1 0 0 0.9\r\n\
        3 B 3.0\t\t9.0 0 1 0 1.1\r\n\
        4 B 10.0 -1.0 0 0 1 0.95\r\n\
        \r\n\
        \n";
    let path = s.file("ovito.xyz", text);
    let loaded: Loaded = io::read_xyz(&path).unwrap();
    let p = loaded.foam.positions();
    // Origin (−1, 0) subtracted, then wrapped into [0, 10) × [0, 8).
    assert_eq!(p[0], Vec2::new(1.5, 4.0));
    assert_eq!(p[1], Vec2::new(0.5, 4.0));
    assert_eq!(p[2], Vec2::new(4.0, 1.0));
    assert_eq!(p[3], Vec2::new(1.0, 7.0));
    assert_eq!(loaded.wrapped, 2);
    assert_eq!(loaded.foam.radii(), &[1.0, 0.9, 1.1, 0.95]);
    assert_eq!(loaded.foam.periodic_box().lengths(), Vec2::new(10.0, 8.0));
}

#[test]
fn xyz_reader_takes_three_column_positions_and_diameters() {
    let s = Scratch::new("xyz-diam");
    let path = s.file(
        "d.xyz",
        "2\nLattice=\"10 0 0 0 10 0 0 0 10\" Properties=species:S:1:pos:R:3:diameter:R:1 pbc=\"F F F\"\n\
         A 1 1 0.5 2\nA 4 4 0 2.4\n",
    );
    let loaded = io::read_xyz(&path).unwrap();
    assert_eq!(loaded.foam.radii(), &[1.0, 1.2]);
    let w = loaded.warnings.join("\n");
    assert!(w.contains("diameter"), "{w}");
    assert!(w.contains("pbc"), "{w}");
    assert!(w.contains("z coordinate"), "{w}");
}

#[test]
fn text_reader_takes_comments_blank_lines_tabs_crlf_and_edges() {
    let s = Scratch::new("text-odd");
    let text = "# x y r, box 10 x 10\r\n\
                \r\n\
                1.25   2.5    1.0\r\n\
                \t3.5\t2.25\t0.9   # trailing comment\n\
                   \n\
                11.0 7.5 1.1\n\
                -0.5  -0.25 1.05   \n\
                # the end\n";
    let path = s.file("bubbles.txt", &format!("\u{feff}{text}"));
    let loaded = io::read_text(&path, 10.0, 10.0).unwrap();
    assert_eq!(loaded.foam.len(), 4);
    assert_eq!(loaded.wrapped, 2);
    assert_eq!(loaded.foam.positions()[2], Vec2::new(1.0, 7.5));
    assert_eq!(loaded.foam.positions()[3], Vec2::new(9.5, 9.75));
    assert_eq!(loaded.foam.radii(), &[1.0, 0.9, 1.1, 1.05]);
    // The dispatcher picks the text reader and needs the box.
    let again = io::read_input(&path, Some((10.0, 10.0))).unwrap();
    assert_eq!(again, loaded);
    let e = io::read_input(&path, None).unwrap_err();
    assert!(matches!(e, IoError::NeedBox { .. }));
    assert_names(&e, &["bubbles.txt"]);
}

#[test]
fn radius_column_that_is_a_diameter_is_flagged() {
    let s = Scratch::new("diameter");
    // Nine bubbles of "radius" 1 in a 5 × 5 box cover 9π/25 = 1.13 of it: diameters.
    let mut text = String::new();
    for a in 0..3 {
        for b in 0..3 {
            text += &format!(
                "{} {} 1.0\n",
                0.8 + 5.0 / 3.0 * a as Real,
                0.8 + 5.0 / 3.0 * b as Real
            );
        }
    }
    let path = s.file("diam.txt", &text);
    let loaded = io::read_text(&path, 5.0, 5.0).unwrap();
    assert_eq!(loaded.warnings.len(), 1);
    let w = &loaded.warnings[0];
    for part in [
        "diam.txt",
        "diameter",
        "1.131",
        "r/2",
        "0.283",
        "How to tell",
    ] {
        assert!(w.contains(part), "warning {w:?} lacks {part:?}");
    }
    // A plausible foam gives no warning.
    let loaded = io::read_text(&path, 9.0, 9.0).unwrap();
    assert!(loaded.warnings.is_empty());
}

// ---------------------------------------------------------------------------------------
// Writers
// ---------------------------------------------------------------------------------------

#[test]
fn writes_are_atomic() {
    let s = Scratch::new("atomic");
    let path = s.path("out.csv");
    io::write_atomic(&path, b"old\n").unwrap();
    io::write_atomic(&path, b"new\n").unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "new\n");
    assert!(!io::tmp_path(&path).exists());
    assert_eq!(name(&io::tmp_path(&path)), "out.csv.tmp");
    // A directory that does not exist: an I/O error naming the file, nothing left behind.
    let bad = s.path("missing-dir").join("x.json");
    let e = io::write_atomic(&bad, b"x").unwrap_err();
    assert!(matches!(e, IoError::Io { .. }));
    assert_names(&e, &["x.json"]);
    assert!(!bad.exists());
}

#[test]
fn csv_rows_are_quoted_and_tables_written() {
    assert_eq!(
        io::csv_row(&["a", "b,c", "say \"hi\""]),
        "a,\"b,c\",\"say \"\"hi\"\"\""
    );
    assert_eq!(io::fmt_real(0.1), "0.1");
    assert_eq!(io::fmt_real(1.0), "1.0");
    let s = Scratch::new("csv");
    let path = s.path("sweep.csv");
    let rows = vec![
        vec!["0.18".to_string(), "true".to_string()],
        vec!["0.17".to_string(), "false".to_string()],
    ];
    io::write_csv(&path, &["phi", "converged"], &rows).unwrap();
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        "phi,converged\n0.18,true\n0.17,false\n"
    );
    let mut t = io::CsvTable::new(&["phi"]);
    t.comments.push("seed 7".into());
    t.push(&["0.13"]);
    assert_eq!(t.to_csv(), "# seed 7\nphi\n0.13\n");
}

#[test]
fn bad_xyz_comment_key_is_refused() {
    let s = Scratch::new("xyz-key");
    let path = s.path("k.xyz");
    let e = io::write_xyz(&path, &small_foam(), &[("my key", "1".into())]).unwrap_err();
    assert!(matches!(e, IoError::BadCommentKey { .. }));
    assert_names(&e, &["k.xyz", "my key"]);
    assert!(!path.exists());
}

// ---------------------------------------------------------------------------------------
// Bad inputs: one test each, error kind and culprit named.
// ---------------------------------------------------------------------------------------

const HEAD: &str = "Lattice=\"10 0 0 0 10 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1";

fn xyz(s: &Scratch, file: &str, body: &str) -> Result<Loaded, IoError> {
    io::read_xyz(&s.file(file, body))
}

#[test]
fn missing_file_is_an_io_error() {
    let s = Scratch::new("missing");
    let path = s.path("nowhere.json");
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::Io { .. }));
    assert_names(&e, &["nowhere.json", "cannot read"]);
}

#[test]
fn malformed_json_names_line_and_column() {
    let s = Scratch::new("json-bad");
    let path = s.file(
        "bad.json",
        "{\n  \"box\": [10, 10],\n  \"radii\": [1, 1,],\n}\n",
    );
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::Json { .. }), "{e}");
    assert_names(&e, &["bad.json", "line 3"]);
    // A wrong type is reported the same way.
    let path = s.file(
        "type.json",
        "{\"box\": [10, 10], \"radii\": \"one\", \"positions\": []}",
    );
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::Json { .. }), "{e}");
    assert_names(&e, &["type.json", "line 1"]);
    // So is a key given twice.
    let path = s.file(
        "dup.json",
        "{\"box\": [10, 10],\n \"radii\": [1, 1],\n \"radii\": [1, 1], \"positions\": []}",
    );
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::Json { .. }), "{e}");
    assert_names(&e, &["dup.json", "line 3", "duplicate field `radii`"]);
}

#[test]
fn truncated_json_is_reported() {
    let s = Scratch::new("json-trunc");
    let full =
        StateRecord::new(&small_foam(), None, &SolverParams::default(), None, None).to_json();
    let path = s.file("cut.json", &full[..full.len() / 2]);
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::Truncated { .. }), "{e}");
    assert_names(&e, &["cut.json", "truncated", "line "]);
}

#[test]
fn inconsistent_json_counts_are_refused() {
    let s = Scratch::new("json-count");
    let rec = StateRecord::new(&small_foam(), None, &SolverParams::default(), None, None);
    let mut r = rec.clone();
    r.n_bubbles = Some(6);
    let path = s.path("n.json");
    io::write_state(&path, &r).unwrap();
    let e = io::read_state(&path).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::CountMismatch {
                declared: 6,
                found: 5,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, &["n.json", "n_bubbles"]);

    let mut r = rec.clone();
    r.positions.pop();
    io::write_state(&path, &r).unwrap();
    let e = io::read_state(&path).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::CountMismatch {
                declared: 5,
                found: 4,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, &["n.json", "positions"]);

    let mut r = rec.clone();
    r.contacts.pop();
    io::write_state(&path, &r).unwrap();
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::CountMismatch { .. }), "{e}");
    assert_names(&e, &["n.json", "contacts"]);

    let mut r = rec.clone();
    r.contacts[1].2 = 0.5;
    io::write_state(&path, &r).unwrap();
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::BadContact { contact: 1, .. }), "{e}");
    assert_names(&e, &["n.json", "contacts[1]", "contact 1"]);

    let mut r = rec.clone();
    r.contact_details[2].j = 9;
    r.contacts[2].1 = 9;
    io::write_state(&path, &r).unwrap();
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::BadContact { contact: 2, .. }), "{e}");
    assert_names(&e, &["n.json", "contact_details[2]", "bubbles 3 and 9"]);

    let mut r = rec;
    r.schema = "mwfoam-state/2".into();
    io::write_state(&path, &r).unwrap();
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::Schema { .. }), "{e}");
    assert_names(&e, &["n.json", "mwfoam-state/2"]);
}

#[test]
fn truncated_xyz_names_expected_and_found() {
    let s = Scratch::new("xyz-trunc");
    let e = xyz(&s, "t.xyz", &format!("3\n{HEAD}\nB 1 1 0 1\nB 4 4 0 1\n")).unwrap_err();
    assert!(matches!(e, IoError::Truncated { .. }), "{e}");
    assert_names(&e, &["t.xyz", "3 bubbles", "only 2"]);
    let e = xyz(&s, "t1.xyz", "3\n").unwrap_err();
    assert!(matches!(e, IoError::Truncated { .. }), "{e}");
    let e = xyz(&s, "t0.xyz", "").unwrap_err();
    assert!(matches!(e, IoError::Truncated { .. }), "{e}");
    assert_names(&e, &["t0.xyz", "empty"]);
}

#[test]
fn extra_xyz_lines_are_refused() {
    let s = Scratch::new("xyz-extra");
    let e = xyz(
        &s,
        "e.xyz",
        &format!("2\n{HEAD}\nB 1 1 0 1\nB 4 4 0 1\nB 7 7 0 1\n"),
    )
    .unwrap_err();
    assert!(matches!(e, IoError::ExtraLines { expected: 2, .. }), "{e}");
    assert_names(&e, &["e.xyz", "line 5"]);
}

#[test]
fn wrong_column_counts_name_the_line() {
    let s = Scratch::new("columns");
    let e = xyz(&s, "c.xyz", &format!("2\n{HEAD}\nB 1 1 0 1\nB 4 4 1\n")).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::Columns {
                expected: 5,
                found: 4,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, &["c.xyz", "line 4"]);
    let path = s.file("c.txt", "# header\n1 1 1\n\n2 2\n");
    let e = io::read_text(&path, 10.0, 10.0).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::Columns {
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, &["c.txt", "line 4"]);
}

#[test]
fn unparsable_numbers_name_line_and_field() {
    let s = Scratch::new("number");
    let e = xyz(&s, "n.xyz", &format!("2\n{HEAD}\nB 1 1 0 1\nB 4 4,5 0 1\n")).unwrap_err();
    assert!(matches!(e, IoError::Number { .. }), "{e}");
    assert_names(&e, &["n.xyz", "line 4", "y", "4,5"]);
    let e = xyz(
        &s,
        "count.xyz",
        &format!("two\n{HEAD}\nB 1 1 0 1\nB 4 4 0 1\n"),
    )
    .unwrap_err();
    assert!(matches!(e, IoError::Number { .. }), "{e}");
    assert_names(&e, &["count.xyz", "line 1", "bubble count"]);
    let path = s.file("n.txt", "1 1 1\n2 2 one\n");
    let e = io::read_text(&path, 10.0, 10.0).unwrap_err();
    assert!(matches!(e, IoError::Number { .. }), "{e}");
    assert_names(&e, &["n.txt", "line 2", "\"one\""]);
}

#[test]
fn missing_lattice_or_radius_is_refused() {
    let s = Scratch::new("xyz-missing");
    let e = xyz(
        &s,
        "l.xyz",
        "2\nProperties=species:S:1:pos:R:3:radius:R:1\nB 1 1 0 1\nB 4 4 0 1\n",
    )
    .unwrap_err();
    assert!(matches!(e, IoError::MissingLattice { .. }), "{e}");
    assert_names(&e, &["l.xyz", "line 2", "Lattice"]);
    let e = xyz(
        &s,
        "r.xyz",
        "2\nLattice=\"10 0 0 0 10 0 0 0 1\" Properties=species:S:1:pos:R:3\nB 1 1 0\nB 4 4 0\n",
    )
    .unwrap_err();
    assert!(matches!(e, IoError::MissingColumn { .. }), "{e}");
    assert_names(&e, &["r.xyz", "line 2", "radius"]);
    let e = xyz(
        &s,
        "p.xyz",
        "2\nLattice=\"10 0 0 0 10 0 0 0 1\"\nB 1 1 0\nB 4 4 0\n",
    )
    .unwrap_err();
    assert!(matches!(e, IoError::MissingColumn { .. }), "{e}");
    assert_names(&e, &["p.xyz", "radius"]);
}

#[test]
fn bad_xyz_headers_are_refused() {
    let s = Scratch::new("xyz-header");
    let body = |lattice: &str| {
        format!("2\nLattice=\"{lattice}\" Properties=species:S:1:pos:R:3:radius:R:1\nB 1 1 0 1\nB 4 4 0 1\n")
    };
    let e = xyz(&s, "shear.xyz", &body("10 0 0 2 10 0 0 0 1")).unwrap_err();
    assert!(matches!(e, IoError::BadHeader { .. }), "{e}");
    assert_names(&e, &["shear.xyz", "line 2", "rectangular"]);
    let e = xyz(&s, "eight.xyz", &body("10 0 0 0 10 0 0 0")).unwrap_err();
    assert!(matches!(e, IoError::BadHeader { .. }), "{e}");
    assert_names(&e, &["eight.xyz", "9 numbers"]);
    let e = xyz(
        &s,
        "dup.xyz",
        &format!("2\n{HEAD} Lattice=\"5 0 0 0 5 0 0 0 1\"\nB 1 1 0 1\nB 4 4 0 1\n"),
    )
    .unwrap_err();
    assert!(matches!(e, IoError::DuplicateKey { .. }), "{e}");
    assert_names(&e, &["dup.xyz", "line 2", "Lattice"]);
    let e = xyz(
        &s,
        "props.xyz",
        "2\nLattice=\"10 0 0 0 10 0 0 0 1\" Properties=species:S:1:pos:R\nB 1 1 0 1\nB 4 4 0 1\n",
    )
    .unwrap_err();
    assert!(matches!(e, IoError::BadHeader { .. }), "{e}");
    assert_names(&e, &["props.xyz", "triples"]);
    let e = xyz(&s, "quote.xyz", "2\nLattice=\"10 0 0 0 10 0 0 0 1 Properties=species:S:1:pos:R:3:radius:R:1\nB 1 1 0 1\nB 4 4 0 1\n").unwrap_err();
    assert!(matches!(e, IoError::BadHeader { .. }), "{e}");
    assert_names(&e, &["quote.xyz", "unterminated"]);
}

#[test]
fn bad_radii_name_the_bubble() {
    let s = Scratch::new("radius");
    for (k, r) in ["-1", "0", "nan", "inf"].into_iter().enumerate() {
        let e = xyz(
            &s,
            &format!("r{k}.xyz"),
            &format!("3\n{HEAD}\nB 1 1 0 1\nB 4 4 0 1\nB 7 7 0 {r}\n"),
        )
        .unwrap_err();
        assert!(matches!(e, IoError::BadRadius { bubble: 2, .. }), "{e}");
        assert_names(&e, &[&format!("r{k}.xyz"), "line 5", "bubble 2", "radius"]);
    }
    let path = s.file("r.txt", "1 1 1\n# comment\n4 4 -0.5\n");
    let e = io::read_text(&path, 10.0, 10.0).unwrap_err();
    assert!(matches!(e, IoError::BadRadius { bubble: 1, .. }), "{e}");
    assert_names(&e, &["r.txt", "line 3", "bubble 1"]);
    let mut rec = StateRecord::new(&small_foam(), None, &SolverParams::default(), None, None);
    rec.radii[3] = -2.0;
    let path = s.path("r.json");
    io::write_state(&path, &rec).unwrap();
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::BadRadius { bubble: 3, .. }), "{e}");
    assert_names(&e, &["r.json", "radii[3]", "bubble 3"]);
}

#[test]
fn non_finite_coordinates_name_the_bubble() {
    let s = Scratch::new("coord");
    let e = xyz(&s, "c.xyz", &format!("2\n{HEAD}\nB 1 1 0 1\nB inf 4 0 1\n")).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::BadCoordinate {
                bubble: 1,
                axis: 'x',
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, &["c.xyz", "line 4", "bubble 1", "x coordinate"]);
    let path = s.file("c.txt", "1 1 1\n4 NaN 1\n");
    let e = io::read_text(&path, 10.0, 10.0).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::BadCoordinate {
                bubble: 1,
                axis: 'y',
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, &["c.txt", "line 2", "bubble 1", "y coordinate"]);
    let mut rec = StateRecord::new(&small_foam(), None, &SolverParams::default(), None, None);
    rec.positions[4][0] = Real::INFINITY;
    let path = s.path("c.json");
    io::write_state(&path, &rec).unwrap(); // written as null: a type error naming the line
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::Json { .. }), "{e}");
    assert_names(&e, &["c.json", "line "]);
}

#[test]
fn non_positive_boxes_are_refused() {
    let s = Scratch::new("box");
    let path = s.file("b.txt", "1 1 1\n4 4 1\n");
    let e = io::read_text(&path, 0.0, 10.0).unwrap_err();
    assert!(matches!(e, IoError::BadBox { .. }), "{e}");
    assert_names(&e, &["b.txt", "Lx = 0"]);
    let e = xyz(&s, "b.xyz", "2\nLattice=\"-10 0 0 0 10 0 0 0 1\" Properties=species:S:1:pos:R:3:radius:R:1\nB 1 1 0 1\nB 4 4 0 1\n").unwrap_err();
    assert!(matches!(e, IoError::BadBox { .. }), "{e}");
    assert_names(&e, &["b.xyz", "line 2", "Lx = -10"]);
    let mut rec = StateRecord::new(&small_foam(), None, &SolverParams::default(), None, None);
    rec.box_sides[1] = -1.0;
    let path = s.path("b.json");
    io::write_state(&path, &rec).unwrap();
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::BadBox { .. }), "{e}");
    assert_names(&e, &["b.json", "field box", "Ly = -1"]);
}

#[test]
fn fewer_than_two_bubbles_are_refused() {
    let s = Scratch::new("few");
    let path = s.file("one.txt", "# just one\n1 1 1\n");
    let e = io::read_text(&path, 10.0, 10.0).unwrap_err();
    assert!(matches!(e, IoError::TooFewBubbles { found: 1, .. }), "{e}");
    assert_names(&e, &["one.txt", "at least 2"]);
    let e = xyz(&s, "one.xyz", &format!("1\n{HEAD}\nB 1 1 0 1\n")).unwrap_err();
    assert!(matches!(e, IoError::TooFewBubbles { found: 1, .. }), "{e}");
    assert_names(&e, &["one.xyz", "line 1"]);
    let path = s.file(
        "none.json",
        "{\"box\": [10, 10], \"radii\": [], \"positions\": []}",
    );
    let e = io::read_state(&path).unwrap_err();
    assert!(matches!(e, IoError::TooFewBubbles { found: 0, .. }), "{e}");
    assert_names(&e, &["none.json"]);
}

#[test]
fn coincident_centres_name_both_bubbles() {
    let s = Scratch::new("coincident");
    let path = s.file("same.txt", "1 1 1\n5 5 1\n# again\n5 5 1.2\n");
    let e = io::read_text(&path, 10.0, 10.0).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::CoincidentCentres {
                first: 1,
                second: 2,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, &["same.txt", "bubbles 1 (line 2) and 2 (line 4)"]);
    // Across the box edge, after wrapping: x = 0 and x = 10 − 1e-12 (and y = 10 ≡ 0).
    let e = xyz(
        &s,
        "edge.xyz",
        &format!("3\n{HEAD}\nB 0 0 0 1\nB 5 5 0 1\nB 9.999999999999 10 0 1\n"),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            IoError::CoincidentCentres {
                first: 0,
                second: 2,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, &["edge.xyz", "line 3", "line 5"]);
    // 1e-6 apart is fine.
    let path = s.file("close.txt", "5 5 1\n5.000001 5 1\n");
    assert!(io::read_text(&path, 10.0, 10.0).is_ok());
}

#[test]
fn bubble_larger_than_half_the_box_is_refused() {
    let s = Scratch::new("large");
    let path = s.file("big.txt", "1 1 1\n5 5 2.6\n");
    let e = io::read_text(&path, 10.0, 10.0).unwrap_err();
    assert!(
        matches!(
            e,
            IoError::Foam {
                source: FoamError::BubbleTooLarge { index: 1, .. },
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, &["big.txt", "line 2", "bubble 1"]);
    // With a coverage above 1 the message asks whether the radii are diameters.
    let path = s.file("big2.txt", "1 1 2.6\n5 5 2.6\n");
    let e = io::read_text(&path, 10.0, 10.0).unwrap_err();
    assert_names(&e, &["big2.txt", "line 1", "bubble 0", "diameter"]);
}
