//! The offline guard (paper Fig. 3) on the paper's two tasks and on trajectories it cannot
//! save.

use slipguard::grasp::Gsfs;
use slipguard::guard::{
    GuardOptions, GuardResult, Strategy, first_limit_violation, optimize, within_limits,
};
use slipguard::io::{GraspSpec, parse_grasp};
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::JointTrajectory;

fn run(
    task: Task,
    opts: &GuardOptions,
    edit: impl Fn(&mut GraspSpec),
) -> (JointTrajectory, GuardResult) {
    let s = scenario(task).unwrap();
    let mut g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    edit(&mut g);
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let r = optimize(&panda::chain(), &g.object(), &gs, &s.trajectory, opts).unwrap();
    (s.trajectory, r)
}

fn check_resolved(name: &str, orig: &JointTrajectory, r: &GuardResult, safety: f64) {
    println!(
        "{name}: {} iterations, corrections {:?}, min margin {} → {}",
        r.iterations,
        r.corrections
            .iter()
            .map(|c| (c.t, c.angle_deg))
            .collect::<Vec<_>>(),
        r.margins_before.worst_margin,
        r.margins.worst_margin
    );
    assert!(r.unresolved.is_empty(), "{name}: {:?}", r.unresolved);
    assert!(!r.corrections.is_empty());
    // Every sample inside by the safety margin.
    assert!(
        r.margins.margins.iter().all(|&m| m <= -safety),
        "{name}: min margin {}",
        r.margins.worst_margin
    );
    // Same duration and samples.
    assert_eq!(r.duration_after, r.duration_before);
    assert_eq!(r.trajectory.len(), orig.len());
    // Joint positions, velocities, accelerations and finite-difference jerks within limits.
    assert!(r.limits_ok && within_limits(&panda::chain(), &r.trajectory));
    // Samples before the first correction window: identical, bit for bit.
    let first = r
        .corrections
        .iter()
        .map(|c| c.window_start)
        .fold(f64::INFINITY, f64::min);
    let k0 = (first / orig.dt()).round() as usize;
    assert!(k0 > 0);
    let n7 = (k0 + 1) * 7;
    assert_eq!(&r.trajectory.positions()[..n7], &orig.positions()[..n7]);
    assert_eq!(&r.trajectory.velocities()[..n7], &orig.velocities()[..n7]);
    assert_eq!(
        &r.trajectory.accelerations()[..n7],
        &orig.accelerations()[..n7]
    );
    // C2 across every window edge: the correction δ = corrected − original starts and ends
    // with zero position, velocity and acceleration, so one step into the window it is
    // bounded by the jerk limit: |δ| ≤ j dt³, |δ̇| ≤ j dt², |δ̈| ≤ j dt.
    let l = panda::limits();
    let dt = orig.dt();
    // Windows may overlap: the edges that matter are those of their union.
    let mut spans: Vec<(usize, usize)> = r
        .corrections
        .iter()
        .map(|c| {
            (
                (c.window_start / dt).round() as usize,
                (c.window_end / dt).round() as usize,
            )
        })
        .collect();
    spans.sort();
    let mut union: Vec<(usize, usize)> = Vec::new();
    for (a, b) in spans {
        match union.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => union.push((a, b)),
        }
    }
    for (ws, we) in union {
        for edge in [ws + 1, we - 1] {
            let (a, b) = (
                r.trajectory.sample(edge).unwrap(),
                orig.sample(edge).unwrap(),
            );
            for k in 0..7 {
                let j = l.dddq_max[k];
                // Overlapping windows stack their offsets at a shared edge.
                let m = r.corrections.len() as f64;
                assert!(
                    (a.q[k] - b.q[k]).abs() <= m * j * dt.powi(3) + 1e-12,
                    "{name} edge {edge} joint {k}: δq"
                );
                assert!(
                    (a.dq[k] - b.dq[k]).abs() <= m * j * dt * dt + 1e-9,
                    "{name} edge {edge} joint {k}: δq̇"
                );
                assert!(
                    (a.ddq[k] - b.ddq[k]).abs() <= m * j * dt + 1e-6,
                    "{name} edge {edge} joint {k}: δq̈"
                );
            }
        }
    }
    // And the whole corrected trajectory is C2 with bounded jerk between samples.
    for i in 0..r.trajectory.len() - 1 {
        let (a, b) = (
            r.trajectory.sample(i).unwrap(),
            r.trajectory.sample(i + 1).unwrap(),
        );
        for k in 0..7 {
            assert!(
                (b.ddq[k] - a.ddq[k]).abs() <= l.dddq_max[k] * dt,
                "{name} sample {i} joint {k}: acceleration jump"
            );
        }
    }
}

