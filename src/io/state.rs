//! The JSON state file, schema `mwfoam-state/1`: everything needed to restart a relaxation
//! or a sweep from a foam (box, radii, positions, the contact network with forces and
//! deformations), the observables of the state, and the settings, seed, version and command
//! that made it. docs/formats.md, "JSON state", describes the same file for users.
//!
//! Numbers are written in the shortest form that reads back to the same `f64` and are read
//! back correctly rounded, so state → file → state loses nothing. Positions are written
//! wrapped into the box (contact image shifts adjusted to match).
//!
//! # Schema
//!
//! | key | type | meaning |
//! |---|---|---|
//! | `schema` | string | `"mwfoam-state/1"` |
//! | `mwfoam_version` | string | version of the crate that wrote the file |
//! | `phi` | number | liquid fraction φ = 1 − Σ π R_i² / (Lx Ly) |
//! | `energy_per_bubble` | number | ε of eq. (18) per bubble ([`crate::analysis::energy_per_bubble`]) |
//! | `converged` | bool or null | the solve converged; null if no solve was run |
//! | `reason` | string | why the solve stopped; present exactly when `converged` is not true |
//! | `stop` | string | machine-readable stop: `converged`, `iteration_cap`, `validity_exceeded`, `non_finite`, `diverged`, `conditions_failed`, `interrupted`, `not_solved` |
//! | `iterations` | integer | iterations of the solve (0 if none) |
//! | `max_net_force` | number | largest net force \|eq. 13\| on a bubble (γ) |
//! | `z`, `z_nonrattler`, `z_isostatic` | number | Z = 2M/N, Z without rattlers, Z_c = 4(1 − 1/N') |
//! | `n_bubbles`, `n_contacts`, `n_rattlers` | integer | N, M, rattler count |
//! | `contacts_added`, `contacts_removed` | integer | contact changes of the solve (absent if none was run) |
//! | `force_solve_work` | {`solves`, `newton_iterations`, `cg_iterations`} | the default schemes' force solves at fixed centres and their iterations, summed over the relaxation: its cost independent of the machine (absent for the paper's scheme and when no solve was run) |
//! | `polydispersity_cv` | number | std(R)/⟨R⟩ |
//! | `polydispersity_paper` | number | the paper's sqrt(⟨R²⟩/⟨R⟩²) − 1 |
//! | `box` | [Lx, Ly] | periodic box `[0, Lx) × [0, Ly)` |
//! | `radii` | [R_0, …] | undeformed radii, input order |
//! | `positions` | [[x, y], …] | centres, wrapped into the box |
//! | `contacts` | [[i, j, F], …] | contact forces with i < j, in the order of `contact_details` |
//! | `contact_details` | [{i, j, shift, force, x_ij, x_ji}, …] | contact c joins bubble i to the image `shift` = [sx, sy] of bubble j (vector c_j + (sx Lx, sy Ly) − c_i); `x_ij` is the deformation of the lower index i, `x_ji` that of j |
//! | `bubble_energy` | [ε_0, …] | energy of every bubble, eq. (18) |
//! | `scheme` | string | `fire` or `paper` |
//! | `parameters` | object | the [`crate::solver::SolverParams`]: `tolerance` (net force), `relative_tolerance` (net force / mean contact force, 0 = off), `deformation_tolerance`, `overlap_tolerance`, `negative_force_tolerance`, `max_iterations`, `skin`, `paper` {`damping`, `step`}, `fire` {`dt_initial`, `dt_max`, `n_min`, `f_inc`, `f_dec`, `alpha_start`, `f_alpha`, `reuse_blocks`, `region_bubbles`} |
//! | `seed` | integer or null | the seed that generated the configuration |
//! | `command` | string or null | the command line that made the file |
//!
//! Non-finite summary numbers (also entries of `bubble_energy`, e.g. when huge stored forces
//! and deformations overflow their product) are written as `null` and read back as NaN. A
//! contact's image shift must lie within ±[`MAX_IMAGE_SHIFT`] boxes per axis, as declared
//! and after the centres are wrapped into the box. Reading needs only `box`, `radii` and
//! `positions` (a hand-written file may omit the rest); when `contact_details` is absent but
//! `contacts` is given, the contacts are rebuilt with minimum-image shifts and zero
//! deformations (with a warning). Unknown keys are ignored.
//!
//! ```json
//! {
//!   "schema": "mwfoam-state/1",
//!   "mwfoam_version": "0.1.0",
//!   "phi": 0.13,
//!   "energy_per_bubble": 0.00123,
//!   "converged": true,
//!   "iterations": 412,
//!   "max_net_force": 8.7e-5,
//!   "box": [9.1, 9.1],
//!   "radii": [1.02, 0.97],
//!   "positions": [[0.5, 1.25], [2.5, 1.25]],
//!   "contacts": [[0, 1, 0.0123]],
//!   "contact_details": [{"i": 0, "j": 1, "shift": [0, 0], "force": 0.0123, "x_ij": 0.004, "x_ji": 0.0041}],
//!   "scheme": "fire",
//!   "seed": 7,
//!   "command": "mwfoam relax in.xyz --phi 0.13 -o out.json"
//! }
//! ```

