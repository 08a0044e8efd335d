//! Trajectory files (CSV, header required, uniform time step) of docs/formats.md.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::{Quaternion, Rotation3, Translation3, UnitQuaternion};

use super::{InputError, OutputError};
use crate::robot::{Chain, LimitViolation};
use crate::spatial::Pose;
use crate::trajectory::{
    CartesianTrajectory, DerivativeSource, JointTrajectory, MIN_SAMPLES, Trajectory,
    first_derivative,
};

mod ros;
mod samples;
mod write;

pub use ros::{parse_ros_json, parse_ros_yaml};
use samples::*;
pub use write::{cartesian_csv, joint_csv, mixed_joint_csv, quaternion_wxyz, write_text};

/// How strictly to read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadOptions {
    /// Position, velocity and acceleration limit violations are errors (default) rather
    /// than warnings.
    pub enforce_limits: bool,
    /// The step (s) a joint file with irregular time stamps is resampled to; `None`: its
    /// smallest step.
    pub resample_dt: Option<f64>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            enforce_limits: true,
            resample_dt: None,
        }
    }
}

/// A trajectory read from a file, with the warnings reading it raised.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedTrajectory {
    /// The trajectory.
    pub trajectory: Trajectory,
    /// Human-readable warnings naming file, line and column.
    pub warnings: Vec<String>,
    /// When a joint CSV with irregular time stamps was resampled: its own rows, so that a
    /// writer can keep them where nothing changed ([`mixed_joint_csv`]).
    pub source: Option<SourceRows>,
}

/// The rows of an irregularly timed joint CSV as they were in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceRows {
    /// Time of each row (s).
    pub times: Vec<f64>,
    /// Its line in the file (1-based).
    pub lines: Vec<usize>,
    /// True when the rows give positions, velocities and accelerations (the columns the
    /// guard writes), so that they can stand in a written file beside its own rows.
    pub full_state: bool,
}

/// Time-step uniformity tolerance, as a fraction of the step.
const TIME_TOLERANCE: f64 = 1e-4;
/// Quaternion norm tolerance before normalising.
const UNIT_TOLERANCE: f64 = 1e-3;

/// Reads a joint or Cartesian trajectory file for `chain`.
///
/// - Joint: `t,q1..qN`, optionally followed by `dq1..dqN` and then `ddq1..ddqN` (`N` is the
///   robot's number of joints, 7 for the Panda). Missing derivatives are computed with the
///   finite-difference scheme of [`crate::trajectory`]; given ones are used as given, and a
///   warning names the first sample where they disagree with finite differences of the
///   positions by more than the scheme's own error bound on a jerk-limited trajectory
///   (`dt²·dddq_max` for velocities, `dt·dddq_max` for accelerations).
/// - Cartesian: `t,x,y,z,qw,qx,qy,qz`, the flange pose `W_T_F` (m; Hamilton quaternion,
///   normalised when within 1e-3 of unit norm).
///
/// Reading validates the header, the field count of every row, that every value is a finite
/// number, that time advances by one uniform step (within `1e-4·dt`), and, for joint files,
/// the robot's position, velocity and acceleration limits (errors unless
/// [`ReadOptions::enforce_limits`] is off, then warnings) and jerk limits (warnings; jerks
/// are finite differences of the accelerations). Floats are written with Rust's shortest
/// round-trip representation, so a written file reads back to the same `f64`s.
pub fn read_trajectory(
    path: &Path,
    chain: &Chain,
    opts: ReadOptions,
) -> Result<LoadedTrajectory, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::file(path, format!("cannot read trajectory file: {e}")))?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext.eq_ignore_ascii_case("json") {
        return parse_ros_json(&text, path, chain, opts);
    }
    if ext.eq_ignore_ascii_case("yaml") || ext.eq_ignore_ascii_case("yml") {
        return parse_ros_yaml(&text, path, chain, opts);
    }
    parse_trajectory(&text, path, chain, opts)
}

enum Kind {
    Joint { derivs: usize },
    Cartesian,
}

