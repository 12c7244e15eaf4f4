//! Pictures: dependency-free SVG of a foam (Figure 8, left) and of line plots (Figures 6a,
//! 6b, 7 and the force distribution of Figure 8, right), each with the data drawn as CSV text
//! to be written beside it. Nothing here prints or touches files: every function returns the
//! text, and the caller writes it ([`crate::io::write_atomic`], [`crate::io::CsvTable`]).
//!
//! # The foam picture ([`foam_svg`])
//!
//! - Each bubble is its deformed Morse–Witten outline ρ_i(θ) = R_i + (R_i/2π) Σ_k F_ik
//!   g(θ − θ_ik) (eqs. 1–2, [`morse_witten::rho`]), a polygon of [`OUTLINE_POINTS`] equally
//!   spaced directions plus the exact direction of every contact ([`bubble_outline`]), so the
//!   inward cusp at each contact is drawn where it is. The linear profile omits the quadratic
//!   term of eq. (10), so two outlines at a contact sit apart by q_ij F² + q_ji F²
//!   (≈ R F²/8 each, below a pixel for ordinary forces); a pair that overlaps in the picture
//!   is an eq. (17) overlap.
//! - Periodic images: every bubble whose outline crosses an edge of the box is drawn again
//!   shifted by ±Lx and/or ±Ly, and everything is clipped to the box rectangle (SVG
//!   `clipPath`), so the box shows one complete periodic tile.
//! - Fill: the excess energy ε_i of [`analysis::bubble_energies`] on a sequential blue ramp
//!   (ColorBrewer "Blues", light = 0), with a colour bar from 0 to the largest ε_i.
//! - Contact forces: a segment from each centre to the image of its partner given by the
//!   contact's image shift, stroke width proportional to F (the largest force has width
//!   [`FORCE_WIDTH_R0`] × the mean radius), drawn again in every periodic image the segment
//!   enters, so a contact across an edge shows both halves; a width scale is drawn beside.
//! - Title (or [`FoamPictureOptions::title`]): "Morse–Witten foam" only for a relaxed state,
//!   and a line with N, φ, ε (eq. 18 per bubble), Z, the box sides (R0) and whether the state
//!   was relaxed and converged ([`FoamPictureOptions::converged`]); the colour bar is
//!   labelled in the unit of ε_i, 4πγR0 (eq. 18).
//! - The y axis points up: world (x, y) is drawn at (x, Ly − y) scaled to pixels.
//!
//! The data drawn: [`foam_picture_csv`] (one row per bubble) and [`contact_network_csv`]
//! (one row per contact, with the segment's end points).
//!
//! # Plots ([`line_plot_svg`])
//!
//! A [`Plot`] is a list of [`Series`] drawn as points, lines or dashed lines on linear or
//! logarithmic axes. Linear axes get "nice" ticks (1, 2, 5 × 10^k); logarithmic axes get
//! decades (labelled 10^k) with minor ticks at 2…9 when few decades are shown. On a log axis
//! points with a non-positive coordinate are skipped (a line is broken there), and non-finite
//! points are skipped everywhere. [`plot_csv`] lists every point of every series, drawn or not.
//! Fitted power laws (ε ∝ Δφ^β, Z − Z_c ∝ Δφ^β) are simply further series; [`histogram`] turns
//! contact forces into the points of a probability density of f/⟨f⟩.

use crate::analysis;
use crate::foam::Foam;
use crate::io::{fmt_real, CsvTable};
use crate::math::{Real, Vec2};
use crate::morse_witten;
use crate::space::PeriodicBox;
use std::f64::consts::PI;
use std::fmt::Write;

/// Equally spaced directions in a bubble outline (contact directions are added exactly).
pub const OUTLINE_POINTS: usize = 180;

/// Stroke width of the largest contact force, in units of the mean radius R0.
pub const FORCE_WIDTH_R0: Real = 0.2;

/// ColorBrewer "Blues" (sequential, perceptually ordered), low to high.
const ENERGY_RAMP: [[u8; 3]; 8] = [
    [247, 251, 255],
    [222, 235, 247],
    [198, 219, 239],
    [158, 202, 225],
    [107, 174, 214],
    [66, 146, 198],
    [33, 113, 181],
    [8, 81, 156],
];

/// Okabe–Ito colours (distinguishable with colour-vision deficiencies) for plot series.
const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
];

const FORCE_COLOUR: &str = "#b2182b";
const FONT: &str = "font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\"";

// ---------------------------------------------------------------------------------------
// The foam picture.
// ---------------------------------------------------------------------------------------

/// What [`foam_svg`] draws.
#[derive(Debug, Clone, PartialEq)]
pub struct FoamPictureOptions {
    /// Width of the whole picture in pixels (box plus legend); the height follows from the
    /// box aspect. Default 800 (at least 240 is used).
    pub width_px: Real,
    /// Draw the contact-force network. Default true.
    pub show_forces: bool,
    /// Shade bubbles by their excess energy ε_i (otherwise a uniform light grey). Default true.
    pub show_energy: bool,
    /// First title line; default "Morse–Witten foam" for a relaxed state and "Bubble
    /// configuration (not relaxed)" otherwise. The line with N, φ, ε, Z, the box and the
    /// state's outcome is always drawn.
    pub title: Option<String>,
    /// The outcome of the solve that produced the state: `Some(true)` relaxed and converged,
    /// `Some(false)` relaxed but not converged, None not relaxed (a starting configuration,
    /// or a file that does not say). Default None.
    pub converged: Option<bool>,
}

