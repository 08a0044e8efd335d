//! Spatial algebra identities (Featherstone, "Rigid Body Dynamics Algorithms", ch. 2),
//! each checked against the explicit 6×6 matrices.

mod common;

use nalgebra::{Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use slipguard::spatial::{Force, Inertia, Motion, Pose, Transform, skew};

fn random_transform(rng: &mut common::Rng) -> Transform {
    Transform::from_pose(&Pose::from_parts(
        Translation3::from(rng.vec3(1.0)),
        Rotation3::new(rng.vec3(3.0)),
    ))
}

fn crm(v: &Motion) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    for k in 0..6 {
        let mut e = Vector6::zeros();
        e[k] = 1.0;
        m.set_column(k, &v.cross(&Motion::from_vector(&e)).to_vector());
    }
    m
}

fn crf(v: &Motion) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    for k in 0..6 {
        let mut e = Vector6::zeros();
        e[k] = 1.0;
        m.set_column(k, &v.cross_force(&Force::from_vector(&e)).to_vector());
    }
    m
}

#[test]
fn transforms_act_like_their_matrices() {
    let mut rng = common::Rng::new(1);
    for _ in 0..200 {
        let x = random_transform(&mut rng);
        let m = Motion::new(rng.vec3(2.0), rng.vec3(2.0));
        let f = Force::new(rng.vec3(2.0), rng.vec3(2.0));
        assert!(
            (x.apply_motion(&m).to_vector() - x.motion_matrix() * m.to_vector()).norm() < 1e-12
        );
        assert!((x.apply_force(&f).to_vector() - x.force_matrix() * f.to_vector()).norm() < 1e-12);
        // X* = X^{-T}.
        let xi = x.motion_matrix().try_inverse().unwrap();
        assert!((x.force_matrix() - xi.transpose()).abs().max() < 1e-12);
        // Inverse transform and the inverse-apply shortcuts.
        assert!((x.inverse().motion_matrix() - xi).abs().max() < 1e-12);
        assert!(
            (x.inverse_apply_motion(&x.apply_motion(&m)).to_vector() - m.to_vector()).norm()
                < 1e-12
        );
        assert!(
            (x.inverse_apply_force(&x.apply_force(&f)).to_vector() - f.to_vector()).norm() < 1e-12
        );
        // Power is frame-invariant: (X m)·(X* f) = m·f.
        assert!((x.apply_motion(&m).dot(&x.apply_force(&f)) - m.dot(&f)).abs() < 1e-12);
    }
}

#[test]
fn composition_is_the_matrix_product() {
    let mut rng = common::Rng::new(2);
    for _ in 0..200 {
        let (a, b) = (random_transform(&mut rng), random_transform(&mut rng));
        let c = a.compose(&b);
        assert!(
            (c.motion_matrix() - a.motion_matrix() * b.motion_matrix())
                .abs()
                .max()
                < 1e-12
        );
        // and it matches pose composition: (A_T_B B_T_C) ↔ C_X_B B_X_A.
        let pose_ab = b.to_pose(); // B in A
        let pose_bc = a.to_pose(); // C in B
        let direct = Transform::from_pose(&(pose_ab * pose_bc));
        assert!((direct.motion_matrix() - c.motion_matrix()).abs().max() < 1e-12);
    }
}

#[test]
fn motion_transform_moves_the_reference_point() {
    // A pure rotation ω about A's origin, seen from frame B displaced by r (same axes):
    // B's origin moves with v = ω × r, so in B coordinates v_O = −r × ω.
    let r = Vector3::new(0.2, -0.1, 0.4);
    let x = Transform::new(nalgebra::Matrix3::identity(), r);
    let w = Vector3::new(0.0, 0.0, 2.0);
    let m = x.apply_motion(&Motion::new(w, Vector3::zeros()));
    assert!((m.linear - w.cross(&r)).norm() < 1e-15);
    // A force f at A's origin has moment −r × f about B's origin.
    let f = Vector3::new(1.0, 2.0, 3.0);
    let ff = x.apply_force(&Force::new(Vector3::zeros(), f));
    assert!((ff.angular - (-r).cross(&f)).norm() < 1e-15);
}

#[test]
fn quaternion_and_rotation_constructors_agree() {
    let mut rng = common::Rng::new(3);
    for _ in 0..100 {
        let q = UnitQuaternion::new(rng.vec3(3.0));
        let p = rng.vec3(1.0);
        let a = Transform::from_quaternion_translation([q.w, q.i, q.j, q.k], &p);
        let b = Transform::from_rotation_translation(q.to_rotation_matrix().matrix(), &p);
        assert!((a.motion_matrix() - b.motion_matrix()).abs().max() < 1e-14);
    }
}