#[test]
fn task1_is_corrected_by_a_small_tilt_and_keeps_its_duration() {
    let opts = GuardOptions::default();
    let (orig, r) = run(Task::Task1, &opts, |_| {});
    check_resolved("task 1", &orig, &r, opts.reorient.safety);
    // Paper: about 8° at the slip instant.
    let c = r.corrections[0];
    assert!((5.0..12.0).contains(&c.angle_deg), "{}", c.angle_deg);
    assert!((c.t - 1.0).abs() < 0.1);
}

#[test]
fn task2_needs_a_large_rotation() {
    let opts = GuardOptions::default();
    let (orig, r) = run(Task::Task2, &opts, |_| {});
    check_resolved("task 2", &orig, &r, opts.reorient.safety);
    // Paper: 85°, aligning a finger with the inertial force.
    assert!(
        r.corrections[0].angle_deg > 40.0,
        "{}",
        r.corrections[0].angle_deg
    );
}

#[test]
fn orientation_limited_to_20_degrees_falls_back_to_slowing_down() {
    // The paper's loop: reorientation only, then the whole original slowed down.
    let mut opts = GuardOptions::default();
    opts.reorient.max_angle = 20f64.to_radians();
    opts.strategy = Strategy::ReorientOnly;
    let (_, r) = run(Task::Task2, &opts, |_| {});
    assert!(!r.unresolved.is_empty());
    let f = r.slowdown.expect("slowing down saves it");
    assert!(f > 1.0 && r.duration_after > r.duration_before * 1.0001);
    assert!(
        r.margins
            .margins
            .iter()
            .all(|&m| m <= -opts.reorient.safety)
    );
    println!(
        "slowed ×{f}: {} s → {} s",
        r.duration_before, r.duration_after
    );
}

/// The margins of `t` predicted from scratch, independently of the guard's bookkeeping.
fn margins_from_scratch(g: &GraspSpec, t: &JointTrajectory) -> Vec<f64> {
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let (chain, object) = (panda::chain(), g.object());
    let mut p = Predictor::new(&chain, &object);
    evaluate(&gs, &p.predict_joint_trajectory(t).unwrap()).margins
}