impl Default for FoamPictureOptions {
    fn default() -> Self {
        Self {
            width_px: 800.0,
            show_forces: true,
            show_energy: true,
            title: None,
            converged: None,
        }
    }
}

/// A contact whose centres are farther apart than this multiple of R_i + R_j is not a
/// contact of the state drawn: undeformed disks just touch at 1, and every equilibrium
/// contact is closer (the deformations of eq. 11 are positive).
pub const CONTACT_REACH: Real = 1.25;

/// A drawn outline reaching farther than this multiple of its radius from the centre means
/// contact forces far beyond the validity of eq. (10) (its largest force, 4π/3 by eq. 7,
/// moves the outline by at most ~R).
pub const OUTLINE_REACH: Real = 3.0;

/// What is wrong with a state as a picture of a foam, one sentence per problem (empty for a
/// consistent state): contact forces that are not finite or negative; contacts between
/// bubbles farther apart than [`CONTACT_REACH`] × (R_i + R_j), naming an image shift beyond
/// the neighbouring boxes; outlines (eqs. 1–2) that are not finite or reach beyond
/// [`OUTLINE_REACH`] × R_i. [`foam_svg`] does not draw those contacts and outlines and says
/// so in the picture; the caller reports the list.
pub fn inconsistencies(foam: &Foam) -> Vec<String> {
    let mut out = Vec::new();
    let bx = foam.periodic_box();
    let pos = foam.positions();
    let radii = foam.radii();
    let cs = &foam.contacts;
    for c in 0..cs.len() {
        let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
        let f = cs.force[c];
        if !(f.is_finite() && f >= 0.0) {
            out.push(format!(
                "contact {c} ({i}–{j}): force {} is not a finite number ≥ 0",
                sci_text(f)
            ));
        }
        let d = bx.displacement(pos[i], pos[j], cs.shift[c]).length();
        let reach = radii[i] + radii[j];
        let within = d <= CONTACT_REACH * reach;
        if !within {
            let sh = cs.shift[c];
            let shift = if sh.x.abs() > 1 || sh.y.abs() > 1 {
                format!(" through the image shift ({}, {}) boxes", sh.x, sh.y)
            } else {
                String::new()
            };
            out.push(format!(
                "contact {c} ({i}–{j}): the centres are {} R0 apart{shift}, far beyond the                  R_i + R_j = {} of two touching disks",
                sci_text(d),
                sci_text(reach)
            ));
        }
    }
    let contacts = bubble_contacts(foam);
    for (b, list) in contacts.iter().enumerate() {
        if let Some(reach) = outline_problem(radii[b], list) {
            out.push(format!(
                "bubble {b}: its outline (eqs. 1–2) {reach}: contact forces beyond the                  validity of eq. (10)"
            ));
        }
    }
    out
}

/// Why the outline of a bubble is not drawn, if it is not: not finite, or reaching beyond
/// [`OUTLINE_REACH`] × R.
fn outline_problem(radius: Real, contacts: &[(Vec2, Real)]) -> Option<String> {
    let outline = bubble_outline(radius, contacts, OUTLINE_POINTS);
    let far = outline.iter().map(|p| p.length()).fold(0.0, |a: Real, r| {
        if r.is_nan() {
            Real::INFINITY
        } else {
            a.max(r)
        }
    });
    if !far.is_finite() {
        Some("is not finite".into())
    } else if far > OUTLINE_REACH * radius {
        Some(format!(
            "reaches {} R from its centre",
            sci_text(far / radius)
        ))
    } else {
        None
    }
}

/// A number in a message: plain when moderate, scientific (`1e308`) otherwise.
fn sci_text(v: Real) -> String {
    if v.is_finite() && v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-3) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// The outline of a bubble of radius `radius` with contacts given as (unit direction from the
/// centre towards the contact, force F): the points ρ(θ) (cos θ, sin θ) relative to the
/// centre, with ρ from [`morse_witten::rho`], at `points` equally spaced θ plus the exact
/// direction of every contact, ordered counter-clockwise from θ = 0. With one contact of force
/// f the point nearest the centre is the contact point, at ρ(0) = R (1 − 3f/4π) (eq. 3).
pub fn bubble_outline(radius: Real, contacts: &[(Vec2, Real)], points: usize) -> Vec<Vec2> {
    let mut dirs: Vec<(Real, Vec2)> = (0..points)
        .map(|k| {
            let t = 2.0 * PI * k as Real / points as Real;
            (t, Vec2::new(t.cos(), t.sin()))
        })
        .collect();
    for &(u, _) in contacts {
        let len = u.length();
        if len.is_finite() && len > 0.0 {
            let u = u / len;
            dirs.push((u.y.atan2(u.x).rem_euclid(2.0 * PI), u));
        }
    }
    dirs.sort_by(|a, b| a.0.total_cmp(&b.0));
    dirs.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-12);
    dirs.into_iter()
        .map(|(_, d)| d * morse_witten::rho(radius, d, contacts.iter().copied()))
        .collect()
}

