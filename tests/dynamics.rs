//! The required wrench `w = I a_B + v_B ×* I v_B − I a_g` checked against physical facts.

#![allow(clippy::needless_range_loop)] // parallel per-joint arrays read clearer by index

mod common;

use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};
use slipguard::dynamics::{GRAVITY, GraspedObject, required_wrench};
use slipguard::predict::Predictor;
use slipguard::robot::{ChainData, classical_acceleration, panda};
use slipguard::spatial::{Inertia, Motion, Pose, Transform};
use slipguard::trajectory::{CartesianTrajectory, Trajectory};

const M: f64 = 0.037;

fn cube() -> Inertia {
    Inertia::solid_box(M, Vector3::new(0.05, 0.05, 0.05))
}

fn level_mount_at_ready() -> Pose {
    // A mount that holds B level (W_R_B = 1) when the Panda is at its ready pose.
    let chain = panda::chain();
    let mut d = ChainData::new(&chain);
    let w_t_f = *chain.forward_kinematics(&mut d, &panda::Q_READY).unwrap();
    Pose::from_parts(
        Translation3::new(0.0, 0.0, 0.1034),
        w_t_f.rotation.inverse(),
    )
}

#[test]
fn resting_cube_held_level_needs_its_weight() {
    let (chain, object) = (
        panda::chain(),
        GraspedObject::new(cube(), level_mount_at_ready()),
    );
    let mut p = Predictor::new(&chain, &object);
    let r = p.predict(&panda::Q_READY, &[0.0; 7], &[0.0; 7]).unwrap();
    let w = r.wrench.to_array();
    let expect = [0.0, 0.0, 0.0, 0.0, 0.0, M * 9.81];
    assert!(common::max_abs_diff(&w, &expect) < 1e-12, "{w:?}");
    // And the object is level: its z axis is the world's.
    assert!(
        (r.state.pose.rotation.matrix() - Matrix3::identity())
            .abs()
            .max()
            < 1e-12
    );
}

#[test]
fn object_upside_down_needs_its_weight_along_minus_z_of_b() {
    let w = required_wrench(
        &cube(),
        &Pose::from_parts(
            Translation3::identity(),
            Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        ),
        &Motion::ZERO,
        &Motion::ZERO,
        &GRAVITY,
    );
    assert!(common::max_abs_diff(&w.to_array(), &[0.0, 0.0, 0.0, 0.0, 0.0, -M * 9.81]) < 1e-12);
}

#[test]
fn pure_lateral_acceleration_needs_m_times_a() {
    // Direct: B level, at rest, accelerating 3 m/s² along x.
    let a = Motion::new(Vector3::zeros(), Vector3::new(3.0, 0.0, 0.0));
    let w = required_wrench(&cube(), &Pose::identity(), &Motion::ZERO, &a, &GRAVITY);
    assert!(common::max_abs_diff(&w.to_array(), &[0.0, 0.0, 0.0, M * 3.0, 0.0, M * 9.81]) < 1e-15);

    // Through a Cartesian trajectory: the flange level, x(t) = ½ a t² (the finite
    // differences are exact on a quadratic), the object 0.1 m below the flange origin.
    let (acc, dt) = (3.0, 1e-3);
    let flip = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let poses: Vec<Pose> = (0..50)
        .map(|i| {
            let t = i as f64 * dt;
            Pose::from_parts(Translation3::new(0.4 + 0.5 * acc * t * t, 0.0, 0.5), flip)
        })
        .collect();
    let traj = Trajectory::Cartesian(CartesianTrajectory::new(0.0, dt, poses).unwrap());
    let mount = Pose::from_parts(Translation3::new(0.0, 0.0, 0.1), flip); // B level again
    let (chain, object) = (panda::chain(), GraspedObject::new(cube(), mount));
    let mut p = Predictor::new(&chain, &object);
    let series = p.predict_trajectory(&traj).unwrap();
    for s in &series.samples {
        let w = s.wrench.to_array();
        assert!(
            common::max_abs_diff(&w, &[0.0, 0.0, 0.0, M * acc, 0.0, M * 9.81]) < 1e-9,
            "{w:?}"
        );
    }
}

