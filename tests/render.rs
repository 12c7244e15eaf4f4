//! The SVG pictures and their CSV data (issue 3, point 5).
//!
//! `MWFOAM_RENDER_OUT=DIR cargo test --test render` also writes the pictures of the relaxed
//! test foam and a sample plot into DIR (foam.svg, foam.csv, contacts.csv, plot.svg, plot.csv,
//! forces.svg) to look at.

use mwfoam::bubbles::Bubbles;
use mwfoam::contacts::ContactStore;
use mwfoam::foam::Foam;
use mwfoam::math::{IVec2, Vec2};
use mwfoam::render::{
    bubble_outline, contact_network_csv, foam_picture_csv, foam_svg, histogram, line_plot_svg,
    plot_csv, FoamPictureOptions, Plot, Series, Style,
};
use mwfoam::solver::{relax, SolverParams};
use mwfoam::space::PeriodicBox;
use std::f64::consts::PI;
use std::sync::OnceLock;

/// 30 bubbles, CV 0.2, compressed 0.2 → 0.14 with the default solver (jammed at the end).
fn relaxed_foam() -> &'static Foam {
    static FOAM: OnceLock<Foam> = OnceLock::new();
    FOAM.get_or_init(|| {
        let mut foam = mwfoam::generate::random_unjammed(30, 0.2, 0.25, 1).unwrap();
        let params = SolverParams::default();
        for phi in [0.2, 0.17, 0.15, 0.14] {
            foam.set_liquid_fraction(phi).unwrap();
            relax(&mut foam, &params);
        }
        foam
    })
}

fn count(haystack: &str, needle: &str) -> usize {
    haystack.matches(needle).count()
}

/// Starts with <svg, ends with </svg>, balanced groups, no non-finite numbers.
fn assert_well_formed(svg: &str) {
    assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
    assert!(svg.trim_end().ends_with("</svg>"));
    assert_eq!(count(svg, "<svg"), 1);
    assert_eq!(count(svg, "</svg>"), 1);
    let open = count(svg, "<g ") + count(svg, "<g>");
    assert_eq!(open, count(svg, "</g>"), "unbalanced <g>");
    assert_eq!(count(svg, "<text"), count(svg, "</text>"));
    assert_eq!(count(svg, "<defs>"), count(svg, "</defs>"));
    for bad in ["NaN", "nan", "inf", "Inf"] {
        assert!(!svg.contains(bad), "SVG contains {bad:?}");
    }
    // Every element closed: as many '<' as '>' (no '<' or '>' in attribute values or text).
    assert_eq!(count(svg, "<"), count(svg, ">"));
}

fn write_out(name: &str, text: &str) {
    if let Ok(dir) = std::env::var("MWFOAM_RENDER_OUT") {
        let dir = std::path::Path::new(&dir);
        std::fs::create_dir_all(dir).unwrap();
        mwfoam::io::write_atomic(&dir.join(name), text.as_bytes()).unwrap();
    }
}

#[test]
fn foam_picture_of_a_relaxed_foam_is_well_formed() {
    let foam = relaxed_foam();
    assert!(foam.contacts().len() > 20, "the test foam should be jammed");
    let svg = foam_svg(foam, &FoamPictureOptions::default());
    assert_well_formed(&svg);
    assert!(svg.contains("clipPath"));
    assert!(svg.contains("N = 30"));
    assert!(svg.contains("φ = 0.1400"));
    // Not said to be relaxed: not titled as a Morse–Witten foam.
    assert!(svg.contains(">Bubble configuration (not relaxed)</text>"));
    assert!(svg.contains("; not relaxed</text>") && !svg.contains("Morse–Witten foam"));
    let box_size = format!(
        "box {:.2} × {:.2} R0",
        foam.periodic_box().lx(),
        foam.periodic_box().ly()
    );
    assert!(svg.contains(&box_size), "{box_size}");
    assert!(svg.contains("</tspan> (4πγR0)</text>"), "ε_i has its unit");
    let relaxed = foam_svg(
        foam,
        &FoamPictureOptions {
            converged: Some(true),
            ..FoamPictureOptions::default()
        },
    );
    assert!(relaxed.contains(">Morse–Witten foam</text>"));
    assert!(relaxed.contains("; relaxed, converged</text>"));
    // One line per contact at least; more where a contact crosses an edge.
    assert!(count(&svg, "data-contact=") >= foam.contacts().len());
    write_out("foam.svg", &svg);
    write_out("foam.csv", &foam_picture_csv(foam));
    write_out("contacts.csv", &contact_network_csv(foam));

    let plain = foam_svg(
        foam,
        &FoamPictureOptions {
            width_px: 500.0,
            show_forces: false,
            show_energy: false,
            title: Some("a <plain> & simple foam".into()),
            converged: Some(false),
        },
    );
    assert_well_formed(&plain);
    assert!(plain.contains("a &lt;plain&gt; &amp; simple foam"));
    assert!(plain.contains("; relaxed, NOT converged</text>"));
    assert_eq!(count(&plain, "data-contact="), 0);
    assert!(!plain.contains("mwfoam-energy"));
}

