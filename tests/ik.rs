//! Inverse kinematics: reaches poses produced by forward kinematics, respects limits, fails
//! clearly when the pose is unreachable, and allocates nothing.

mod common;

use nalgebra::{Rotation3, Translation3, Vector3};
use slipguard::robot::ik::{IkError, IkOptions, IkSolver};
use slipguard::robot::{ChainData, panda};
use slipguard::spatial::{Pose, rotation_log};

#[test]
fn reaches_random_reachable_poses_from_a_nearby_seed() {
    let chain = panda::chain();
    let mut data = ChainData::new(&chain);
    let mut ik = IkSolver::new(&chain, IkOptions::default());
    let l = panda::limits();
    let mut rng = common::Rng::new(3);
    let mut q = [0.0; 7];
    let mut worst_iters = 0;
    for _ in 0..200 {
        let goal: Vec<f64> = (0..7)
            .map(|j| rng.uniform(l.q_min[j] + 0.2, l.q_max[j] - 0.2))
            .collect();
        let target = *chain.forward_kinematics(&mut data, &goal).unwrap();
        // Seed: the goal perturbed by up to 0.15 rad per joint.
        let seed: Vec<f64> = goal.iter().map(|g| g + rng.uniform(-0.15, 0.15)).collect();
        let r = ik.solve(&chain, &target, &seed, &seed, &mut q).unwrap();
        worst_iters = worst_iters.max(r.iterations);
        let reached = *chain.forward_kinematics(&mut data, &q).unwrap();
        assert!((reached.translation.vector - target.translation.vector).norm() < 1e-9);
        assert!(rotation_log(&(reached.rotation.inverse() * target.rotation)).norm() < 1e-9);
        assert!(l.check_position(&q).is_none());
    }
    println!("worst iterations {worst_iters}");
}

#[test]
fn tilting_the_flange_by_8_degrees_at_the_ready_pose() {
    let chain = panda::chain();
    let mut data = ChainData::new(&chain);
    let start = *chain
        .forward_kinematics(&mut data, &panda::Q_READY)
        .unwrap();
    let tilt = Rotation3::from_axis_angle(&Vector3::y_axis(), 8f64.to_radians());
    let target = Pose::from_parts(start.translation, tilt * start.rotation);
    let mut ik = IkSolver::new(&chain, IkOptions::default());
    let mut q = [0.0; 7];
    let r = ik
        .solve(&chain, &target, &panda::Q_READY, &panda::Q_READY, &mut q)
        .unwrap();
    assert!(r.position_error < 1e-10 && r.rotation_error < 1e-10);
    let moved: f64 = q
        .iter()
        .zip(&panda::Q_READY)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        moved < 0.5,
        "an 8° tilt should be a small joint change, moved {moved} rad"
    );
}

#[test]
fn unreachable_pose_fails_clearly() {
    let chain = panda::chain();
    let mut ik = IkSolver::new(&chain, IkOptions::default());
    let target = Pose::from_parts(Translation3::new(2.0, 0.0, 0.5), Rotation3::identity());
    let mut q = [0.0; 7];
    let e = ik
        .solve(&chain, &target, &panda::Q_READY, &panda::Q_READY, &mut q)
        .unwrap_err();
    assert!(
        matches!(e, IkError::NotReached { position_error, .. } if position_error > 0.5),
        "{e}"
    );
    assert!(e.to_string().contains("not reached"));
    let e = ik
        .solve(&chain, &target, &[0.0; 6], &panda::Q_READY, &mut q)
        .unwrap_err();
    assert!(matches!(e, IkError::Chain(_)));
}
