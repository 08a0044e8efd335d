//! Trajectory files written: joint (with or without derivatives, or mixed), Cartesian.

use super::*;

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