use super::{build, read_to_string, strip_bom, write_atomic, IoError, Loaded, Location, Raw};
use crate::analysis;
use crate::contacts::ContactStore;
use crate::equilibrium::Tolerances;
use crate::foam::Foam;
use crate::math::{IVec2, Real, Vec2};
use crate::solver::forces::ForceSolveWork;
use crate::solver::{FireParams, PaperParams, Scheme, SolveReport, SolverParams};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::Path;

/// The schema tag written in every state file.
pub const STATE_SCHEMA: &str = "mwfoam-state/1";

fn nan() -> Real {
    Real::NAN
}

/// A summary number: `null` reads as NaN (non-finite numbers are written as `null`).
fn nullable<'de, D: Deserializer<'de>>(d: D) -> Result<Real, D::Error> {
    Ok(Option::<Real>::deserialize(d)?.unwrap_or(Real::NAN))
}

/// A list of summary numbers, `null` entries read as NaN.
fn nullable_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Real>, D::Error> {
    Ok(Vec::<Option<Real>>::deserialize(d)?
        .into_iter()
        .map(|x| x.unwrap_or(Real::NAN))
        .collect())
}

/// The largest image shift (in boxes, per axis) a stored contact may have. A contact joins
/// two touching bubbles, so after wrapping its shift is −1, 0 or 1; a hand-made file with
/// unwrapped centres may need more, but a shift beyond ±2^20 boxes is no contact (and near
/// i32::MIN it could not even be negated).
pub const MAX_IMAGE_SHIFT: i32 = 1 << 20;

fn default_scheme() -> String {
    Scheme::default().name().to_string()
}

/// One contact in full: bubble `i`, the image `shift` of bubble `j`, force and deformations
/// (an entry of `contact_details`, module docs and docs/formats.md, "JSON state").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactDetail {
    /// The lower bubble index.
    pub i: usize,
    /// The higher bubble index.
    pub j: usize,
    /// The image of bubble j that i touches, in boxes: the contact vector is
    /// c_j + (sx Lx, sy Ly) − c_i.
    pub shift: [i32; 2],
    /// The contact force F (γ), eq. (10).
    pub force: Real,
    /// Deformation of bubble i at this contact (R0, eq. 10).
    pub x_ij: Real,
    /// Deformation of bubble j at this contact (R0, eq. 10).
    pub x_ji: Real,
}

/// Parameters of the paper's scheme as written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PaperRecord {
    /// Damping a of the force update, eq. (14) ([`PaperParams::damping`]).
    pub damping: Real,
    /// Step b of the centre update, eq. (16), in R0/γ ([`PaperParams::step`]).
    pub step: Real,
}

impl Default for PaperRecord {
    fn default() -> Self {
        let p = PaperParams::default();
        Self {
            damping: p.damping,
            step: p.step,
        }
    }
}

/// FIRE parameters as written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FireRecord {
    /// First time step ([`FireParams::dt_initial`]).
    pub dt_initial: Real,
    /// Largest time step ([`FireParams::dt_max`]).
    pub dt_max: Real,
    /// Steps with positive power before dt may grow ([`FireParams::n_min`]).
    pub n_min: usize,
    /// dt growth factor ([`FireParams::f_inc`]).
    pub f_inc: Real,
    /// dt shrink factor on negative power ([`FireParams::f_dec`]).
    pub f_dec: Real,
    /// Initial mixing α ([`FireParams::alpha_start`]).
    pub alpha_start: Real,
    /// α decay ([`FireParams::f_alpha`]).
    pub f_alpha: Real,
    /// Whether g-matrix blocks are reused between steps ([`FireParams::reuse_blocks`]).
    pub reuse_blocks: bool,
    /// Bubbles per FIRE region ([`FireParams::region_bubbles`]; 0: one region).
    pub region_bubbles: usize,
}

impl Default for FireRecord {
    fn default() -> Self {
        let f = FireParams::default();
        Self {
            dt_initial: f.dt_initial,
            dt_max: f.dt_max,
            n_min: f.n_min,
            f_inc: f.f_inc,
            f_dec: f.f_dec,
            alpha_start: f.alpha_start,
            f_alpha: f.f_alpha,
            reuse_blocks: f.reuse_blocks,
            region_bubbles: f.region_bubbles,
        }
    }
}

