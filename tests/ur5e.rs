//! A 6-joint arm from a URDF (issue 13): the UR5e of `src/scenario/data/ur5e.urdf`, written from
//! Universal Robots' published DH parameters, against those parameters; and Task 1's cube
//! on its plate swung by the UR5e's base joint, whose slip the offline guard finds and
//! corrects with 6-joint re-timing, IK and (where needed) local slow-down.

mod common;

use std::path::Path;

use nalgebra::Matrix4;
use slipguard::grasp::Gsfs;
use slipguard::guard::{GuardOptions, first_limit_violation, optimize};
use slipguard::io::read_grasp;
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;
use slipguard::robot::ChainData;
use slipguard::trajectory::JointTrajectory;

const D: [f64; 6] = [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996];
const A: [f64; 6] = [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0];
const ALPHA: [f64; 6] = [
    std::f64::consts::FRAC_PI_2,
    0.0,
    0.0,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];
/// The tool pointing down (a common UR "home").
const Q_DOWN: [f64; 6] = [
    0.0,
    -std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];

/// The tool pose by the standard DH product `Π Rz(θ) Tz(d) Tx(a) Rx(α)`.
fn dh(q: &[f64]) -> Matrix4<f64> {
    let mut t = Matrix4::identity();
    for i in 0..6 {
        let (ct, st) = (q[i].cos(), q[i].sin());
        let (ca, sa) = (ALPHA[i].cos(), ALPHA[i].sin());
        #[rustfmt::skip]
        let link = Matrix4::new(
            ct, -st * ca, st * sa, A[i] * ct,
            st, ct * ca, -ct * sa, A[i] * st,
            0.0, sa, ca, D[i],
            0.0, 0.0, 0.0, 1.0,
        );
        t *= link;
    }
    t
}

fn grasp() -> (slipguard::io::GraspSpec, slipguard::robot::Chain) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/scenario/data/ur5e_cube.toml");
    let g = read_grasp(&path).unwrap();
    let chain = g.chain(&path).unwrap();
    (g, chain)
}

#[test]
fn the_urdf_is_the_published_dh_chain() {
    let (_, chain) = grasp();
    assert_eq!(chain.dof(), 6);
    let mut data = ChainData::new(&chain);
    let mut worst = 0.0f64;
    for k in 0..50 {
        let q: Vec<f64> = (0..6)
            .map(|j| ((k * 7 + j * 3) as f64 * 0.731).sin() * 3.0)
            .collect();
        let got = *chain.forward_kinematics(&mut data, &q).unwrap();
        let want = dh(&q);
        let m = got.to_homogeneous();
        worst = worst.max((m - want).abs().max());
    }
    assert!(worst < 1e-12, "URDF vs DH: {worst}");
    // The pose used below points the tool down.
    let t = dh(&Q_DOWN);
    assert!((t[(2, 2)] + 1.0).abs() < 1e-12);
    let l = chain.limits();
    assert!(
        l.dq_max
            .iter()
            .all(|&v| (v - std::f64::consts::PI).abs() < 1e-15)
    );
    // The URDF has no acceleration or jerk limits; the grasp file's `[limits]` adds them.
    assert_eq!(l.ddq_max, vec![15.0; 6]);
    assert_eq!(l.dddq_max, vec![1500.0; 6]);
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/scenario/data/ur5e.urdf");
    let bare = slipguard::robot::Chain::from_urdf_file(&urdf, Some("base_link"), "tool0").unwrap();
    assert!(bare.limits().ddq_max.iter().all(|v| v.is_infinite()));
    assert!(bare.limits().dddq_max.iter().all(|v| v.is_infinite()));
    assert_eq!(bare.limits().dq_max, l.dq_max);
}

