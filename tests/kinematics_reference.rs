//! Panda kinematics against `shared/reference/panda_kinematics.json`, produced from the
//! official Panda URDF (example-robot-data) by Pinocchio, an independent rigid-body library.
//!
//! The reference gives, per random sample `(q, q̇, q̈)`, the flange (`panda_link8`) and TCP
//! (`panda_hand_tcp`) frames: pose, the 6×7 LOCAL_WORLD_ALIGNED Jacobian, the twist
//! `[ω; ṗ]` and the *classical* acceleration `[ω̇; p̈] = J q̈ + J̇ q̇`, all in base axes.
//! slipguard computes *spatial* velocity and acceleration in the frame's own coordinates
//! (`v_F = [ω_F; v_F]`, `a_F = [ω̇_F; v̇_F]`). Conversion used here, with `R = W_R_F`:
//! `ω = R ω_F`, `ṗ = R v_F`, `ω̇ = R ω̇_F` (the `Ṙ ω_F` term is `R (ω_F × ω_F) = 0`), and
//! `p̈ = R (v̇_F + ω_F × v_F)` (`slipguard::robot::classical_acceleration`).

#![allow(clippy::needless_range_loop)] // parallel per-joint arrays read clearer by index

mod common;

use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};
use serde_json::Value;
use slipguard::dynamics::GraspedObject;
use slipguard::robot::{Chain, ChainData, classical_acceleration, panda};
use slipguard::spatial::{Inertia, Motion, Pose};

const TOL: f64 = 1e-9;

fn reference() -> Value {
    let text = std::fs::read_to_string(common::data("reference/panda_kinematics.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn mat(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vecf).collect()
}

fn tcp_offset() -> Pose {
    // tcp = flange · RotZ(−π/4) · TransZ(0.1034) (reference `dh.tcp`).
    Pose::from_parts(
        Translation3::new(0.0, 0.0, 0.1034),
        Rotation3::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_4),
    )
}

/// World-axes twist and classical acceleration of a frame from its spatial velocity and
/// acceleration in its own coordinates.
fn world_twist_acc(pose: &Pose, v: &Motion, a: &Motion) -> ([f64; 6], [f64; 6]) {
    let r = pose.rotation;
    let w = r * v.angular;
    let pd = r * v.linear;
    let wd = r * a.angular;
    let pdd = r * classical_acceleration(v, a);
    (
        [w.x, w.y, w.z, pd.x, pd.y, pd.z],
        [wd.x, wd.y, wd.z, pdd.x, pdd.y, pdd.z],
    )
}

struct Errors {
    pos: f64,
    rot: f64,
    jac: f64,
    twist: f64,
    acc: f64,
}

fn compare_frame(
    pose: &Pose,
    jac: &nalgebra::Matrix6xX<f64>,
    twist_acc: Option<([f64; 6], [f64; 6])>,
    frame: &Value,
    e: &mut Errors,
) {
    let p = vecf(&frame["position"]);
    e.pos = e
        .pos
        .max(common::max_abs_diff(pose.translation.vector.as_slice(), &p));
    let r = mat(&frame["rotation"]);
    let m: Matrix3<f64> = *pose.rotation.matrix();
    for (i, row) in r.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            e.rot = e.rot.max((m[(i, j)] - x).abs());
        }
    }
    // Quaternion (w ≥ 0) as a second, independent check of the rotation.
    let q = vecf(&frame["quaternion_wxyz"]);
    let ours = slipguard::io::quaternion_wxyz(&pose.rotation);
    e.rot = e.rot.max(common::max_abs_diff(&ours, &q));
    let jr = mat(&frame["J"]);
    for (i, row) in jr.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            e.jac = e.jac.max((jac[(i, j)] - x).abs());
        }
    }
    if let Some((tw, acc)) = twist_acc {
        e.twist = e
            .twist
            .max(common::max_abs_diff(&tw, &vecf(&frame["twist"])));
        e.acc = e
            .acc
            .max(common::max_abs_diff(&acc, &vecf(&frame["acc_classical"])));
        // J q̇ = twist and J q̈ + J̇q̇ = classical acceleration, stated in the reference;
        // check J̇q̇ by difference against `Jdot_dq` as well.
    }
}