/// The [`SolverParams`] as written (the scheme is the record's `scheme`). Missing keys
/// take the defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ParamsRecord {
    /// Net-force tolerance (the paper's convergence criterion).
    pub tolerance: Real,
    /// Net-force tolerance relative to the mean contact force (0: not used).
    pub relative_tolerance: Real,
    /// Largest allowed residual of eqs. (10) and (11) (R0).
    pub deformation_tolerance: Real,
    /// Largest allowed eq. (17) overlap of a non-contacting pair (R0).
    pub overlap_tolerance: Real,
    /// Largest allowed negative contact force (γ).
    pub negative_force_tolerance: Real,
    /// Iteration cap (FIRE steps, or paper iterations).
    pub max_iterations: usize,
    /// Neighbour-list skin (R0).
    pub skin: Real,
    /// The paper scheme's parameters.
    pub paper: PaperRecord,
    /// FIRE's parameters.
    pub fire: FireRecord,
}

impl Default for ParamsRecord {
    fn default() -> Self {
        Self::from(&SolverParams::default())
    }
}

impl From<&SolverParams> for ParamsRecord {
    fn from(p: &SolverParams) -> Self {
        Self {
            tolerance: p.tolerances.net_force,
            relative_tolerance: p.tolerances.relative_net_force,
            deformation_tolerance: p.tolerances.deformation,
            overlap_tolerance: p.tolerances.overlap,
            negative_force_tolerance: p.tolerances.negative_force,
            max_iterations: p.max_iterations,
            skin: p.skin,
            paper: PaperRecord {
                damping: p.paper.damping,
                step: p.paper.step,
            },
            fire: FireRecord {
                dt_initial: p.fire.dt_initial,
                dt_max: p.fire.dt_max,
                n_min: p.fire.n_min,
                f_inc: p.fire.f_inc,
                f_dec: p.fire.f_dec,
                alpha_start: p.fire.alpha_start,
                f_alpha: p.fire.f_alpha,
                reuse_blocks: p.fire.reuse_blocks,
                region_bubbles: p.fire.region_bubbles,
            },
        }
    }
}

impl ParamsRecord {
    /// The solver parameters with the given scheme.
    pub fn to_solver_params(&self, scheme: Scheme) -> SolverParams {
        SolverParams {
            scheme,
            tolerances: Tolerances {
                net_force: self.tolerance,
                relative_net_force: self.relative_tolerance,
                deformation: self.deformation_tolerance,
                overlap: self.overlap_tolerance,
                negative_force: self.negative_force_tolerance,
            },
            max_iterations: self.max_iterations,
            skin: self.skin,
            paper: PaperParams {
                damping: self.paper.damping,
                step: self.paper.step,
            },
            fire: FireParams {
                dt_initial: self.fire.dt_initial,
                dt_max: self.fire.dt_max,
                n_min: self.fire.n_min,
                f_inc: self.fire.f_inc,
                f_dec: self.fire.f_dec,
                alpha_start: self.fire.alpha_start,
                f_alpha: self.fire.f_alpha,
                reuse_blocks: self.fire.reuse_blocks,
                region_bubbles: self.fire.region_bubbles,
            },
        }
    }
}

