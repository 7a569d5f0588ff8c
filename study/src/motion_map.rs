//! Motions named by the user: a map from trial-name patterns to motion names
//! (`--motion-map 'boire=reach_to_mouth,tete=touch_head'`, or a TOML / JSON sidecar file).
//!
//! A pattern matches a trial name (the file stem, e.g. `F0_boire_05`) when the name contains it,
//! case-insensitively; `*` in a pattern matches any run of characters (`F0_*_05`). When several
//! patterns match, the **longest** pattern wins, and between equally long ones the first given;
//! so the result does not depend on the order a TOML table happens to be stored in.
//!
//! Motion names: the paper's four motions are canonical — `reach_to_mouth`, `clean_table`,
//! `touch_head`, `arm_cycling` ([`MOTIONS`]) — and spellings that
//! differ only in case, spaces or hyphens (`Reach-to-mouth`) are written canonically. Any
//! other name (`brush_teeth`) is kept as given.
//!
//! Sidecar files: TOML with a `[motions]` table (or top-level keys), or a JSON object, both
//! `pattern = "motion"`:
//!
//! ```toml
//! [motions]
//! boire = "reach_to_mouth"
//! tete = "touch_head"
//! ```
//!
//! `freexo angles --motion-map` records the motion of each trial in the angles metadata
//! (`motion`, `motion_source`), and `freexo train`, `evaluate` and `demo` read it from there;
//! given to those commands, the map overrides what the files say.

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The paper's four ADL motions, as named in file names and tables (the canonical names).
pub const MOTIONS: [&str; 4] = ["reach_to_mouth", "clean_table", "touch_head", "arm_cycling"];

/// Pattern → motion rules (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct MotionMap {
    /// `(pattern, motion)` in the order given; patterns lower-cased.
    pub rules: Vec<(String, String)>,
    /// Where the map came from (`--motion-map '…'` or the sidecar's path), for metadata.
    pub origin: String,
}

/// The canonical spelling of a motion name: one of the paper's four motions when the name
/// equals it up to case, spaces and hyphens; else the name unchanged (trimmed).
pub fn canonical_motion(name: &str) -> String {
    let t = name.trim();
    let norm = t.to_ascii_lowercase().replace([' ', '-'], "_");
    MOTIONS
        .iter()
        .find(|m| **m == norm)
        .map_or_else(|| t.to_string(), |m| m.to_string())
}

/// True when `name` contains `pattern` (lower-case, `*` = any run of characters),
/// case-insensitively.
fn matches(pattern: &str, name: &str) -> bool {
    let name = name.to_ascii_lowercase();
    let parts: Vec<&str> = pattern.split('*').collect();
    // the first literal part may start anywhere (substring semantics), each next part after it
    let mut pos = 0;
    for p in parts {
        if p.is_empty() {
            continue;
        }
        match name[pos..].find(p) {
            Some(i) => pos += i + p.len(),
            None => return false,
        }
    }
    true
}

impl MotionMap {
    fn bad(origin: &str, field: &str, value: &str, reason: &str) -> Error {
        Error::Malformed {
            path: origin.into(),
            field: field.into(),
            value: value.into(),
            reason: reason.into(),
        }
    }

    fn from_pairs(pairs: Vec<(String, String)>, origin: &str, field: &str) -> Result<Self> {
        let mut rules = Vec::new();
        for (p, m) in pairs {
            let p = p.trim().to_ascii_lowercase();
            let m = canonical_motion(&m);
            if p.replace('*', "").is_empty() {
                return Err(Self::bad(
                    origin,
                    field,
                    &p,
                    "a pattern needs at least one character other than *",
                ));
            }
            if m.is_empty() || m.chars().any(char::is_whitespace) {
                return Err(Self::bad(
                    origin,
                    &format!("{field}.{p}"),
                    &m,
                    "a motion name must be non-empty and without spaces (e.g. reach_to_mouth)",
                ));
            }
            if let Some((_, old)) = rules.iter().find(|(q, _)| *q == p) {
                return Err(Self::bad(
                    origin,
                    &format!("{field}.{p}"),
                    &m,
                    &format!("pattern given twice (first as {old})"),
                ));
            }
            rules.push((p, m));
        }
        if rules.is_empty() {
            return Err(Self::bad(
                origin,
                field,
                "",
                "expected at least one pattern=motion pair",
            ));
        }
        Ok(Self {
            rules,
            origin: origin.into(),
        })
    }

