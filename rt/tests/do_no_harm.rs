//! Do no harm, measured on plans nobody tuned the guard for: generated (seeded) joint-space
//! moves of Task 1's cube on its plate, on the Panda and the FR3 — one to three joints at
//! once (the base joint moves the cube tangentially, the shoulder and elbow vertically and
//! forward, the wrist tilts and yaws it), smooth (quintic) and bang-bang (jerk-limited
//! constant acceleration), slow and fast enough to slip — each played by the project's robot
//! side against the guard's cycle in one thread (`common::robot_loop`). Every run is judged
//! by physics and the robot's limits, not by the guard's own account: every commanded step
//! within v·Δt, a·Δt, j·Δt by backward differences; the commanded trajectory, re-analysed
//! from scratch, never less safe than the plan (its worst margin no larger than the plan's),
//! and clean (≤ 0) whenever the guard never said `UNRESOLVED`; the run ends on the plan's
//! last pose, at rest — going on past it at that pose (as `docs/protocol.md` says) until the
//! guard's stream is there, for at most 3 s. (Plans whose first or last pose lets the cube
//! slide at rest are not used: the guard keeps the correction that holds it there.)

mod common;

use common::robot_loop::{self, Run, Setup};
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;
use slipguard::robot::JointLimits;
use slipguard::scenario::Task;
use slipguard::trajectory::JointTrajectory;
use slipguard_rt::robot_side::RobotOptions;
use slipguard_test_support::Rng;

const DT: f64 = 1e-3;

/// How the move's joints go from rest to rest.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Profile {
    /// A quintic (minimum-jerk) blend.
    Smooth,
    /// Constant acceleration one way, then the other, with jerk-limited ramps of `ramp` of
    /// the move's duration each.
    BangBang { ramp: f64 },
}

/// One generated plan: `joints` (index, displacement in rad) move together with `profile`
/// over `duration` s, after `rest` s at rest at Task 1's first pose, then 0.3 s at rest.
#[derive(Debug, Clone)]
struct Move {
    fr3: bool,
    joints: Vec<(usize, f64)>,
    profile: Profile,
    duration: f64,
    rest: f64,
}

/// The unit profile's position, velocity, acceleration at `s` ∈ [0, 1] of a move of duration
/// 1 and displacement 1.
fn unit(profile: Profile, s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    match profile {
        Profile::Smooth => (
            10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5),
            30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4),
            60.0 * s - 180.0 * s * s + 120.0 * s.powi(3),
        ),
        Profile::BangBang { ramp } => bang_bang(ramp, s),
    }
}

/// The bang-bang unit profile: jerk ±J on ramps of `r` (a fraction of the duration), the
/// acceleration held at ±A between them (+A on the first half, −A on the second), scaled to a
/// displacement of 1. Integrated exactly (the jerk is piecewise constant).
fn bang_bang(r: f64, s: f64) -> (f64, f64, f64) {
    // Accelerations for A = 1: up over [0, r], held to 0.5 − r, down to −1 over
    // [0.5 − r, 0.5 + r], held to 1 − r, up to 0 over [1 − r, 1].
    let jerk_at = |u: f64| {
        if u < r {
            1.0 / r
        } else if u < 0.5 - r {
            0.0
        } else if u < 0.5 + r {
            -1.0 / r
        } else if u < 1.0 - r {
            0.0
        } else {
            1.0 / r
        }
    };
    let breaks = [0.0, r, 0.5 - r, 0.5 + r, 1.0 - r, 1.0];
    let state_at = |u: f64| {
        let (mut p, mut v, mut a) = (0.0f64, 0.0f64, 0.0f64);
        for w in breaks.windows(2) {
            let (lo, hi) = (w[0], w[1].min(u));
            if hi <= lo {
                break;
            }
            let j = jerk_at(0.5 * (w[0] + w[1]));
            let h = hi - lo;
            p += v * h + a * h * h / 2.0 + j * h * h * h / 6.0;
            v += a * h + j * h * h / 2.0;
            a += j * h;
        }
        (p, v, a)
    };
    let total = state_at(1.0).0;
    let (p, v, a) = state_at(s);
    (p / total, v / total, a / total)
}

