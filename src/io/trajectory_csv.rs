//! Trajectory files (CSV, header required, uniform time step) of the README's "File formats".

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

/// Parses a ROS `trajectory_msgs/JointTrajectory` exported as JSON: `joint_names` and
/// `points[]` with `positions` and optionally `velocities` and `accelerations` (all points
/// alike), and `time_from_start` as `{sec, nanosec}` (ROS 2), `{secs, nsecs}` (ROS 1) or
/// seconds. Names are mapped to the chain's joints (every joint must be named once; other
/// names are errors); irregular times are resampled as for CSV files. Messages name the
/// field, e.g. `points[3].velocities`.
pub fn parse_ros_json(
    text: &str,
    path: &Path,
    chain: &Chain,
    opts: ReadOptions,
) -> Result<LoadedTrajectory, InputError> {
    let v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| InputError::at(path, e.line(), format!("not JSON: {e}")))?;
    parse_ros_value(&v, path, chain, opts)
}

/// Parses a ROS `trajectory_msgs/JointTrajectory` as YAML — what `ros2 topic echo` (or
/// `rostopic echo`) prints, the first document when there are several — with the fields and
/// rules of [`parse_ros_json`]. The YAML is read by `yaml-rust2`; a syntax error names its
/// line.
pub fn parse_ros_yaml(
    text: &str,
    path: &Path,
    chain: &Chain,
    opts: ReadOptions,
) -> Result<LoadedTrajectory, InputError> {
    let docs = yaml_rust2::YamlLoader::load_from_str(text)
        .map_err(|e| InputError::at(path, e.marker().line(), format!("not YAML: {e}")))?;
    let doc = docs
        .first()
        .ok_or_else(|| InputError::file(path, "the YAML file holds no document"))?;
    parse_ros_value(&yaml_to_json(doc), path, chain, opts)
}

/// A YAML node as the JSON value the ROS reader walks: numbers that do not parse to a
/// finite `f64` (`.nan`, `.inf`) stay strings, so the reader reports them as not numbers.
fn yaml_to_json(y: &yaml_rust2::Yaml) -> serde_json::Value {
    use serde_json::Value;
    use yaml_rust2::Yaml;
    match y {
        Yaml::Real(s) => s
            .parse::<f64>()
            .ok()
            .and_then(serde_json::Number::from_f64)
            .map_or_else(|| Value::String(s.clone()), Value::Number),
        Yaml::Integer(i) => Value::Number((*i).into()),
        Yaml::String(s) => Value::String(s.clone()),
        Yaml::Boolean(b) => Value::Bool(*b),
        Yaml::Array(a) => Value::Array(a.iter().map(yaml_to_json).collect()),
        Yaml::Hash(h) => Value::Object(
            h.iter()
                .map(|(k, v)| {
                    let key = match k {
                        Yaml::String(s) | Yaml::Real(s) => s.clone(),
                        Yaml::Integer(i) => i.to_string(),
                        Yaml::Boolean(b) => b.to_string(),
                        _ => String::new(),
                    };
                    (key, yaml_to_json(v))
                })
                .collect(),
        ),
        Yaml::Alias(_) | Yaml::Null | Yaml::BadValue => Value::Null,
    }
}

