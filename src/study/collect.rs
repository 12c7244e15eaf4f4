//! Ensembles read back — ensemble directories (complete members only) and merged
//! directories — with the checks that make a set of them one ensemble (same settings, no
//! duplicate member, no gap), and [`merge`], which writes them as one merged directory.

use super::ensemble::{
    complete_member_rows, member_dir_name, member_seed, EnsembleSettings, ENSEMBLE_SCHEMA,
};
use super::files::{create_dir, first_difference, read_csv, read_json, write_json};
use super::rows::{deterministic_columns, parse_wall, SweepRow};
use super::sweep::state_name;
use super::StudyError;
use crate::io::{self, fmt_real, CsvTable};
use crate::jamming::SweepPoint;
use std::path::{Path, PathBuf};

/// Schema of `ensemble.json` in a merged directory.
pub const MERGED_SCHEMA: &str = "mwfoam-merged/1";

/// One complete member, read back.
#[derive(Debug, Clone)]
pub struct MemberData {
    /// The member index k.
    pub k: usize,
    /// Its seed.
    pub seed: u64,
    /// The sweep rows, one per φ of the grid (`wall_s` None where unknown).
    pub rows: Vec<SweepRow>,
    /// Contacts (i, j, F) of the final state.
    pub final_contacts: Vec<(usize, usize, f64)>,
    /// The state file drawn for this member (the snapshot, else the final state).
    pub picture: Option<PathBuf>,
    /// Index into [`EnsembleData::sources`].
    pub source: usize,
}

impl MemberData {
    /// The rows as the analysis needs them.
    pub fn points(&self) -> Vec<SweepPoint> {
        self.rows.iter().map(SweepRow::point).collect()
    }
}

/// One input directory.
#[derive(Debug, Clone)]
pub struct Source {
    /// The directory.
    pub dir: PathBuf,
    /// Its schema ([`ENSEMBLE_SCHEMA`] or [`MERGED_SCHEMA`]).
    pub schema: String,
    /// Its shard as recorded (null: none).
    pub shard: serde_json::Value,
    /// Complete members found in it.
    pub members: usize,
}

/// An ensemble read back from one or more directories.
#[derive(Debug, Clone)]
pub struct EnsembleData {
    /// The settings as recorded (JSON).
    pub settings_value: serde_json::Value,
    /// The settings.
    pub settings: EnsembleSettings,
    /// Complete members, by member index.
    pub members: Vec<MemberData>,
    /// The input directories, in the order given.
    pub sources: Vec<Source>,
    /// Members of 0..M found in none of the sources.
    pub missing: Vec<usize>,
}

fn bad(dir: &Path, what: impl std::fmt::Display) -> StudyError {
    StudyError::Invalid(format!("{}: {what}", dir.display()))
}

fn parse_index(s: &str, what: &str, name: &str) -> Result<usize, StudyError> {
    s.parse()
        .map_err(|_| StudyError::Invalid(format!("{what}: {name} {s:?} is not a number")))
}

/// The contacts `[i, j, F]` of a state file (read as plain JSON: only the list is needed).
fn state_contacts(path: &Path) -> Result<Vec<(usize, usize, f64)>, StudyError> {
    let v = read_json(path)?;
    let list = v["contacts"]
        .as_array()
        .ok_or_else(|| bad(path, "no contacts list in the state file"))?;
    list.iter()
        .map(|c| {
            let i = c[0].as_u64();
            let j = c[1].as_u64();
            let f = c[2].as_f64();
            match (i, j, f) {
                (Some(i), Some(j), Some(f)) => Ok((i as usize, j as usize, f)),
                _ => Err(bad(path, format!("contact {c} is not [i, j, force]"))),
            }
        })
        .collect()
}