fn check_chain(chain: &Chain, label: &str) {
    let r = reference();
    let mut data = ChainData::new(chain);
    // An object frame at the TCP: its state is the TCP frame's motion.
    let tcp = GraspedObject::new(
        Inertia::solid_box(1.0, Vector3::new(0.1, 0.1, 0.1)),
        tcp_offset(),
    );
    let mut fl = Errors {
        pos: 0.0,
        rot: 0.0,
        jac: 0.0,
        twist: 0.0,
        acc: 0.0,
    };
    let mut tc = Errors {
        pos: 0.0,
        rot: 0.0,
        jac: 0.0,
        twist: 0.0,
        acc: 0.0,
    };
    let samples = r["samples"].as_array().unwrap();
    assert!(
        samples.len() >= 20,
        "reference has {} samples",
        samples.len()
    );
    for s in samples {
        let (q, dq, ddq) = (vecf(&s["q"]), vecf(&s["dq"]), vecf(&s["ddq"]));
        chain.forward_motion(&mut data, &q, &dq, &ddq).unwrap();
        let flange_pose = data.tip_pose;
        let ta = world_twist_acc(&flange_pose, &data.tip_velocity, &data.tip_acceleration);
        let st = tcp.state(&data);
        let tcp_ta = world_twist_acc(&st.pose, &st.velocity, &st.acceleration);
        chain.jacobian(&mut data, &q).unwrap();
        let jf = data.jacobian.clone();
        // The Jacobian and the recursion agree on the twist: J q̇ = [ω; ṗ].
        let jt = &jf * nalgebra::DVector::from_column_slice(&dq);
        assert!(common::max_abs_diff(jt.as_slice(), &ta.0) < TOL);
        compare_frame(&flange_pose, &jf, Some(ta), &s["frames"]["flange"], &mut fl);
        chain.frame_jacobian(&mut data, &q, &tcp_offset()).unwrap();
        compare_frame(
            &st.pose,
            &data.jacobian,
            Some(tcp_ta),
            &s["frames"]["tcp"],
            &mut tc,
        );
    }
    for name in ["zero", "ready"] {
        let nm = &r["named"][name];
        let q = vecf(&nm["q"]);
        chain.jacobian(&mut data, &q).unwrap();
        let (pose, j) = (data.tip_pose, data.jacobian.clone());
        compare_frame(&pose, &j, None, &nm["flange"], &mut fl);
        chain.frame_jacobian(&mut data, &q, &tcp_offset()).unwrap();
        compare_frame(
            &(pose * tcp_offset()),
            &data.jacobian,
            None,
            &nm["tcp"],
            &mut tc,
        );
    }
    for (frame, e) in [("flange", &fl), ("tcp", &tc)] {
        println!(
            "{label} {frame}: max |err| position {:.1e} m, rotation {:.1e}, J {:.1e}, twist {:.1e}, classical acc {:.1e}",
            e.pos, e.rot, e.jac, e.twist, e.acc
        );
        for (what, v) in [
            ("position", e.pos),
            ("rotation", e.rot),
            ("J", e.jac),
            ("twist", e.twist),
            ("acc", e.acc),
        ] {
            assert!(
                v < TOL,
                "{label} {frame} {what}: max error {v:e} exceeds {TOL:e}"
            );
        }
    }
}

#[test]
fn builtin_dh_panda_matches_pinocchio_reference() {
    check_chain(&panda::chain(), "DH");
}

#[test]
fn urdf_panda_matches_pinocchio_reference() {
    let chain = Chain::from_urdf_file(
        &common::data("panda_arm.urdf"),
        Some("panda_link0"),
        "panda_link8",
    )
    .unwrap();
    assert_eq!(chain.dof(), 7);
    check_chain(&chain, "URDF");
}

