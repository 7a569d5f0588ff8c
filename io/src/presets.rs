//! Marker presets: named maps from an anatomical **role** (what a later stage needs, e.g. the
//! thorax landmark `IJ`) to the **label** a recording uses for it.
//!
//! A preset is a TOML file (built-ins in `io/presets/`):
//!
//! ```toml
//! name = "my_lab"
//! description = "ISB landmarks with our lab's labels"
//! [roles]
//! IJ = "STER"             # one label
//! EL = ["EL", "LE"]       # or candidates: the first one present in the recording is used
//! ```
//!
//! Built-ins: [`ISB`] (`isb`: IJ PX C7 T8 SC AC GH EL EM RS US TS AI AA PC),
//! [`PLUG_IN_GAIT_UPPER`] (`plug_in_gait_upper`: CLAV STRN C7 T10 RBAK, L/R SHO UPA ELB FRM
//! WRA WRB FIN) and [`S2M_SHOULDER`] (`s2m_shoulder`: the S2M / Wu shoulder set, ISB roles
//! → S2M labels, T10 standing in for T8; it picks `gh = "pivot-scapula"`, see the file).
//! A preset may name the GH method it prefers (`gh = "pivot-scapula"`, `gh_reason = "…"`),
//! used when `--gh` is not given and the recording has the markers for it. `freexo convert --markers NAME|FILE` resolves the preset against each
//! recording and records the result ([`ResolvedPreset`]) in the Parquet metadata
//! (`freexo.preset`), where the angles stage reads it.

use crate::{Error, Recording, Result};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// Name of the built-in ISB landmark preset.
pub const ISB: &str = "isb";
/// Name of the built-in Vicon Plug-in Gait upper-body preset.
pub const PLUG_IN_GAIT_UPPER: &str = "plug_in_gait_upper";
/// Name of the built-in S2M / Wu shoulder preset (the markers of the S2M bioMod models,
/// e.g. the bioptim_exo recordings: MAN XYP C7 T10, CLAV_SC CLAV_AC, SCAP_AA SCAP_TS SCAP_IA,
/// EPI_lat EPI_med, RADIUS ULNA).
pub const S2M_SHOULDER: &str = "s2m_shoulder";

const BUILTIN: [(&str, &str); 3] = [
    (ISB, include_str!("../presets/isb.toml")),
    (
        PLUG_IN_GAIT_UPPER,
        include_str!("../presets/plug_in_gait_upper.toml"),
    ),
    (S2M_SHOULDER, include_str!("../presets/s2m_shoulder.toml")),
];

#[derive(Deserialize)]
#[serde(untagged)]
enum Labels {
    One(String),
    Many(Vec<String>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PresetFile {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    gh: Option<String>,
    #[serde(default)]
    gh_reason: Option<String>,
    roles: BTreeMap<String, Labels>,
}

/// A marker preset: role → candidate labels (first present wins).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Preset {
    /// Preset name.
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Role → candidate labels, in preference order (never empty).
    pub roles: BTreeMap<String, Vec<String>>,
    /// The GH method the preset picks when `--gh` is not given (a `--gh` value such as
    /// `pivot-scapula`), used when the recording has the markers it needs.
    pub gh: Option<String>,
    /// Why the preset picks [`Preset::gh`] (written to the angles metadata, `methods.gh_choice`).
    pub gh_reason: Option<String>,
}

/// A preset resolved against one recording; stored as JSON under `freexo.preset`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ResolvedPreset {
    /// Preset name.
    pub name: String,
    /// Role → the label found in the recording.
    pub roles: BTreeMap<String, String>,
    /// Roles none of whose candidate labels is in the recording.
    pub missing: Vec<String>,
}

impl ResolvedPreset {
    /// The recording's label for a role, when present.
    pub fn label(&self, role: &str) -> Option<&str> {
        self.roles.get(role).map(String::as_str)
    }

    /// Reads the resolved preset back from a marker file's key-value metadata; `None` when
    /// the file was converted without a preset or the entry does not parse.
    pub fn from_metadata(meta: &HashMap<String, String>) -> Option<Self> {
        serde_json::from_str(meta.get(crate::schema::keys::PRESET)?).ok()
    }
}