#[test]
fn spinning_about_a_non_principal_axis_shows_the_gyroscopic_term() {
    // A 4×2×1 cm box spinning at a constant body rate about a non-principal axis needs a
    // moment ω × Ī ω even though nothing accelerates. Check against the rate of change of
    // angular momentum L(t) = R(t) Ī ω_B computed by finite differences of the actual
    // rotation R(t) = exp(t [ω_B]×) — Euler's equation from its definition.
    let inertia = Inertia::solid_box(0.5, Vector3::new(0.04, 0.02, 0.01));
    let w_b = Vector3::new(3.0, 2.0, 1.0);
    let v = Motion::new(w_b, Vector3::zeros());
    let w = required_wrench(
        &inertia,
        &Pose::identity(),
        &v,
        &Motion::ZERO,
        &Vector3::zeros(),
    );
    let gyro = w_b.cross(&(inertia.rot_com * w_b));
    assert!(gyro.norm() > 1e-6);
    assert!((w.angular - gyro).norm() < 1e-15);
    assert!(w.linear.norm() < 1e-15);

    let h = 1e-5;
    let l = |t: f64| Rotation3::new(w_b * t) * (inertia.rot_com * w_b);
    let dl = (l(h) - l(-h)) / (2.0 * h);
    assert!(
        (dl - w.angular).norm() < 1e-8 * gyro.norm(),
        "dL/dt {dl:?} vs {:?}",
        w.angular
    );

    // About a principal axis there is no gyroscopic moment.
    let v = Motion::new(Vector3::new(0.0, 0.0, 5.0), Vector3::zeros());
    let w = required_wrench(
        &inertia,
        &Pose::identity(),
        &v,
        &Motion::ZERO,
        &Vector3::zeros(),
    );
    assert!(w.angular.norm() < 1e-15);
}

#[test]
fn wrench_is_invariant_to_where_the_flange_is() {
    // The same object motion (pose, v_B, a_B) reached through different mounts F_T_B: the
    // flange motion differs, the required wrench does not.
    let mut rng = common::Rng::new(5);
    let inertia = Inertia::solid_box(0.3, Vector3::new(0.05, 0.08, 0.02));
    let pose_b = Pose::from_parts(
        Translation3::new(0.3, -0.2, 0.6),
        Rotation3::new(rng.vec3(1.0)),
    );
    let v_b = Motion::new(rng.vec3(2.0), rng.vec3(1.0));
    let a_b = Motion::new(rng.vec3(20.0), rng.vec3(10.0));
    let reference = required_wrench(&inertia, &pose_b, &v_b, &a_b, &GRAVITY);
    for _ in 0..100 {
        let mount = Pose::from_parts(
            Translation3::from(rng.vec3(0.3)),
            Rotation3::new(rng.vec3(3.0)),
        );
        let f_x_b = Transform::from_pose(&mount).inverse(); // F_X_B
        let pose_f = pose_b * mount.inverse();
        let (v_f, a_f) = (f_x_b.apply_motion(&v_b), f_x_b.apply_motion(&a_b));
        let obj = GraspedObject::new(inertia, mount);
        let s = obj.state_from_flange(&pose_f, &v_f, &a_f);
        let w = obj.required_wrench(&s);
        assert!((w.to_vector() - reference.to_vector()).norm() < 1e-12);
    }
}

fn skew_vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5
}

