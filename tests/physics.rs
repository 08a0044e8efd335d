//! Physics check with rapier3d (an independent rigid-body engine with Coulomb friction):
//! a plate follows the object frame's trajectory as a kinematic body, the 37 g cube rests on
//! it as a dynamic body with the grasp's friction, and the cube's slide relative to the
//! plate is measured.

mod common;

use slipguard::grasp::Gsfs;
use slipguard::guard::{GuardOptions, optimize};
use slipguard::io::parse_grasp;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::spatial::Pose;
use slipguard::trajectory::JointTrajectory;
use slipguard_test_support::{plate_slide as slide, plate_slide_series as slide_series};

fn object_poses(t: &JointTrajectory, mount: &Pose) -> Vec<Pose> {
    let g = slipguard::dynamics::GraspedObject::new(
        slipguard::spatial::Inertia::solid_box(0.037, ::nalgebra::Vector3::new(0.05, 0.05, 0.05)),
        *mount,
    );
    common::object_poses(t, &g)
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
