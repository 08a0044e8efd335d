//! Smooth plan changes, as a replanning (model-predictive) planner makes them: a bump
//! `δ(t) = A·64·u³(1 − u)³`, `u = (t − t₀)/T`, added to one joint of a plan from a given
//! sample on. It starts and ends with zero offset, velocity and acceleration (so the changed
//! plan is as continuous as the plan, with a jerk step of `384·A/T³` at its ends), and its
//! amplitude is halved until the changed plan stays inside the limits. Used by
//! `slipguard sim --replan-every N` and the replanning benchmark.
//!
//! A [`Shift`] is the other kind of change: a new goal. The plan from a given sample on moves
//! by `A·s(u)`, `s(u) = 10u³ − 15u⁴ + 6u⁵` (zero velocity and acceleration at both ends), and
//! holds `A` to its end, so that the changed plan ends `A` away, at rest. A planner that
//! changes its target mid-motion makes one; a teleoperation stream makes a small one every few
//! milliseconds (both in `rt/tests/replanning.rs`, through `RobotSide::retarget`).

use crate::online::Joints;
use crate::robot::JointLimits;

/// One bump on one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bump {
    /// The joint (0-based).
    pub joint: usize,
    /// Peak offset `A` (rad; either sign).
    pub amplitude: f64,
    /// Duration `T` (s, > 0).
    pub duration_s: f64,
}

impl Bump {
    /// Offset, velocity and acceleration of the bump (rad, rad/s, rad/s²) `t` seconds after
    /// it starts (zero outside `[0, T]`).
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let big_t = self.duration_s;
        if big_t.is_nan() || big_t <= 0.0 || !(0.0..=big_t).contains(&t) {
            return (0.0, 0.0, 0.0);
        }
        let u = t / big_t;
        let v = 1.0 - u;
        let a = 64.0 * self.amplitude;
        // d/du u³v³ = 3u²v²(v − u); d²/du² = 6uv(v² − 3uv + u²).
        (
            a * u.powi(3) * v.powi(3),
            a * 3.0 * u * u * v * v * (v - u) / big_t,
            a * 6.0 * u * v * (v * v - 3.0 * u * v + u * u) / (big_t * big_t),
        )
    }
}

/// Adds `bump` to the plan rows `[q, dq, ddq]` (one per `dt` s) from sample `from` on,
/// halving its amplitude (up to 6 times) until every changed sample stays within
/// `limit_factor` of the velocity and acceleration limits and inside the position limits.
/// Returns the amplitude used, or `None` when none fits (the plan is then unchanged), the
/// joint is not the robot's, or the bump would not end before the plan's last sample.
pub fn add_bump(
    plan: [&mut [Joints]; 3],
    from: usize,
    dt: f64,
    bump: &Bump,
    limits: &JointLimits,
    limit_factor: f64,
) -> Option<f64> {
    let [q, dq, ddq] = plan;
    let n = q.len().min(dq.len()).min(ddq.len());
    let steps = (bump.duration_s / dt).ceil() as usize;
    // The whole bump inside the plan, so that the plan still ends where it ended.
    if bump.joint >= limits.len() || steps == 0 || from.saturating_add(steps) >= n {
        return None;
    }
    let at = |a: f64, t: f64| {
        Bump {
            amplitude: a,
            ..*bump
        }
        .at(t)
    };
    let (joint, range) = (bump.joint, from..from + steps + 1);
    let ok = Fit {
        joint,
        from,
        dt,
        limits,
        limit_factor,
    };
    let used = ok.amplitude([q, dq, ddq], range.clone(), bump.amplitude, &at)?;
    ok.add([q, dq, ddq], range, &|t| at(used, t));
    Some(used)
}

/// One joint's change to a plan from sample `from` on (`dt` s apart), within
/// `limit_factor` of the velocity and acceleration limits and inside the position limits.
struct Fit<'a> {
    joint: usize,
    from: usize,
    dt: f64,
    limits: &'a JointLimits,
    limit_factor: f64,
}

