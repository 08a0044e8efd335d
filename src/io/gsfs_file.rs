//! The stored GSFS (JSON) of docs/formats.md:
//! `{"version": 1, "torque_scale": s, "a": [[6 floats], ...], "b": [...],
//!   "equalities": {"a": [...], "b": [...]}, "vertices": n}` — unit rows acting on the scaled
//! wrench `[n/s; f]`. A cone (resting contacts) is the GSFS whose offsets are all exactly 0.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::InputError;
use crate::grasp::{Gsfs, GsfsKind};

/// Version of the stored layout.
pub const GSFS_VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Equalities {
    a: Vec<[f64; 6]>,
    b: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GsfsFile {
    version: u32,
    torque_scale: f64,
    a: Vec<[f64; 6]>,
    b: Vec<f64>,
    equalities: Equalities,
    vertices: usize,
}

/// The JSON text of a GSFS (an error only if serde_json fails, which it does not for these
/// plain numbers; the caller reports it rather than writing an empty file).
pub fn gsfs_json(g: &Gsfs) -> Result<String, serde_json::Error> {
    let (ea, eb) = g.equalities();
    let f = GsfsFile {
        version: GSFS_VERSION,
        torque_scale: g.torque_scale(),
        a: g.rows().map(|(a, _)| a).collect(),
        b: g.rows().map(|(_, b)| b).collect(),
        equalities: Equalities {
            a: ea.to_vec(),
            b: eb.to_vec(),
        },
        vertices: g.vertices(),
    };
    serde_json::to_string_pretty(&f)
}

/// Reads and validates a stored GSFS.
pub fn read_gsfs(path: &Path) -> Result<Gsfs, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::file(path, format!("cannot read GSFS file: {e}")))?;
    parse_gsfs(&text, path)
}

/// Parses and validates GSFS JSON text; `path` names the file in errors.
pub fn parse_gsfs(text: &str, path: &Path) -> Result<Gsfs, InputError> {
    let f: GsfsFile =
        serde_json::from_str(text).map_err(|e| InputError::at(path, e.line(), e.to_string()))?;
    if f.version != GSFS_VERSION {
        return Err(InputError::field(
            path,
            None,
            "version",
            format!("expected {GSFS_VERSION}, found {}", f.version),
        ));
    }
    if !(f.torque_scale.is_finite() && f.torque_scale > 0.0) {
        return Err(InputError::field(
            path,
            None,
            "torque_scale",
            format!("expected a positive length in m, found {}", f.torque_scale),
        ));
    }
    for (what, a, b) in [
        ("a", &f.a, &f.b),
        ("equalities.a", &f.equalities.a, &f.equalities.b),
    ] {
        if a.len() != b.len() {
            return Err(InputError::field(
                path,
                None,
                what,
                format!("{} rows but {} offsets", a.len(), b.len()),
            ));
        }
        for (k, (row, off)) in a.iter().zip(b.iter()).enumerate() {
            let n = row.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !row
                .iter()
                .chain(std::iter::once(off))
                .all(|x| x.is_finite())
                || (n - 1.0).abs() > 1e-9
            {
                return Err(InputError::field(
                    path,
                    None,
                    format!("{what}[{k}]"),
                    format!("expected a finite unit-norm row, found norm {n}"),
                ));
            }
        }
    }
    let cone = f.b.iter().chain(&f.equalities.b).all(|&x| x == 0.0);
    let kind = if cone {
        GsfsKind::Cone
    } else {
        GsfsKind::Polytope
    };
    Ok(Gsfs::from_rows(
        kind,
        f.torque_scale,
        &f.a,
        &f.b,
        &f.equalities.a,
        &f.equalities.b,
        f.vertices,
    ))
}