/// The profile's peak speed, acceleration and jerk for a unit move of duration 1.
fn unit_peaks(profile: Profile) -> [f64; 3] {
    let mut peaks = [0.0f64; 3];
    let n = 4000;
    let mut last_a = 0.0;
    for i in 0..=n {
        let (_, v, a) = unit(profile, i as f64 / n as f64);
        peaks[0] = peaks[0].max(v.abs());
        peaks[1] = peaks[1].max(a.abs());
        if i > 0 {
            peaks[2] = peaks[2].max(((a - last_a) * n as f64).abs());
        }
        last_a = a;
    }
    peaks
}

impl Move {
    /// A random move from `rng`: 1 to 3 joints, each by 0.15–0.9 rad (kept 0.25 rad inside
    /// its position limits), over 0.5–1.4 s, stretched until every joint's speed,
    /// acceleration and jerk are within 0.9 of the limits.
    fn random(rng: &mut Rng, fr3: bool, q0: &[f64], l: &JointLimits) -> Self {
        let profile = if rng.below(2) == 0 {
            Profile::Smooth
        } else {
            Profile::BangBang {
                ramp: rng.uniform(0.03, 0.15),
            }
        };
        let count = 1 + rng.below(3) as usize;
        let mut joints: Vec<(usize, f64)> = vec![];
        while joints.len() < count {
            let j = rng.below(7) as usize;
            if joints.iter().any(|(k, _)| *k == j) {
                continue;
            }
            let mut d = rng.uniform(0.15, 0.9) * if rng.below(2) == 0 { -1.0 } else { 1.0 };
            let (lo, hi) = (l.q_min[j] + 0.25 - q0[j], l.q_max[j] - 0.25 - q0[j]);
            d = d.clamp(lo, hi);
            if d.abs() > 0.05 {
                joints.push((j, d));
            }
        }
        let peaks = unit_peaks(profile);
        let mut duration = rng.uniform(0.5, 1.4);
        let within = |t: f64| {
            joints.iter().all(|&(j, d)| {
                peaks[0] * d.abs() / t <= 0.9 * l.dq_max[j]
                    && peaks[1] * d.abs() / (t * t) <= 0.9 * l.ddq_max[j]
                    && peaks[2] * d.abs() / (t * t * t) <= 0.9 * l.dddq_max[j]
            })
        };
        while !within(duration) {
            duration *= 1.05;
        }
        // Whole milliseconds.
        duration = (duration / DT).ceil() * DT;
        Move {
            fr3,
            joints,
            profile,
            duration,
            rest: (rng.uniform(0.2, 0.5) / DT).round() * DT,
        }
    }

    /// The plan at 1 kHz from `q0`.
    fn plan(&self, q0: &[f64]) -> JointTrajectory {
        let n = ((self.rest + self.duration + 0.3) / DT).round() as usize + 1;
        let (mut q, mut dq, mut ddq) = (vec![], vec![], vec![]);
        for i in 0..n {
            let t = i as f64 * DT;
            let s = (t - self.rest) / self.duration;
            let (p, v, a) = if s <= 0.0 {
                (0.0, 0.0, 0.0)
            } else if s >= 1.0 {
                (1.0, 0.0, 0.0)
            } else {
                unit(self.profile, s)
            };
            let mut row = [q0[0], q0[1], q0[2], q0[3], q0[4], q0[5], q0[6]];
            let (mut vr, mut ar) = ([0.0; 7], [0.0; 7]);
            for &(j, d) in &self.joints {
                row[j] += d * p;
                vr[j] = d * v / self.duration;
                ar[j] = d * a / (self.duration * self.duration);
            }
            q.extend(row);
            dq.extend(vr);
            ddq.extend(ar);
        }
        JointTrajectory::new(0.0, DT, 7, q, Some(dq), Some(ddq)).unwrap()
    }
}

/// What a run must hold; returns what it broke. `strict`: also never less safe than the
/// plan.
fn judge(name: &str, r: &Run, strict: bool) -> Vec<String> {
    let mut fail = vec![];
    if r.worst.iter().any(|w| *w > 1.0) {
        fail.push(format!("{name}: a step past the limits {:?}", r.worst));
    }
    if strict && r.worst_margin > r.plan_margin + 1e-9 {
        fail.push(format!(
            "{name}: less safe than the plan: {:+.4} (plan {:+.4})",
            r.worst_margin, r.plan_margin
        ));
    }
    if !r.unresolved && r.worst_margin > 0.0 {
        fail.push(format!(
            "{name}: slips ({:+.4}) though the guard never said UNRESOLVED",
            r.worst_margin
        ));
    }
    if r.end_error > 1e-6 || r.end_speed > 1e-6 {
        fail.push(format!(
            "{name}: ends {:.1e} rad off the plan's end, at {:.1e} rad/s",
            r.end_error, r.end_speed
        ));
    }
    fail
}

