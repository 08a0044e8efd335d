use super::*;

#[test]
fn smoothstep_integral_and_derivative_agree_with_quadrature() {
    let n = 10_000;
    let mut area = 0.0;
    for i in 0..n {
        let x = (i as f64 + 0.5) / n as f64;
        area += smooth(x).0 / n as f64;
    }
    assert!((area - smooth(1.0).2).abs() < 1e-9 && (smooth(1.0).2 - 0.5).abs() < 1e-15);
    let h = 1e-6;
    for x in [0.1, 0.37, 0.5, 0.9] {
        let fd = (smooth(x + h).0 - smooth(x - h).0) / (2.0 * h);
        assert!((fd - smooth(x).1).abs() < 1e-6);
    }
    assert_eq!((smooth(0.0).1, smooth(1.0).1), (0.0, 0.0));
}

#[test]
fn the_time_map_adds_exactly_the_area_times_g_minus_one_and_inverts() {
    let p = Profile {
        us: 1.0,
        p0: 1.2,
        p1: 1.5,
        ue: 1.7,
        k: 0.75,
    };
    // τ(u_e) − u_s = (u_e − u_s) + k·W.
    let (_, _, total) = p.weight(p.ue);
    assert!((total - p.area()).abs() < 1e-15);
    let mut guess = p.us;
    for i in 0..=1000 {
        let u_true = p.us + (p.ue - p.us) * i as f64 / 1000.0;
        let tau = (u_true - p.us) + p.k * p.weight(u_true).2;
        let u = p.invert(tau, guess);
        assert!((u - u_true).abs() < 1e-12, "{u} vs {u_true}");
        guess = u;
    }
    // The weight is continuous at the plateau's edges, with zero slope.
    for x in [p.p0, p.p1] {
        let (a, b) = (p.weight(x - 1e-9), p.weight(x + 1e-9));
        assert!((a.0 - b.0).abs() < 1e-8 && a.1.abs() < 1e-6 && b.1.abs() < 1e-6);
    }
}

/// The new samples follow the original path at the independently integrated time map,
/// and their velocities and accelerations are the derivatives of their positions.
#[test]
fn a_slowed_quintic_follows_its_path_at_the_integrated_time_map() {
    // 1 ms: the finite differences below then err by < 1e-4 (dt²/12 · q̃⁗, which the
    // ramps' third derivative makes ≈ 800 rad/s⁴ here).
    let dt = 0.001;
    let n = 3001;
    let qf = |t: f64| t * t * t - 0.3 * t.powi(4) + 0.05 * t.powi(5);
    let dqf = |t: f64| 3.0 * t * t - 1.2 * t.powi(3) + 0.25 * t.powi(4);
    let ddqf = |t: f64| 6.0 * t - 3.6 * t * t + t.powi(3);
    let t = |i: usize| i as f64 * dt;
    let q: Vec<f64> = (0..n).map(|i| qf(t(i))).collect();
    let dq: Vec<f64> = (0..n).map(|i| dqf(t(i))).collect();
    let ddq: Vec<f64> = (0..n).map(|i| ddqf(t(i))).collect();
    let margins = vec![-1.0; n];
    let traj = Samples {
        q: &q,
        dq: &dq,
        ddq: &ddq,
        margins: &margins,
    };
    let (s, e, m) = (500, 2500, 400);
    let p = Profile {
        us: t(s),
        p0: 1.0,
        p1: 2.0,
        ue: t(e),
        k: m as f64 * dt / 1.5,
    };
    let mut ls = LocalSlowdown::new(&JointLimits::unlimited(1), dt, SlowdownOptions::default());
    let count = ls.build(traj, s, e, p);
    assert_eq!(count, e - s + 1 + m);
    // The weight from its definition, integrated by the midpoint rule.
    let w = |u: f64| {
        let x = if u < 1.0 {
            (u - 0.5) / 0.5
        } else if u > 2.0 {
            (2.5 - u) / 0.5
        } else {
            1.0
        };
        let x = x.clamp(0.0, 1.0);
        6.0 * x.powi(5) - 15.0 * x.powi(4) + 10.0 * x.powi(3)
    };
    let tau_of = |u: f64| {
        let steps = 4000;
        let h = (u - 0.5) / steps as f64;
        (0..steps)
            .map(|j| 1.0 + p.k * w(0.5 + (j as f64 + 0.5) * h))
            .sum::<f64>()
            * h
    };
    for i in (0..count).step_by(37) {
        let tau = i as f64 * dt;
        let (mut lo, mut hi) = (0.5, 2.5);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if tau_of(mid) < tau {
                lo = mid
            } else {
                hi = mid
            }
        }
        let u = 0.5 * (lo + hi);
        // 1e-7: the midpoint rule's own error at 4000 steps, times q' ≈ 3.
        assert!(
            (ls.cq[i] - qf(u)).abs() < 1e-7,
            "sample {i}: {} vs {}",
            ls.cq[i],
            qf(u)
        );
    }
    for i in 1..count - 1 {
        let fd_v = (ls.cq[i + 1] - ls.cq[i - 1]) / (2.0 * dt);
        let fd_a = (ls.cq[i + 1] - 2.0 * ls.cq[i] + ls.cq[i - 1]) / (dt * dt);
        assert!(
            (fd_v - ls.cdq[i]).abs() < 1e-5,
            "v at {i}: {fd_v} vs {}",
            ls.cdq[i]
        );
        assert!(
            (fd_a - ls.cddq[i]).abs() < 2e-4,
            "a at {i}: {fd_a} vs {}",
            ls.cddq[i]
        );
    }
    // The edges are the kept samples; the slowed middle is slower.
    assert_eq!((ls.cq[0], ls.cq[count - 1]), (q[s], q[e]));
    assert!(ls.cdq[count / 2] < dqf(1.5));
}