fn header_kind(path: &Path, names: &[String], dof: usize) -> Result<Kind, InputError> {
    let joint_hint = format!("t,q1..q{dof}[,dq1..dq{dof}[,ddq1..ddq{dof}]]");
    let hint =
        format!("expected a joint header {joint_hint} or a Cartesian header t,x,y,z,qw,qx,qy,qz");
    let col = |i: usize| names.get(i).map(String::as_str);
    match col(0) {
        Some("t") => {}
        Some(other) => {
            return Err(InputError::field(
                path,
                Some(1),
                other,
                format!("first column must be `t`; {hint}"),
            ));
        }
        None => return Err(InputError::at(path, 1, format!("empty header; {hint}"))),
    }
    if col(1) == Some("x") {
        let want = ["t", "x", "y", "z", "qw", "qx", "qy", "qz"];
        for (i, w) in want.iter().enumerate() {
            match col(i) {
                Some(c) if c == *w => {}
                Some(c) => {
                    return Err(InputError::field(
                        path,
                        Some(1),
                        c,
                        format!(
                            "unexpected column, expected `{w}` here (Cartesian header t,x,y,z,qw,qx,qy,qz)"
                        ),
                    ));
                }
                None => {
                    return Err(InputError::field(
                        path,
                        Some(1),
                        *w,
                        "missing column (Cartesian header t,x,y,z,qw,qx,qy,qz)",
                    ));
                }
            }
        }
        if let Some(extra) = col(want.len()) {
            return Err(InputError::field(
                path,
                Some(1),
                extra,
                "unexpected column after qz",
            ));
        }
        return Ok(Kind::Cartesian);
    }
    let mut i = 1;
    let mut derivs = 0;
    for (g, prefix) in ["q", "dq", "ddq"].iter().enumerate() {
        if g > 0 && col(i).is_none() {
            break;
        }
        for j in 1..=dof {
            let w = format!("{prefix}{j}");
            match col(i) {
                Some(c) if c == w => {}
                Some(c) => {
                    return Err(InputError::field(
                        path,
                        Some(1),
                        c,
                        format!("unexpected column, expected `{w}` here; {hint}"),
                    ));
                }
                None => {
                    return Err(InputError::field(
                        path,
                        Some(1),
                        w,
                        format!("missing column; {hint}"),
                    ));
                }
            }
            i += 1;
        }
        derivs = g;
    }
    if let Some(extra) = col(i) {
        return Err(InputError::field(
            path,
            Some(1),
            extra,
            format!("unexpected column; {hint}"),
        ));
    }
    Ok(Kind::Joint { derivs })
}

/// Parses trajectory text; `path` names the file in messages.
pub fn parse_trajectory(
    text: &str,
    path: &Path,
    chain: &Chain,
    opts: ReadOptions,
) -> Result<LoadedTrajectory, InputError> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let names: Vec<String> = rdr
        .headers()
        .map_err(|e| InputError::at(path, 1, format!("cannot read the header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    let dof = chain.dof();
    let kind = header_kind(path, &names, dof)?;

    let width = names.len();
    let mut times = Vec::new();
    let mut lines = Vec::new();
    let mut values: Vec<f64> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize);
            InputError {
                file: Some(path.to_path_buf()),
                line,
                field: None,
                message: format!("malformed CSV: {e}"),
            }
        })?;
        let line = rec.position().map_or(0, |p| p.line() as usize);
        if rec.len() != width {
            return Err(InputError::at(
                path,
                line,
                format!(
                    "expected {width} fields as in the header, found {}",
                    rec.len()
                ),
            ));
        }
        for (field, name) in rec.iter().zip(&names) {
            let v: f64 = field.parse().map_err(|_| {
                InputError::field(
                    path,
                    Some(line),
                    name.clone(),
                    format!("expected a number, found `{field}`"),
                )
            })?;
            if !v.is_finite() {
                return Err(InputError::field(
                    path,
                    Some(line),
                    name.clone(),
                    format!("expected a finite number, found {v}"),
                ));
            }
            if name == "t" {
                times.push(v);
            } else {
                values.push(v);
            }
        }
        lines.push(line);
    }
    samples_to_trajectory(path, chain, opts, kind, times, values, lines)
}