fn campaign(seed: u64, count: usize, fr3: bool, strict: bool) -> (Vec<String>, usize) {
    let (chain, object, gs, task1) = robot_loop::task_parts(Task::Task1, fr3);
    let q0 = task1.positions()[..7].to_vec();
    let mut rng = Rng::new(seed);
    let mut fail = vec![];
    let mut slipping = 0;
    let mut rejected_rest = 0;
    for case in 0..count {
        // Its poses at rest hold the cube with room (margin ≤ −0.05): a plan whose last pose
        // lets the cube slide at rest cannot end there without dropping it, and the guard
        // rightly keeps the correction that holds it.
        let (m, plan) = loop {
            let m = Move::random(&mut rng, fr3, &q0, chain.limits());
            let plan = m.plan(&q0);
            let margins = evaluate(
                &gs,
                &Predictor::new(&chain, &object)
                    .predict_joint_trajectory(&plan)
                    .unwrap(),
            )
            .margins;
            if margins.first().is_some_and(|x| *x <= -0.05)
                && margins.last().is_some_and(|x| *x <= -0.05)
            {
                break (m, plan);
            }
            rejected_rest += 1;
        };
        let setup = Setup {
            chain: &chain,
            object: &object,
            gsfs: &gs,
            plan: &plan,
        };
        // For a diagnosis: `SLIPGUARD_CASE=n` plays only case n (with `SLIPGUARD_TRACE`).
        if std::env::var("SLIPGUARD_CASE").is_ok_and(|c| c.parse() != Ok(case)) {
            continue;
        }
        let r = robot_loop::play(
            &setup,
            RobotOptions::default(),
            0,
            1_000_000,
            &|_| 1,
            3_000_000_000,
        );
        slipping += usize::from(r.plan_margin > 0.0);
        let name = format!(
            "{} #{case} {:?} {:?} over {:.3} s",
            if m.fr3 { "FR3" } else { "Panda" },
            m.joints,
            m.profile,
            m.duration
        );
        println!(
            "{name}: plan {:+.4}, executed {:+.4}, unresolved {}, corrections {}, lag {:.0} ms, overtime {:.0} ms, blends {}, end {:.1e}, worst {:.2?}",
            r.plan_margin,
            r.worst_margin,
            r.unresolved,
            r.corrections,
            r.lag_ms,
            r.overtime_ms,
            r.blends,
            r.end_error,
            r.worst
        );
        fail.extend(judge(&name, &r, strict));
    }
    println!("{rejected_rest} generated plans set the cube down where it slides at rest: not used");
    (fail, slipping)
}

/// Do no harm, on 100 plans on the Panda: never less safe than the plan, clean unless the
/// guard said `UNRESOLVED`, within the limits, ending on the plan at rest. A reorientation of
/// the plan is undone and the run slowed down instead when it makes its own run (and the
/// time a release needs after it) less safe than the plan, or when its hold makes the object
/// slip where the plan does not, worse than the plan's worst in view, before the hold can be
/// released (to the horizon's end when the plan leaves the joints no room for a release:
/// FR3 #77 at 0.9 of its acceleration limits, +0.314 against +0.137 before this check); a
/// reach made on top of earlier corrections is undone when it leaves what it answers for
/// worse than before it (FR3 #16: +0.099 against the plan's +0.072 before, now −0.035,
/// slowed down); and a run no correction reaches that earlier corrections made worse than
/// planned has them undone (FR3 #17 and #70: +0.288 against +0.283 and +0.101 against
/// +0.090 before). Without these checks 15 of the 200 were less safe.
#[test]
fn generated_plans_on_the_panda_are_never_made_less_safe_and_end_on_the_plan_at_rest() {
    let (fail, slipping) = campaign(26, 100, false, true);
    println!("Panda: {slipping} of 100 plans slip");
    assert!(fail.is_empty(), "{} failures: {fail:#?}", fail.len());
}

/// [`generated_plans_on_the_panda_are_never_made_less_safe_and_end_on_the_plan_at_rest`]
/// on the FR3.
#[test]
fn generated_plans_on_the_fr3_are_never_made_less_safe_and_end_on_the_plan_at_rest() {
    let (fail, slipping) = campaign(2026, 100, true, true);
    println!("FR3: {slipping} of 100 plans slip");
    assert!(fail.is_empty(), "{} failures: {fail:#?}", fail.len());
}