/// The content of a state file (the module docs and docs/formats.md, "JSON state", give
/// the schema; every field is the key of the same name, `box_sides` is `box`). Build it with
/// [`StateRecord::new`], write it with [`write_state`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateRecord {
    /// `"mwfoam-state/1"` ([`STATE_SCHEMA`]); empty when the file has none.
    #[serde(default)]
    pub schema: String,
    /// Version of mwfoam that wrote the file.
    #[serde(default)]
    pub mwfoam_version: String,
    /// Liquid fraction φ = 1 − Σ π R_i² / (Lx Ly); NaN when absent or `null`.
    #[serde(default = "nan", deserialize_with = "nullable")]
    pub phi: Real,
    /// ε of eq. (18) per bubble; NaN when absent or `null`.
    #[serde(default = "nan", deserialize_with = "nullable")]
    pub energy_per_bubble: Real,
    /// None when no solve was run.
    #[serde(default)]
    pub converged: Option<bool>,
    /// Why the solve stopped; present exactly when `converged` is not `Some(true)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The stop reason's code ([`crate::solver::StopReason::code`], `converged` too, or
    /// `not_solved` when no solve was run); None only in files written without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<String>,
    /// Iterations of the solve (FIRE steps or paper iterations; 0 if none).
    #[serde(default)]
    pub iterations: usize,
    /// Largest net force |eq. 13| on a bubble (γ).
    #[serde(default = "nan", deserialize_with = "nullable")]
    pub max_net_force: Real,
    /// Mean coordination Z = 2M/N.
    #[serde(default = "nan", deserialize_with = "nullable")]
    pub z: Real,
    /// Z over the non-rattlers.
    #[serde(default = "nan", deserialize_with = "nullable")]
    pub z_nonrattler: Real,
    /// Z_c = 4 (1 − 1/N') of the N' non-rattlers.
    #[serde(default = "nan", deserialize_with = "nullable")]
    pub z_isostatic: Real,
    /// N; checked against `radii` when given.
    #[serde(default)]
    pub n_bubbles: Option<usize>,
    /// M; checked against the contact list when given.
    #[serde(default)]
    pub n_contacts: Option<usize>,
    /// Bubbles with fewer than 3 contacts once the other rattlers are removed.
    #[serde(default)]
    pub n_rattlers: Option<usize>,
    /// Contacts created during the solve (None if none was run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts_added: Option<usize>,
    /// Contacts removed during the solve (None if none was run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts_removed: Option<usize>,
    /// Force solves and their Newton and CG iterations, summed over the relaxation (the
    /// default schemes; None for the paper's scheme and when no solve was run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_solve_work: Option<ForceSolveWork>,
    /// Polydispersity std(R)/⟨R⟩.
    #[serde(default = "nan", deserialize_with = "nullable")]
    pub polydispersity_cv: Real,
    /// The paper's polydispersity sqrt(⟨R²⟩/⟨R⟩²) − 1.
    #[serde(default = "nan", deserialize_with = "nullable")]
    pub polydispersity_paper: Real,
    /// The periodic box [Lx, Ly] (R0), key `box`; the box is [0, Lx) × [0, Ly).
    #[serde(rename = "box")]
    pub box_sides: [Real; 2],
    /// Undeformed radii R_i (R0), in input order.
    pub radii: Vec<Real>,
    /// Centres [x, y] (R0), wrapped into the box.
    pub positions: Vec<[Real; 2]>,
    /// `[i, j, F]` with i < j, in the order of `contact_details`.
    #[serde(default)]
    pub contacts: Vec<(usize, usize, Real)>,
    /// Every contact in full, in the order of `contacts`.
    #[serde(default)]
    pub contact_details: Vec<ContactDetail>,
    /// Derived, not read back into the foam; non-finite entries are written as `null`.
    #[serde(default, deserialize_with = "nullable_list")]
    pub bubble_energy: Vec<Real>,
    /// The scheme of the solve: `fire`, `newton`, `lbfgs` or `paper` ([`Scheme::name`]).
    #[serde(default = "default_scheme")]
    pub scheme: String,
    /// The solver settings (missing keys take the defaults).
    #[serde(default)]
    pub parameters: ParamsRecord,
    /// The seed that generated the configuration, if known.
    #[serde(default)]
    pub seed: Option<u64>,
    /// The command line that wrote the file, if any.
    #[serde(default)]
    pub command: Option<String>,
}

impl StateRecord {
    /// The record of `foam` (positions wrapped into the box on a copy), with the outcome of
    /// the solve that produced it (if any), the parameters, seed and command line.
    pub fn new(
        foam: &Foam,
        report: Option<&SolveReport>,
        params: &SolverParams,
        seed: Option<u64>,
        command: Option<String>,
    ) -> Self {
        let mut f = foam.clone();
        f.wrap_positions();
        let coord = analysis::coordination(&f);
        let bubbles = f.bubbles();
        let cs = &f.contacts;
        let details: Vec<ContactDetail> = (0..cs.len())
            .map(|c| {
                let (i, j, s) = (cs.i[c] as usize, cs.j[c] as usize, cs.shift[c]);
                if i <= j {
                    ContactDetail {
                        i,
                        j,
                        shift: [s.x, s.y],
                        force: cs.force[c],
                        x_ij: cs.x_ij[c],
                        x_ji: cs.x_ji[c],
                    }
                } else {
                    ContactDetail {
                        i: j,
                        j: i,
                        shift: [-s.x, -s.y],
                        force: cs.force[c],
                        x_ij: cs.x_ji[c],
                        x_ji: cs.x_ij[c],
                    }
                }
            })
            .collect();
        let max_net_force = match report {
            Some(r) => r.max_net_force,
            None => f
                .net_forces()
                .iter()
                .map(|v| v.length())
                .fold(0.0, Real::max),
        };
        let (converged, reason, stop) = match report {
            Some(r) if r.converged => (Some(true), None, Some(r.stop.code().to_string())),
            Some(r) => (
                Some(false),
                Some(r.stop.to_string()),
                Some(r.stop.code().to_string()),
            ),
            None => (
                None,
                Some("no solve was run on this state".to_string()),
                Some("not_solved".to_string()),
            ),
        };
        Self {
            schema: STATE_SCHEMA.to_string(),
            mwfoam_version: env!("CARGO_PKG_VERSION").to_string(),
            phi: f.liquid_fraction(),
            energy_per_bubble: analysis::energy_per_bubble(&f),
            converged,
            reason,
            stop,
            iterations: report.map_or(0, |r| r.iterations),
            max_net_force,
            z: coord.z,
            z_nonrattler: coord.z_nonrattler,
            z_isostatic: coord.z_isostatic,
            n_bubbles: Some(f.len()),
            n_contacts: Some(cs.len()),
            n_rattlers: Some(f.len() - coord.nonrattlers),
            contacts_added: report.map(|r| r.contacts_added),
            contacts_removed: report.map(|r| r.contacts_removed),
            force_solve_work: report.map(|r| r.force_work).filter(|w| w.solves > 0),
            polydispersity_cv: bubbles.polydispersity_cv(),
            polydispersity_paper: bubbles.polydispersity_paper(),
            box_sides: [f.periodic_box().lx(), f.periodic_box().ly()],
            radii: f.radii().to_vec(),
            positions: f.positions().iter().map(|p| [p.x, p.y]).collect(),
            contacts: details.iter().map(|d| (d.i, d.j, d.force)).collect(),
            contact_details: details,
            bubble_energy: analysis::bubble_energies(&f),
            scheme: report
                .map_or(params.scheme, |r| r.scheme)
                .name()
                .to_string(),
            parameters: ParamsRecord::from(params),
            seed,
            command,
        }
    }

