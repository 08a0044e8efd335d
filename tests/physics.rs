//! Physics check with rapier3d (an independent rigid-body engine with Coulomb friction):
//! a plate follows the object frame's trajectory as a kinematic body, the 37 g cube rests on
//! it as a dynamic body with the grasp's friction, and the cube's slide relative to the
//! plate is measured.

mod common;

use rapier3d::na::{Isometry3, Translation3, UnitQuaternion, Vector3 as V3};
use rapier3d::prelude::*;
use slipguard::grasp::Gsfs;
use slipguard::guard::{GuardOptions, optimize};
use slipguard::io::parse_grasp;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::spatial::Pose;
use slipguard::trajectory::JointTrajectory;

const HALF: f32 = 0.025; // cube half-size (m)
const PLATE_HALF_T: f32 = 0.05;

fn iso(p: &Pose) -> Isometry3<f32> {
    let t = p.translation.vector;
    let q = ::nalgebra::UnitQuaternion::from_rotation_matrix(&p.rotation);
    let q = UnitQuaternion::new_normalize(rapier3d::na::Quaternion::new(
        q.w as f32, q.i as f32, q.j as f32, q.k as f32,
    ));
    Isometry3::from_parts(Translation3::new(t.x as f32, t.y as f32, t.z as f32), q)
}

/// Plays object-frame poses (1 ms apart) on a kinematic plate with the cube resting on it;
/// returns the horizontal slide of the cube relative to the plate after each step (m).
fn slide_series(object_poses: &[Pose], mu: f32, dt: f32) -> Vec<f32> {
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    // The plate's top face is B's z = −HALF plane (the cube's base).
    let plate_of = |p: &Pose| iso(p) * Isometry3::translation(0.0, 0.0, -HALF - PLATE_HALF_T);
    let plate = bodies.insert(
        RigidBodyBuilder::kinematic_position_based()
            .pose(plate_of(&object_poses[0]))
            .build(),
    );
    colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.2, 0.2, PLATE_HALF_T)
            .friction(mu)
            .restitution(0.0)
            .build(),
        plate,
        &mut bodies,
    );
    let cube = bodies.insert(
        RigidBodyBuilder::dynamic()
            .pose(iso(&object_poses[0]))
            .can_sleep(false)
            .build(),
    );
    let density = 0.037 / (2.0 * HALF).powi(3);
    colliders.insert_with_parent(
        ColliderBuilder::cuboid(HALF, HALF, HALF)
            .density(density)
            .friction(mu)
            .restitution(0.0)
            .build(),
        cube,
        &mut bodies,
    );
    let mut params = IntegrationParameters {
        dt,
        ..Default::default()
    };
    params.num_solver_iterations = 8;
    let (mut pipeline, mut islands, mut broad, mut narrow) = (
        PhysicsPipeline::new(),
        IslandManager::new(),
        BroadPhaseBvh::new(),
        NarrowPhase::new(),
    );
    let (mut ij, mut mj, mut ccd) = (
        ImpulseJointSet::new(),
        MultibodyJointSet::new(),
        CCDSolver::new(),
    );
    let g = vector![0.0, 0.0, -9.81];
    let rel = |bodies: &RigidBodySet| -> V3<f32> {
        let (p, c) = (bodies[plate].position(), bodies[cube].position());
        p.inverse_transform_point(&c.translation.vector.into())
            .coords
    };
    let mut step = |bodies: &mut RigidBodySet| {
        pipeline.step(
            &g,
            &params,
            &mut islands,
            &mut broad,
            &mut narrow,
            bodies,
            &mut colliders,
            &mut ij,
            &mut mj,
            &mut ccd,
            &(),
            &(),
        )
    };
    // Let the cube settle on the plate at rest first.
    for _ in 0..200 {
        step(&mut bodies);
    }
    let start = rel(&bodies);
    let mut out = Vec::with_capacity(object_poses.len());
    for p in &object_poses[1..] {
        bodies[plate].set_next_kinematic_position(plate_of(p));
        step(&mut bodies);
        let d = rel(&bodies) - start;
        out.push((d.x * d.x + d.y * d.y).sqrt());
    }
    out
}

fn slide(object_poses: &[Pose], mu: f32, dt: f32) -> f32 {
    slide_series(object_poses, mu, dt)
        .into_iter()
        .fold(0.0, f32::max)
}

fn object_poses(t: &JointTrajectory, mount: &Pose) -> Vec<Pose> {
    let g = slipguard::dynamics::GraspedObject::new(
        slipguard::spatial::Inertia::solid_box(0.037, ::nalgebra::Vector3::new(0.05, 0.05, 0.05)),
        *mount,
    );
    let chain = panda::chain();
    let mut p = Predictor::new(&chain, &g);
    p.predict_joint_trajectory(t)
        .unwrap()
        .samples
        .iter()
        .map(|s| s.state.pose)
        .collect()
}

