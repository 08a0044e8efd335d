//! Cartesian trajectories the Panda can follow are followed: flange pose sequences made from
//! joint trajectories inside the limits (so a followable joint trajectory exists by
//! construction — the witness — and what judges the answer is forward kinematics and the
//! limits, not the IK under test), solved from the ready pose as `slipguard optimize` solves
//! a Cartesian file. Two kinds, seeded: joint-space quintic moves of one to four joints
//! (yaw through joints 1 and 7, or not), and straight Cartesian lines with a tilt of up to 9°
//! and a yaw of up to 60° from a start configuration, whose witness is IK tracked from that
//! configuration and kept only when it stays inside the limits; the flange pointing up and
//! down, near the base axis and far from it, slow and up to 0.85 of a limit. Every one must
//! be accepted with a joint trajectory that meets every pose and stays within every limit;
//! a trajectory 4 times too fast is refused, naming the best limit use it found.

mod common;

use common::Rng;
use nalgebra::{Rotation3, Translation3, Unit, Vector3};
use slipguard::robot::{
    Chain, ChainData, FollowError, FollowOptions, follow_poses, joint_trajectory_through,
    limit_use, panda,
};
use slipguard::spatial::{Pose, rotation_log};

const DT: f64 = 1e-3;
/// Rest before and after each move (samples).
const REST: usize = 50;

/// A generated case: its name, the witness joint trajectory's largest use of a limit, the
/// flange poses.
struct Case {
    name: String,
    witness: f64,
    poses: Vec<Pose>,
}

fn fk(chain: &Chain, data: &mut ChainData, q: &[f64]) -> Pose {
    *chain.forward_kinematics(data, q).unwrap()
}

/// A configuration 0.3 rad inside every limit whose flange points up (`up`) or down within
/// 20° of the vertical, `near` (0.30–0.45 m from the base axis) or far (0.50–0.70 m), its
/// flange 0.15–0.70 m high.
fn start(rng: &mut Rng, chain: &Chain, up: bool, near: bool) -> [f64; 7] {
    let l = chain.limits();
    let mut data = ChainData::new(chain);
    loop {
        let mut q = [0.0; 7];
        for (j, v) in q.iter_mut().enumerate() {
            *v = rng.uniform(l.q_min[j] + 0.3, l.q_max[j] - 0.3);
        }
        let p = fk(chain, &mut data, &q);
        let z = p.rotation.matrix().column(2).z;
        let r = p.translation.vector.xy().norm();
        let h = p.translation.vector.z;
        let facing = if up { z } else { -z };
        let radial = if near {
            (0.30..0.45).contains(&r)
        } else {
            (0.50..0.70).contains(&r)
        };
        if facing > 20f64.to_radians().cos() && radial && (0.15..0.70).contains(&h) {
            return q;
        }
    }
}

/// Minimum-jerk position, velocity and acceleration factors at `s` ∈ [0, 1].
fn quintic(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5)
}

/// `n` samples of `f(s)` over the move, with [`REST`] samples at rest before and after.
fn timed<T>(n: usize, f: impl Fn(f64) -> T) -> Vec<T> {
    (0..REST + n + REST)
        .map(|i| f((i.saturating_sub(REST)) as f64 / n as f64))
        .collect()
}