    /// The solver parameters recorded (scheme and `parameters`).
    pub fn solver_params(&self) -> Result<SolverParams, String> {
        let scheme: Scheme = self.scheme.parse()?;
        Ok(self.parameters.to_solver_params(scheme))
    }

    /// The record as the text of a state file (indented JSON, one key per line).
    pub fn to_json(&self) -> String {
        let compact = serde_json::to_string(self).expect("a state record always serialises");
        let tree = Parser::new(&compact)
            .parse()
            .expect("serde_json output is valid JSON");
        let mut out = String::with_capacity(compact.len() * 5 / 4);
        pretty(&tree, 0, 0, false, &mut out);
        out.push('\n');
        out
    }

    /// Validate the record and rebuild its foam, with contacts; `path` names the file in
    /// errors and warnings.
    pub fn to_loaded(&self, path: &Path) -> Result<Loaded, IoError> {
        load(path, self)
    }
}

/// Write a state file atomically.
pub fn write_state(path: &Path, record: &StateRecord) -> Result<(), IoError> {
    write_atomic(path, record.to_json().as_bytes())
}

/// Read a state file and rebuild its foam with its contacts (shifts, forces, x_ij, x_ji),
/// ready for a relax or sweep to restart from.
pub fn read_state(path: &Path) -> Result<Loaded, IoError> {
    read_state_record(path).map(|(l, _)| l)
}

/// [`read_state`], also returning the record itself (observables, parameters, seed, command).
pub fn read_state_record(path: &Path) -> Result<(Loaded, StateRecord), IoError> {
    parse_state_record(&read_to_string(path)?, path)
}

/// What [`read_state`] does with the file's text (a leading UTF-8 byte-order mark is
/// skipped); `path` names the file in errors and warnings and is not opened.
pub fn parse_state(text: &str, path: &Path) -> Result<Loaded, IoError> {
    parse_state_record(text, path).map(|(l, _)| l)
}

/// What [`read_state_record`] does with the file's text (see [`parse_state`]).
pub fn parse_state_record(text: &str, path: &Path) -> Result<(Loaded, StateRecord), IoError> {
    let record = parse_record(path, strip_bom(text))?;
    let loaded = load(path, &record)?;
    Ok((loaded, record))
}

fn parse_record(path: &Path, text: &str) -> Result<StateRecord, IoError> {
    // serde_json checks the syntax and the types and reports where they fail ...
    if let Err(e) = serde_json::from_str::<StateRecord>(text) {
        let at = Location {
            line: Some(e.line()).filter(|&l| l > 0),
            column: Some(e.column()).filter(|_| e.line() > 0),
            ..Location::file(path)
        };
        let full = e.to_string();
        let message = match full.rfind(" at line ") {
            Some(k) => full[..k].to_string(),
            None => full,
        };
        return Err(match e.classify() {
            serde_json::error::Category::Eof => IoError::Truncated {
                at: at.into(),
                detail: format!("the JSON ends early ({message})"),
            },
            _ => IoError::Json {
                at: at.into(),
                message,
            },
        });
    }
    // ... but without its `float_roundtrip` feature it may round the last bit of a number:
    // the values are taken from our own tokenizer, read with the correctly rounded std parser.
    let value = Parser::new(text)
        .parse()
        .ok_or_else(|| json_internal(path, "tokenizer failed".into()))
        .and_then(|t| to_value(&t).map_err(|m| json_internal(path, m)))?;
    serde_json::from_value(value).map_err(|e| json_internal(path, e.to_string()))
}

fn json_internal(path: &Path, message: String) -> IoError {
    IoError::Json {
        at: Location::file(path).into(),
        message,
    }
}