/// The complete members of an ensemble directory.
fn read_ensemble_dir(
    dir: &Path,
    st: &EnsembleSettings,
    settings: &serde_json::Value,
    source: usize,
) -> Result<Vec<MemberData>, StudyError> {
    let entries = std::fs::read_dir(dir).map_err(|e| bad(dir, format!("cannot list: {e}")))?;
    let mut ks = Vec::new();
    for e in entries {
        let e = e.map_err(|e| bad(dir, format!("cannot list: {e}")))?;
        let name = e.file_name();
        let Some(k) = name
            .to_str()
            .and_then(|n| n.strip_prefix("member_"))
            .and_then(|n| n.parse::<usize>().ok())
        else {
            continue;
        };
        if member_dir_name(k) != name.to_string_lossy() {
            continue;
        }
        if k >= st.members {
            return Err(bad(
                &dir.join(member_dir_name(k)),
                format!(
                    "member {k} lies outside the ensemble of {} members",
                    st.members
                ),
            ));
        }
        ks.push(k);
    }
    ks.sort_unstable();
    let mut out = Vec::new();
    for k in ks {
        let Some(rows) = complete_member_rows(dir, k, st, settings) else {
            continue;
        };
        let mdir = dir.join(member_dir_name(k));
        let final_contacts = state_contacts(&mdir.join("final.json"))?;
        let picture = match st.snapshot_phi {
            Some(p) => Some(mdir.join(state_name(p))),
            None => Some(mdir.join("final.json")),
        };
        out.push(MemberData {
            k,
            seed: member_seed(st.master_seed, k),
            rows,
            final_contacts,
            picture,
            source,
        });
    }
    Ok(out)
}

/// The header of a merged directory's `members.csv`.
fn merged_header() -> Vec<&'static str> {
    let mut h = vec!["member", "seed"];
    h.extend(deterministic_columns());
    h
}

/// The members of a merged directory.
fn read_merged_dir(
    dir: &Path,
    meta: &serde_json::Value,
    st: &EnsembleSettings,
    source: usize,
) -> Result<Vec<MemberData>, StudyError> {
    let path = dir.join("members.csv");
    let t = read_csv(&path)?;
    if t.header != merged_header() {
        return Err(bad(
            &path,
            "columns differ from member, seed and the sweep columns",
        ));
    }
    let what = path.display().to_string();
    let mut members: Vec<MemberData> = Vec::new();
    for r in &t.rows {
        let k: usize = r[0]
            .parse()
            .map_err(|_| bad(&path, format!("member {:?} is not a whole number", r[0])))?;
        if k >= st.members {
            return Err(bad(
                &path,
                format!(
                    "member {k} lies outside the ensemble of {} members",
                    st.members
                ),
            ));
        }
        let row = SweepRow::parse_deterministic(&r[2..], &what)?;
        match members.last_mut() {
            Some(m) if m.k == k => m.rows.push(row),
            _ => {
                if members.iter().any(|m| m.k == k) {
                    return Err(bad(
                        &path,
                        format!("the rows of member {k} are not together"),
                    ));
                }
                members.push(MemberData {
                    k,
                    seed: member_seed(st.master_seed, k),
                    rows: vec![row],
                    final_contacts: Vec::new(),
                    picture: None,
                    source,
                });
            }
        }
    }
    let walls = read_csv(&dir.join("wall_times.csv")).ok();
    let forces = read_csv(&dir.join("final_forces.csv"))?;
    let snapshot_member = meta["snapshot_member"].as_u64().map(|k| k as usize);
    // Where member k sits in `members`.
    let mut index = vec![usize::MAX; st.members];
    for (p, m) in members.iter().enumerate() {
        index[m.k] = p;
    }
    let mut wall_of: Vec<Vec<String>> = vec![Vec::new(); members.len()];
    if let Some(w) = &walls {
        for r in &w.rows {
            if let Some(&p) = r[0].parse::<usize>().ok().and_then(|k| index.get(k)) {
                if p != usize::MAX {
                    wall_of[p].push(r[2].clone());
                }
            }
        }
    }
    for (m, wall) in members.iter_mut().zip(wall_of) {
        if m.rows.len() != st.phis.len() {
            return Err(bad(
                &path,
                format!(
                    "member {} has {} rows, the grid {} φ",
                    m.k,
                    m.rows.len(),
                    st.phis.len()
                ),
            ));
        }
        if wall.len() == m.rows.len() {
            for (row, w) in m.rows.iter_mut().zip(&wall) {
                row.wall_s = parse_wall(w, &what).ok().flatten();
            }
        }
        if snapshot_member == Some(m.k) {
            m.picture = Some(dir.join("snapshot.json"));
        }
    }
    // final_forces.csv: member, i, j, force, rows of one member together.
    let fpath = dir.join("final_forces.csv").display().to_string();
    for r in &forces.rows {
        let k = parse_index(&r[0], &fpath, "member")?;
        let i = parse_index(&r[1], &fpath, "i")?;
        let j = parse_index(&r[2], &fpath, "j")?;
        let f: f64 = r[3]
            .trim()
            .parse()
            .map_err(|_| StudyError::Invalid(format!("{fpath}: {:?} is not a number", r[3])))?;
        match index.get(k) {
            Some(&p) if p != usize::MAX => members[p].final_contacts.push((i, j, f)),
            _ => {
                return Err(StudyError::Invalid(format!(
                    "{fpath}: forces of member {k}, which has no rows in members.csv"
                )))
            }
        }
    }
    Ok(members)
}

