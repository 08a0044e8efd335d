use super::*;
use crate::robot::panda;

const DT: u64 = 1_000_000;
const N: usize = 500;

/// A held horizon of `N` samples from t = 0 on joint 1: a bump of 0.05 rad (zero
/// velocity and acceleration at both ends) and, with `end_off`, a quintic move to
/// `end_off` rad at rest.
fn horizon(end_off: f64) -> (Vec<Joints>, Vec<Joints>, Vec<Joints>) {
    let t_end = (N - 1) as f64 * 1e-3;
    let (mut q, mut dq, mut ddq) = (vec![], vec![], vec![]);
    for i in 0..N {
        let s = i as f64 * 1e-3 / t_end;
        let bump = [
            64.0 * (s * (1.0 - s)).powi(3),
            192.0 * (s * (1.0 - s)).powi(2) * (1.0 - 2.0 * s) / t_end,
            384.0 * s * (1.0 - s) * ((1.0 - 2.0 * s).powi(2) - s * (1.0 - s)) / t_end.powi(2),
        ];
        let step = [
            s.powi(3) * (10.0 - 15.0 * s + 6.0 * s * s),
            30.0 * (s * (1.0 - s)).powi(2) / t_end,
            60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / t_end.powi(2),
        ];
        let (mut a, mut b, mut c) = (panda::Q_READY, [0.0; DOF], [0.0; DOF]);
        a[0] += 0.05 * bump[0] + end_off * step[0];
        b[0] = 0.05 * bump[1] + end_off * step[1];
        c[0] = 0.05 * bump[2] + end_off * step[2];
        q.push(a);
        dq.push(b);
        ddq.push(c);
    }
    (q, dq, ddq)
}

/// Plays a guard that sends one horizon at t = 0 and falls silent, against a plan at
/// rest at the ready pose; returns the sources per tick and the follower's statistics.
fn play(end_off: f64) -> (Vec<SetpointSource>, FollowStats) {
    let (q, dq, ddq) = horizon(end_off);
    let flags = vec![0u8; N];
    let g = CorrectedRef {
        t0_ns: 0,
        dt_ns: DT,
        q: &q,
        dq: &dq,
        ddq: &ddq,
        flags: &flags,
    };
    let mut f = Follower::new(&panda::limits(), DT, FollowOptions::default()).unwrap();
    let rest = [panda::Q_READY, [0.0; DOF], [0.0; DOF]];
    let plan = |_t: u64| rest;
    let mut last: Option<[Joints; 3]> = None;
    let mut sources = vec![];
    for k in 0..N as u64 + 600 {
        let sp = f.tick(k * DT, Some(&g), k == 0, &plan);
        let now = [sp.q, sp.dq, sp.ddq];
        if let Some(l) = last {
            assert!(f.continuous(&l, &now), "a step at tick {k}");
        }
        last = Some(now);
        sources.push(sp.source);
    }
    (sources, f.stats())
}

/// The plan of the robot-clock tests: joint 6 swings up to 0.05 rad at 3 Hz from the
/// ready pose for 1.5 s, then rests (well inside the Panda's 2.61 rad/s, 20 rad/s² and
/// 10 000 rad/s³).
fn swing(t_ns: u64) -> [Joints; 3] {
    let t = (t_ns as f64 * 1e-9).min(1.5);
    let w = 2.0 * std::f64::consts::PI * 3.0;
    let moving = t_ns < 1_500_000_000;
    let (mut q, mut dq, mut ddq) = (panda::Q_READY, [0.0; DOF], [0.0; DOF]);
    // A sine under the window 16 s²(1 − s)², s = t / 1.5 s: at rest at both ends.
    let s = t / 1.5;
    let win = 16.0 * (s * (1.0 - s)).powi(2);
    let dwin = 32.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / 1.5;
    let ddwin = 32.0 * (1.0 - 6.0 * s + 6.0 * s * s) / (1.5 * 1.5);
    if moving {
        let (sn, cs) = (w * t).sin_cos();
        q[5] += 0.05 * win * sn;
        dq[5] = 0.05 * (dwin * sn + win * w * cs);
        ddq[5] = 0.05 * (ddwin * sn + 2.0 * dwin * w * cs - win * w * w * sn);
    }
    [q, dq, ddq]
}