fn load(path: &Path, rec: &StateRecord) -> Result<Loaded, IoError> {
    let field = |f: String| Location::field(path, f);
    if !rec.schema.is_empty() && rec.schema != STATE_SCHEMA {
        return Err(IoError::Schema {
            at: field("schema".into()).into(),
            found: rec.schema.clone(),
        });
    }
    let n = rec.radii.len();
    if rec.positions.len() != n {
        return Err(IoError::CountMismatch {
            at: field("positions".into()).into(),
            what: "positions (one per radius)".into(),
            declared: n,
            found: rec.positions.len(),
        });
    }
    if let Some(declared) = rec.n_bubbles {
        if declared != n {
            return Err(IoError::CountMismatch {
                at: field("n_bubbles".into()).into(),
                what: "bubbles (n_bubbles vs radii)".into(),
                declared,
                found: n,
            });
        }
    }
    if !rec.bubble_energy.is_empty() && rec.bubble_energy.len() != n {
        return Err(IoError::CountMismatch {
            at: field("bubble_energy".into()).into(),
            what: "bubble energies (one per radius)".into(),
            declared: n,
            found: rec.bubble_energy.len(),
        });
    }
    for (b, (&r, p)) in rec.radii.iter().zip(&rec.positions).enumerate() {
        if !(r.is_finite() && r > 0.0) {
            return Err(IoError::BadRadius {
                at: field(format!("radii[{b}]")).into(),
                bubble: b,
                radius: r,
            });
        }
        for (axis, value) in [('x', p[0]), ('y', p[1])] {
            if !value.is_finite() {
                return Err(IoError::BadCoordinate {
                    at: field(format!("positions[{b}]")).into(),
                    bubble: b,
                    axis,
                    value,
                });
            }
        }
    }
    let [lx, ly] = rec.box_sides;
    let m = if rec.contact_details.is_empty() {
        rec.contacts.len()
    } else {
        rec.contact_details.len()
    };
    if let Some(declared) = rec.n_contacts {
        if declared != m {
            return Err(IoError::CountMismatch {
                at: field("n_contacts".into()).into(),
                what: "contacts (n_contacts vs the contact list)".into(),
                declared,
                found: m,
            });
        }
    }
    let mut warnings = Vec::new();
    let mut cs = ContactStore::new();
    let positions: Vec<Vec2> = rec
        .positions
        .iter()
        .map(|p| Vec2::new(p[0], p[1]))
        .collect();
    let check_pair = |at: Location, c: usize, i: usize, j: usize| -> Result<(), IoError> {
        if i >= n || j >= n || i == j {
            return Err(IoError::BadContact {
                at: at.into(),
                contact: c,
                detail: format!("joins bubbles {i} and {j}: need two different bubbles below {n}"),
            });
        }
        Ok(())
    };
    let check_finite = |at: Location, c: usize, what: &str, v: Real| -> Result<(), IoError> {
        if !v.is_finite() {
            return Err(IoError::BadContact {
                at: at.into(),
                contact: c,
                detail: format!("{what} {v} is not finite"),
            });
        }
        Ok(())
    };
    let check_shift = |at: Location, c: usize, s: [i32; 2]| -> Result<(), IoError> {
        if s.iter().any(|v| v.unsigned_abs() > MAX_IMAGE_SHIFT as u32) {
            return Err(IoError::BadContact {
                at: at.into(),
                contact: c,
                detail: format!(
                    "image shift [{}, {}] is beyond ±{MAX_IMAGE_SHIFT} boxes: a contact joins \
                     two touching bubbles (after wrapping its shift is −1, 0 or 1)",
                    s[0], s[1]
                ),
            });
        }
        Ok(())
    };
    if !rec.contact_details.is_empty() {
        if !rec.contacts.is_empty() && rec.contacts.len() != rec.contact_details.len() {
            return Err(IoError::CountMismatch {
                at: field("contacts".into()).into(),
                what: "contacts (one per entry of contact_details)".into(),
                declared: rec.contact_details.len(),
                found: rec.contacts.len(),
            });
        }
        for (c, d) in rec.contact_details.iter().enumerate() {
            let at = || field(format!("contact_details[{c}]"));
            check_pair(at(), c, d.i, d.j)?;
            check_shift(at(), c, d.shift)?;
            check_finite(at(), c, "force", d.force)?;
            check_finite(at(), c, "x_ij", d.x_ij)?;
            check_finite(at(), c, "x_ji", d.x_ji)?;
            if let Some(&(a, b, f)) = rec.contacts.get(c) {
                let same =
                    (a, b) == (d.i.min(d.j), d.i.max(d.j)) && f.to_bits() == d.force.to_bits();
                if !same {
                    return Err(IoError::BadContact {
                        at: field(format!("contacts[{c}]")).into(),
                        contact: c,
                        detail: format!(
                            "[{a}, {b}, {f}] disagrees with contact_details[{c}] (bubbles {} and \
                             {}, force {})",
                            d.i, d.j, d.force
                        ),
                    });
                }
            }
            cs.push(
                d.i as u32,
                d.j as u32,
                IVec2::new(d.shift[0], d.shift[1]),
                d.force,
            );
            *cs.x_ij.last_mut().unwrap() = d.x_ij;
            *cs.x_ji.last_mut().unwrap() = d.x_ji;
        }
    } else if !rec.contacts.is_empty() {
        let bx_ok = lx.is_finite() && ly.is_finite() && lx > 0.0 && ly > 0.0;
        for (c, &(i, j, f)) in rec.contacts.iter().enumerate() {
            let at = || field(format!("contacts[{c}]"));
            check_pair(at(), c, i, j)?;
            check_finite(at(), c, "force", f)?;
            let shift = if bx_ok {
                let bx = crate::space::PeriodicBox::new(lx, ly).expect("checked");
                bx.min_image_shift(positions[i], positions[j])
            } else {
                IVec2::ZERO
            };
            cs.push(i as u32, j as u32, shift, f);
        }
        warnings.push(format!(
            "{}: no contact_details: the {} contacts were rebuilt from the [i, j, force] list \
             with minimum-image shifts and zero deformations (stale until the next solve)",
            path.display(),
            rec.contacts.len()
        ));
    }
    let bubble_at = (0..n).map(|b| field(format!("bubble {b}"))).collect();
    let loaded = build(
        path,
        Raw {
            lx,
            ly,
            box_at: field("box".into()),
            positions,
            radii: rec.radii.clone(),
            bubble_at,
            contacts: Some(cs),
            warnings,
        },
    )?;
    // Shifts rebuilt by minimum image, or adjusted when the centres were wrapped, can be as
    // extreme as a declared one when a centre lies very far from the box.
    let cs = &loaded.foam.contacts;
    let list = if rec.contact_details.is_empty() {
        "contacts"
    } else {
        "contact_details"
    };
    for (c, s) in cs.shift.iter().enumerate() {
        if s.x.unsigned_abs() > MAX_IMAGE_SHIFT as u32
            || s.y.unsigned_abs() > MAX_IMAGE_SHIFT as u32
        {
            return Err(IoError::BadContact {
                at: field(format!("{list}[{c}]")).into(),
                contact: c,
                detail: format!(
                    "with the centres wrapped into the box its image shift is [{}, {}], beyond \
                     ±{MAX_IMAGE_SHIFT} boxes: bubbles {} and {} are too far apart to touch \
                     (does a centre lie far outside the box?)",
                    s.x, s.y, cs.i[c], cs.j[c]
                ),
            });
        }
    }
    Ok(loaded)
}