/// Read the directories (ensemble or merged) as one ensemble. Refuses mixed settings,
/// duplicate members and (unless `allow_gaps`) missing members, each with one sentence
/// naming the problem.
pub fn load(inputs: &[PathBuf], allow_gaps: bool) -> Result<EnsembleData, StudyError> {
    let mut first: Option<(serde_json::Value, EnsembleSettings, PathBuf)> = None;
    let mut sources = Vec::new();
    let mut members: Vec<MemberData> = Vec::new();
    for (s, dir) in inputs.iter().enumerate() {
        let meta_path = dir.join("ensemble.json");
        if !meta_path.is_file() {
            return Err(bad(
                dir,
                "not an ensemble directory (no ensemble.json; make one with `mwfoam ensemble`)",
            ));
        }
        let meta = read_json(&meta_path)?;
        let schema = meta["schema"].as_str().unwrap_or("").to_string();
        if schema != ENSEMBLE_SCHEMA && schema != MERGED_SCHEMA {
            return Err(bad(
                &meta_path,
                format!(
                    "schema {:?} is neither {ENSEMBLE_SCHEMA} nor {MERGED_SCHEMA}",
                    meta["schema"]
                ),
            ));
        }
        let value = meta["settings"].clone();
        let st = EnsembleSettings::from_value(&value, &meta_path.display().to_string())?;
        match &first {
            None => first = Some((value.clone(), st.clone(), dir.clone())),
            Some((first_value, _, first_dir)) => {
                if let Some(d) = first_difference(first_value, &value) {
                    return Err(StudyError::Invalid(format!(
                        "mixed settings: {} and {} differ in {d}; only runs of one ensemble can \
                         be joined",
                        first_dir.display(),
                        dir.display()
                    )));
                }
            }
        }
        let found = if schema == ENSEMBLE_SCHEMA {
            read_ensemble_dir(dir, &st, &value, s)?
        } else {
            read_merged_dir(dir, &meta, &st, s)?
        };
        sources.push(Source {
            dir: dir.clone(),
            schema,
            shard: meta["shard"].clone(),
            members: found.len(),
        });
        for m in found {
            if let Some(other) = members.iter().find(|x| x.k == m.k) {
                return Err(StudyError::Invalid(format!(
                    "duplicate member: member {} is in both {} and {}; give each member once",
                    m.k,
                    sources[other.source].dir.display(),
                    dir.display()
                )));
            }
            members.push(m);
        }
    }
    let (settings_value, settings, _) = first.ok_or_else(|| {
        StudyError::Invalid("no ensemble directory given: nothing to read".into())
    })?;
    members.sort_by_key(|m| m.k);
    let missing: Vec<usize> = (0..settings.members)
        .filter(|k| members.binary_search_by_key(k, |m| m.k).is_err())
        .collect();
    let names: Vec<String> = inputs.iter().map(|d| d.display().to_string()).collect();
    if members.is_empty() {
        return Err(StudyError::Invalid(format!(
            "no complete member in {} (a member is complete once its sweep.csv lists every step)",
            names.join(", ")
        )));
    }
    if !missing.is_empty() && !allow_gaps {
        let list: Vec<String> = missing.iter().take(8).map(|k| k.to_string()).collect();
        return Err(StudyError::Invalid(format!(
            "gap: {} of {} members missing (not complete in {}): member {}{}",
            missing.len(),
            settings.members,
            names.join(", "),
            list.join(", "),
            if missing.len() > 8 { ", …" } else { "" }
        )));
    }
    Ok(EnsembleData {
        settings_value,
        settings,
        members,
        sources,
        missing,
    })
}