#[test]
fn cross_products_are_duals() {
    let mut rng = common::Rng::new(4);
    for _ in 0..100 {
        let v = Motion::new(rng.vec3(2.0), rng.vec3(2.0));
        // crf(v) = −crm(v)ᵀ, and the block forms of Featherstone eq. 2.31/2.32.
        assert!((crf(&v) + crm(&v).transpose()).abs().max() < 1e-14);
        let mut expect = Matrix6::zeros();
        expect
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&skew(&v.angular));
        expect
            .fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&skew(&v.linear));
        expect
            .fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&skew(&v.angular));
        assert!((crm(&v) - expect).abs().max() < 1e-14);
        // v × v = 0.
        assert!(v.cross(&v).to_vector().norm() < 1e-14);
    }
}

#[test]
fn inertia_acts_like_paper_eq_2_and_gives_the_kinetic_energy() {
    let mut rng = common::Rng::new(6);
    for _ in 0..100 {
        let c = rng.vec3(0.2);
        let base = Inertia::solid_box(
            rng.uniform(0.1, 2.0),
            Vector3::new(
                rng.uniform(0.01, 0.3),
                rng.uniform(0.01, 0.3),
                rng.uniform(0.01, 0.3),
            ),
        );
        let rot = Rotation3::new(rng.vec3(3.0));
        let i = Inertia::new(base.mass, c, rot * base.rot_com * rot.inverse());
        let m = Motion::new(rng.vec3(2.0), rng.vec3(2.0));
        assert!((i.apply(&m).to_vector() - i.matrix() * m.to_vector()).norm() < 1e-12);
        assert!((i.matrix() - i.matrix().transpose()).abs().max() < 1e-15);
        assert!(i.matrix().symmetric_eigenvalues().iter().all(|&e| e > 0.0));
        // Kinetic energy computed at the centre of mass equals ½ vᵀ I v at the origin:
        // velocity of the COM = v_O + ω × c.
        let v_com = m.linear + m.angular.cross(&c);
        let ke_com =
            0.5 * i.mass * v_com.norm_squared() + 0.5 * m.angular.dot(&(i.rot_com * m.angular));
        assert!((ke_com - 0.5 * m.dot(&i.apply(&m))).abs() < 1e-12);
    }
}

#[test]
fn solid_box_has_the_textbook_moments() {
    let i = Inertia::solid_box(12.0, Vector3::new(1.0, 2.0, 3.0));
    assert_eq!(
        i.rot_com.diagonal(),
        Vector3::new(4.0 + 9.0, 1.0 + 9.0, 1.0 + 4.0)
    );
    assert!(i.validate().is_ok());
    let bad = Inertia::new(
        1.0,
        Vector3::zeros(),
        nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 3.0)),
    );
    let e = bad.validate().unwrap_err();
    assert!(
        matches!(e, slipguard::spatial::InertiaError::Triangle(_)),
        "{e}"
    );
    assert!(e.to_string().contains("triangle"));
}

#[test]
fn rotation_log_is_accurate_for_small_and_large_angles() {
    let mut rng = common::Rng::new(8);
    for k in 0..300 {
        let axis = nalgebra::Unit::new_normalize(rng.vec3(1.0));
        // From 1e-12 rad to just below π.
        let theta = if k < 100 {
            10f64.powf(rng.uniform(-12.0, -3.0))
        } else {
            rng.uniform(1e-3, std::f64::consts::PI - 1e-6)
        };
        let r = Rotation3::from_axis_angle(&axis, theta);
        let v = slipguard::spatial::rotation_log(&r);
        assert!(
            (v - axis.into_inner() * theta).norm() <= 1e-15 + 1e-12 * theta,
            "θ = {theta}: {v:?}"
        );
    }
}

#[test]
fn quintic_hermite_is_exact_for_quintics_and_matches_its_ends() {
    use slipguard::trajectory::hermite5;
    // p(t) = 1 + 2t − t² + 0.5t³ − 3t⁴ + 0.7t⁵ over [0.3, 0.3 + h].
    let c = [1.0, 2.0, -1.0, 0.5, -3.0, 0.7];
    let p = |t: f64| {
        c.iter()
            .enumerate()
            .map(|(i, a)| a * t.powi(i as i32))
            .sum::<f64>()
    };
    let v = |t: f64| {
        (1..6)
            .map(|i| i as f64 * c[i] * t.powi(i as i32 - 1))
            .sum::<f64>()
    };
    let a = |t: f64| {
        (2..6)
            .map(|i| (i * (i - 1)) as f64 * c[i] * t.powi(i as i32 - 2))
            .sum::<f64>()
    };
    let (t0, h) = (0.3, 0.002);
    for s in [0.0, 0.1, 0.37, 0.5, 0.9, 1.0] {
        let t = t0 + s * h;
        let (pp, vv, aa) = hermite5(
            (p(t0), v(t0), a(t0)),
            (p(t0 + h), v(t0 + h), a(t0 + h)),
            h,
            s,
        );
        assert!((pp - p(t)).abs() < 1e-13, "s {s}: {pp} vs {}", p(t));
        assert!((vv - v(t)).abs() < 1e-9, "s {s}: {vv} vs {}", v(t));
        assert!((aa - a(t)).abs() < 1e-5, "s {s}: {aa} vs {}", a(t));
    }
}