// ---------------------------------------------------------------------------------------
// A small JSON tokenizer keeping the raw text of every scalar: numbers are read with the
// correctly rounded std parser, and the writer lays out serde_json's compact output.
// ---------------------------------------------------------------------------------------

enum Tree<'a> {
    /// A scalar as written: number, string (with its quotes), true, false, null.
    Lit(&'a str),
    Arr(Vec<Tree<'a>>),
    Obj(Vec<(&'a str, Tree<'a>)>),
}

struct Parser<'a> {
    s: &'a str,
    i: usize,
}

impl<'a> Parser<'a> {
    fn new(s: &'a str) -> Self {
        Self { s, i: 0 }
    }

    fn parse(mut self) -> Option<Tree<'a>> {
        let t = self.value()?;
        self.ws();
        (self.i == self.s.len()).then_some(t)
    }

    fn peek(&self) -> Option<u8> {
        self.s.as_bytes().get(self.i).copied()
    }

    fn ws(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.i += 1;
        }
    }

    fn expect(&mut self, c: u8) -> Option<()> {
        self.ws();
        (self.peek()? == c).then(|| self.i += 1)
    }

    fn string(&mut self) -> Option<&'a str> {
        self.ws();
        let start = self.i;
        self.expect(b'"')?;
        loop {
            match self.peek()? {
                b'\\' => self.i += 2,
                b'"' => {
                    self.i += 1;
                    return self.s.get(start..self.i);
                }
                _ => self.i += 1,
            }
        }
    }

    fn value(&mut self) -> Option<Tree<'a>> {
        self.ws();
        match self.peek()? {
            b'{' => {
                self.i += 1;
                let mut v = Vec::new();
                self.ws();
                if self.peek()? == b'}' {
                    self.i += 1;
                    return Some(Tree::Obj(v));
                }
                loop {
                    let k = self.string()?;
                    self.expect(b':')?;
                    v.push((k, self.value()?));
                    self.ws();
                    match self.peek()? {
                        b',' => self.i += 1,
                        b'}' => {
                            self.i += 1;
                            return Some(Tree::Obj(v));
                        }
                        _ => return None,
                    }
                }
            }
            b'[' => {
                self.i += 1;
                let mut v = Vec::new();
                self.ws();
                if self.peek()? == b']' {
                    self.i += 1;
                    return Some(Tree::Arr(v));
                }
                loop {
                    v.push(self.value()?);
                    self.ws();
                    match self.peek()? {
                        b',' => self.i += 1,
                        b']' => {
                            self.i += 1;
                            return Some(Tree::Arr(v));
                        }
                        _ => return None,
                    }
                }
            }
            b'"' => self.string().map(Tree::Lit),
            _ => {
                let start = self.i;
                while let Some(c) = self.peek() {
                    if matches!(c, b',' | b']' | b'}' | b' ' | b'\t' | b'\n' | b'\r') {
                        break;
                    }
                    self.i += 1;
                }
                (self.i > start).then(|| Tree::Lit(&self.s[start..self.i]))
            }
        }
    }
}