#[test]
fn bubbles_across_an_edge_are_drawn_with_their_images() {
    let foam = relaxed_foam();
    let bx = foam.periodic_box();
    // Some bubble of a 30-bubble foam crosses an edge (checked, not assumed).
    let straddles = foam
        .positions()
        .iter()
        .zip(foam.radii())
        .filter(|(p, r)| {
            let p = bx.wrap(**p);
            p.x < **r || p.y < **r || p.x > bx.lx() - **r || p.y > bx.ly() - **r
        })
        .count();
    assert!(straddles > 0);
    let svg = foam_svg(foam, &FoamPictureOptions::default());
    assert!(count(&svg, "<polygon") > foam.len());

    // A hand-made case: a bubble in the corner is drawn four times, one in the middle once;
    // the contact across the corner is drawn in every image cell it enters.
    let bx = PeriodicBox::new(10.0, 10.0).unwrap();
    let bubbles = Bubbles::new(
        vec![
            Vec2::new(0.3, 0.4),
            Vec2::new(5.0, 5.0),
            Vec2::new(9.1, 9.2),
        ],
        vec![1.0; 3],
    )
    .unwrap();
    let mut cs = ContactStore::new();
    cs.push(0, 2, IVec2::new(-1, -1), 0.1);
    let foam = Foam::with_contacts(bx, bubbles, cs).unwrap();
    let svg = foam_svg(&foam, &FoamPictureOptions::default());
    assert_well_formed(&svg);
    assert_eq!(count(&svg, "data-bubble=\"0\""), 4);
    assert_eq!(count(&svg, "data-bubble=\"1\""), 1);
    assert_eq!(count(&svg, "data-bubble=\"2\""), 4);
    // Segment (0.3, 0.4) → (−0.9, −0.8) (the image of bubble 2): its bounding box crosses both
    // edges, so it is drawn from all four cells, and clipping leaves the pieces in (0, 0),
    // (−1, 0) and (−1, −1) — the whole segment, folded into the box.
    assert_eq!(count(&svg, "data-contact=\"0\""), 4);
}

#[test]
fn outline_of_a_single_contact_is_deepest_at_the_contact() {
    let (r, f) = (1.3, 0.25);
    let angle: f64 = 0.7234; // not one of the equally spaced directions
    let u = Vec2::new(angle.cos(), angle.sin());
    let outline = bubble_outline(r, &[(u, f)], 180);
    assert_eq!(outline.len(), 181, "180 directions plus the contact's");
    let deepest = outline
        .iter()
        .min_by(|a, b| a.length().total_cmp(&b.length()))
        .unwrap();
    let expected = r * (1.0 - 3.0 * f / (4.0 * PI)); // ρ(0), eq. (3)
    assert!(
        (deepest.length() - expected).abs() < 1e-12,
        "{}",
        deepest.length()
    );
    assert!((deepest.normalize() - u).length() < 1e-12);
    // Ordered counter-clockwise, and without contacts a circle of radius R.
    let angles: Vec<f64> = outline
        .iter()
        .map(|p| p.y.atan2(p.x).rem_euclid(2.0 * PI))
        .collect();
    assert!(angles.windows(2).all(|w| w[0] < w[1]));
    assert!(bubble_outline(r, &[], 36)
        .iter()
        .all(|p| (p.length() - r).abs() < 1e-12));
}

#[test]
fn histogram_is_a_normalised_density() {
    let values: Vec<f64> = (0..1000)
        .map(|k| ((k as f64) * 0.7361).sin().abs() * 0.3)
        .collect();
    for (bins, by_mean) in [(10, false), (25, true), (1, true)] {
        let h = histogram(&values, bins, by_mean);
        assert_eq!(h.len(), bins);
        let w = if bins > 1 {
            h[1].0 - h[0].0
        } else {
            2.0 * h[0].0
        };
        let integral: f64 = h.iter().map(|(_, d)| d * w).sum();
        assert!((integral - 1.0).abs() < 1e-12, "{integral}");
        assert!(h.iter().all(|(_, d)| *d >= 0.0));
    }
    // f/<f>: the mean of the normalised values is 1, so the density's first moment is ≈ 1.
    let h = histogram(&values, 200, true);
    let w = h[1].0 - h[0].0;
    let mean: f64 = h.iter().map(|(x, d)| x * d * w).sum();
    assert!((mean - 1.0).abs() < 0.01, "{mean}");
    assert!(histogram(&[], 10, true).is_empty());
    assert!(histogram(&[0.0, 0.0], 10, true).is_empty());
    assert!(histogram(&[1.0, f64::NAN], 0, false).is_empty());
    let h = histogram(&[2.0, 2.0, f64::INFINITY], 4, false);
    let integral: f64 = h.iter().map(|(_, d)| d * 0.5).sum();
    assert!((integral - 1.0).abs() < 1e-12);

    // The distribution of the relaxed foam's contact forces draws as points.
    let foam = relaxed_foam();
    let forces = &foam.contacts().force;
    let plot = Plot {
        title: "Contact forces".into(),
        x_label: "f / ⟨f⟩".into(),
        y_label: "P(f / ⟨f⟩)".into(),
        series: vec![Series::new(
            "N = 30",
            histogram(forces, 12, true),
            Style::Points,
        )],
        ..Plot::default()
    };
    let svg = line_plot_svg(&plot);
    assert_well_formed(&svg);
    assert_eq!(
        count(&svg, "<circle"),
        12 + 1,
        "12 points and a legend marker"
    );
    write_out("forces.svg", &svg);
}