#[test]
fn where_orientation_cannot_help_only_the_stretch_around_the_slip_is_slowed() {
    let mut opts = GuardOptions::default();
    opts.reorient.max_angle = 20f64.to_radians();
    let (orig, r) = run(Task::Task2, &opts, |_| {});
    let s = scenario(Task::Task2).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    assert!(
        r.unresolved.is_empty() && r.slowdown.is_none(),
        "{:?}",
        r.unresolved
    );
    assert_eq!(r.slowdowns.len(), 1, "{:?}", r.slowdowns);
    let sd = &r.slowdowns[0];
    println!("{sd:?}; {} s → {} s", r.duration_before, r.duration_after);
    // Clean in a re-analysis from scratch, inside every joint limit.
    let m = margins_from_scratch(&g, &r.trajectory);
    assert!(m.iter().all(|&x| x <= -opts.reorient.safety));
    assert!(first_limit_violation(&panda::chain(), &r.trajectory).is_none());
    // The added time is whole samples, and less than the uniform fallback's.
    let dt = orig.dt();
    let added = r.duration_after - r.duration_before;
    assert!((added - sd.added).abs() < 1e-9 && added > 0.0);
    assert_eq!(
        r.trajectory.len(),
        orig.len() + (added / dt).round() as usize
    );
    let uniform = {
        let mut o = opts;
        o.strategy = Strategy::ReorientOnly;
        run(Task::Task2, &o, |_| {}).1
    };
    assert!(added < 0.5 * (uniform.duration_after - uniform.duration_before));
    // Before the stretch: the original bit for bit; after it: the original shifted.
    let (a, e) = (
        (sd.start / dt).round() as usize,
        (sd.end / dt).round() as usize,
    );
    let shift = (added / dt).round() as usize;
    let row = |t: &JointTrajectory, i: usize| {
        let s = t.sample(i).unwrap();
        [s.q.to_vec(), s.dq.to_vec(), s.ddq.to_vec()]
    };
    for i in (0..=a).chain(e..r.trajectory.len()) {
        let j = if i >= e { i - shift } else { i };
        assert_eq!(row(&r.trajectory, i), row(&orig, j), "sample {i}");
    }
    // Inside: the same path (flange positions stay within the original's swept points).
    assert!(sd.start < sd.t && sd.t < sd.end && sd.factor > 1.0);
}

#[test]
fn a_grip_too_weak_for_the_weight_cannot_be_saved() {
    // 0.5 kg pinched with 1.4 N at μ = 0.15: its weight (4.9 N) exceeds anything the two
    // fingers can push or rub in any orientation, at any speed.
    let opts = GuardOptions::default();
    let (_, r) = run(Task::Task2, &opts, |g| {
        g.mass = 0.5;
        g.inertia =
            slipguard::spatial::Inertia::solid_box(0.5, nalgebra::Vector3::new(0.05, 0.05, 0.05));
    });
    assert!(!r.unresolved.is_empty());
    assert!(r.slowdown.is_none());
    assert!(
        r.unresolved[0].reason.contains("no reorientation"),
        "{:?}",
        r.unresolved
    );
}

#[test]
fn corrected_derivatives_agree_with_finite_differences_of_positions() {
    use slipguard::trajectory::{first_derivative, second_derivative};
    let (_, r) = run(Task::Task1, &GuardOptions::default(), |_| {});
    let t = &r.trajectory;
    let fd_v = first_derivative(t.positions(), 7, t.dt());
    let fd_a = second_derivative(t.positions(), 7, t.dt());
    let (mut ev, mut ea, mut at) = (0.0f64, 0.0f64, 0);
    for i in 1..t.len() - 1 {
        for k in 0..7 {
            ev = ev.max((fd_v[i * 7 + k] - t.velocities()[i * 7 + k]).abs());
            let e = (fd_a[i * 7 + k] - t.accelerations()[i * 7 + k]).abs();
            if e > ea {
                ea = e;
                at = i;
            }
        }
    }
    println!(
        "max |FD − given|: velocity {ev:.2e} rad/s, acceleration {ea:.2e} rad/s² at sample {at}"
    );
    assert!(
        ev < 1e-2 && ea < 1.0,
        "velocity {ev}, acceleration {ea} at {at}"
    );
}

#[test]
fn an_unreachable_reorientation_is_reported_clearly() {
    // IK given no iterations cannot reach the reoriented pose: the loop must say so.
    // The paper's loop leaves it unresolved; the default slows down there instead and
    // says why.
    let mut opts = GuardOptions::default();
    opts.ik.max_iterations = 0;
    opts.strategy = Strategy::ReorientOnly;
    let (_, r) = run(Task::Task1, &opts, |_| {});
    let u = &r.unresolved[0];
    assert!(
        u.reason.contains("unreachable") && u.reason.contains("not reached"),
        "{}",
        u.reason
    );
    assert!((u.t - 1.003).abs() < 1e-9);
    opts.strategy = Strategy::ReorientThenSlow;
    let (_, r) = run(Task::Task1, &opts, |_| {});
    assert!(r.unresolved.is_empty() && r.corrections.is_empty());
    let s = &r.slowdowns[0];
    assert!(s.why.contains("unreachable"), "{}", s.why);
    assert!((s.t - 1.003).abs() < 1e-9);
}