#[test]
fn finite_differences_of_poses_reproduce_velocity_acceleration_and_newton_euler() {
    // A smooth joint trajectory within the Panda's limits: q(t) = q0 + A sin(Ω t + φ).
    let l = panda::limits();
    let q0 = [0.1, -0.5, 0.2, -2.0, 0.3, 1.8, 0.6];
    let amp = [0.4, 0.3, 0.4, 0.3, 0.5, 0.4, 0.6];
    let om = [2.0, 2.5, 1.7, 3.0, 2.2, 2.8, 3.3];
    let ph = [0.0, 0.3, 0.7, 1.1, 1.9, 2.3, 2.9];
    let q = |t: f64| -> Vec<f64> {
        (0..7)
            .map(|j| q0[j] + amp[j] * (om[j] * t + ph[j]).sin())
            .collect()
    };
    let dq = |t: f64| -> Vec<f64> {
        (0..7)
            .map(|j| amp[j] * om[j] * (om[j] * t + ph[j]).cos())
            .collect()
    };
    let ddq = |t: f64| -> Vec<f64> {
        (0..7)
            .map(|j| -amp[j] * om[j] * om[j] * (om[j] * t + ph[j]).sin())
            .collect()
    };
    for j in 0..7 {
        assert!(amp[j] * om[j] < l.dq_max[j] && amp[j] * om[j] * om[j] < l.ddq_max[j]);
    }
    let inertia = Inertia::solid_box(0.2, Vector3::new(0.06, 0.04, 0.02));
    let mount = Pose::from_parts(
        Translation3::new(0.02, -0.01, 0.12),
        Rotation3::new(Vector3::new(0.3, -0.2, 0.5)),
    );
    let (chain, object) = (panda::chain(), GraspedObject::new(inertia, mount));
    let mut p = Predictor::new(&chain, &object);
    let h = 1e-4;
    let mut worst = [0.0f64; 5];
    for k in 0..40 {
        let t = 0.05 * k as f64;
        let pose_at =
            |p: &mut Predictor, t: f64| p.predict(&q(t), &dq(t), &ddq(t)).unwrap().state.pose;
        let (pm, p0, pp) = (
            pose_at(&mut p, t - h),
            pose_at(&mut p, t),
            pose_at(&mut p, t + h),
        );
        let s = p.predict(&q(t), &dq(t), &ddq(t)).unwrap();
        let r = p0.rotation;
        // Linear: ṗ and p̈ of the centre of mass (B's origin) in world axes.
        let (xm, x0, xp) = (
            pm.translation.vector,
            p0.translation.vector,
            pp.translation.vector,
        );
        let pd_fd = (xp - xm) / (2.0 * h);
        let pdd_fd = (xp - 2.0 * x0 + xm) / (h * h);
        // Angular: ω from Ṙ Rᵀ.
        let rdot = (pp.rotation.matrix() - pm.rotation.matrix()) / (2.0 * h);
        let w_fd = skew_vee(&(rdot * r.matrix().transpose()));
        let v = s.state.velocity;
        let pd = r * v.linear;
        let w = r * v.angular;
        let pdd = r * classical_acceleration(&v, &s.state.acceleration);
        // ω̇ from finite differences of the computed world angular velocity.
        let wv = |p: &mut Predictor, t: f64| {
            let s = p.predict(&q(t), &dq(t), &ddq(t)).unwrap();
            s.state.pose.rotation * s.state.velocity.angular
        };
        let wd_fd = (wv(&mut p, t + h) - wv(&mut p, t - h)) / (2.0 * h);
        let wd = r * s.state.acceleration.angular;
        worst[0] = worst[0].max((pd - pd_fd).norm());
        worst[1] = worst[1].max((w - w_fd).norm());
        worst[2] = worst[2].max((pdd - pdd_fd).norm());
        worst[3] = worst[3].max((wd - wd_fd).norm());
        // Newton–Euler about the centre of mass, from the finite differences alone:
        // f = m (p̈ − g), n = Ī ω̇ + ω × Ī ω, in B.
        let ib = inertia.rot_com;
        let w_b = r.inverse() * w_fd;
        let f_ne = r.inverse() * ((pdd_fd - GRAVITY) * inertia.mass);
        let n_ne = ib * (r.inverse() * wd_fd) + w_b.cross(&(ib * w_b));
        let ne = [n_ne.x, n_ne.y, n_ne.z, f_ne.x, f_ne.y, f_ne.z];
        worst[4] = worst[4].max(common::max_abs_diff(&ne, &s.wrench.to_array()));
    }
    println!(
        "max |FD − computed|: ṗ {:.1e}, ω {:.1e}, p̈ {:.1e}, ω̇ {:.1e}, Newton–Euler wrench {:.1e}",
        worst[0], worst[1], worst[2], worst[3], worst[4]
    );
    assert!(worst[0] < 1e-6 && worst[1] < 1e-6, "velocities {worst:?}");
    assert!(
        worst[2] < 1e-6 && worst[3] < 5e-6,
        "accelerations {worst:?}"
    );
    assert!(worst[4] < 1e-5, "Newton–Euler {worst:?}");
}