#[test]
fn a_fast_base_swing_slips_and_is_corrected_on_six_joints() {
    let (g, chain) = grasp();
    // Rest 0.2 s, then the base turns by −1 rad in 0.8 s (a quintic: up to 9 rad/s², so about
    // 5 m/s² sideways at the tool), rest to 2 s.
    let (dt, n) = (0.001, 2001);
    let s = |t: f64| {
        let x = ((t - 0.2) / 0.8).clamp(0.0, 1.0);
        (
            10.0 * x.powi(3) - 15.0 * x.powi(4) + 6.0 * x.powi(5),
            (30.0 * x * x - 60.0 * x.powi(3) + 30.0 * x.powi(4)) / 0.8,
            (60.0 * x - 180.0 * x * x + 120.0 * x.powi(3)) / 0.64,
        )
    };
    let (mut q, mut dq, mut ddq) = (vec![], vec![], vec![]);
    for i in 0..n {
        let (p, v, a) = s(i as f64 * dt);
        for (j, &qj) in Q_DOWN.iter().enumerate() {
            q.push(qj - if j == 0 { p } else { 0.0 });
            dq.push(if j == 0 { -v } else { 0.0 });
            ddq.push(if j == 0 { -a } else { 0.0 });
        }
    }
    let traj = JointTrajectory::new(0.0, dt, 6, q, Some(dq), Some(ddq)).unwrap();
    // The built-in scenario is this trajectory.
    let (_, _, builtin) = slipguard::scenario::ur5e_swing().unwrap();
    assert_eq!(builtin.positions(), traj.positions());
    assert_eq!(first_limit_violation(&chain, &traj), None);
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let margins = |t: &JointTrajectory| {
        let object = g.object();
        let mut p = Predictor::new(&chain, &object);
        evaluate(&gs, &p.predict_joint_trajectory(t).unwrap())
    };
    let before = margins(&traj);
    assert!(
        before.worst_margin > 0.0,
        "no slip predicted: {}",
        before.worst_margin
    );
    let r = optimize(&chain, &g.object(), &gs, &traj, &GuardOptions::default()).unwrap();
    println!(
        "UR5e swing: min margin {:.4} → {:.4}; {} corrections {:?}, {} slow-downs (+{:.3} s)",
        before.worst_margin,
        r.margins.worst_margin,
        r.corrections.len(),
        r.corrections
            .iter()
            .map(|c| (c.t, c.angle_deg))
            .collect::<Vec<_>>(),
        r.slowdowns.len(),
        r.duration_after - r.duration_before
    );
    assert!(
        r.unresolved.is_empty() && r.slowdown.is_none(),
        "{:?}",
        r.unresolved
    );
    assert!(!r.corrections.is_empty() || !r.slowdowns.is_empty());
    let out = &r.trajectory;
    assert_eq!(out.dof(), 6);
    // Clean from scratch, inside every limit, every step within limit·dt.
    let after = margins(out);
    assert!(
        after.margins.iter().all(|&m| m <= -0.01),
        "{}",
        after.worst_margin
    );
    common::assert_within_limits_and_steps(&chain, out);
    // Before the first correction window: the input's samples, bit for bit.
    let first = r
        .corrections
        .iter()
        .map(|c| c.window_start)
        .chain(r.slowdowns.iter().map(|s| s.start))
        .fold(f64::INFINITY, f64::min);
    let k0 = (first / dt).round() as usize;
    assert!(k0 > 0);
    assert!(out.positions()[..k0 * 6] == traj.positions()[..k0 * 6]);
    assert!(out.velocities()[..k0 * 6] == traj.velocities()[..k0 * 6]);

    // Local slow-down alone, on six joints: also clean, with time added.
    let o = GuardOptions {
        strategy: slipguard::guard::Strategy::SlowOnly,
        ..GuardOptions::default()
    };
    let r = optimize(&chain, &g.object(), &gs, &traj, &o).unwrap();
    assert!(
        r.unresolved.is_empty() && !r.slowdowns.is_empty(),
        "{:?}",
        r.unresolved
    );
    let after = margins(&r.trajectory);
    assert!(
        after.margins.iter().all(|&m| m <= -0.01),
        "{}",
        after.worst_margin
    );
    assert_eq!(first_limit_violation(&chain, &r.trajectory), None);
    println!(
        "slow-down only: +{:.3} s",
        r.duration_after - r.duration_before
    );
}
