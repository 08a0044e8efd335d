//! ROS `trajectory_msgs/JointTrajectory` messages, as JSON or YAML, read as joint trajectories.

use super::*;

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
pub(super) fn yaml_to_json(y: &yaml_rust2::Yaml) -> serde_json::Value {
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
pub(super) fn parse_ros_value(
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