/// Every bubble's contacts as (unit direction towards the partner's image, F), from the
/// contact arrays (the same directions as the per-bubble slots of the store).
fn bubble_contacts(foam: &Foam) -> Vec<Vec<(Vec2, Real)>> {
    let bx = foam.periodic_box();
    let pos = foam.positions();
    let cs = &foam.contacts;
    let mut out = vec![Vec::new(); foam.len()];
    for c in 0..cs.len() {
        let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
        let f = cs.force[c];
        let d = bx.displacement(pos[i], pos[j], cs.shift[c]);
        let len = d.length();
        if !(f.is_finite() && len.is_finite() && len > 0.0) {
            continue;
        }
        let u = d / len;
        out[i].push((u, f));
        out[j].push((-u, f));
    }
    out
}

/// The periodic images (shift in box lengths, each in −1..=1) of a shape with bounding box
/// `lo..hi` that overlap the open box with positive area.
fn image_shifts(bx: &PeriodicBox, lo: Vec2, hi: Vec2) -> Vec<Vec2> {
    let l = bx.lengths();
    let mut out = Vec::new();
    for sx in -1..=1 {
        for sy in -1..=1 {
            let s = Vec2::new(sx as Real * l.x, sy as Real * l.y);
            let (a, b) = (lo + s, hi + s);
            if a.x < l.x && b.x > 0.0 && a.y < l.y && b.y > 0.0 {
                out.push(s);
            }
        }
    }
    out
}

/// World → pixel map: scale `s`, origin of the box at pixel (`ox`, `oy` + Ly s), y up.
#[derive(Clone, Copy)]
struct View {
    ox: Real,
    oy: Real,
    s: Real,
    ly: Real,
}

impl View {
    fn px(&self, p: Vec2) -> (Real, Real) {
        (self.ox + p.x * self.s, self.oy + (self.ly - p.y) * self.s)
    }
}