/// Plays the swing on the robot's clock with the ticks `gaps(k)` ticks long (1 = on
/// time; 2, 3, 20 = that many milliseconds since the last, the control box extrapolating
/// the commands in between) and returns the commanded position of every 1 ms cycle (the
/// lost ones as the box extrapolates them: `3q₀ − 3q₁ + q₂`, written out here) and the
/// follower's statistics.
fn play_on_robot_clock(gaps: &dyn Fn(u64) -> u64) -> (Vec<Joints>, FollowStats) {
    play_with_unsent(gaps, &|_| false, true)
}

/// The box's substitute for a lost command after `cycles`: `3q₀ − 3q₁ + q₂` (frozen
/// acceleration), or the last command while there are fewer than three.
fn box_extrapolation(cycles: &[Joints]) -> Joints {
    let n = cycles.len();
    if n >= 3 {
        std::array::from_fn(|j| 3.0 * cycles[n - 1][j] - 3.0 * cycles[n - 2][j] + cycles[n - 3][j])
    } else {
        cycles[n - 1]
    }
}

/// [`play_on_robot_clock`] where the robot does not send the setpoint of tick `k` when
/// `unsent(k)` (the box extrapolates that cycle instead), telling the follower so when
/// `tell`.
fn play_with_unsent(
    gaps: &dyn Fn(u64) -> u64,
    unsent: &dyn Fn(u64) -> bool,
    tell: bool,
) -> (Vec<Joints>, FollowStats) {
    let mut f = Follower::new(&panda::limits(), DT, FollowOptions::default()).unwrap();
    let mut cycles: Vec<Joints> = vec![];
    let (mut t, mut k) = (0u64, 0u64);
    while t <= 1_700_000_000 {
        let sp = f.tick(t, None, false, &swing);
        if unsent(k) && !cycles.is_empty() {
            cycles.push(box_extrapolation(&cycles));
            if tell {
                f.not_sent();
            }
        } else {
            cycles.push(sp.q);
        }
        let g = gaps(k).max(1);
        for _ in 1..g {
            cycles.push(box_extrapolation(&cycles));
        }
        t += g * DT;
        k += 1;
    }
    (cycles, f.stats())
}

/// The largest backward differences of the commanded positions per 1 ms cycle, as
/// fractions of the Panda's velocity, acceleration and jerk limits (what a Franka
/// control box checks every cycle).
fn worst_differences(cycles: &[Joints]) -> [f64; 3] {
    let l = panda::limits();
    slipguard_test_support::worst_backward_differences(
        cycles,
        DT as f64 * 1e-9,
        &l.dq_max,
        &l.ddq_max,
        &l.dddq_max,
    )
}

#[test]
fn ticks_of_one_two_and_three_ms_follow_the_plan_without_a_blend_or_a_step() {
    let end = swing(2_000_000_000)[0];
    for (name, gaps) in [
        ("1 ms", &(|_k: u64| 1u64) as &dyn Fn(u64) -> u64),
        ("every 7th 2 ms", &|k: u64| if k % 7 == 3 { 2 } else { 1 }),
        ("every 11th 3 ms", &|k: u64| if k % 11 == 5 { 3 } else { 1 }),
    ] {
        let (cycles, st) = play_on_robot_clock(gaps);
        let w = worst_differences(&cycles);
        println!("{name}: worst v/a/j {w:.3?}, {st:?}");
        assert!(w.iter().all(|x| *x <= 1.0), "{name}: {w:?}");
        assert_eq!(st.blends, 0, "{name}: {st:?}");
        let last = cycles.last().unwrap();
        assert!(
            last.iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-9),
            "{name}"
        );
        if name != "1 ms" {
            assert!(
                st.late_ticks > 10 && st.lost_ticks >= st.late_ticks,
                "{st:?}"
            );
        }
    }
}

