//! The plate judge: an independent rigid-body engine (rapier3d, Coulomb friction) in
//! which a kinematic plate follows the object frame's trajectory and the 37 g, 5 cm cube of
//! Task 1 rests on it as a dynamic body; the cube's slide relative to the plate is measured.
//! Shared by the core's physics tests and the online campaigns in `rt/tests`.

use ::nalgebra::IsometryMatrix3;
use rapier3d::na::{Isometry3, Translation3, UnitQuaternion, Vector3 as V3};
use rapier3d::prelude::*;

/// An object-frame pose (world frame, m): the object's frame B, the cube's centre.
pub type Pose = IsometryMatrix3<f64>;

/// The cube's half size (m).
pub const HALF: f32 = 0.025; // cube half-size (m)
/// The plate's half thickness (m).
pub const PLATE_HALF_T: f32 = 0.05;

/// The pose in rapier's single precision.
pub fn rapier_pose(p: &Pose) -> Isometry3<f32> {
    let t = p.translation.vector;
    let q = ::nalgebra::UnitQuaternion::from_rotation_matrix(&p.rotation);
    let q = UnitQuaternion::new_normalize(rapier3d::na::Quaternion::new(
        q.w as f32, q.i as f32, q.j as f32, q.k as f32,
    ));
    Isometry3::from_parts(Translation3::new(t.x as f32, t.y as f32, t.z as f32), q)
}

/// Plays object-frame poses (1 ms apart) on a kinematic plate with the cube resting on it;
/// returns the horizontal slide of the cube relative to the plate after each step (m).
pub fn plate_slide_series(object_poses: &[Pose], mu: f32, dt: f32) -> Vec<f32> {
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    // The plate's top face is B's z = −HALF plane (the cube's base).
    let plate_of =
        |p: &Pose| rapier_pose(p) * Isometry3::translation(0.0, 0.0, -HALF - PLATE_HALF_T);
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
            .pose(rapier_pose(&object_poses[0]))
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

/// The largest horizontal slide of the cube relative to the plate over the run (m).
pub fn plate_slide(object_poses: &[Pose], mu: f32, dt: f32) -> f32 {
    plate_slide_series(object_poses, mu, dt)
        .into_iter()
        .fold(0.0, f32::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rapier_pose_conversion_keeps_the_rotation() {
        let r = ::nalgebra::Rotation3::new(::nalgebra::Vector3::new(0.3, -0.7, 1.1));
        let p = Pose::from_parts(::nalgebra::Translation3::new(0.1, 0.2, 0.3), r);
        let i = rapier_pose(&p);
        let z = i.rotation * V3::new(0.0f32, 0.0, 1.0);
        let zr = r * ::nalgebra::Vector3::z();
        assert!(
            ((z.x as f64 - zr.x).abs() + (z.y as f64 - zr.y).abs() + (z.z as f64 - zr.z).abs())
                < 1e-6,
            "{z:?} vs {zr:?}"
        );
    }
}
