//! The commanded motion as a Franka control box judges it.

/// The largest first, second and third backward differences of `q` (one row of joint
/// positions per tick of `dt` s; rad) as fractions of the velocity, acceleration and jerk
/// limits `v`, `a`, `j` (rad/s, rad/s², rad/s³; one per joint, as many as are judged): what
/// a Franka control box checks of a joint-position command stream every cycle. Rows shorter
/// than the limits, or the first three rows, contribute nothing.
pub fn worst_backward_differences<const N: usize>(
    q: &[[f64; N]],
    dt: f64,
    v: &[f64],
    a: &[f64],
    j: &[f64],
) -> [f64; 3] {
    let mut w = [0.0f64; 3];
    for r in q.windows(4) {
        let joints = v.iter().zip(a).zip(j).enumerate().take(N);
        for (k, ((v, a), j)) in joints {
            let x = [r[3][k], r[2][k], r[1][k], r[0][k]];
            let d1 = (x[0] - x[1]) / dt;
            let d2 = (x[0] - 2.0 * x[1] + x[2]) / (dt * dt);
            let d3 = (x[0] - 3.0 * x[1] + 3.0 * x[2] - x[3]) / (dt * dt * dt);
            w[0] = w[0].max(d1.abs() / v);
            w[1] = w[1].max(d2.abs() / a);
            w[2] = w[2].max(d3.abs() / j);
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_has_the_differences_of_its_derivatives() {
        // q = t³ at dt = 1 ms: third differences are exactly 6, the second 6t, the first ≈ 3t².
        let q: Vec<[f64; 1]> = (0..100).map(|i| [(i as f64 * 1e-3).powi(3)]).collect();
        let w = worst_backward_differences(&q, 1e-3, &[1.0], &[1.0], &[6.0]);
        assert!((w[2] - 1.0).abs() < 1e-6, "{w:?}");
        assert!((w[1] - 6.0 * 0.098).abs() < 1e-6, "{w:?}");
        assert!(w[0] > 0.02 && w[0] < 0.03, "{w:?}");
    }
}