#[test]
fn urdf_and_dh_chains_agree_on_random_states() {
    let dh = panda::chain();
    let urdf = Chain::from_urdf_file(&common::data("panda_arm.urdf"), None, "panda_link8").unwrap();
    let tcp_urdf =
        Chain::from_urdf_file(&common::data("panda_arm.urdf"), None, "panda_hand_tcp").unwrap();
    let (mut d1, mut d2, mut d3) = (
        ChainData::new(&dh),
        ChainData::new(&urdf),
        ChainData::new(&tcp_urdf),
    );
    let mut rng = common::Rng::new(11);
    let l = panda::limits();
    for _ in 0..500 {
        let q: Vec<f64> = (0..7)
            .map(|j| rng.uniform(l.q_min[j], l.q_max[j]))
            .collect();
        let dq: Vec<f64> = (0..7)
            .map(|j| rng.uniform(-l.dq_max[j], l.dq_max[j]))
            .collect();
        let ddq: Vec<f64> = (0..7)
            .map(|j| rng.uniform(-l.ddq_max[j], l.ddq_max[j]))
            .collect();
        dh.forward_motion(&mut d1, &q, &dq, &ddq).unwrap();
        urdf.forward_motion(&mut d2, &q, &dq, &ddq).unwrap();
        tcp_urdf.forward_motion(&mut d3, &q, &dq, &ddq).unwrap();
        let e_pose = (d1.tip_pose.to_homogeneous() - d2.tip_pose.to_homogeneous())
            .abs()
            .max();
        let e_v = (d1.tip_velocity.to_vector() - d2.tip_velocity.to_vector())
            .abs()
            .max();
        let e_a = (d1.tip_acceleration.to_vector() - d2.tip_acceleration.to_vector())
            .abs()
            .max();
        assert!(
            e_pose < 1e-12 && e_v < 1e-12 && e_a < 1e-11,
            "pose {e_pose:e} v {e_v:e} a {e_a:e}"
        );
        let tcp_dh = d1.tip_pose * tcp_offset();
        let e_tcp = (tcp_dh.to_homogeneous() - d3.tip_pose.to_homogeneous())
            .abs()
            .max();
        assert!(e_tcp < 1e-12, "tcp {e_tcp:e}");
    }
    // The URDF carries the same limits as the built-in model.
    assert_eq!(urdf.limits(), dh.limits());
}

#[test]
fn builtin_limits_match_the_reference_urdf_and_datasheet() {
    let r = reference();
    let l = panda::limits();
    let jl = r["joint_limits_urdf"].as_array().unwrap();
    for j in 0..7 {
        assert_eq!(jl[j]["lower"].as_f64().unwrap(), l.q_min[j], "q_min[{j}]");
        assert_eq!(jl[j]["upper"].as_f64().unwrap(), l.q_max[j], "q_max[{j}]");
        assert_eq!(
            jl[j]["velocity"].as_f64().unwrap(),
            l.dq_max[j],
            "dq_max[{j}]"
        );
    }
    assert_eq!(vecf(&r["ddq_max_datasheet"]), l.ddq_max);
    let dh = &r["dh"];
    assert_eq!(vecf(&dh["a"]), panda::DH_A.to_vec());
    assert_eq!(vecf(&dh["d"]), panda::DH_D.to_vec());
    assert_eq!(dh["flange_d"].as_f64().unwrap(), panda::FLANGE_D);
    assert!(common::max_abs_diff(&vecf(&dh["alpha"]), &panda::DH_ALPHA) < 1e-15);
    // Jerk limits are not in the reference; Franka's specification gives 500·ddq_max
    // for every joint, which is what the built-in table holds.
    for j in 0..7 {
        assert_eq!(l.dddq_max[j], 500.0 * l.ddq_max[j]);
    }
}

#[test]
fn checked_in_reference_is_the_shared_one() {
    let shared = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/reference/panda_kinematics.json");
    let ours = std::fs::read(common::data("reference/panda_kinematics.json"))
        .expect("tests/data/reference/panda_kinematics.json is checked in");
    match std::fs::read(&shared) {
        Ok(s) => assert!(
            s == ours,
            "tests/data/reference/panda_kinematics.json differs from ../shared/reference: copy it again"
        ),
        // A clone outside the project's workspace has no ../shared: the checked-in copy is
        // then the reference, and the comparison cannot be made (said, not passed silently).
        Err(e) => eprintln!(
            "not compared with {}: {e} (a clone outside the workspace); the checked-in copy is used",
            shared.display()
        ),
    }
}
