//! Trajectories with irregular time stamps (a MoveIt / ROS time-parameterised trajectory, a
//! logged run) resampled onto a uniform grid, as the guard needs them: quintic Hermite
//! through the given positions, velocities and accelerations, or, when only positions (or
//! positions and velocities) are given, the C2 cubic spline through the positions (natural
//! ends: zero second derivative at the first and last sample).

use crate::trajectory::hermite5;

/// A joint trajectory on a uniform grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Uniform {
    /// Time of the first sample (s): the input's.
    pub t0: f64,
    /// Step (s).
    pub dt: f64,
    /// Positions, velocities, accelerations (rad, rad/s, rad/s²), `n × dof` row-major.
    pub q: Vec<f64>,
    /// Velocities.
    pub dq: Vec<f64>,
    /// Accelerations.
    pub ddq: Vec<f64>,
    /// For each grid sample, the input sample at or before it.
    pub source: Vec<usize>,
    /// What the grid leaves off the input's end (s, less than a step): the last input
    /// time minus the last grid time.
    pub dropped_tail: f64,
}

/// How the samples were interpolated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Quintic Hermite through positions, velocities and accelerations.
    Hermite5,
    /// C2 cubic spline through the positions.
    Spline,
}

/// The smallest step between consecutive `times` (s), to the nanosecond (time stamps as
/// ROS writes them; the float differences of decimal times carry noise in the last bits).
pub fn smallest_step(times: &[f64]) -> f64 {
    let s = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let ns = (s * 1e9).round();
    if ns >= 1.0 { ns * 1e-9 } else { s }
}

/// Resamples `q` (and, when given, `dq`, `ddq`: `times.len() × dof` row-major) at strictly
/// increasing `times` onto the grid `times[0] + k·dt` up to the last input time. Returns
/// the grid and the method used (Hermite when both derivatives are given).
pub fn resample_joints(
    times: &[f64],
    dof: usize,
    q: &[f64],
    dq: Option<&[f64]>,
    ddq: Option<&[f64]>,
    dt: f64,
) -> (Uniform, Method) {
    let n = times.len();
    let (t0, t_end) = (times[0], times[n - 1]);
    let m = ((t_end - t0) / dt + 1e-9).floor() as usize + 1;
    let (method, d1, d2) = match (dq, ddq) {
        (Some(v), Some(a)) => (Method::Hermite5, v.to_vec(), a.to_vec()),
        _ => {
            let (v, a) = spline_derivatives(times, dof, q);
            (Method::Spline, v, a)
        }
    };
    let mut out = Uniform {
        t0,
        dt,
        q: Vec::with_capacity(m * dof),
        dq: Vec::with_capacity(m * dof),
        ddq: Vec::with_capacity(m * dof),
        source: Vec::with_capacity(m),
        dropped_tail: t_end - (t0 + (m - 1) as f64 * dt),
    };
    let mut seg = 0;
    for k in 0..m {
        let t = t0 + k as f64 * dt;
        while seg + 2 < n && times[seg + 1] <= t {
            seg += 1;
        }
        let (ta, tb) = (times[seg], times[seg + 1]);
        let h = tb - ta;
        let s = ((t - ta) / h).clamp(0.0, 1.0);
        out.source.push(if s >= 1.0 { seg + 1 } else { seg });
        for j in 0..dof {
            let (a, b) = (seg * dof + j, (seg + 1) * dof + j);
            let (p, v, acc) = match method {
                Method::Hermite5 => hermite5((q[a], d1[a], d2[a]), (q[b], d1[b], d2[b]), h, s),
                Method::Spline => cubic(q[a], q[b], d2[a], d2[b], h, s),
            };
            out.q.push(p);
            out.dq.push(v);
            out.ddq.push(acc);
        }
    }
    (out, method)
}

/// The cubic spline segment between positions `p0`, `p1` with second derivatives `m0`, `m1`
/// a step `h` apart, at `s ∈ [0, 1]`: position, velocity, acceleration.
fn cubic(p0: f64, p1: f64, m0: f64, m1: f64, h: f64, s: f64) -> (f64, f64, f64) {
    let (a, b) = (1.0 - s, s);
    let pos = a * p0 + b * p1 + h * h / 6.0 * ((a * a * a - a) * m0 + (b * b * b - b) * m1);
    let vel = (p1 - p0) / h + h / 6.0 * (-(3.0 * a * a - 1.0) * m0 + (3.0 * b * b - 1.0) * m1);
    let acc = a * m0 + b * m1;
    (pos, vel, acc)
}

/// The natural cubic spline through `q` at `times`: its velocities and second derivatives
/// at the knots (per joint, a tridiagonal system solved by the Thomas algorithm).
fn spline_derivatives(times: &[f64], dof: usize, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = times.len();
    let mut m = vec![0.0; n * dof];
    let mut v = vec![0.0; n * dof];
    let h: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    for j in 0..dof {
        let y = |i: usize| q[i * dof + j];
        // Interior equations i = 1..n-2: h_{i-1} m_{i-1} + 2 (h_{i-1}+h_i) m_i + h_i m_{i+1}
        // = 6 ((y_{i+1}−y_i)/h_i − (y_i−y_{i-1})/h_{i-1}); m_0 = m_{n-1} = 0.
        let k = n.saturating_sub(2);
        let mut c = vec![0.0; k];
        let mut d = vec![0.0; k];
        for r in 0..k {
            let i = r + 1;
            let (a, b, cc) = (h[i - 1], 2.0 * (h[i - 1] + h[i]), h[i]);
            let rhs = 6.0 * ((y(i + 1) - y(i)) / h[i] - (y(i) - y(i - 1)) / h[i - 1]);
            let (cp, dp) = if r == 0 {
                (0.0, 0.0)
            } else {
                (c[r - 1], d[r - 1])
            };
            let den = b - a * cp;
            c[r] = cc / den;
            d[r] = (rhs - a * dp) / den;
        }
        for r in (0..k).rev() {
            let next = if r + 1 < k { m[(r + 2) * dof + j] } else { 0.0 };
            m[(r + 1) * dof + j] = d[r] - c[r] * next;
        }
        for i in 0..n {
            let (seg, s) = if i + 1 < n { (i, 0.0) } else { (i - 1, 1.0) };
            let (_, vel, _) = cubic(
                y(seg),
                y(seg + 1),
                m[seg * dof + j],
                m[(seg + 1) * dof + j],
                h[seg],
                s,
            );
            v[i * dof + j] = vel;
        }
    }
    (v, m)
}