    /// Parses the inline form `pattern=motion,pattern=motion,…`.
    pub fn parse_inline(spec: &str) -> Result<Self> {
        let origin = format!("--motion-map '{spec}'");
        let mut pairs = Vec::new();
        for item in spec.split(',').filter(|s| !s.trim().is_empty()) {
            let Some((p, m)) = item.split_once('=') else {
                return Err(Self::bad(
                    "--motion-map",
                    "--motion-map",
                    item,
                    "expected pattern=motion (comma-separated), e.g. boire=reach_to_mouth",
                ));
            };
            pairs.push((p.to_string(), m.to_string()));
        }
        Self::from_pairs(pairs, &origin, "--motion-map")
    }

    /// Loads a sidecar: `.json` (an object of pattern → motion) or TOML (a `[motions]` table,
    /// or top-level keys). Errors name the file and the key.
    pub fn load(path: &Path) -> Result<Self> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        let pairs: Vec<(String, String)> = if is_json {
            let v: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text)
                .map_err(|e| Self::bad(&origin, "json", "", &e.to_string()))?;
            v.into_iter()
                .map(|(k, v)| match v {
                    serde_json::Value::String(s) => Ok((k, s)),
                    o => Err(Self::bad(
                        &origin,
                        &k,
                        &o.to_string(),
                        "expected a motion name (string)",
                    )),
                })
                .collect::<Result<_>>()?
        } else {
            let t: toml::Table = text
                .parse()
                .map_err(|e: toml::de::Error| Self::bad(&origin, "toml", "", &e.to_string()))?;
            let table = match t.get("motions") {
                Some(toml::Value::Table(m)) => m.clone(),
                Some(o) => {
                    return Err(Self::bad(
                        &origin,
                        "motions",
                        &o.to_string(),
                        "expected a table of pattern = \"motion\"",
                    ));
                }
                None => t,
            };
            table
                .into_iter()
                .map(|(k, v)| match v {
                    toml::Value::String(s) => Ok((k, s)),
                    o => Err(Self::bad(
                        &origin,
                        &k,
                        &o.to_string(),
                        "expected a motion name (string)",
                    )),
                })
                .collect::<Result<_>>()?
        };
        Self::from_pairs(pairs, &origin, "motions")
    }

    /// A sidecar file when `spec` names an existing file, else the inline form.
    pub fn from_spec(spec: &str) -> Result<Self> {
        let p = Path::new(spec);
        if !spec.contains('=') && p.is_file() {
            Self::load(p)
        } else {
            Self::parse_inline(spec)
        }
    }

    /// The winning rule for a trial name: `(pattern, motion)`, or `None` when no pattern
    /// matches.
    pub fn rule_for(&self, trial: &str) -> Option<(&str, &str)> {
        let mut best: Option<&(String, String)> = None;
        for r in &self.rules {
            if matches(&r.0, trial) && best.is_none_or(|b| r.0.len() > b.0.len()) {
                best = Some(r);
            }
        }
        best.map(|(p, m)| (p.as_str(), m.as_str()))
    }

    /// The motion of a trial name, or `None` when no pattern matches.
    pub fn motion_for(&self, trial: &str) -> Option<&str> {
        self.rule_for(trial).map(|(_, m)| m)
    }

    /// The map in its inline form (`pattern=motion,…`), for metadata and messages.
    pub fn to_inline(&self) -> String {
        self.rules
            .iter()
            .map(|(p, m)| format!("{p}={m}"))
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// `--motion-map MAP|FILE`, shared by `freexo angles`, `train`, `evaluate` and `demo`.
#[derive(Debug, Clone, Default)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct MotionMapArg {
    /// Motions named by the user: `pattern=motion,…` (e.g. `boire=reach_to_mouth,tete=touch_head`;
    /// a pattern matches trial names containing it, case-insensitively, `*` = anything, the
    /// longest match wins) or a TOML/JSON sidecar file. `angles` records the motion in the
    /// angles metadata; `train`, `evaluate` and `demo` use it over what the files say.
    #[cfg_attr(feature = "cli", arg(long, value_name = "MAP|FILE"))]
    pub motion_map: Option<String>,
}

impl MotionMapArg {
    /// The parsed map, when given.
    pub fn map(&self) -> Result<Option<MotionMap>> {
        self.motion_map
            .as_deref()
            .map(MotionMap::from_spec)
            .transpose()
    }
}

/// `--subject S --session S`, shared by `freexo train` and `evaluate`: which trials of a study
/// to read, by the recordings' own subject and session (the angles metadata).
#[derive(Debug, Clone, Default)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct StudyArg {
    /// Keep only the trials of this subject (the angles metadata's `subject`, e.g. `Martin`).
    #[cfg_attr(feature = "cli", arg(long))]
    pub subject: Option<String>,
    /// Keep only the trials of this session (the angles metadata's `session`, e.g. `f3`).
    #[cfg_attr(feature = "cli", arg(long))]
    pub session: Option<String>,
}