/// The picture of Figure 8 (left): deformed outlines, periodic images clipped to the box,
/// energy shading, the force network and legends (see the module docs). Returns SVG text.
pub fn foam_svg(foam: &Foam, opts: &FoamPictureOptions) -> String {
    let bx = *foam.periodic_box();
    let (lx, ly) = (bx.lx(), bx.ly());
    let n = foam.len();
    let radii = foam.radii();
    let wrapped: Vec<Vec2> = foam.positions().iter().map(|p| bx.wrap(*p)).collect();
    let energies = analysis::bubble_energies(foam);
    let contacts = bubble_contacts(foam);
    let problems = inconsistencies(foam);
    let r0 = if n > 0 {
        foam.bubbles().mean_radius()
    } else {
        1.0
    };

    // Layout.
    let width = if opts.width_px.is_finite() {
        opts.width_px.max(240.0)
    } else {
        800.0
    };
    let margin = 16.0;
    let title_h = if problems.is_empty() { 58.0 } else { 76.0 };
    let legend_w = if opts.show_energy || opts.show_forces {
        180.0
    } else {
        0.0
    };
    let box_w = width - 2.0 * margin - legend_w;
    let s = box_w / lx;
    let box_h = ly * s;
    let legend_h = 330.0;
    let height = title_h + box_h.max(legend_h) + margin;
    let view = View {
        ox: margin,
        oy: title_h,
        s,
        ly,
    };

    // Energy scale: 0 to the largest positive ε_i.
    let e_max = energies
        .iter()
        .copied()
        .filter(|e| e.is_finite())
        .fold(0.0, Real::max);
    let fill_of = |b: usize| -> String {
        if !opts.show_energy {
            return "#e6e6e6".to_string();
        }
        let e = energies[b];
        let t = if e_max > 0.0 && e.is_finite() {
            (e / e_max).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ramp(t)
    };

    // Force scale.
    let f_max = foam
        .contacts
        .force
        .iter()
        .copied()
        .filter(|f| f.is_finite())
        .fold(0.0, Real::max);
    let w_max = FORCE_WIDTH_R0 * r0 * s;
    let width_of = |f: Real| if f_max > 0.0 { w_max * f / f_max } else { 0.0 };

    let mut out = String::new();
    svg_open(&mut out, width, height);
    let _ = writeln!(
        out,
        "<defs><clipPath id=\"mwfoam-box\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>",
        num(margin),
        num(title_h),
        num(box_w),
        num(box_h)
    );
    if opts.show_energy {
        out.push_str("<linearGradient id=\"mwfoam-energy\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">\n");
        for (k, c) in ENERGY_RAMP.iter().enumerate() {
            let _ = writeln!(
                out,
                "<stop offset=\"{}\" stop-color=\"{}\"/>",
                num(k as Real / (ENERGY_RAMP.len() - 1) as Real),
                hex(*c)
            );
        }
        out.push_str("</linearGradient>\n");
    }
    out.push_str("</defs>\n");
    let _ = writeln!(
        out,
        "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"white\"/>",
        num(width),
        num(height)
    );

    // Titles.
    let (default_title, outcome) = match opts.converged {
        Some(true) => ("Morse–Witten foam", "relaxed, converged"),
        Some(false) => ("Morse–Witten foam", "relaxed, NOT converged"),
        None => ("Bubble configuration (not relaxed)", "not relaxed"),
    };
    let title = opts.title.as_deref().unwrap_or(default_title);
    let coordination = analysis::coordination(foam);
    let _ = writeln!(
        out,
        "<text x=\"{}\" y=\"24\" {FONT} font-size=\"18\">{}</text>",
        num(margin),
        escape(title)
    );
    let _ = writeln!(
        out,
        "<text x=\"{}\" y=\"46\" {FONT} font-size=\"13\">N = {n}, φ = {}, ε = {}, Z = {}, {} contacts, box {} × {} R0; {outcome}</text>",
        num(margin),
        fixed(foam.liquid_fraction(), 4),
        sci(if n > 0 { energies.iter().sum::<Real>() / n as Real } else { 0.0 }),
        fixed(coordination.z, 3),
        foam.contacts.len(),
        fixed(lx, 2),
        fixed(ly, 2)
    );

    if !problems.is_empty() {
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"64\" {FONT} font-size=\"12\" fill=\"{FORCE_COLOUR}\">Inconsistent state, {} problem{} (not drawn): {}</text>",
            num(margin),
            problems.len(),
            if problems.len() == 1 { "" } else { "s" },
            escape(&problems[0])
        );
    }

    // Bubbles and their images, clipped to the box.
    out.push_str("<g clip-path=\"url(#mwfoam-box)\">\n");
    out.push_str(
        "<g class=\"bubbles\" stroke=\"#333333\" stroke-width=\"0.7\" stroke-linejoin=\"round\">\n",
    );
    for b in 0..n {
        let outline = bubble_outline(radii[b], &contacts[b], OUTLINE_POINTS);
        let c = wrapped[b];
        if !c.is_finite() || outline_problem(radii[b], &contacts[b]).is_some() {
            continue;
        }
        let ext = outline.iter().map(|p| p.abs()).fold(Vec2::ZERO, Vec2::max);
        let fill = fill_of(b);
        for shift in image_shifts(&bx, c - ext, c + ext) {
            let mut pts = String::new();
            for p in &outline {
                let (x, y) = view.px(c + shift + *p);
                let _ = write!(pts, "{},{} ", num(x), num(y));
            }
            let _ = writeln!(
                out,
                "<polygon data-bubble=\"{b}\" fill=\"{fill}\" points=\"{}\"/>",
                pts.trim_end()
            );
        }
    }
    out.push_str("</g>\n");

    // The force network.
    if opts.show_forces && f_max > 0.0 {
        let _ = writeln!(
            out,
            "<g class=\"forces\" stroke=\"{FORCE_COLOUR}\" stroke-linecap=\"round\">"
        );
        let cs = &foam.contacts;
        let pos = foam.positions();
        for c in 0..cs.len() {
            let f = cs.force[c];
            if !(f.is_finite() && f > 0.0) {
                continue;
            }
            let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
            let d = bx.displacement(pos[i], pos[j], cs.shift[c]);
            let a = wrapped[i];
            let e = a + d;
            let reach = CONTACT_REACH * (radii[i] + radii[j]);
            if !(a.is_finite() && e.is_finite() && d.length() <= reach) {
                continue;
            }
            for shift in image_shifts(&bx, a.min(e), a.max(e)) {
                let (x1, y1) = view.px(a + shift);
                let (x2, y2) = view.px(e + shift);
                let _ = writeln!(
                    out,
                    "<line data-contact=\"{c}\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke-width=\"{}\"/>",
                    num(x1),
                    num(y1),
                    num(x2),
                    num(y2),
                    num3(width_of(f))
                );
            }
        }
        out.push_str("</g>\n");
    }
    out.push_str("</g>\n");
    let _ = writeln!(
        out,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\" stroke-width=\"1.2\"/>",
        num(margin),
        num(title_h),
        num(box_w),
        num(box_h)
    );

    // Legends.
    let lx0 = margin + box_w + 28.0;
    let mut y = title_h + 8.0;
    if opts.show_energy {
        let bar_h = 170.0;
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"13\">excess energy ε<tspan baseline-shift=\"sub\" font-size=\"10\">i</tspan> (4πγR0)</text>",
            num(lx0),
            num(y + 4.0)
        );
        y += 16.0;
        let _ = writeln!(
            out,
            "<rect x=\"{}\" y=\"{}\" width=\"18\" height=\"{}\" fill=\"url(#mwfoam-energy)\" stroke=\"#333333\" stroke-width=\"0.7\"/>",
            num(lx0),
            num(y),
            num(bar_h)
        );
        if e_max > 0.0 {
            for k in 0..=4 {
                let t = k as Real / 4.0;
                let ty = y + bar_h * (1.0 - t);
                let _ = writeln!(
                    out,
                    "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#333333\" stroke-width=\"0.7\"/>\
                     <text x=\"{}\" y=\"{}\" {FONT} font-size=\"11\">{}</text>",
                    num(lx0 + 18.0),
                    num(ty),
                    num(lx0 + 23.0),
                    num(ty),
                    num(lx0 + 26.0),
                    num(ty + 4.0),
                    if k == 0 { "0".to_string() } else { sci(t * e_max) }
                );
            }
        } else {
            let _ = writeln!(
                out,
                "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"11\">ε<tspan baseline-shift=\"sub\" font-size=\"8\">i</tspan> = 0 for</text>\
                 <text x=\"{}\" y=\"{}\" {FONT} font-size=\"11\">every bubble</text>",
                num(lx0 + 26.0),
                num(y + bar_h - 14.0),
                num(lx0 + 26.0),
                num(y + bar_h)
            );
        }
        y += bar_h + 34.0;
    }
    if opts.show_forces {
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"13\">contact force F (γ)</text>",
            num(lx0),
            num(y)
        );
        y += 20.0;
        if f_max > 0.0 {
            let reference = nice_floor(f_max);
            for frac in [1.0, 0.5, 0.25] {
                let f = reference * frac;
                let _ = writeln!(
                    out,
                    "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{FORCE_COLOUR}\" stroke-linecap=\"round\" stroke-width=\"{}\"/>\
                     <text x=\"{}\" y=\"{}\" {FONT} font-size=\"11\">{}</text>",
                    num(lx0),
                    num(y),
                    num(lx0 + 44.0),
                    num(y),
                    num3(width_of(f)),
                    num(lx0 + 54.0),
                    num(y + 4.0),
                    short(f)
                );
                y += (w_max + 8.0).max(18.0);
            }
            let _ = writeln!(
                out,
                "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"11\">largest F = {}</text>",
                num(lx0),
                num(y + 4.0),
                short(f_max)
            );
        } else {
            let _ = writeln!(
                out,
                "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"11\">no contacts</text>",
                num(lx0),
                num(y)
            );
        }
    }
    out.push_str("</svg>\n");
    out
}

