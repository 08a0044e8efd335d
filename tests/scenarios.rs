//! The built-in scenarios: inside the Panda's limits, and slipping where the paper says.

use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};

/// Every sample of `j` inside the Panda's position, velocity, acceleration and
/// (finite-difference) jerk limits, at rest at both ends.
fn feasible_and_at_rest(name: &str, j: &slipguard::trajectory::JointTrajectory) {
    let l = panda::limits();
    let jerk = j.jerks();
    for (i, smp) in j.samples().enumerate() {
        assert!(l.check_position(smp.q).is_none(), "{name} sample {i}");
        assert!(l.check_velocity(smp.dq).is_none(), "{name} sample {i}");
        assert!(
            l.check_acceleration(smp.ddq).is_none(),
            "{name} sample {i}: {:?}",
            l.check_acceleration(smp.ddq)
        );
        assert!(
            l.check_jerk(&jerk[i * 7..i * 7 + 7]).is_none(),
            "{name} sample {i}"
        );
    }
    for k in [0, j.len() - 1] {
        let s = j.sample(k).unwrap();
        assert!(
            s.dq.iter().chain(s.ddq).all(|x| x.abs() < 1e-6),
            "{name} sample {k}"
        );
    }
}

struct Outcome {
    first: f64,
    worst_t: f64,
    wrench: [f64; 6],
}

fn run(task: Task) -> Outcome {
    let s = scenario(task).unwrap();
    let j = &s.trajectory;
    assert!(j.len() == 2001 || j.len() == 2501);
    feasible_and_at_rest(&format!("{task:?}"), j);
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let (chain, object) = (panda::chain(), g.object());
    let mut p = Predictor::new(&chain, &object);
    let series = p.predict_joint_trajectory(j).unwrap();
    let m = evaluate(&gs, &series);
    let v = m.violations.first().copied().unwrap();
    let k = (v.worst_t / j.dt()).round() as usize;
    Outcome {
        first: v.start,
        worst_t: v.worst_t,
        wrench: series.samples[k].wrench.to_array(),
    }
}

#[test]
fn task1_slips_sideways_when_the_contact_is_unloaded() {
    let o = run(Task::Task1);
    println!(
        "task 1: first violation {} s, worst at {} s, wrench {:?}",
        o.first, o.worst_t, o.wrench
    );
    // Paper: slip at t = 1.05 s with f = (−0.105, 0, 0.279) N and no moment.
    assert!((0.8..1.1).contains(&o.worst_t));
    let [nx, ny, nz, fx, fy, fz] = o.wrench;
    assert!(nx.abs() < 1e-6 && ny.abs() < 1e-6 && nz.abs() < 1e-6 && fy.abs() < 1e-4);
    assert!(
        fx < -0.35 * fz && fz < 0.037 * 9.81,
        "lateral {fx}, normal {fz}"
    );
}

#[test]
fn task2_slips_when_it_swings_up() {
    let o = run(Task::Task2);
    println!(
        "task 2: first violation {} s, worst at {} s, wrench {:?}",
        o.first, o.worst_t, o.wrench
    );
    // Paper: slip at t = 0.9 s when the motion reverses upwards (here the moves start
    // 0.15 s later, which leaves room before the slip for the correction).
    assert!((0.95..1.2).contains(&o.worst_t));
    // z_B points down (the gripper points down): swinging up needs more than the weight
    // along −z_B, more than the two fingers' friction holds (2 · 0.15 · 1.4 N).
    assert!(-o.wrench[5] > 0.037 * 9.81 && o.wrench[5].hypot(o.wrench[3]) > 0.42);
}

/// Every sample inside the Panda's limits (jerks by finite differences), at rest at both
/// ends; returns the predicted violations with the Task 1 cube.
fn generated_checks(name: &str, s: &slipguard::scenario::Scenario) -> usize {
    let j = &s.trajectory;
    feasible_and_at_rest(name, j);
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let (chain, object) = (panda::chain(), g.object());
    let mut p = Predictor::new(&chain, &object);
    evaluate(&gs, &p.predict_joint_trajectory(j).unwrap())
        .violations
        .len()
}

#[test]
fn fast_starts_are_feasible_and_slip_soon_after_rest() {
    use slipguard::scenario::{FAST_STARTS, fast_start};
    for k in 0..FAST_STARTS {
        let s = fast_start(k).unwrap();
        let name = format!("fast-start{}", k + 1);
        assert_eq!(s.trajectory.len(), 2001);
        assert!(generated_checks(&name, &s) > 0, "{name} does not slip");
    }
    assert!(fast_start(FAST_STARTS).is_err());
}

#[test]
fn pick_and_place_is_feasible_and_slips_many_times() {
    let s = slipguard::scenario::pick_and_place(60.0, 3).unwrap();
    assert_eq!(s.trajectory.len(), 60_001);
    let slips = generated_checks("pick-and-place", &s);
    // Moves of 1.5–4.5 m/s² against a cube that slips above ~3: many, but not all.
    assert!((5..60).contains(&slips), "{slips} slips in 60 s");
    // Deterministic for a seed, different for another.
    let again = slipguard::scenario::pick_and_place(60.0, 3).unwrap();
    assert_eq!(again.trajectory.positions(), s.trajectory.positions());
    let other = slipguard::scenario::pick_and_place(60.0, 4).unwrap();
    assert_ne!(other.trajectory.positions(), s.trajectory.positions());
}