impl Preset {
    /// The names of the built-in presets.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// A built-in preset by name (`isb`, `plug_in_gait_upper`, `s2m_shoulder`).
    pub fn builtin(name: &str) -> Option<Self> {
        let (_, text) = BUILTIN.iter().find(|(n, _)| *n == name)?;
        Self::from_toml(text, Path::new(name)).ok()
    }

    /// Parses a preset TOML; `origin` names the file in errors.
    pub fn from_toml(text: &str, origin: &Path) -> Result<Self> {
        let bad = |field: &str, value: String, reason: String| Error::Malformed {
            path: origin.to_path_buf(),
            field: field.into(),
            value,
            reason,
        };
        let file: PresetFile =
            toml::from_str(text).map_err(|e| bad("toml", String::new(), e.to_string()))?;
        if file.roles.is_empty() {
            return Err(bad(
                "roles",
                "{}".into(),
                "a preset needs at least one role".into(),
            ));
        }
        let mut roles = BTreeMap::new();
        for (role, labels) in file.roles {
            let list = match labels {
                Labels::One(l) => vec![l],
                Labels::Many(v) => v,
            };
            let list: Vec<String> = list.into_iter().filter(|l| !l.trim().is_empty()).collect();
            if list.is_empty() {
                return Err(bad(
                    &format!("roles.{role}"),
                    "[]".into(),
                    "expected a label or a non-empty list of labels".into(),
                ));
            }
            roles.insert(role, list);
        }
        Ok(Self {
            name: file.name,
            description: file.description,
            roles,
            gh: file.gh,
            gh_reason: file.gh_reason,
        })
    }

    /// Loads a preset TOML file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// A built-in name, or else a path to a TOML file.
    pub fn from_spec(spec: &str) -> Result<Self> {
        match Self::builtin(spec) {
            Some(p) => Ok(p),
            None if Path::new(spec).exists() => Self::load(Path::new(spec)),
            None => Err(Error::Malformed {
                path: spec.into(),
                field: "--markers".into(),
                value: spec.into(),
                reason: format!(
                    "neither a built-in preset ({}) nor an existing TOML file",
                    Self::builtin_names().join(", ")
                ),
            }),
        }
    }

    /// Resolves each role to the first candidate label present in `rec` (exact match, then
    /// case-insensitive).
    ///
    /// Errors: [`Error::AmbiguousMarker`] naming `path`, the role and both points when the
    /// label found was carried by more than one point of the source
    /// ([`Recording::duplicated_points`]).
    pub fn resolve(&self, rec: &Recording, path: &Path) -> Result<ResolvedPreset> {
        let mut roles = BTreeMap::new();
        let mut missing = Vec::new();
        for (role, candidates) in &self.roles {
            let found = candidates
                .iter()
                .find_map(|c| rec.labels.iter().find(|l| *l == c))
                .or_else(|| {
                    candidates
                        .iter()
                        .find_map(|c| rec.labels.iter().find(|l| l.eq_ignore_ascii_case(c)))
                });
            match found {
                Some(l) => {
                    rec.check_unambiguous(role, l, path)?;
                    roles.insert(role.clone(), l.clone());
                }
                None => missing.push(role.clone()),
            }
        }
        Ok(ResolvedPreset {
            name: self.name.clone(),
            roles,
            missing,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_parse_with_their_roles() {
        let isb = Preset::builtin(ISB).unwrap();
        for r in [
            "IJ", "PX", "C7", "T8", "SC", "AC", "GH", "EL", "EM", "RS", "US", "TS", "AI", "AA",
            "PC",
        ] {
            assert!(isb.roles.contains_key(r), "ISB lacks {r}");
        }
        let pig = Preset::builtin(PLUG_IN_GAIT_UPPER).unwrap();
        for r in [
            "CLAV", "STRN", "C7", "T10", "RSHO", "RELB", "RWRA", "RWRB", "RFIN",
        ] {
            assert!(pig.roles.contains_key(r), "PiG lacks {r}");
        }
    }

    #[test]
    fn bad_toml_names_the_file() {
        let e = Preset::from_toml("name = 1", Path::new("lab.toml")).unwrap_err();
        assert!(e.to_string().contains("lab.toml"));
        let e = Preset::from_toml("name = \"x\"\n[roles]\nIJ = []\n", Path::new("lab.toml"))
            .unwrap_err();
        assert!(e.to_string().contains("roles.IJ"), "{e}");
    }
}
