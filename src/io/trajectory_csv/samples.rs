//! Parsed rows made a trajectory: time steps checked or resampled, derivatives given or
//! differentiated (and compared), the robot's limits checked.

use super::*;

/// The samples of a joint (`q[, dq[, ddq]]` per row, `derivs` derivative groups) or
/// Cartesian file, with their times and source lines, made a trajectory: time checked,
/// resampled when irregular (joint files), derivatives checked against the positions,
/// limits checked.
pub(super) fn samples_to_trajectory(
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
            .unwrap_or_else(|| crate::io::resample::smallest_step(&times));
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
            let take = |g: usize| column_group(&values, w, dof, g);
            let (q, dq, ddq) = (
                take(0),
                (derivs >= 1).then(|| take(1)),
                (derivs >= 2).then(|| take(2)),
            );
            let (u, method) = crate::io::resample::resample_joints(
                &times,
                dof,
                &q,
                dq.as_deref(),
                ddq.as_deref(),
                dt,
            );
            let how = match method {
                crate::io::resample::Method::Hermite5 => {
                    "quintic Hermite through the given positions, velocities and accelerations"
                }
                crate::io::resample::Method::Spline if derivs == 1 => {
                    "a C2 cubic spline through the positions (velocities without accelerations are not used)"
                }
                crate::io::resample::Method::Spline => "a C2 cubic spline through the positions",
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
            let take = |g: usize| column_group(&values, w, dof, g);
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
pub(super) fn resample_cartesian(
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
    let (u, _) = crate::io::resample::resample_joints(times, 7, &rows, None, None, dt);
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

pub(super) fn first_disagreement(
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

pub(super) fn check_limits(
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

pub(super) fn fd_note(source: DerivativeSource, what: &str) -> &'static str {
    match (source, what) {
        (DerivativeSource::Given, _) => "",
        (_, "velocity") => " (finite-difference velocity)",
        _ => " (finite-difference acceleration)",
    }
}

/// Group `g` (0: positions, 1: velocities, 2: accelerations) of rows `w` values wide, `dof`
/// values a group, as one flat series.
fn column_group(values: &[f64], w: usize, dof: usize, g: usize) -> Vec<f64> {
    values
        .chunks_exact(w)
        .flat_map(|r| r[g * dof..(g + 1) * dof].iter().copied())
        .collect()
}