/// A joint-space move from a start of the given kind: `k` joints (joints 1 and 7 among
/// them when `yaw`, neither otherwise) by quintics over `duration` s whose peak velocity,
/// acceleration and jerk are at most `speed` of every limit.
fn joint_move(rng: &mut Rng, chain: &Chain, up: bool, near: bool, yaw: bool, speed: f64) -> Case {
    let l = chain.limits();
    let q0 = start(rng, chain, up, near);
    let duration = rng.uniform(0.6, 1.4);
    let mut joints: Vec<usize> = if yaw { vec![0, 6] } else { vec![] };
    let others: Vec<usize> = (1..6).collect();
    let extra = 1 + rng.below(if yaw { 2 } else { 3 }) as usize;
    while joints.len() < extra + if yaw { 2 } else { 0 } {
        let j = others[rng.below(others.len() as u64) as usize];
        if !joints.contains(&j) {
            joints.push(j);
        }
    }
    let mut dq = [0.0; 7];
    for &j in &joints {
        let reach = (l.dq_max[j] * duration / 1.875)
            .min(l.ddq_max[j] * duration * duration / 5.7735)
            .min(l.dddq_max[j] * duration.powi(3) / 60.0);
        let sign = if rng.below(2) == 0 { 1.0 } else { -1.0 };
        let mut d = sign * speed * reach * rng.uniform(0.8, 1.0);
        // Stay 0.05 rad inside the limits.
        d = d.clamp(l.q_min[j] + 0.05 - q0[j], l.q_max[j] - 0.05 - q0[j]);
        dq[j] = d;
    }
    let n = (duration / DT).round() as usize;
    let qs: Vec<[f64; 7]> = timed(n, |s| {
        let mut q = q0;
        for j in 0..7 {
            q[j] += dq[j] * quintic(s);
        }
        q
    });
    let mut data = ChainData::new(chain);
    let poses: Vec<Pose> = qs.iter().map(|q| fk(chain, &mut data, q)).collect();
    let flat: Vec<f64> = qs.iter().flatten().copied().collect();
    let w = slipguard::trajectory::JointTrajectory::new(0.0, DT, 7, flat, None, None).unwrap();
    let witness = limit_use(chain, &w).unwrap().ratio;
    let name = format!(
        "joints {:?} by {:.2?} rad in {duration:.2} s, flange {}, {}, {speed} of the limits",
        joints.iter().map(|j| j + 1).collect::<Vec<_>>(),
        joints.iter().map(|&j| dq[j]).collect::<Vec<_>>(),
        if up { "up" } else { "down" },
        if near { "near" } else { "far" },
    );
    Case {
        name,
        witness,
        poses,
    }
}

/// A straight Cartesian line of the flange from a start of the given kind: 0.10–0.35 m in a
/// random direction, a tilt of up to 9° about a random horizontal axis and, when `yaw`, a yaw
/// of 20–60° about the vertical, by a quintic over 0.8–1.5 s; `None` when IK tracked from
/// the start does not stay inside the limits (no witness).
fn line(rng: &mut Rng, chain: &Chain, up: bool, near: bool, yaw: bool) -> Option<Case> {
    let q0 = start(rng, chain, up, near);
    let mut data = ChainData::new(chain);
    let p0 = fk(chain, &mut data, &q0);
    let dir = Unit::new_normalize(rng.vec3(1.0));
    let dist = rng.uniform(0.10, 0.35);
    let az = rng.uniform(0.0, std::f64::consts::TAU);
    let tilt_axis = Unit::new_normalize(Vector3::new(az.cos(), az.sin(), 0.0));
    let tilt = rng.uniform(0.0, 9f64.to_radians());
    let yaw_angle = if yaw {
        rng.uniform(20f64.to_radians(), 60f64.to_radians())
            * if rng.below(2) == 0 { 1.0 } else { -1.0 }
    } else {
        0.0
    };
    let duration = rng.uniform(0.8, 1.5);
    let n = (duration / DT).round() as usize;
    let poses: Vec<Pose> = timed(n, |s| {
        let u = quintic(s);
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), u * yaw_angle)
            * Rotation3::from_axis_angle(&tilt_axis, u * tilt);
        Pose::from_parts(
            Translation3::from(p0.translation.vector + dir.into_inner() * (u * dist)),
            r * p0.rotation,
        )
    });
    let w = joint_trajectory_through(chain, &poses, 0.0, DT, &q0).ok()?;
    let witness = limit_use(chain, &w)?.ratio;
    (witness <= 1.0).then(|| Case {
        name: format!(
            "line {dist:.2} m along {:.2?}, tilt {:.1}°, yaw {:.0}° in {duration:.2} s, flange {}, {}",
            dir.into_inner().as_slice(),
            tilt.to_degrees(),
            yaw_angle.to_degrees(),
            if up { "up" } else { "down" },
            if near { "near" } else { "far" },
        ),
        witness,
        poses,
    })
}