/// The ROS `JointTrajectory` reader of [`parse_ros_json`] on a parsed document.
fn parse_ros_value(
    v: &serde_json::Value,
    path: &Path,
    chain: &Chain,
    opts: ReadOptions,
) -> Result<LoadedTrajectory, InputError> {
    let field = |name: &str, msg: String| InputError::field(path, None, name.to_string(), msg);
    let names: Vec<&str> = v
        .get("joint_names")
        .and_then(|n| n.as_array())
        .ok_or_else(|| field("joint_names", "expected an array of joint names".into()))?
        .iter()
        .enumerate()
        .map(|(i, n)| {
            n.as_str().ok_or_else(|| {
                field(
                    &format!("joint_names[{i}]"),
                    format!("expected a name, found {n}"),
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let dof = chain.dof();
    // Column of each chain joint in the message.
    let mut col = Vec::with_capacity(dof);
    for j in chain.joints() {
        let hits: Vec<usize> = names
            .iter()
            .enumerate()
            .filter(|(_, n)| **n == j.name)
            .map(|(i, _)| i)
            .collect();
        match hits.as_slice() {
            [i] => col.push(*i),
            [] => {
                return Err(field(
                    "joint_names",
                    format!(
                        "joint `{}` of {} is missing (found {names:?})",
                        j.name,
                        chain.name()
                    ),
                ));
            }
            _ => {
                return Err(field(
                    "joint_names",
                    format!("joint `{}` is named twice", j.name),
                ));
            }
        }
    }
    if names.len() != dof {
        let extra: Vec<&&str> = names
            .iter()
            .filter(|n| !chain.joints().iter().any(|j| j.name == **n))
            .collect();
        return Err(field(
            "joint_names",
            format!("names {extra:?} are not joints of {}", chain.name()),
        ));
    }
    let points = v
        .get("points")
        .and_then(|p| p.as_array())
        .ok_or_else(|| field("points", "expected an array of points".into()))?;
    let has = |key: &str| {
        points
            .first()
            .and_then(|p| p.get(key))
            .is_some_and(|a| a.as_array().is_some_and(|a| !a.is_empty()))
    };
    let derivs = match (has("velocities"), has("accelerations")) {
        (true, true) => 2,
        (true, false) => 1,
        _ => 0,
    };
    let mut times = Vec::with_capacity(points.len());
    let mut values = Vec::with_capacity(points.len() * dof * (derivs + 1));
    for (i, p) in points.iter().enumerate() {
        let t = p
            .get("time_from_start")
            .ok_or_else(|| field(&format!("points[{i}].time_from_start"), "missing".into()))?;
        let secs = match t {
            serde_json::Value::Number(x) => x.as_f64(),
            serde_json::Value::Object(o) => {
                let get = |k: &str| o.get(k).and_then(|x| x.as_f64());
                match (get("sec").or(get("secs")), get("nanosec").or(get("nsecs"))) {
                    (Some(s), ns) => Some(s + ns.unwrap_or(0.0) * 1e-9),
                    _ => None,
                }
            }
            _ => None,
        }
        .filter(|x| x.is_finite())
        .ok_or_else(|| {
            field(
                &format!("points[{i}].time_from_start"),
                format!("expected {{sec, nanosec}}, {{secs, nsecs}} or seconds, found {t}"),
            )
        })?;
        times.push(secs);
        for key in ["positions", "velocities", "accelerations"]
            .iter()
            .take(derivs + 1)
        {
            let name = format!("points[{i}].{key}");
            let arr = p
                .get(*key)
                .and_then(|a| a.as_array())
                .filter(|a| a.len() == names.len())
                .ok_or_else(|| {
                    field(
                        &name,
                        format!("expected {} numbers (one per joint name)", names.len()),
                    )
                })?;
            for &c in &col {
                let x = arr
                    .get(c)
                    .and_then(|x| x.as_f64())
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        field(
                            &name,
                            format!("expected a finite number for `{}`", names[c]),
                        )
                    })?;
                values.push(x);
            }
        }
    }
    // Points stand in for lines: point i is "line" i + 1, named `points[i]` in messages
    // (so the loaded trajectory's `source` rows are not a CSV's and are dropped below).
    let lines = (1..=points.len()).collect();
    let mut loaded = samples_to_trajectory(
        path,
        chain,
        opts,
        Kind::Joint { derivs },
        times,
        values,
        lines,
    )
    .map_err(|mut e| {
        if let Some(l) = e.line.take() {
            let f = e.field.take().unwrap_or_default();
            e.field = Some(format!("points[{}] {f}", l.saturating_sub(1)));
        }
        e
    })?;
    for w in &mut loaded.warnings {
        *w = w.replace(", line ", ", point ");
    }
    loaded.source = None;
    Ok(loaded)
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

/// The samples of a joint (`q[, dq[, ddq]]` per row, `derivs` derivative groups) or
/// Cartesian file, with their times and source lines, made a trajectory: time checked,
/// resampled when irregular (joint files), derivatives checked against the positions,
/// limits checked.
fn samples_to_trajectory(
    path: &Path,
    chain: &Chain,
    opts: ReadOptions,
    kind: Kind,
    mut times: Vec<f64>,
    mut values: Vec<f64>,
    mut lines: Vec<usize>,
) -> Result<LoadedTrajectory, InputError> {
    let dof = chain.dof();
    let n = times.len();
    if n < MIN_SAMPLES {
        return Err(InputError::file(
            path,
            format!("expected at least {MIN_SAMPLES} samples, found {n}"),
        ));
    }
    // Time: increasing everywhere; uniform, or (joint files) resampled to a uniform grid.
    for w in lines.windows(2).zip(times.windows(2)) {
        let ([_, line], [ta, tb]) = w else { continue };
        if tb <= ta {
            return Err(InputError::field(
                path,
                Some(*line),
                "t",
                format!("time must increase: t = {tb} s after t = {ta} s"),
            ));
        }
    }
    let (t0, step) = (times[0], times[1] - times[0]);
    let irregular = times
        .iter()
        .zip(&lines)
        .enumerate()
        .find(|(i, (t, _))| {
            let expect = t0 + step * *i as f64;
            (**t - expect).abs() > TIME_TOLERANCE * step
        })
        .map(|(i, (&t, &line))| (i, t, line));
    let mut warnings = Vec::new();
    let mut kind = kind;
    let mut source = None;
    if let Some((i, t, line)) = irregular {
        let derivs = match kind {
            Kind::Joint { derivs } => derivs,
            Kind::Cartesian => 0,
        };
        let dt = opts
            .resample_dt
            .unwrap_or_else(|| super::resample::smallest_step(&times));
        if !(dt.is_finite() && dt > 0.0) {
            return Err(InputError::field(
                path,
                None,
                "--dt",
                format!("expected a resampling step > 0 s, found {dt}"),
            ));
        }
        if let Kind::Cartesian = kind {
            let (v, n_out, ls) = resample_cartesian(
                path,
                &times,
                &values,
                &lines,
                dt,
                t0,
                step,
                i,
                t,
                line,
                &mut warnings,
            );
            // Cartesian rows are not kept beside the grid (`source` stays empty).
            lines = ls;
            times = (0..n_out).map(|k| t0 + k as f64 * dt).collect();
            values = v;
        } else {
            let w = dof * (derivs + 1);
            let take = |g: usize| -> Vec<f64> {
                values
                    .chunks_exact(w)
                    .flat_map(|r| r[g * dof..(g + 1) * dof].iter().copied())
                    .collect()
            };
            let (q, dq, ddq) = (
                take(0),
                (derivs >= 1).then(|| take(1)),
                (derivs >= 2).then(|| take(2)),
            );
            let (u, method) = super::resample::resample_joints(
                &times,
                dof,
                &q,
                dq.as_deref(),
                ddq.as_deref(),
                dt,
            );
            let how = match method {
                super::resample::Method::Hermite5 => {
                    "quintic Hermite through the given positions, velocities and accelerations"
                }
                super::resample::Method::Spline if derivs == 1 => {
                    "a C2 cubic spline through the positions (velocities without accelerations are not used)"
                }
                super::resample::Method::Spline => "a C2 cubic spline through the positions",
            };
            warnings.push(format!(
            "{}, line {line}: time stamps are not uniform (t = {t} s where the first step predicts {} s); the trajectory is resampled to dt = {dt} s by {how}: {} samples from {} s to {} s{}",
            path.display(),
            t0 + step * i as f64,
            u.source.len(),
            u.t0,
            u.t0 + (u.source.len() - 1) as f64 * dt,
            if u.dropped_tail > 1e-12 {
                format!(" (the last {} s, less than a step, are left off)", u.dropped_tail)
            } else {
                String::new()
            }
        ));
            source = Some(SourceRows {
                times: times.clone(),
                lines: lines.clone(),
                full_state: derivs == 2,
            });
            let n = u.source.len();
            let mut v = Vec::with_capacity(n * dof * 3);
            for k in 0..n {
                v.extend_from_slice(&u.q[k * dof..(k + 1) * dof]);
                v.extend_from_slice(&u.dq[k * dof..(k + 1) * dof]);
                v.extend_from_slice(&u.ddq[k * dof..(k + 1) * dof]);
            }
            lines = u
                .source
                .iter()
                .map(|&i| lines.get(i).copied().unwrap_or(0))
                .collect();
            times = (0..n).map(|k| u.t0 + k as f64 * dt).collect();
            values = v;
            kind = Kind::Joint { derivs: 2 };
        }
    }
    let n = times.len();
    if n < MIN_SAMPLES {
        return Err(InputError::file(
            path,
            format!("expected at least {MIN_SAMPLES} samples, found {n}"),
        ));
    }
    let t0 = times[0];
    let dt = (times[n - 1] - t0) / (n - 1) as f64;

    let trajectory = match kind {
        Kind::Cartesian => {
            let mut poses = Vec::with_capacity(n);
            for (row, &line) in values.chunks_exact(7).zip(&lines) {
                let q = Quaternion::new(row[3], row[4], row[5], row[6]);
                let norm = q.norm();
                if (norm - 1.0).abs() > UNIT_TOLERANCE {
                    return Err(InputError::field(
                        path,
                        Some(line),
                        "qw",
                        format!("expected a unit quaternion qw,qx,qy,qz, found norm {norm}"),
                    ));
                }
                let r = UnitQuaternion::from_quaternion(q).to_rotation_matrix();
                poses.push(Pose::from_parts(
                    Translation3::new(row[0], row[1], row[2]),
                    r,
                ));
            }
            let c = CartesianTrajectory::new(t0, dt, poses)
                .map_err(|e| InputError::file(path, e.to_string()))?;
            Trajectory::Cartesian(c)
        }
        Kind::Joint { derivs } => {
            let w = dof * (derivs + 1);
            let take = |g: usize| -> Vec<f64> {
                values
                    .chunks_exact(w)
                    .flat_map(|r| r[g * dof..(g + 1) * dof].iter().copied())
                    .collect()
            };
            let q = take(0);
            let dq = (derivs >= 1).then(|| take(1));
            let ddq = (derivs >= 2).then(|| take(2));
            let limits = chain.limits();
            // Consistency of given derivatives with finite differences.
            if let Some(dq) = &dq {
                let fd = first_derivative(&q, dof, dt);
                let tol: Vec<f64> = limits
                    .dddq_max
                    .iter()
                    .map(|&j| if j.is_finite() { dt * dt * j } else { 1e-2 })
                    .collect();
                if let Some(wmsg) = first_disagreement(dq, &fd, &tol, dof, &lines, "dq", "rad/s") {
                    warnings.push(format!("{}: {wmsg}", path.display()));
                }
                if let Some(ddq) = &ddq {
                    let fd2 = first_derivative(dq, dof, dt);
                    let tol: Vec<f64> = limits
                        .dddq_max
                        .iter()
                        .map(|&j| if j.is_finite() { dt * j } else { 1.0 })
                        .collect();
                    if let Some(wmsg) =
                        first_disagreement(ddq, &fd2, &tol, dof, &lines, "ddq", "rad/s²")
                    {
                        warnings.push(format!("{}: {wmsg}", path.display()));
                    }
                }
            }
            let traj = JointTrajectory::new(t0, dt, dof, q, dq, ddq)
                .map_err(|e| InputError::file(path, e.to_string()))?;
            check_limits(&traj, chain, path, &lines, opts, &mut warnings)?;
            Trajectory::Joint(traj)
        }
    };
    Ok(LoadedTrajectory {
        trajectory,
        warnings,
        source,
    })
}

/// Resamples a Cartesian file's rows (`x, y, z, qw, qx, qy, qz`) at irregular `times` onto
/// the grid `t0 + k·dt`: the natural C2 cubic spline through the positions and through the
/// quaternion's components (signs made continuous first, so that `q` and `−q` do not
/// alternate), the quaternion normalised after; a warning says so. Returns the rows, their
/// count and their source lines.
#[allow(clippy::too_many_arguments)]
fn resample_cartesian(
    path: &Path,
    times: &[f64],
    values: &[f64],
    lines: &[usize],
    dt: f64,
    t0: f64,
    step: f64,
    i: usize,
    t: f64,
    line: usize,
    warnings: &mut Vec<String>,
) -> (Vec<f64>, usize, Vec<usize>) {
    let mut rows = values.to_vec();
    for k in 1..rows.len() / 7 {
        let (a, b) = rows.split_at_mut(k * 7);
        let prev = &a[(k - 1) * 7 + 3..(k - 1) * 7 + 7];
        let cur = &mut b[3..7];
        if prev.iter().zip(cur.iter()).map(|(x, y)| x * y).sum::<f64>() < 0.0 {
            cur.iter_mut().for_each(|x| *x = -*x);
        }
    }
    let (u, _) = super::resample::resample_joints(times, 7, &rows, None, None, dt);
    let n = u.source.len();
    let mut out = u.q;
    for r in out.chunks_exact_mut(7) {
        let norm = r[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 0.0 {
            r[3..7].iter_mut().for_each(|x| *x /= norm);
        }
    }
    warnings.push(format!(
        "{}, line {line}: time stamps are not uniform (t = {t} s where the first step predicts {} s); the poses are resampled to dt = {dt} s by a C2 cubic spline through the positions and the (normalised) quaternions: {n} samples from {} s to {} s",
        path.display(),
        t0 + step * i as f64,
        u.t0,
        u.t0 + (n - 1) as f64 * dt,
    ));
    let ls = u
        .source
        .iter()
        .map(|&k| lines.get(k).copied().unwrap_or(0))
        .collect();
    (out, n, ls)
}

fn first_disagreement(
    given: &[f64],
    fd: &[f64],
    tol: &[f64],
    dof: usize,
    lines: &[usize],
    prefix: &str,
    unit: &str,
) -> Option<String> {
    given.iter().zip(fd).enumerate().find_map(|(k, (&g, &f))| {
        let (i, j) = (k / dof, k % dof);
        let t = tol.get(j).copied().unwrap_or(0.0);
        ((g - f).abs() > t).then(|| {
            format!(
                "line {}, `{prefix}{}`: given {g} {unit} disagrees with the finite difference of the positions ({f} {unit}) by more than {t} {unit}; the given values are used",
                lines.get(i).copied().unwrap_or(0),
                j + 1
            )
        })
    })
}

fn check_limits(
    traj: &JointTrajectory,
    chain: &Chain,
    path: &Path,
    lines: &[usize],
    opts: ReadOptions,
    warnings: &mut Vec<String>,
) -> Result<(), InputError> {
    let limits = chain.limits();
    let report = |i: usize, v: LimitViolation, origin: &str| -> InputError {
        let line = lines.get(i).copied();
        InputError::field(
            path,
            line,
            format!("{}{}", v.kind.quantity(), v.joint + 1),
            format!("{v}{origin} (joint limit of {})", chain.name()),
        )
    };
    // Positions first (the most basic limit), then velocities, then accelerations; the
    // first violation of each kind is reported.
    for kind in 0..3 {
        for (i, s) in traj.samples().enumerate() {
            let (v, origin) = match kind {
                0 => (limits.check_position(s.q), ""),
                1 => (
                    limits.check_velocity(s.dq),
                    fd_note(traj.dq_source(), "velocity"),
                ),
                _ => (
                    limits.check_acceleration(s.ddq),
                    fd_note(traj.ddq_source(), "acceleration"),
                ),
            };
            if let Some(v) = v {
                let e = report(i, v, origin);
                if opts.enforce_limits {
                    return Err(e);
                }
                warnings.push(e.to_string());
                break;
            }
        }
    }
    let jerks = traj.jerks();
    if let Some((i, v)) = jerks
        .chunks_exact(traj.dof())
        .enumerate()
        .find_map(|(i, j)| limits.check_jerk(j).map(|v| (i, v)))
    {
        warnings.push(format!(
            "{} (finite-difference jerk; a warning only)",
            report(i, v, "")
        ));
    }
    Ok(())
}

fn fd_note(source: DerivativeSource, what: &str) -> &'static str {
    match (source, what) {
        (DerivativeSource::Given, _) => "",
        (_, "velocity") => " (finite-difference velocity)",
        _ => " (finite-difference acceleration)",
    }
}

/// The joint CSV text of `traj`, with `dq` and `ddq` columns when `derivatives` is true.
pub fn joint_csv(traj: &JointTrajectory, derivatives: bool) -> String {
    let dof = traj.dof();
    let mut s = String::from("t");
    let groups: &[&str] = if derivatives {
        &["q", "dq", "ddq"]
    } else {
        &["q"]
    };
    for g in groups {
        for j in 1..=dof {
            let _ = write!(s, ",{g}{j}");
        }
    }
    s.push('\n');
    for smp in traj.samples() {
        let _ = write!(s, "{}", smp.t);
        let cols: [&[f64]; 3] = [smp.q, smp.dq, smp.ddq];
        for c in cols.iter().take(groups.len()) {
            for v in c.iter() {
                let _ = write!(s, ",{v}");
            }
        }
        s.push('\n');
    }
    s
}

/// The joint CSV text of a guard's result `traj` (on the uniform grid an irregular input was
/// resampled to) that keeps the input's own rows where the guard changed nothing: the rows
/// of `traj` inside the `changed` intervals (s, in `traj`'s time, inclusive), and between
/// them the input's rows (`input` is the file's text, `source` its rows) verbatim — their
/// time column moved by the time the local slow-downs before them added (`shifts`: the
/// result time each slow-down's stretch ends at and the time it added, s). Rows of the input
/// at a changed interval's edge give way to the result's row there. `source.full_state`
/// must hold (the input's rows have the columns written here).
pub fn mixed_joint_csv(
    traj: &JointTrajectory,
    changed: &[(f64, f64)],
    shifts: &[(f64, f64)],
    input: &str,
    source: &SourceRows,
) -> String {
    let ours = joint_csv(traj, true);
    let mut ours = ours.lines();
    let header = ours.next().unwrap_or_default();
    let ours: Vec<&str> = ours.collect();
    let theirs: Vec<&str> = input.lines().collect();
    let (t0, dt, n) = (traj.t0(), traj.dt(), traj.len());
    let eps = 1e-9 * dt.max(1e-9);
    // Changed sample ranges, merged.
    let mut ranges: Vec<(usize, usize)> = changed
        .iter()
        .map(|&(a, b)| {
            let idx = |t: f64| (((t - t0) / dt).round().max(0.0) as usize).min(n - 1);
            (idx(a.min(b)), idx(a.max(b)))
        })
        .collect();
    ranges.sort_unstable();
    let mut merged: Vec<(usize, usize)> = Vec::new();
    for r in ranges {
        match merged.last_mut() {
            Some(last) if r.0 <= last.1 + 1 => last.1 = last.1.max(r.1),
            _ => merged.push(r),
        }
    }
    let shift_at = |t: f64| -> f64 {
        shifts
            .iter()
            .filter(|&&(end, _)| end <= t + eps)
            .map(|&(_, added)| added)
            .sum()
    };
    let mut out = String::with_capacity(input.len() + ours.len() * 64);
    out.push_str(header);
    out.push('\n');
    // The input's rows whose moved time lies strictly between `lo` and `hi` (s).
    let mut next = 0; // first input row not yet considered
    let mut gap = |out: &mut String, lo: f64, hi: f64| {
        let shift = shift_at(if lo.is_finite() { lo } else { t0 });
        while next < source.times.len() {
            let t = source.times[next] + shift;
            if t >= hi - eps {
                break;
            }
            if let Some(line) = source
                .lines
                .get(next)
                .and_then(|&l| theirs.get(l.wrapping_sub(1)))
                .filter(|_| t > lo + eps)
            {
                if shift == 0.0 {
                    out.push_str(line);
                } else {
                    let rest = line.split_once(',').map_or("", |(_, r)| r);
                    let _ = write!(out, "{t},{rest}");
                }
                out.push('\n');
            }
            next += 1;
        }
    };
    let time = |i: usize| t0 + i as f64 * dt;
    let mut lo = f64::NEG_INFINITY;
    for &(a, b) in &merged {
        gap(&mut out, lo, time(a));
        for row in ours.get(a..=b).unwrap_or_default() {
            out.push_str(row);
            out.push('\n');
        }
        lo = time(b);
    }
    gap(&mut out, lo, f64::INFINITY);
    out
}

/// The Cartesian CSV text of `traj` (`t,x,y,z,qw,qx,qy,qz`, quaternion with `qw ≥ 0`).
pub fn cartesian_csv(traj: &CartesianTrajectory) -> String {
    let mut s = String::from("t,x,y,z,qw,qx,qy,qz\n");
    for (i, p) in traj.poses().iter().enumerate() {
        let [qw, qx, qy, qz] = quaternion_wxyz(&p.rotation);
        let t = p.translation.vector;
        let _ = writeln!(
            s,
            "{},{},{},{},{qw},{qx},{qy},{qz}",
            traj.time(i),
            t.x,
            t.y,
            t.z
        );
    }
    s
}

/// The Hamilton quaternion `[w, x, y, z]` of a rotation, with `w ≥ 0`.
pub fn quaternion_wxyz(r: &Rotation3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(r);
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// Writes `text` to `path`, naming the file in the error.
pub fn write_text(path: &Path, text: &str) -> Result<(), OutputError> {
    std::fs::write(path, text).map_err(|source| OutputError {
        path: path.to_path_buf(),
        source,
    })
}