fn to_value(t: &Tree) -> Result<serde_json::Value, String> {
    use serde_json::{Number, Value};
    Ok(match t {
        Tree::Lit(s) => match s.as_bytes()[0] {
            b'n' => Value::Null,
            b't' => Value::Bool(true),
            b'f' => Value::Bool(false),
            b'"' => Value::String(serde_json::from_str(s).map_err(|e| e.to_string())?),
            _ => {
                let float = || {
                    s.parse::<f64>()
                        .ok()
                        .and_then(Number::from_f64)
                        .ok_or_else(|| format!("bad number {s}"))
                };
                if s.contains(['.', 'e', 'E']) {
                    Value::Number(float()?)
                } else if let Ok(u) = s.parse::<u64>() {
                    Value::Number(u.into())
                } else if let Ok(i) = s.parse::<i64>() {
                    Value::Number(i.into())
                } else {
                    Value::Number(float()?)
                }
            }
        },
        Tree::Arr(v) => Value::Array(v.iter().map(to_value).collect::<Result<_, _>>()?),
        Tree::Obj(v) => {
            let mut m = serde_json::Map::new();
            for (k, x) in v {
                let k: String = serde_json::from_str(k).map_err(|e| e.to_string())?;
                m.insert(k, to_value(x)?);
            }
            Value::Object(m)
        }
    })
}

const WIDTH: usize = 100;

fn compact(t: &Tree, out: &mut String) {
    match t {
        Tree::Lit(s) => out.push_str(s),
        Tree::Arr(v) => {
            out.push('[');
            for (k, x) in v.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                compact(x, out);
            }
            out.push(']');
        }
        Tree::Obj(v) => {
            out.push('{');
            for (k, (key, x)) in v.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                out.push_str(key);
                out.push_str(": ");
                compact(x, out);
            }
            out.push('}');
        }
    }
}

fn depth(t: &Tree) -> usize {
    match t {
        Tree::Lit(_) => 0,
        Tree::Arr(v) => 1 + v.iter().map(depth).max().unwrap_or(0),
        Tree::Obj(v) => 1 + v.iter().map(|(_, x)| depth(x)).max().unwrap_or(0),
    }
}

/// Lay out `t` starting at column `col` with block indent `indent`: a value that fits the
/// line (or a small record inside a list) stays on one line; lists of scalars are packed.
fn pretty(t: &Tree, indent: usize, col: usize, in_array: bool, out: &mut String) {
    let mut one = String::new();
    compact(t, &mut one);
    if matches!(t, Tree::Lit(_)) || col + one.len() <= WIDTH || (in_array && depth(t) <= 2) {
        out.push_str(&one);
        return;
    }
    let pad = " ".repeat(indent + 2);
    match t {
        Tree::Lit(_) => unreachable!(),
        Tree::Arr(v) if v.iter().all(|x| matches!(x, Tree::Lit(_))) => {
            out.push_str("[\n");
            out.push_str(&pad);
            let mut c = indent + 2;
            for (k, x) in v.iter().enumerate() {
                let Tree::Lit(s) = x else { unreachable!() };
                let last = k + 1 == v.len();
                let len = s.len() + usize::from(!last);
                if c > indent + 2 && c + 1 + len > WIDTH {
                    out.push('\n');
                    out.push_str(&pad);
                    c = indent + 2;
                } else if c > indent + 2 {
                    out.push(' ');
                    c += 1;
                }
                out.push_str(s);
                if !last {
                    out.push(',');
                }
                c += len;
            }
            out.push('\n');
            out.push_str(&" ".repeat(indent));
            out.push(']');
        }
        Tree::Arr(v) => {
            out.push_str("[\n");
            for (k, x) in v.iter().enumerate() {
                out.push_str(&pad);
                pretty(x, indent + 2, indent + 2, true, out);
                if k + 1 < v.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            out.push_str(&" ".repeat(indent));
            out.push(']');
        }
        Tree::Obj(v) => {
            out.push_str("{\n");
            for (k, (key, x)) in v.iter().enumerate() {
                out.push_str(&pad);
                out.push_str(key);
                out.push_str(": ");
                pretty(x, indent + 2, indent + 4 + key.len(), false, out);
                if k + 1 < v.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            out.push_str(&" ".repeat(indent));
            out.push('}');
        }
    }
}