/// The per-bubble data of the foam picture as CSV: header
/// `index,x,y,radius,energy,contacts` and one row per bubble — the centre wrapped into the
/// box (as drawn), R_i, ε_i of [`analysis::bubble_energies`] and the number of contacts.
pub fn foam_picture_csv(foam: &Foam) -> String {
    let bx = foam.periodic_box();
    let energies = analysis::bubble_energies(foam);
    let z = analysis::contact_numbers(foam);
    let mut t = CsvTable::new(&["index", "x", "y", "radius", "energy", "contacts"]);
    for (b, (p, r)) in foam.positions().iter().zip(foam.radii()).enumerate() {
        let p = bx.wrap(*p);
        t.push(&[
            b.to_string(),
            fmt_real(p.x),
            fmt_real(p.y),
            fmt_real(*r),
            fmt_real(energies[b]),
            z[b].to_string(),
        ]);
    }
    t.to_csv()
}

/// The force network of the foam picture as CSV: header
/// `contact,i,j,shift_x,shift_y,force,x_i,y_i,x_j_image,y_j_image` and one row per contact:
/// the contact's image shift, F_ij, and the segment drawn (from the wrapped centre of i to the
/// image of j; it may end outside the box).
pub fn contact_network_csv(foam: &Foam) -> String {
    let bx = foam.periodic_box();
    let pos = foam.positions();
    let cs = &foam.contacts;
    let mut t = CsvTable::new(&[
        "contact",
        "i",
        "j",
        "shift_x",
        "shift_y",
        "force",
        "x_i",
        "y_i",
        "x_j_image",
        "y_j_image",
    ]);
    for c in 0..cs.len() {
        let (i, j) = (cs.i[c] as usize, cs.j[c] as usize);
        let a = bx.wrap(pos[i]);
        let e = a + bx.displacement(pos[i], pos[j], cs.shift[c]);
        t.push(&[
            c.to_string(),
            i.to_string(),
            j.to_string(),
            cs.shift[c].x.to_string(),
            cs.shift[c].y.to_string(),
            fmt_real(cs.force[c]),
            fmt_real(a.x),
            fmt_real(a.y),
            fmt_real(e.x),
            fmt_real(e.y),
        ]);
    }
    t.to_csv()
}

// ---------------------------------------------------------------------------------------
// Plots.
// ---------------------------------------------------------------------------------------

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A marker (circle) at every point.
    #[default]
    Points,
    /// A solid polyline through the points in order.
    Line,
    /// A dashed polyline (fits, analytic curves).
    Dashed,
}

/// One data series of a [`Plot`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text (e.g. "mwfoam", "fit: slope 2.21 ± 0.03").
    pub label: String,
    /// The (x, y) points, in the order they are drawn.
    pub points: Vec<(Real, Real)>,
    /// How the points are drawn.
    pub style: Style,
}

impl Series {
    /// A series from its legend text, points and style.
    pub fn new(label: impl Into<String>, points: Vec<(Real, Real)>, style: Style) -> Self {
        Self {
            label: label.into(),
            points,
            style,
        }
    }
}

/// A 2D plot: title, axis labels, linear or logarithmic axes, series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plot {
    /// The title above the plot.
    pub title: String,
    /// The label of the x axis (with its unit).
    pub x_label: String,
    /// The label of the y axis (with its unit).
    pub y_label: String,
    /// A logarithmic x axis (non-positive x are left out).
    pub log_x: bool,
    /// A logarithmic y axis (non-positive y are left out).
    pub log_y: bool,
    /// The data series, drawn in order, each with its legend entry.
    pub series: Vec<Series>,
}

/// One axis: range in plotted units (log10 of the value on a log axis) and its ticks.
struct Axis {
    lo: Real,
    hi: Real,
    /// (position in plotted units, label — empty for a minor tick).
    ticks: Vec<(Real, String)>,
}