#[test]
fn a_tick_of_twenty_ms_mid_swing_rejoins_the_plan_by_a_blend_within_the_limits() {
    // 19 commands lost at 0.6 s, where the swing moves fastest through its turn.
    let (cycles, st) = play_on_robot_clock(&|k| if k == 600 { 20 } else { 1 });
    let w = worst_differences(&cycles[600 + 19..]);
    println!("20 ms: worst v/a/j after the gap {w:.3?}, {st:?}");
    assert_eq!((st.late_ticks, st.lost_ticks), (1, 19), "{st:?}");
    assert!(w.iter().all(|x| *x <= 1.0), "{w:?}");
    assert!(st.blends >= 1, "the extrapolation left the plan: {st:?}");
    let end = swing(2_000_000_000)[0];
    let last = cycles.last().unwrap();
    assert!(last.iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-9));
}

#[test]
fn setpoints_not_sent_mid_blend_are_continued_from_the_boxs_extrapolation() {
    // A 20 ms gap at 0.6 s starts a blend back to the swing (jerk near the limits); the
    // robot then sends none of every 5th setpoint for the next 300 ms, which the box
    // replaces by its extrapolation. Told so, the follower continues from what the box
    // commanded, and every 1 ms cycle stays within the limits.
    let gaps = |k: u64| if k == 600 { 20 } else { 1 };
    let unsent = |k: u64| (601..900).contains(&k) && k.is_multiple_of(5);
    let (cycles, st) = play_with_unsent(&gaps, &unsent, true);
    let w = worst_differences(&cycles[600 + 19..]);
    println!("told: worst v/a/j {w:.3?}, {st:?}");
    assert!(w.iter().all(|x| *x <= 1.0), "{w:?}");
    let n = (0..2000).filter(|k| unsent(*k)).count() as u64;
    assert!(st.blends >= 1 && st.unsent_ticks == n, "{st:?}");
    let end = swing(2_000_000_000)[0];
    let last = cycles.last().unwrap();
    assert!(last.iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-9));
    // Not told, it differences its next setpoints against a command the box never got.
    let (cycles, _) = play_with_unsent(&gaps, &unsent, false);
    let w = worst_differences(&cycles[600 + 19..]);
    println!("not told: worst v/a/j {w:.3?}");
    assert!(w.iter().any(|x| *x > 1.0), "{w:?}");
}

#[test]
fn the_same_time_twice_repeats_the_last_setpoint() {
    let mut f = Follower::new(&panda::limits(), DT, FollowOptions::default()).unwrap();
    let a = f.tick(100 * DT, None, false, &swing);
    let b = f.tick(100 * DT, None, false, &swing);
    assert_eq!((a.q, a.dq), (b.q, b.dq));
    assert_eq!(f.stats().repeated_ticks, 1);
}

#[test]
fn a_silent_guards_horizon_that_ends_on_the_plan_is_executed_to_its_end() {
    let (src, stats) = play(0.0);
    assert_eq!(stats.guard_lost, 1);
    assert!(
        src[..N].iter().all(|s| *s == SetpointSource::Guard),
        "left before its end"
    );
    assert!(src[N..].iter().all(|s| *s == SetpointSource::Plan));
    assert_eq!(stats.blends, 0, "{stats:?}");
}

#[test]
fn a_silent_guards_horizon_that_ends_off_the_plan_is_left_by_a_blend_before_its_end() {
    let (src, stats) = play(0.02);
    let blend_from = src
        .iter()
        .position(|s| *s == SetpointSource::BlendToPlan)
        .expect("a blend back to the plan");
    // Left `blend_s` (0.2 s) before the end, not later.
    assert!(blend_from <= N - 199, "blend from tick {blend_from}");
    assert!(
        src[..blend_from]
            .iter()
            .all(|s| *s == SetpointSource::Guard)
    );
    assert!(stats.blends >= 1 && *src.last().unwrap() == SetpointSource::Plan);
}