impl EnsembleData {
    /// The member whose state is drawn: the lowest-numbered one with a picture file.
    pub fn picture_member(&self) -> Option<&MemberData> {
        self.members
            .iter()
            .find(|m| m.picture.as_ref().is_some_and(|p| p.is_file()))
    }
}

/// Whether two paths name the same directory (after resolving, when they exist).
pub fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Join the ensemble directories `inputs` (shards, earlier merges: every member once, none
/// missing) into the merged directory `out`: `members.csv` (member, seed and the sweep
/// columns without wall_s), `wall_times.csv`, `final_forces.csv`, `snapshot.json` (the
/// state drawn) and `ensemble.json` (recording `command`, what ran the merge). Returns the
/// ensemble as read, for the analysis.
pub fn merge(inputs: &[PathBuf], out: &Path, command: &str) -> Result<EnsembleData, StudyError> {
    for d in inputs {
        if same_dir(d, out) {
            return Err(StudyError::Invalid(format!(
                "-o {}: is one of the inputs; merge into a new directory",
                out.display()
            )));
        }
    }
    let data = load(inputs, false)?;
    create_dir(out)?;
    let mut table = CsvTable::new(&merged_header());
    let mut walls = CsvTable::new(&["member", "phi", "wall_s"]);
    let mut forces = CsvTable::new(&["member", "i", "j", "force"]);
    for m in &data.members {
        for r in &m.rows {
            let mut row = vec![m.k.to_string(), m.seed.to_string()];
            row.extend(r.deterministic_fields());
            table.push(&row);
            walls.push(&[m.k.to_string(), fmt_real(r.phi), r.wall_text()]);
        }
        for &(i, j, f) in &m.final_contacts {
            forces.push(&[m.k.to_string(), i.to_string(), j.to_string(), fmt_real(f)]);
        }
    }
    table.write(&out.join("members.csv"))?;
    walls.write(&out.join("wall_times.csv"))?;
    forces.write(&out.join("final_forces.csv"))?;
    let picture = data.picture_member();
    if let Some(m) = picture {
        let src = m.picture.as_ref().expect("picture member has a file");
        let bytes = std::fs::read(src)
            .map_err(|e| StudyError::Invalid(format!("{}: cannot read: {e}", src.display())))?;
        io::write_atomic(&out.join("snapshot.json"), &bytes)?;
    }
    let meta = serde_json::json!({
        "schema": MERGED_SCHEMA,
        "mwfoam_version": env!("CARGO_PKG_VERSION"),
        "settings": data.settings_value,
        "members": data.members.len(),
        "snapshot_member": picture.map(|m| m.k),
        "sources": data.sources.iter().map(|s| serde_json::json!({
            "dir": s.dir.display().to_string(),
            "schema": s.schema,
            "shard": s.shard,
            "members": s.members,
        })).collect::<Vec<_>>(),
        "command": command,
        "reproduce": data.settings.command(),
        "deterministic": "members.csv, final_forces.csv, snapshot.json and the analysis files \
                          depend only on the settings; wall_times.csv and this file do not",
    });
    write_json(&out.join("ensemble.json"), &meta)?;
    Ok(data)
}