impl Axis {
    fn linear(values: &[Real]) -> Self {
        let (mut lo, mut hi) = min_max(values).unwrap_or((0.0, 1.0));
        if hi <= lo {
            let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
            lo -= d;
            hi += d;
        }
        let step = nice(nice(hi - lo, false) / 4.0, true);
        let lo = (lo / step).floor() * step;
        let hi = (hi / step).ceil() * step;
        let decimals = (-step.log10() - 1e-9).ceil().max(0.0) as usize;
        let scientific = decimals > 5 || lo.abs().max(hi.abs()) >= 1e6;
        let count = ((hi - lo) / step).round() as i64;
        let ticks = (0..=count)
            .map(|k| {
                let v = lo + k as Real * step + 0.0;
                let label = if scientific {
                    sci(v)
                } else {
                    format!("{:.*}", decimals, v + 0.0)
                };
                (v, label.replace('-', "−"))
            })
            .collect();
        Self { lo, hi, ticks }
    }

    /// `values` are log10 of the positive data.
    fn log(values: &[Real]) -> Self {
        let (lo, hi) = min_max(values).unwrap_or((0.0, 1.0));
        let lo = (lo + 1e-9).floor();
        let mut hi = (hi - 1e-9).ceil();
        if hi <= lo {
            hi = lo + 1.0;
        }
        let decades = (hi - lo) as i64;
        let every = (decades + 7) / 8;
        let mut ticks = Vec::new();
        for k in lo as i64..=hi as i64 {
            let label = if (k - lo as i64) % every == 0 {
                format!(
                    "10<tspan dy=\"-6\" font-size=\"9\">{}</tspan>",
                    k.to_string().replace('-', "−")
                )
            } else {
                String::new()
            };
            ticks.push((k as Real, label));
            if decades <= 6 && k < hi as i64 {
                for m in 2..=9 {
                    ticks.push((k as Real + (m as Real).log10(), String::new()));
                }
            }
        }
        Self { lo, hi, ticks }
    }
}