impl StudyArg {
    /// The angles files among `inputs`: files as given, folders searched recursively for
    /// `*.angles.parquet` (sorted), each kept when its `freexo.angles` subject and session match
    /// the filters. Errors: an unreadable file (named), a filter on a file without angles
    /// metadata, or nothing left (the filters named).
    pub fn select(&self, inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
        let mut files = Vec::new();
        for i in inputs {
            if i.is_dir() {
                let mut found: Vec<PathBuf> =
                    freexo_io::batch::discover(std::slice::from_ref(i), |p| {
                        p.to_string_lossy().ends_with(".angles.parquet")
                    })?
                    .into_iter()
                    .map(|f| f.path)
                    .collect();
                found.sort();
                files.extend(found);
            } else {
                files.push(i.clone());
            }
        }
        if self.subject.is_none() && self.session.is_none() {
            return Ok(files);
        }
        let mut kept = Vec::new();
        for f in files {
            let kv = freexo_io::parquet_io::read_metadata(&f)?;
            let meta: serde_json::Value = kv
                .get("freexo.angles")
                .and_then(|j| serde_json::from_str(j).ok())
                .ok_or_else(|| Error::Malformed {
                    path: f.clone(),
                    field: "freexo.angles".into(),
                    value: "missing".into(),
                    reason:
                        "--subject / --session need the angles metadata (`freexo angles` output)"
                            .into(),
                })?;
            let is = |key: &str, want: &Option<String>| {
                want.as_deref()
                    .is_none_or(|w| meta[key].as_str() == Some(w))
            };
            if is("subject", &self.subject) && is("session", &self.session) {
                kept.push(f);
            }
        }
        if kept.is_empty() {
            return Err(Error::Malformed {
                path: inputs.first().cloned().unwrap_or_default(),
                field: "--subject / --session".into(),
                value: format!(
                    "{} / {}",
                    self.subject.as_deref().unwrap_or("any"),
                    self.session.as_deref().unwrap_or("any")
                ),
                reason: "no angles file of the inputs has that subject and session".into(),
            });
        }
        Ok(kept)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longest_pattern_wins_and_names_are_canonical() {
        let m = MotionMap::parse_inline(
            "boire=Reach-to-mouth, tete=touch head,F3_tete=x,dents=brush_teeth",
        )
        .unwrap();
        assert_eq!(m.motion_for("F0_boire_05"), Some("reach_to_mouth"));
        assert_eq!(m.motion_for("F0_TETE_05"), Some("touch_head"));
        assert_eq!(m.motion_for("F3_tete_01"), Some("x"), "longer pattern wins");
        assert_eq!(m.motion_for("F0_dents_05"), Some("brush_teeth"));
        assert_eq!(m.motion_for("F0_aisselle_05"), None);
        let g = MotionMap::parse_inline("f0_*_05=s1").unwrap();
        assert_eq!(g.motion_for("F0_boire_05"), Some("s1"));
        assert_eq!(g.motion_for("F3_boire_01"), None);
    }

    #[test]
    fn bad_specs_name_the_field() {
        let e = MotionMap::parse_inline("boire").unwrap_err().to_string();
        assert!(e.contains("pattern=motion"), "{e}");
        let e = MotionMap::parse_inline("a=x,a=y").unwrap_err().to_string();
        assert!(e.contains("twice"), "{e}");
        let e = MotionMap::parse_inline("*=x").unwrap_err().to_string();
        assert!(e.contains("other than *"), "{e}");
        let e = MotionMap::parse_inline("a=two words")
            .unwrap_err()
            .to_string();
        assert!(e.contains("--motion-map.a"), "{e}");
    }

    #[test]
    fn sidecars_toml_and_json() {
        let d = tempfile::tempdir().unwrap();
        let t = d.path().join("m.toml");
        std::fs::write(
            &t,
            "[motions]\nboire = \"reach_to_mouth\"\ntete = \"touch_head\"\n",
        )
        .unwrap();
        let m = MotionMap::from_spec(t.to_str().unwrap()).unwrap();
        assert_eq!(m.motion_for("F3_tete_01"), Some("touch_head"));
        let j = d.path().join("m.json");
        std::fs::write(&j, r#"{"boire": "reach_to_mouth", "dessiner": 3}"#).unwrap();
        let e = MotionMap::from_spec(j.to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.json") && e.contains("dessiner"), "{e}");
    }
}