fn cases() -> Vec<Case> {
    let chain = panda::chain();
    let mut rng = Rng::new(27);
    let mut out = vec![];
    for up in [true, false] {
        for near in [true, false] {
            for yaw in [false, true] {
                for speed in [0.35, 0.85] {
                    out.push(joint_move(&mut rng, &chain, up, near, yaw, speed));
                }
                let mut lines = 0;
                while lines < 3 {
                    if let Some(c) = line(&mut rng, &chain, up, near, yaw) {
                        out.push(c);
                        lines += 1;
                    }
                }
            }
        }
    }
    out
}

/// Largest position (m) and orientation (rad) error of `q` against `poses`.
fn pose_error(
    chain: &Chain,
    t: &slipguard::trajectory::JointTrajectory,
    poses: &[Pose],
) -> (f64, f64) {
    let mut data = ChainData::new(chain);
    t.samples().zip(poses).fold((0.0, 0.0), |(dp, dr), (s, p)| {
        let got = fk(chain, &mut data, s.q);
        (
            f64::max(dp, (got.translation.vector - p.translation.vector).norm()),
            f64::max(
                dr,
                rotation_log(&(p.rotation * got.rotation.inverse())).norm(),
            ),
        )
    })
}

#[test]
fn every_generated_cartesian_trajectory_with_a_followable_joint_trajectory_is_followed() {
    let chain = panda::chain();
    let cases = cases();
    assert!(cases.len() >= 30, "{} cases", cases.len());
    let (mut fail, mut first_branch_breaks) = (vec![], 0);
    for c in &cases {
        // The IK before this choice: the first seed that carries through.
        let old = joint_trajectory_through(&chain, &c.poses, 0.0, DT, &panda::Q_READY)
            .ok()
            .and_then(|t| limit_use(&chain, &t));
        if old.is_none_or(|u| u.ratio > 1.0) {
            first_branch_breaks += 1;
        }
        match follow_poses(
            &chain,
            &c.poses,
            0.0,
            DT,
            &panda::Q_READY,
            &FollowOptions::default(),
        ) {
            Ok(f) => {
                let (dp, dr) = pose_error(&chain, &f.trajectory, &c.poses);
                let u = limit_use(&chain, &f.trajectory).unwrap();
                println!(
                    "{}: witness {:.3}, first branch {}, chosen (seed {} of {}, {} tracked to the end, {} dropped) {}",
                    c.name,
                    c.witness,
                    old.map_or("none".to_string(), |u| format!("{:.3}", u.ratio)),
                    f.seed,
                    f.tried,
                    f.carried,
                    f.dropped,
                    u
                );
                if dp > 1e-9 || dr > 1e-9 {
                    fail.push(format!("{}: misses a pose by {dp:e} m, {dr:e} rad", c.name));
                }
                if u.ratio > 1.0 || u != f.worst {
                    fail.push(format!("{}: {u} (reported {})", c.name, f.worst));
                }
            }
            Err(e) => fail.push(format!(
                "{} (witness {:.3}): refused: {e}",
                c.name, c.witness
            )),
        }
    }
    println!(
        "{} cases; the first branch from the ready pose breaks a limit (or none carries through) on {first_branch_breaks}",
        cases.len()
    );
    assert!(
        fail.is_empty(),
        "{} of {}: {fail:#?}",
        fail.len(),
        cases.len()
    );
}

#[test]
fn a_cartesian_trajectory_too_fast_for_every_branch_is_refused_with_the_best_found() {
    let chain = panda::chain();
    let mut rng = Rng::new(4);
    let c = joint_move(&mut rng, &chain, false, false, true, 0.85);
    // The same poses 4 times as fast: 16 times the accelerations of the witness.
    let e = follow_poses(
        &chain,
        &c.poses,
        0.0,
        DT / 4.0,
        &panda::Q_READY,
        &FollowOptions::default(),
    )
    .unwrap_err();
    let FollowError::Infeasible {
        best,
        tried,
        carried,
        ..
    } = e
    else {
        panic!("{e}");
    };
    println!("{e}");
    // 49 seeds, each with 3 ways of spending the redundancy.
    assert!(best.ratio > 1.0 && carried > 0 && tried == 3 * 49, "{e}");
    let text = e.to_string();
    assert!(
        text.contains("of 147 starts") && text.contains(&format!("{:.3} of", best.ratio)),
        "{text}"
    );
}