/// A line plot as SVG: axes with ticks, grid, series, legend (see the module docs).
pub fn line_plot_svg(plot: &Plot) -> String {
    let (width, height) = (780.0, 480.0);
    let (left, right, top, bottom) = (86.0, 560.0, 44.0, 410.0);
    let ok = |v: Real, log: bool| v.is_finite() && (!log || v > 0.0);
    let tr = |v: Real, log: bool| if log { v.log10() } else { v };
    // Each series as runs of drawable points (plotted units), broken at skipped points.
    let runs: Vec<Vec<Vec<(Real, Real)>>> = plot
        .series
        .iter()
        .map(|s| {
            let mut runs = vec![Vec::new()];
            for &(x, y) in &s.points {
                if ok(x, plot.log_x) && ok(y, plot.log_y) {
                    runs.last_mut()
                        .unwrap()
                        .push((tr(x, plot.log_x), tr(y, plot.log_y)));
                } else if !runs.last().unwrap().is_empty() {
                    runs.push(Vec::new());
                }
            }
            runs.retain(|r| !r.is_empty());
            runs
        })
        .collect();
    let xs: Vec<Real> = runs.iter().flatten().flatten().map(|p| p.0).collect();
    let ys: Vec<Real> = runs.iter().flatten().flatten().map(|p| p.1).collect();
    let xa = if plot.log_x {
        Axis::log(&xs)
    } else {
        Axis::linear(&xs)
    };
    let ya = if plot.log_y {
        Axis::log(&ys)
    } else {
        Axis::linear(&ys)
    };
    let px = |x: Real| left + (x - xa.lo) / (xa.hi - xa.lo) * (right - left);
    let py = |y: Real| bottom - (y - ya.lo) / (ya.hi - ya.lo) * (bottom - top);

    let mut out = String::new();
    svg_open(&mut out, width, height);
    let _ = writeln!(
        out,
        "<defs><clipPath id=\"mwfoam-plot\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath></defs>",
        num(left),
        num(top),
        num(right - left),
        num(bottom - top)
    );
    let _ = writeln!(
        out,
        "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"white\"/>",
        num(width),
        num(height)
    );
    let _ = writeln!(
        out,
        "<text x=\"{}\" y=\"26\" {FONT} font-size=\"16\" text-anchor=\"middle\">{}</text>",
        num((left + right) / 2.0),
        escape(&plot.title)
    );

    // Grid and ticks.
    out.push_str("<g class=\"axes\">\n");
    for (v, label) in &xa.ticks {
        let x = px(*v);
        let major = !label.is_empty() || !plot.log_x;
        if major {
            let _ = writeln!(
                out,
                "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"#e3e3e3\" stroke-width=\"0.8\"/>",
                num(x),
                num(top),
                num(bottom)
            );
        }
        let len = if major { 6.0 } else { 3.5 };
        let _ = writeln!(
            out,
            "<line x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\" stroke=\"black\" stroke-width=\"0.8\"/>",
            num(x),
            num(bottom),
            num(bottom + len)
        );
        if !label.is_empty() {
            let _ = writeln!(
                out,
                "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"12\" text-anchor=\"middle\">{label}</text>",
                num(x),
                num(bottom + 22.0)
            );
        }
    }
    for (v, label) in &ya.ticks {
        let y = py(*v);
        let major = !label.is_empty() || !plot.log_y;
        if major {
            let _ = writeln!(
                out,
                "<line x1=\"{1}\" y1=\"{0}\" x2=\"{2}\" y2=\"{0}\" stroke=\"#e3e3e3\" stroke-width=\"0.8\"/>",
                num(y),
                num(left),
                num(right)
            );
        }
        let len = if major { 6.0 } else { 3.5 };
        let _ = writeln!(
            out,
            "<line x1=\"{1}\" y1=\"{0}\" x2=\"{2}\" y2=\"{0}\" stroke=\"black\" stroke-width=\"0.8\"/>",
            num(y),
            num(left - len),
            num(left)
        );
        if !label.is_empty() {
            let _ = writeln!(
                out,
                "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"12\" text-anchor=\"end\">{label}</text>",
                num(left - 9.0),
                num(y + 4.0)
            );
        }
    }
    let _ = writeln!(
        out,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\" stroke-width=\"1\"/>",
        num(left),
        num(top),
        num(right - left),
        num(bottom - top)
    );
    let _ = writeln!(
        out,
        "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"14\" text-anchor=\"middle\">{}</text>",
        num((left + right) / 2.0),
        num(bottom + 48.0),
        escape(&plot.x_label)
    );
    let _ = writeln!(
        out,
        "<text transform=\"translate(22,{}) rotate(-90)\" {FONT} font-size=\"14\" text-anchor=\"middle\">{}</text>",
        num((top + bottom) / 2.0),
        escape(&plot.y_label)
    );
    out.push_str("</g>\n");

    // Data.
    // Markers are not clipped (the axes cover every drawn point; one on the frame shows whole).
    out.push_str("<g class=\"data\">\n");
    for (k, (series, runs)) in plot.series.iter().zip(&runs).enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let _ = writeln!(out, "<g class=\"series\" data-series=\"{k}\">");
        for run in runs {
            match series.style {
                Style::Points => {
                    for &(x, y) in run {
                        let _ = writeln!(
                            out,
                            "<circle cx=\"{}\" cy=\"{}\" r=\"3.2\" fill=\"{colour}\" fill-opacity=\"0.85\"/>",
                            num(px(x)),
                            num(py(y))
                        );
                    }
                }
                Style::Line | Style::Dashed => {
                    let pts: Vec<String> = run
                        .iter()
                        .map(|&(x, y)| format!("{},{}", num(px(x)), num(py(y))))
                        .collect();
                    let dash = if series.style == Style::Dashed {
                        " stroke-dasharray=\"7 4\""
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        out,
                        "<polyline clip-path=\"url(#mwfoam-plot)\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.8\"{dash} points=\"{}\"/>",
                        pts.join(" ")
                    );
                }
            }
        }
        out.push_str("</g>\n");
    }
    out.push_str("</g>\n");
    if xs.is_empty() {
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"14\" text-anchor=\"middle\" fill=\"#777777\">no data to draw</text>",
            num((left + right) / 2.0),
            num((top + bottom) / 2.0)
        );
    }

    // Legend.
    out.push_str("<g class=\"legend\">\n");
    for (k, series) in plot.series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let (x, y) = (right + 18.0, top + 12.0 + 22.0 * k as Real);
        match series.style {
            Style::Points => {
                let _ = writeln!(
                    out,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"3.2\" fill=\"{colour}\"/>",
                    num(x + 13.0),
                    num(y)
                );
            }
            Style::Line | Style::Dashed => {
                let dash = if series.style == Style::Dashed {
                    " stroke-dasharray=\"7 4\""
                } else {
                    ""
                };
                let _ = writeln!(
                    out,
                    "<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"{colour}\" stroke-width=\"1.8\"{dash}/>",
                    num(x),
                    num(y),
                    num(x + 26.0)
                );
            }
        }
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{}\" {FONT} font-size=\"12\">{}</text>",
            num(x + 34.0),
            num(y + 4.0),
            escape(&series.label)
        );
    }
    out.push_str("</g>\n</svg>\n");
    out
}

/// The data of a plot as CSV: header `series,label,x,y` and one row per point of every
/// series (series numbered from 0 in plot order), including points a log axis skips.
pub fn plot_csv(plot: &Plot) -> String {
    let mut t = CsvTable::new(&["series", "label", "x", "y"]);
    for (k, s) in plot.series.iter().enumerate() {
        for &(x, y) in &s.points {
            t.push(&[k.to_string(), s.label.clone(), fmt_real(x), fmt_real(y)]);
        }
    }
    t.to_csv()
}