#[test]
fn friction_threshold_is_resolved_as_expected() {
    // The plate held level, accelerating sideways at 0.8 μg and 1.2 μg from rest for 0.5 s.
    let mu = 0.35;
    for (k, expect_slip) in [(0.8, false), (1.2, true)] {
        let a = k * mu * 9.81;
        let poses: Vec<Pose> = (0..=500)
            .map(|i| {
                let t = i as f64 * 1e-3;
                Pose::from_parts(
                    ::nalgebra::Translation3::new(0.5 * a * t * t, 0.0, 0.5),
                    ::nalgebra::Rotation3::identity(),
                )
            })
            .collect();
        let s = slide(&poses, mu as f32, 1e-3);
        // Sliding at (k − 1) μ g relative to the plate for 0.5 s: ½ (k−1) μ g t².
        let expect = if expect_slip {
            0.5 * (k - 1.0) * mu * 9.81 * 0.25
        } else {
            0.0
        };
        println!(
            "plate at {k} μg: cube slides {:.2} mm (Coulomb: {:.2} mm)",
            s * 1e3,
            expect * 1e3
        );
        if expect_slip {
            assert!((s as f64 - expect).abs() < 0.25 * expect, "{s}");
        } else {
            // rapier's friction creeps a little under a sudden load (0.6 mm here).
            assert!(s < 1e-3, "{s}");
        }
    }
}

#[test]
fn task1_cube_slides_off_the_original_where_predicted_and_stays_on_the_optimized() {
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let (chain, object) = (panda::chain(), g.object());
    let mut p = Predictor::new(&chain, &object);
    let series = p.predict_joint_trajectory(&s.trajectory).unwrap();
    let m = slipguard::margin::evaluate(&gs, &series);
    let v = m.violations[0];
    let slides = slide_series(&object_poses(&s.trajectory, &g.mount), 0.35, 1e-3);
    // slides[i] is after step i + 1, i.e. at t = (i + 1) ms.
    let onset = slides
        .iter()
        .position(|&d| d > 5e-4)
        .map(|i| (i + 1) as f64 * 1e-3)
        .unwrap();
    let total = slides.iter().copied().fold(0.0, f32::max);
    println!(
        "task 1 in rapier: predicted slip {} – {} s; the cube starts sliding at {onset} s and slides {:.1} mm",
        v.start,
        v.end,
        total * 1e3
    );
    assert!(
        onset >= v.start && onset <= v.end,
        "onset {onset} outside [{}, {}]",
        v.start,
        v.end
    );
    assert!(total > 5e-3);
    // Before the predicted slip, no sliding.
    let k = (v.start / 1e-3) as usize - 1;
    assert!(slides[..k].iter().all(|&d| d < 5e-4));

    // The optimized trajectory: slipguard predicts no slip anywhere, and in rapier the cube
    // stays (rapier 0.22 moved it ~14 mm here even at μ = 1.0, a bug with kinematic bodies
    // that rotate and translate at once; 0.29 does not).
    let r = optimize(
        &panda::chain(),
        &g.object(),
        &gs,
        &s.trajectory,
        &GuardOptions::default(),
    )
    .unwrap();
    let after = slide(&object_poses(&r.trajectory, &g.mount), 0.35, 1e-3);
    println!(
        "task 1 in rapier: the optimized trajectory slides the cube {:.2} mm",
        after * 1e3
    );
    assert!(after < 1e-3, "optimized: {after}");
}

#[test]
fn task1_as_the_online_guard_executed_it_keeps_the_cube_in_rapier() {
    use common::online_play::{plan_of, play, to_traj};
    use slipguard::online::{OnlineGuard, OnlineOptions};
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    // A 1 kHz loop's lookahead, 1 ms apart: 1024 samples (corrected by reorientation), 512
    // and 256 (slowed down); and 1024 samples 2 ms apart.
    for (step, horizon) in [(1, 1024), (1, 512), (1, 256), (2, 1024)] {
        let mut guard = OnlineGuard::new(
            panda::chain(),
            g.object(),
            gs.clone(),
            OnlineOptions::default(),
        )
        .unwrap();
        let (exec, _) = play(
            &mut guard,
            &plan_of(&s.trajectory),
            1_000_000_000,
            50,
            step,
            horizon,
        );
        let executed = to_traj(&exec);
        let d = slide(&object_poses(&executed, &g.mount), 0.35, 1e-3);
        println!(
            "task 1 in rapier: as the online guard executed it with {horizon} samples {step} ms apart, the cube slides {:.2} mm",
            d * 1e3
        );
        assert!(d < 1e-3, "online, {horizon} samples {step} ms apart: {d}");
    }
}

#[test]
fn tilting_the_plate_slowly_by_8_degrees_does_not_slide_the_cube() {
    // tan 8° = 0.14 < μ = 0.35: the cube must stay; a check of the tilting set-up itself.
    let poses: Vec<Pose> = (0..=1000)
        .map(|i| {
            let u = (i as f64 / 1000.0).min(1.0);
            let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            Pose::from_parts(
                ::nalgebra::Translation3::new(0.5, 0.0, 0.5),
                ::nalgebra::Rotation3::from_axis_angle(
                    &::nalgebra::Vector3::y_axis(),
                    s * 8f64.to_radians(),
                ),
            )
        })
        .collect();
    let s = slide(&poses, 0.35, 1e-3);
    println!("slow 8° tilt: cube slides {:.3} mm", s * 1e3);
    assert!(s < 5e-4, "{s}");
}

#[test]
fn rapier_pose_conversion_keeps_the_rotation() {
    let r = ::nalgebra::Rotation3::new(::nalgebra::Vector3::new(0.3, -0.7, 1.1));
    let p = Pose::from_parts(::nalgebra::Translation3::new(0.1, 0.2, 0.3), r);
    let i = iso(&p);
    let z = i.rotation * V3::new(0.0f32, 0.0, 1.0);
    let zr = r * ::nalgebra::Vector3::z();
    assert!(
        ((z.x as f64 - zr.x).abs() + (z.y as f64 - zr.y).abs() + (z.z as f64 - zr.z).abs()) < 1e-6,
        "{z:?} vs {zr:?}"
    );
}