fn log_plot() -> Plot {
    let data: Vec<(f64, f64)> = vec![
        (-0.001, 1e-6), // skipped: x ≤ 0
        (0.0, 1e-6),    // skipped: x ≤ 0
        (0.001, 2.1e-6),
        (0.002, 0.0), // skipped: y ≤ 0
        (0.004, 4.7e-5),
        (0.008, 2.2e-4),
        (0.016, f64::NAN), // skipped: not finite
        (0.032, 4.0e-3),
    ];
    let fit: Vec<(f64, f64)> = [0.001, 0.04]
        .iter()
        .map(|&x: &f64| (x, 0.9 * x.powf(2.2)))
        .collect();
    Plot {
        title: "Excess energy".into(),
        x_label: "Δφ".into(),
        y_label: "ε".into(),
        log_x: true,
        log_y: true,
        series: vec![
            Series::new("mwfoam", data, Style::Points),
            Series::new("fit: slope 2.20", fit, Style::Dashed),
            Series::new(
                "same data as a line",
                vec![(0.001, 2e-6), (0.0, 1.0), (0.01, 3e-4), (0.02, 1e-3)],
                Style::Line,
            ),
        ],
    }
}

#[test]
fn log_axes_skip_non_positive_points() {
    let plot = log_plot();
    let svg = line_plot_svg(&plot);
    assert_well_formed(&svg);
    // 4 drawable points of the first series plus its legend marker.
    assert_eq!(count(&svg, "<circle"), 4 + 1);
    // The dashed fit is one polyline; the third series is broken at its (0, 1) point.
    assert_eq!(count(&svg, "<polyline"), 3);
    // Decade labels from 10^-4 (below 0.001) to 10^-1.
    assert!(svg.contains(">−4</tspan>") && svg.contains(">−6</tspan>"));
    // The CSV lists every point, drawn or not.
    let csv = plot_csv(&plot);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "series,label,x,y");
    assert_eq!(lines.len(), 1 + 8 + 2 + 4);
    assert!(lines[1].starts_with("0,mwfoam,-0.001,"));
    assert!(csv.contains("\n1,fit: slope 2.20,0.001,"));
    write_out("plot.svg", &svg);
    write_out("plot.csv", &csv);

    // On linear axes those points are drawn (except the NaN one).
    let linear = Plot {
        log_x: false,
        log_y: false,
        ..plot
    };
    let svg = line_plot_svg(&linear);
    assert_well_formed(&svg);
    assert_eq!(count(&svg, "<circle"), 7 + 1);
    assert_eq!(
        count(&svg, "<polyline"),
        2,
        "nothing breaks the third series here"
    );
    // An empty plot still draws.
    let svg = line_plot_svg(&Plot {
        log_x: true,
        series: vec![Series::new("nothing", vec![(-1.0, 2.0)], Style::Line)],
        ..Plot::default()
    });
    assert_well_formed(&svg);
    assert!(svg.contains("no data to draw"));
}

#[test]
fn foam_csv_has_one_row_per_bubble() {
    let foam = relaxed_foam();
    let csv = foam_picture_csv(foam);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "index,x,y,radius,energy,contacts");
    assert_eq!(lines.len(), 1 + foam.len());
    let bx = foam.periodic_box();
    let mut total_contacts = 0;
    for (b, line) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 6);
        assert_eq!(f[0], b.to_string());
        let (x, y): (f64, f64) = (f[1].parse().unwrap(), f[2].parse().unwrap());
        assert!((0.0..bx.lx()).contains(&x) && (0.0..bx.ly()).contains(&y));
        assert_eq!(f[3].parse::<f64>().unwrap(), foam.radii()[b]);
        assert!(f[4].parse::<f64>().unwrap().is_finite());
        total_contacts += f[5].parse::<usize>().unwrap();
    }
    assert_eq!(total_contacts, 2 * foam.contacts().len());
    let net = contact_network_csv(foam);
    assert!(net.starts_with("contact,i,j,shift_x,shift_y,force,"));
    assert_eq!(net.lines().count(), 1 + foam.contacts().len());
}