impl Fit<'_> {
    /// The largest of `amplitude`, its half, … (7 tries) at which the offset `at(a, t)`
    /// (`t` s after `from`) added to plan samples `range` stays within the limits.
    fn amplitude(
        &self,
        [q, dq, ddq]: [&[Joints]; 3],
        range: std::ops::Range<usize>,
        amplitude: f64,
        at: &dyn Fn(f64, f64) -> (f64, f64, f64),
    ) -> Option<f64> {
        let j = self.joint;
        let lim = |v: &[f64]| v.get(j).copied().unwrap_or(f64::INFINITY);
        let (lo, hi) = (lim(&self.limits.q_min), lim(&self.limits.q_max));
        let (vmax, amax) = (
            self.limit_factor * lim(&self.limits.dq_max),
            self.limit_factor * lim(&self.limits.ddq_max),
        );
        let mut a = amplitude;
        for _ in 0..7 {
            let fits = range.clone().all(|k| {
                let (d, dd, ddd) = at(a, (k - self.from) as f64 * self.dt);
                match (q.get(k), dq.get(k), ddq.get(k)) {
                    (Some(q), Some(dq), Some(ddq)) => {
                        let (x, v, acc) = (q[j] + d, dq[j] + dd, ddq[j] + ddd);
                        (lo..=hi).contains(&x) && v.abs() <= vmax && acc.abs() <= amax
                    }
                    _ => true,
                }
            });
            if fits {
                return Some(a);
            }
            a *= 0.5;
        }
        None
    }

    /// Adds the offset `at(t)` to plan samples `range`.
    fn add(
        &self,
        [q, dq, ddq]: [&mut [Joints]; 3],
        range: std::ops::Range<usize>,
        at: &dyn Fn(f64) -> (f64, f64, f64),
    ) {
        let j = self.joint;
        for k in range {
            let (d, dd, ddd) = at((k - self.from) as f64 * self.dt);
            if let (Some(q), Some(dq), Some(ddq)) = (q.get_mut(k), dq.get_mut(k), ddq.get_mut(k)) {
                q[j] += d;
                dq[j] += dd;
                ddq[j] += ddd;
            }
        }
    }
}

/// A change of goal on one joint: the plan moves by `A·s(t/T)` and holds `A` after `T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shift {
    /// The joint (0-based).
    pub joint: usize,
    /// The goal's change `A` (rad; either sign).
    pub amplitude: f64,
    /// Duration `T` of the move to the new goal (s, > 0).
    pub duration_s: f64,
}

impl Shift {
    /// Offset, velocity and acceleration of the shift (rad, rad/s, rad/s²) `t` seconds after
    /// it starts: zero before, `(A, 0, 0)` after `T`.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let big_t = self.duration_s;
        if big_t.is_nan() || big_t <= 0.0 || t.is_nan() || t < 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if t >= big_t {
            return (self.amplitude, 0.0, 0.0);
        }
        let u = t / big_t;
        let v = 1.0 - u;
        let a = self.amplitude;
        // s = 10u³ − 15u⁴ + 6u⁵; s' = 30u²v²; s'' = 60uv(v − u).
        (
            a * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u),
            a * 30.0 * u * u * v * v / big_t,
            a * 60.0 * u * v * (v - u) / (big_t * big_t),
        )
    }
}