/// A histogram as the points of a probability density: `bins` equal bins over [0, max] when
/// every value is ≥ 0 (over [min, max] otherwise; the largest value falls in the last bin),
/// returned as (bin centre, count / (n × bin width)), so that Σ density × width = 1.
///
/// With `normalise_by_mean` the values are first divided by their mean: the density of
/// f/⟨f⟩ of Figure 8 (right). Non-finite values are ignored. Empty when there is nothing to
/// count (no finite values, `bins` = 0) or when normalising by a mean that is not positive.
/// If the range is empty (all values zero, or all equal and negative) the bins span
/// [min, min + 1].
pub fn histogram(values: &[Real], bins: usize, normalise_by_mean: bool) -> Vec<(Real, Real)> {
    let mut v: Vec<Real> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() || bins == 0 {
        return Vec::new();
    }
    if normalise_by_mean {
        let mean = v.iter().sum::<Real>() / v.len() as Real;
        if !(mean > 0.0 && mean.is_finite()) {
            return Vec::new();
        }
        v.iter_mut().for_each(|x| *x /= mean);
    }
    let (min, max) = min_max(&v).expect("non-empty");
    let lo = if min >= 0.0 { 0.0 } else { min };
    let hi = if max > lo { max } else { lo + 1.0 };
    let w = (hi - lo) / bins as Real;
    let mut counts = vec![0usize; bins];
    for x in &v {
        let k = (((x - lo) / w).floor() as usize).min(bins - 1);
        counts[k] += 1;
    }
    let total = v.len() as Real;
    counts
        .iter()
        .enumerate()
        .map(|(k, &c)| (lo + (k as Real + 0.5) * w, c as Real / (total * w)))
        .collect()
}

// ---------------------------------------------------------------------------------------
// Small helpers.
// ---------------------------------------------------------------------------------------

fn svg_open(out: &mut String, width: Real, height: Real) {
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\">",
        num(width),
        num(height)
    );
}

fn min_max(values: &[Real]) -> Option<(Real, Real)> {
    let mut it = values.iter().copied().filter(|v| v.is_finite());
    let first = it.next()?;
    Some(it.fold((first, first), |(a, b), v| (a.min(v), b.max(v))))
}

/// A "nice" number near `x` > 0 (1, 2, 5 × 10^k): rounded if `round`, else the ceiling.
fn nice(x: Real, round: bool) -> Real {
    if !(x > 0.0 && x.is_finite()) {
        return 1.0;
    }
    let e = x.log10().floor();
    let f = x / 10f64.powf(e);
    let n = if round {
        if f < 1.5 {
            1.0
        } else if f < 3.0 {
            2.0
        } else if f < 7.0 {
            5.0
        } else {
            10.0
        }
    } else if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    n * 10f64.powf(e)
}

/// The largest 1, 2, 5 × 10^k not above `x` > 0.
fn nice_floor(x: Real) -> Real {
    let e = x.log10().floor();
    let p = 10f64.powf(e);
    let f = x / p;
    let n = if f >= 5.0 {
        5.0
    } else if f >= 2.0 {
        2.0
    } else {
        1.0
    };
    n * p
}

/// One colour of the energy ramp, t in [0, 1].
fn ramp(t: Real) -> String {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (ENERGY_RAMP.len() - 1) as Real;
    let k = (x.floor() as usize).min(ENERGY_RAMP.len() - 2);
    let u = x - k as Real;
    let (a, b) = (ENERGY_RAMP[k], ENERGY_RAMP[k + 1]);
    let mix = |i: usize| (a[i] as Real + u * (b[i] as Real - a[i] as Real)).round() as u8;
    hex([mix(0), mix(1), mix(2)])
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// A pixel coordinate with two decimals (non-finite values, which callers skip, as 0).
fn num(v: Real) -> String {
    let r = (v * 100.0).round() / 100.0;
    if r.is_finite() {
        format!("{}", r + 0.0)
    } else {
        "0".to_string()
    }
}

/// A stroke width with three decimals.
fn num3(v: Real) -> String {
    let r = (v * 1000.0).round() / 1000.0;
    if r.is_finite() {
        format!("{}", r + 0.0)
    } else {
        "0".to_string()
    }
}

/// A value in text: fixed decimals, "n/a" when not finite.
fn fixed(v: Real, decimals: usize) -> String {
    if v.is_finite() {
        format!("{:.*}", decimals, v + 0.0)
    } else {
        "n/a".to_string()
    }
}

/// A value in scientific notation with three significant digits ("1.23e−5"), "0" for zero.
fn sci(v: Real) -> String {
    if !v.is_finite() {
        "n/a".to_string()
    } else if v == 0.0 {
        "0".to_string()
    } else {
        format!("{:.2e}", v).replace('-', "−")
    }
}

/// A force value in a legend: up to three significant digits.
fn short(v: Real) -> String {
    if !v.is_finite() {
        return "n/a".to_string();
    }
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e4) {
        return sci(v);
    }
    let digits = (2 - v.abs().log10().floor() as i64).max(0) as usize;
    let s = format!("{:.*}", digits, v);
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    s.replace('-', "−")
}

/// Text content escaped for XML.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_numbers() {
        assert_eq!(nice(0.43, true), 0.5);
        assert_eq!(nice(0.73, true), 1.0);
        assert_eq!(nice(7.3, false), 10.0);
        assert_eq!(nice_floor(0.37), 0.2);
        assert_eq!(nice_floor(5.0), 5.0);
        assert_eq!(short(0.12345), "0.123");
        assert_eq!(short(2.0), "2");
    }

    #[test]
    fn linear_ticks_cover_the_data() {
        let a = Axis::linear(&[0.013, 0.087]);
        assert!(a.lo <= 0.013 && a.hi >= 0.087);
        assert!(a.ticks.len() >= 3 && a.ticks.len() <= 11);
        assert!(a
            .ticks
            .iter()
            .all(|(_, l)| !l.is_empty() && !l.contains("−0.00")));
    }
}
