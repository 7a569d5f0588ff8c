//! The inputs of `freexo angles` as the library sees them: which files the stage reads, how
//! one is read, which marker roles a recording needs, and the computation over a whole study
//! (grouped by role map, then by subject and session inside [`compute`]). The command
//! (`freexo_pipeline::commands::angles`) and the Python binding (`freexo.angles`) both call
//! [`compute_inputs`].

use super::{AnglesOptions, AnglesTable, MarkerRoles, compute};
use crate::{Error, Result};
use freexo_core::human::Side;
use freexo_io::Recording;
use freexo_io::presets::Preset;
use freexo_io::sniff::ReadOptions;
use std::path::{Path, PathBuf};

/// True for inputs the stage reads: marker Parquet files (not `*.angles.parquet`,
/// `*.analog.parquet`, `*.truth.parquet`) and mocap files recognised by content.
pub fn accept(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if name.ends_with(".parquet") {
        return !(name.ends_with(".angles.parquet")
            || name.ends_with(".analog.parquet")
            || name.ends_with(".truth.parquet"));
    }
    freexo_io::convert::looks_like_mocap(path)
}

/// Reads one input: marker Parquet through [`freexo_io::parquet_io::read_markers`] (already
/// converted: `opts` do not apply), anything else through [`freexo_io::sniff::read_with`].
pub fn read_input(path: &Path, opts: &ReadOptions) -> Result<Recording> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
    {
        freexo_io::parquet_io::read_markers(path)
    } else {
        freexo_io::sniff::read_with(path, opts)
    }
}

/// The role map for one recording: the given preset, else ISB, else Plug-in Gait when the
/// recording has CLAV and no IJ.
pub fn roles_for(rec: &Recording, preset: Option<&Preset>, side: Side) -> MarkerRoles {
    if let Some(p) = preset {
        return MarkerRoles::from_preset(p, side);
    }
    let has = |l: &str| rec.labels.iter().any(|x| x == l);
    let name = if !has("IJ") && has("CLAV") {
        freexo_io::presets::PLUG_IN_GAIT_UPPER
    } else {
        freexo_io::presets::ISB
    };
    Preset::builtin(name)
        .map(|p| MarkerRoles::from_preset(&p, side))
        .unwrap_or_else(|| MarkerRoles::isb(side))
}

/// The stem of an input's angles file `<stem>.angles.parquet`: the file name without
/// `.parquet` for a marker Parquet file, else without its extension.
pub fn output_stem(input: &Path) -> String {
    let name = input
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    name.strip_suffix(".parquet")
        .or_else(|| Path::new(&name).file_stem().and_then(|s| s.to_str()))
        .unwrap_or(&name)
        .to_string()
}

/// Angles of every input, in input order: one result per `(path, recording)` (a read error
/// is passed through as that input's result). Recordings needing the same role map
/// ([`roles_for`] with `preset` and `base.side`) are computed together by [`compute`]
/// (`Oc` once per subject and session); `base` holds every other setting (its `roles` are
/// replaced per recording).
pub fn compute_inputs(
    inputs: Vec<(PathBuf, Result<Recording>)>,
    preset: Option<&Preset>,
    base: &AnglesOptions,
) -> Vec<Result<AnglesTable>> {
    let side = base.side;
    let mut results: Vec<Option<Result<AnglesTable>>> = (0..inputs.len()).map(|_| None).collect();
    let mut by_roles: Vec<(MarkerRoles, Vec<usize>)> = Vec::new();
    // Sessions are computed with their trials in path order, whatever order the inputs came
    // in (a command line, an engine's partition): the pooled fits (Oc, GH pivot) sum in one
    // order, so the angles are bit-for-bit the same for every caller.
    let mut order: Vec<usize> = (0..inputs.len()).collect();
    order.sort_by(|&a, &b| inputs[a].0.cmp(&inputs[b].0));
    for i in order {
        if let Ok(rec) = &inputs[i].1 {
            let roles = roles_for(rec, preset, side);
            match by_roles.iter_mut().find(|(m, _)| *m == roles) {
                Some((_, v)) => v.push(i),
                None => by_roles.push((roles, vec![i])),
            }
        }
    }
    let mut recs: Vec<Option<(PathBuf, Result<Recording>)>> =
        inputs.into_iter().map(Some).collect();
    for (roles, idx) in by_roles {
        let opts = AnglesOptions {
            roles,
            ..base.clone()
        };
        let batch_in: Vec<(PathBuf, Recording)> = idx
            .iter()
            .filter_map(|&i| match recs[i].take() {
                Some((p, Ok(r))) => Some((p, r)),
                _ => None,
            })
            .collect();
        for (k, res) in compute(&batch_in, &opts).into_iter().enumerate() {
            results[idx[k]] = Some(res);
        }
    }
    results
        .into_iter()
        .zip(recs)
        .map(|(res, rec)| match (res, rec) {
            (Some(r), _) => r,
            (None, Some((_, Err(e)))) => Err(e),
            (None, rec) => Err(Error::NoUsableFrames {
                path: rec.map(|(p, _)| p).unwrap_or_default(),
                frames: 0,
                reason: "not processed".into(),
            }),
        })
        .collect()
}