/// Adds `shifts` (one revision of the plan: a new goal on one or more joints) to the plan
/// rows `[q, dq, ddq]` (one per `dt` s) from sample `from` on, each holding its amplitude to
/// the plan's end. Each shift's amplitude is halved (up to 6 times) until every changed
/// sample stays within `limit_factor` of the velocity and acceleration limits and inside the
/// position limits. Returns the amplitudes used (0 for a shift that does not fit), or `None`
/// when none fits (the plan is then unchanged), a joint is not the robot's, or a move would
/// not end before the plan's last sample (which must stay at rest).
pub fn add_shifts<const N: usize>(
    plan: [&mut [Joints]; 3],
    from: usize,
    dt: f64,
    shifts: &[Shift; N],
    limits: &JointLimits,
    limit_factor: f64,
) -> Option<[f64; N]> {
    let [q, dq, ddq] = plan;
    let n = q.len().min(dq.len()).min(ddq.len());
    let mut used = [0.0; N];
    for (s, u) in shifts.iter().zip(used.iter_mut()) {
        let steps = (s.duration_s / dt).ceil() as usize;
        if s.joint >= limits.len() || steps == 0 || from.saturating_add(steps) >= n {
            return None;
        }
        let fit = Fit {
            joint: s.joint,
            from,
            dt,
            limits,
            limit_factor,
        };
        let at = |a: f64, t: f64| Shift { amplitude: a, ..*s }.at(t);
        *u = fit
            .amplitude([q, dq, ddq], from..n, s.amplitude, &at)
            .unwrap_or(0.0);
    }
    if used.iter().all(|u| *u == 0.0) {
        return None;
    }
    for (s, u) in shifts.iter().zip(used) {
        let fit = Fit {
            joint: s.joint,
            from,
            dt,
            limits,
            limit_factor,
        };
        let b = Shift { amplitude: u, ..*s };
        fit.add([&mut *q, &mut *dq, &mut *ddq], from..n, &|t| b.at(t));
    }
    Some(used)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shift_is_c2_at_its_ends_holds_its_goal_and_its_derivatives_are_its_own() {
        let s = Shift {
            joint: 2,
            amplitude: -0.05,
            duration_s: 0.3,
        };
        assert_eq!(s.at(0.0), (0.0, 0.0, 0.0));
        assert_eq!(s.at(-0.1), (0.0, 0.0, 0.0));
        let (d, v, a) = s.at(0.3 - 1e-12);
        assert!((d + 0.05).abs() < 1e-12 && v.abs() < 1e-12 && a.abs() < 1e-9);
        assert_eq!(s.at(0.7), (-0.05, 0.0, 0.0));
        assert!((s.at(0.15).0 + 0.025).abs() < 1e-15, "half way at T/2");
        let h = 1e-6;
        for t in [0.02, 0.1, 0.15, 0.22, 0.29] {
            let (_, v, a) = s.at(t);
            let fd_v = (s.at(t + h).0 - s.at(t - h).0) / (2.0 * h);
            let fd_a = (s.at(t + h).1 - s.at(t - h).1) / (2.0 * h);
            assert!((v - fd_v).abs() < 1e-8, "v at {t}: {v} vs {fd_v}");
            assert!((a - fd_a).abs() < 1e-6, "a at {t}: {a} vs {fd_a}");
        }
    }

    #[test]
    fn a_shift_that_does_not_fit_is_halved_and_the_plan_ends_at_rest_on_the_new_goal() {
        let limits = crate::robot::panda::chain().limits().clone();
        let n = 600;
        let mut q = vec![[0.0; 7]; n];
        let (mut dq, mut ddq) = (q.clone(), q.clone());
        // 1 rad in 0.2 s needs 5.77·1/0.04 = 144 rad/s² peak against 0.9 × 15: halved to 1/16
        // (9.0 rad/s²).
        let s = [Shift {
            joint: 0,
            amplitude: 1.0,
            duration_s: 0.2,
        }];
        let used = add_shifts([&mut q, &mut dq, &mut ddq], 100, 1e-3, &s, &limits, 0.9).unwrap();
        assert_eq!(used, [1.0 / 16.0]);
        assert_eq!(q[99][0], 0.0);
        assert_eq!(q[n - 1][0], 1.0 / 16.0);
        assert_eq!((dq[n - 1][0], ddq[n - 1][0]), (0.0, 0.0));
        assert!(ddq.iter().all(|r| r[0].abs() <= 0.9 * limits.ddq_max[0]));
        // A move that would end past the plan's last sample is refused, the plan unchanged.
        let before = q.clone();
        assert!(add_shifts([&mut q, &mut dq, &mut ddq], 450, 1e-3, &s, &limits, 0.9).is_none());
        assert_eq!(q, before);
    }

    #[test]
    fn the_bump_is_c2_at_its_ends_and_its_derivatives_are_its_own() {
        let b = Bump {
            joint: 0,
            amplitude: 0.03,
            duration_s: 0.4,
        };
        assert_eq!(b.at(0.0), (0.0, 0.0, 0.0));
        let (d, v, a) = b.at(0.4);
        assert!(d.abs() < 1e-15 && v.abs() < 1e-15 && a.abs() < 1e-12);
        assert!((b.at(0.2).0 - 0.03).abs() < 1e-15, "peak A at T/2");
        // Central differences of the offset and the velocity.
        let h = 1e-6;
        for t in [0.05, 0.13, 0.2, 0.31, 0.39] {
            let (_, v, a) = b.at(t);
            let fd_v = (b.at(t + h).0 - b.at(t - h).0) / (2.0 * h);
            let fd_a = (b.at(t + h).1 - b.at(t - h).1) / (2.0 * h);
            assert!((v - fd_v).abs() < 1e-7, "v at {t}: {v} vs {fd_v}");
            assert!((a - fd_a).abs() < 1e-5, "a at {t}: {a} vs {fd_a}");
        }
    }
}