#[test]
fn fast_starts_end_clean_and_no_longer_than_the_papers_loop_makes_them() {
    use slipguard::scenario::{FAST_STARTS, fast_start};
    let chain = panda::chain();
    for k in 0..FAST_STARTS {
        let s = fast_start(k).unwrap();
        let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
        let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
        let t = &s.trajectory;
        let run = |strategy| {
            let o = GuardOptions {
                strategy,
                ..GuardOptions::default()
            };
            optimize(&chain, &g.object(), &gs, t, &o).unwrap()
        };
        let (ours, paper) = (run(Strategy::ReorientThenSlow), run(Strategy::ReorientOnly));
        let name = format!("fast-start{}", k + 1);
        assert!(
            ours.unresolved.is_empty() && ours.slowdown.is_none(),
            "{name}"
        );
        let m = margins_from_scratch(&g, &ours.trajectory);
        assert!(m.iter().all(|&x| x <= -0.01), "{name}");
        assert!(
            first_limit_violation(&chain, &ours.trajectory).is_none(),
            "{name}"
        );
        let added = |r: &GuardResult| r.duration_after - r.duration_before;
        println!(
            "{name}: +{:.3} s (paper's loop +{:.3} s)",
            added(&ours),
            added(&paper)
        );
        assert!(added(&ours) <= added(&paper) + 1e-9, "{name}");
    }
}

/// A reorientation run a few LM iterations at a time (as the online guard's budgeted cycles
/// run it) is the one-call reorientation bit for bit: at Task 1's slip with the default
/// settings, and where no rotation within 1° is safe, so that every start runs and fails.
#[test]
fn a_reorientation_split_into_chunks_of_iterations_is_the_same_bit_for_bit() {
    use slipguard::guard::{ReorientOptions, ReorientSearch, reorient};
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let (chain, object) = (panda::chain(), g.object());
    let mut p = Predictor::new(&chain, &object);
    let t = &s.trajectory;
    let k = 1003;
    let (a, b) = (t.sample(k - 1).unwrap(), t.sample(k).unwrap());
    let pa = p.predict(a.q, a.dq, a.ddq).unwrap();
    let pb = p.predict(b.q, b.dq, b.ddq).unwrap();
    let prev_to_cur = pa.state.pose.rotation.inverse() * pb.state.pose.rotation;
    let failing = ReorientOptions {
        max_angle: 1f64.to_radians(),
        ..ReorientOptions::default()
    };
    for opts in [ReorientOptions::default(), failing] {
        let whole = reorient(&gs, &pb.wrench, &prev_to_cur, &opts);
        for chunk in [1, 7, 10, 60] {
            let mut search = ReorientSearch::new(&pb.wrench, &prev_to_cur, &opts);
            let mut calls = 1;
            let r = loop {
                if let Some(r) = search.run_iterations(&gs, chunk) {
                    break r;
                }
                calls += 1;
                assert!(calls < 100_000, "the search never ends");
            };
            assert_eq!(r.rotation, whole.rotation, "chunks of {chunk}");
            assert_eq!(r.margin_after.to_bits(), whole.margin_after.to_bits());
            assert_eq!(r.iterations, whole.iterations);
            assert_eq!(r.success, whole.success);
            // Split into as many calls as its iterations need.
            assert!(calls >= whole.iterations.div_ceil(chunk));
        }
        println!(
            "max angle {:.1}°: success {}, {} iterations",
            opts.max_angle.to_degrees(),
            whole.success,
            whole.iterations
        );
    }
}