#[test]
fn a_late_answer_then_a_three_ms_tick_never_steps_in_the_boxs_differences() {
    // franka-sim on CI: an answer too late to send (the box extrapolates its cycle), the
    // next state 3 ms later (two more extrapolated), and often that answer late too. The
    // first setpoint after them is one the box's differences accept but that its own
    // derivatives do not continue; the blend that the next one needs then started from the
    // setpoint's claimed state, and its first commands stepped up to 1.4 × the jerk limit
    // in the box's differences (the reflex `joint_motion_generator_acceleration_
    // discontinuity`). Every offset through the swing, both gaps, with and without the
    // second late answer.
    let end = swing(2_000_000_000)[0];
    let mut worst = [0.0f64; 3];
    let mut rebased = 0;
    for k0 in (100..1400).step_by(7) {
        for (gap, second) in [(2, false), (2, true), (3, false), (3, true)] {
            let gaps = move |k: u64| if k == k0 { gap } else { 1 };
            let unsent = move |k: u64| k == k0 || (second && k == k0 + 1);
            let (cycles, st) = play_with_unsent(&gaps, &unsent, true);
            let w = worst_differences(&cycles);
            assert!(
                w.iter().all(|x| *x <= 1.0),
                "at tick {k0}, {gap} ms, second late {second}: {w:?} {st:?}"
            );
            let last = cycles.last().unwrap();
            assert!(last.iter().zip(&end).all(|(a, b)| (a - b).abs() < 1e-9));
            rebased += st.rebased_blends;
            for (w, x) in worst.iter_mut().zip(w) {
                *w = w.max(x);
            }
        }
    }
    println!("worst v/a/j {worst:.3?}, {rebased} blends rebased");
    assert!(rebased > 0, "no blend was rebased: the test tests nothing");
}

#[test]
fn random_late_ticks_and_unsent_answers_never_step_in_the_boxs_differences() {
    // 200 seeded patterns over the swing: 2 % of ticks 2 ms, 1 % 3 ms, 0.2 % 5 ms, 0.1 %
    // 9 ms (CI's other franka-sim stop: 8 commands extrapolated, the first after them
    // accepted, the blend after it at 1.36 × the jerk limit), and 4 % of the answers too
    // late to send. Before blends were rebased on the box's history, 103 of 300 such
    // patterns (without the 9 ms ticks) stepped past the limits, up to 1.1 × the
    // acceleration and 1.6 × the jerk limit.
    let mut worst = [0.0f64; 3];
    let (mut blends, mut rebased) = (0, 0);
    for seed in 0..200u64 {
        // splitmix64 of the tick, the seed and what is drawn: a pattern that repeats.
        let draw = move |k: u64, what: u64| {
            let mut x = (k ^ (seed << 20) ^ (what << 40)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            x ^= x >> 29;
            x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x ^= x >> 32;
            x % 1000
        };
        let gaps = move |k: u64| match draw(k, 1) {
            0..20 => 2,
            20..30 => 3,
            30..32 => 5,
            32..33 => 9,
            _ => 1,
        };
        let unsent = move |k: u64| draw(k, 2) < 40;
        let (cycles, st) = play_with_unsent(&gaps, &unsent, true);
        let w = worst_differences(&cycles);
        assert!(w.iter().all(|x| *x <= 1.0), "seed {seed}: {w:?} {st:?}");
        blends += st.blends;
        rebased += st.rebased_blends;
        for (a, b) in worst.iter_mut().zip(w) {
            *a = a.max(b);
        }
    }
    println!("worst v/a/j {worst:.3?}, {blends} blends, {rebased} rebased");
    assert!(rebased > 0, "no blend was rebased: the test tests nothing");
}
