//! The paper's two tasks as built-in scenarios on the Panda: a grasp file and a joint
//! trajectory each, generated with jerk-limited motion (Ruckig) through Cartesian via
//! points and inverse kinematics, inside the robot's limits.
//!
//! The flange path is a sum of rest-to-rest, time-optimal, jerk-limited 1-D moves along
//! world axes, each started at a chosen time (so that, as in the paper, one move's
//! deceleration overlaps the next one's acceleration); the orientation is held at the
//! ready pose's (flange pointing down). Each 1 kHz sample is mapped to joints by IK warm
//! started at the previous sample (and pulled toward it in the null space), and the joint
//! velocities and accelerations are the finite differences of [`crate::trajectory`].
//!
//! - **Task 1** (`src/scenario/data/task1_cube.toml`): the plate with the 37 g cube on it (μ = 0.35)
//!   moves down 10 cm, back up, and sideways 35 cm along −y (which is −x_B); the lateral acceleration
//!   (3.3 m/s²) peaks while the upward move decelerates, which unloads the contact, so the
//!   cube slips there. Duration 2 s.
//! - **Task 2** (`src/scenario/data/task2_pinch.toml`): the cube pinched at μ = 0.15 moves forwards
//!   and down at about (0.33, 0, −0.42) m/s, then swings up at about (0, 0, 0.42) m/s; the
//!   upward acceleration of the reversal exceeds what the grip holds. Duration 2.5 s.

use rsruckig::prelude::*;

use crate::robot::ik::{IkError, joint_trajectory_through};
use crate::robot::{ChainData, ChainError, panda};
use crate::spatial::Pose;
use crate::trajectory::{JointTrajectory, TrajectoryError};
use nalgebra::{Translation3, Vector3};

/// Which scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    /// Non-prehensile transport of a cube on a plate.
    Task1,
    /// A pinched cube moved down and swung up.
    Task2,
}

impl Task {
    /// Parses `task1` / `task2`.
    pub fn parse(s: &str) -> Option<Task> {
        match s {
            "task1" => Some(Task::Task1),
            "task2" => Some(Task::Task2),
            _ => None,
        }
    }
}

/// Why a scenario could not be generated (a bug in its parameters, never user input).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// Ruckig rejected a move.
    #[error("jerk-limited move {0} could not be planned")]
    Move(usize),
    /// A sample was not reachable.
    #[error("sample {sample}: {source}")]
    Ik {
        /// Sample index.
        sample: usize,
        /// What IK said.
        source: IkError,
    },
    /// The joint trajectory could not be formed.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// The ready pose's forward kinematics failed (the chain and the ready pose disagree).
    #[error("the ready pose: {0}")]
    Ready(#[from] ChainError),
}

/// A built-in scenario: the grasp file text and the joint trajectory.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Grasp file (TOML) text.
    pub grasp_toml: &'static str,
    /// Joint trajectory of the Panda at 1 kHz.
    pub trajectory: JointTrajectory,
}

/// One rest-to-rest move of `distance` (m) along world axis `axis` (0 x, 1 y, 2 z) starting
/// at `start` (s), with velocity, acceleration and jerk limits (m/s, m/s², m/s³).
#[derive(Debug, Clone, Copy)]
struct Move {
    axis: usize,
    start: f64,
    distance: f64,
    v: f64,
    a: f64,
    j: f64,
}

const TASK1: &[Move] = &[
    Move {
        axis: 2,
        start: 0.10,
        distance: -0.10,
        v: 0.5,
        a: 2.5,
        j: 40.0,
    },
    Move {
        axis: 2,
        start: 0.60,
        distance: 0.10,
        v: 0.5,
        a: 2.5,
        j: 40.0,
    },
    Move {
        axis: 1,
        start: 0.78,
        distance: -0.35,
        v: 1.2,
        a: 3.3,
        j: 40.0,
    },
];

const TASK2: &[Move] = &[
    Move {
        axis: 0,
        start: 0.35,
        distance: 0.22,
        v: 0.33,
        a: 0.8,
        j: 20.0,
    },
    Move {
        axis: 2,
        start: 0.35,
        distance: -0.28,
        v: 0.42,
        a: 1.0,
        j: 20.0,
    },
    Move {
        axis: 2,
        start: 0.85,
        distance: 0.30,
        v: 0.42,
        a: 1.0,
        j: 20.0,
    },
];

/// Start of the flange path: position (m) in the base frame, orientation of the ready pose.
const TASK1_START: [f64; 3] = [0.50, 0.175, 0.45];
const TASK2_START: [f64; 3] = [0.42, 0.0, 0.55];
const TASK1_DURATION: f64 = 2.0;
const TASK2_DURATION: f64 = 2.5;
const DT: f64 = 0.001;

fn plan(m: &Move) -> Option<Trajectory<1>> {
    let mut otg = Ruckig::<1, ThrowErrorHandler>::new(None, DT);
    let mut input = InputParameter::<1>::new(None);
    input.current_position[0] = 0.0;
    input.target_position[0] = m.distance;
    input.max_velocity[0] = m.v;
    input.max_acceleration[0] = m.a;
    input.max_jerk[0] = m.j;
    let mut traj = Trajectory::<1>::new(None);
    otg.calculate(&input, &mut traj).ok()?;
    Some(traj)
}

fn position_at(traj: &Trajectory<1>, t: f64) -> f64 {
    let mut p = DataArrayOrVec::<f64, 1>::new(None, 0.0);
    let tt = t.clamp(0.0, traj.get_duration());
    traj.at_time(
        tt,
        &mut Some(&mut p),
        &mut None,
        &mut None,
        &mut None,
        &mut None,
    );
    p[0]
}

/// The flange poses of a list of moves from `start`.
fn flange_path(
    moves: &[Move],
    start: [f64; 3],
    orientation: &Pose,
    duration: f64,
) -> Result<Vec<Pose>, ScenarioError> {
    let plans: Vec<Trajectory<1>> = moves
        .iter()
        .enumerate()
        .map(|(i, m)| plan(m).ok_or(ScenarioError::Move(i)))
        .collect::<Result<_, _>>()?;
    let n = (duration / DT).round() as usize + 1;
    Ok((0..n)
        .map(|i| {
            let t = i as f64 * DT;
            let mut p = Vector3::from(start);
            for (m, tr) in moves.iter().zip(&plans) {
                if t > m.start {
                    p[m.axis] += position_at(tr, t - m.start);
                }
            }
            Pose::from_parts(Translation3::from(p), orientation.rotation)
        })
        .collect())
}

/// The Panda's flange pose at the ready pose (flange pointing down), the orientation every
/// built-in flange path holds.
fn ready_pose(chain: &crate::robot::Chain) -> Result<Pose, ChainError> {
    let mut data = ChainData::new(chain);
    chain
        .forward_kinematics(&mut data, &panda::Q_READY)
        .copied()
}

/// Generates a built-in scenario.
pub fn scenario(task: Task) -> Result<Scenario, ScenarioError> {
    let chain = panda::chain();
    let ready = ready_pose(&chain)?;
    let (moves, start, duration, grasp_toml) = match task {
        Task::Task1 => (
            TASK1,
            TASK1_START,
            TASK1_DURATION,
            include_str!("data/task1_cube.toml"),
        ),
        Task::Task2 => (
            TASK2,
            TASK2_START,
            TASK2_DURATION,
            include_str!("data/task2_pinch.toml"),
        ),
    };
    let poses = flange_path(moves, start, &ready, duration)?;
    let trajectory = joint_trajectory_through(&chain, &poses, 0.0, DT, &panda::Q_READY)
        .map_err(|(sample, source)| ScenarioError::Ik { sample, source })?;
    Ok(Scenario {
        grasp_toml,
        trajectory,
    })
}

/// A planned move: where it starts (s) and ends, along which axis, how far (m).
struct Planned {
    start: f64,
    end: f64,
    axis: usize,
    distance: f64,
    v: f64,
    a: f64,
    plan: Trajectory<1>,
}

/// Flange positions (m) at `n` samples of [`DT`] of moves planned in start order: a sum of
/// the finished moves' distances and the running moves' positions, in one pass.
fn sequential_path(start: [f64; 3], moves: &[Planned], n: usize) -> Vec<Vector3<f64>> {
    let mut done = Vector3::from(start);
    let mut first = 0;
    (0..n)
        .map(|i| {
            let t = i as f64 * DT;
            while first < moves.len() && moves[first].end <= t {
                done[moves[first].axis] += moves[first].distance;
                first += 1;
            }
            let mut p = done;
            for m in moves[first..].iter().take_while(|m| m.start < t) {
                if m.end > t {
                    p[m.axis] += position_at(&m.plan, t - m.start);
                } else {
                    p[m.axis] += m.distance;
                }
            }
            p
        })
        .collect()
}

/// The box (m, base frame) the generated workloads' flange stays in: around Task 1's start,
/// reachable with the flange pointing down.
const BOX: [[f64; 2]; 3] = [[0.40, 0.60], [-0.05, 0.30], [0.36, 0.52]];

/// A long pick-and-place workload with Task 1's grasp (the cube on the plate): `duration`
/// (s) of rest-to-rest jerk-limited moves along world axes between points of a box in
/// front of the robot, with random (Halton, from `seed`) targets, speeds (0.3–1.2 m/s),
/// accelerations (1.5–4.5 m/s², each move made 10 % gentler until it is inside the joint
/// limits), overlaps (the next move may start during this one's
/// deceleration) and pauses (0–0.4 s), flange pointing down, through IK at 1 kHz. About a
/// third of the moves are fast enough to make the cube slip — a workload with many
/// violations spread over a long trajectory. It starts and ends at rest.
pub fn pick_and_place(duration: f64, seed: usize) -> Result<Scenario, ScenarioError> {
    let h = |i: usize, b: usize| crate::robot::ik::halton(seed * 7919 + i + 1, b);
    let mut pos = TASK1_START;
    let mut moves = Vec::new();
    let mut t = 0.3;
    let mut i = 0;
    while t < duration - 2.0 {
        let axis = ((h(i, 2) * 3.0) as usize).min(2);
        let [lo, hi] = BOX[axis];
        let mut target = lo + (hi - lo) * h(i, 3);
        if (target - pos[axis]).abs() < 0.05 {
            target = if pos[axis] - lo > hi - pos[axis] {
                lo
            } else {
                hi
            };
        }
        let m = Move {
            axis,
            start: t,
            distance: target - pos[axis],
            v: 0.3 + 0.9 * h(i, 5),
            a: 1.5 + 3.0 * h(i, 7),
            j: 40.0,
        };
        let plan = plan(&m).ok_or(ScenarioError::Move(i))?;
        let length = plan.get_duration();
        moves.push(Planned {
            start: t,
            end: t + length,
            axis,
            distance: m.distance,
            v: m.v,
            a: m.a,
            plan,
        });
        pos[axis] = target;
        // The next move on another axis may start during this one's deceleration.
        let overlap = if h(i, 11) < 0.5 {
            0.7 + 0.3 * h(i, 13)
        } else {
            1.0
        };
        t += length * overlap + 0.4 * h(i, 17);
        i += 1;
    }
    let n = (duration / DT).round() as usize + 1;
    // Every move that takes a joint past a limit is made 10 % gentler, until none does.
    let chain = panda::chain();
    for _ in 0..50 {
        let s = generated(sequential_path(TASK1_START, &moves, n))?;
        let (l, tr) = (chain.limits(), &s.trajectory);
        let jerk = tr.jerks();
        let bad: Vec<f64> = tr
            .samples()
            .enumerate()
            .filter(|(i, x)| {
                l.check_position(x.q).is_some()
                    || l.check_velocity(x.dq).is_some()
                    || l.check_acceleration(x.ddq).is_some()
                    || jerk
                        .get(i * 7..(i + 1) * 7)
                        .is_some_and(|j| l.check_jerk(j).is_some())
            })
            .map(|(_, x)| x.t)
            .collect();
        if bad.is_empty() {
            return Ok(s);
        }
        for (k, m) in moves.iter_mut().enumerate() {
            let lo = bad.partition_point(|&t| t < m.start - 0.05);
            if bad.get(lo).is_some_and(|&t| t <= m.end + 0.05) {
                let gentler = Move {
                    axis: m.axis,
                    start: m.start,
                    distance: m.distance,
                    v: m.v * 0.9,
                    a: m.a * 0.9,
                    j: 40.0,
                };
                m.plan = plan(&gentler).ok_or(ScenarioError::Move(k))?;
                m.end = m.start + m.plan.get_duration();
                (m.v, m.a) = (gentler.v, gentler.a);
            }
        }
    }
    Err(ScenarioError::Move(moves.len()))
}

/// Number of [`fast_start`] cases.
pub const FAST_STARTS: usize = 6;

/// A short trajectory with Task 1's grasp whose slip comes soon after rest, where the
/// motion leaves reorientation little room: from Task 1's start, a fast move (3–3.8 m/s²)
/// begins 0.1–0.3 s after rest, along one of the world axes or two at once. Case
/// `0..FAST_STARTS`; 2 s each.
pub fn fast_start(case: usize) -> Result<Scenario, ScenarioError> {
    /// (axis, distance m, speed m/s, acceleration m/s², start s); distance 0: no move.
    type Leg = (usize, f64, f64, f64, f64);
    const CASES: [[Leg; 2]; FAST_STARTS] = [
        [(1, -0.30, 1.2, 3.6, 0.10), (0, 0.0, 0.0, 0.0, 0.0)],
        [(1, 0.18, 1.0, 3.8, 0.12), (0, 0.0, 0.0, 0.0, 0.0)],
        [(1, -0.30, 1.0, 3.2, 0.20), (2, -0.10, 0.5, 2.0, 0.20)],
        [(2, -0.10, 0.6, 3.0, 0.30), (1, -0.20, 1.0, 3.3, 0.30)],
        [(1, -0.30, 1.2, 3.3, 0.15), (2, 0.06, 0.4, 2.0, 0.50)],
        [(2, -0.12, 0.8, 2.6, 0.10), (1, -0.25, 1.1, 3.3, 0.25)],
    ];
    let c = CASES.get(case).ok_or(ScenarioError::Move(case))?;
    let mut moves: Vec<Planned> = Vec::new();
    for (i, &(axis, distance, v, a, start)) in c.iter().enumerate() {
        if distance == 0.0 {
            continue;
        }
        let m = Move {
            axis,
            start,
            distance,
            v,
            a,
            j: 40.0,
        };
        let plan = plan(&m).ok_or(ScenarioError::Move(i))?;
        moves.push(Planned {
            start,
            end: start + plan.get_duration(),
            axis,
            distance,
            v,
            a,
            plan,
        });
    }
    moves.sort_by(|a, b| a.start.total_cmp(&b.start));
    generated(sequential_path(
        TASK1_START,
        &moves,
        (2.0 / DT) as usize + 1,
    ))
}

/// The Task 1 grasp and the joint trajectory through flange positions `path` (m) with the
/// ready pose's orientation.
fn generated(path: Vec<Vector3<f64>>) -> Result<Scenario, ScenarioError> {
    let chain = panda::chain();
    let ready = ready_pose(&chain)?;
    let poses: Vec<Pose> = path
        .into_iter()
        .map(|p| Pose::from_parts(Translation3::from(p), ready.rotation))
        .collect();
    let trajectory = joint_trajectory_through(&chain, &poses, 0.0, DT, &panda::Q_READY)
        .map_err(|(sample, source)| ScenarioError::Ik { sample, source })?;
    Ok(Scenario {
        grasp_toml: include_str!("data/task1_cube.toml"),
        trajectory,
    })
}

/// The UR5e (`src/scenario/data/ur5e.urdf`, from Universal Robots' published DH parameters) with
/// Task 1's cube on its plate, the tool pointing down: after 0.2 s at rest the base joint
/// turns by −1 rad in 0.8 s (a rest-to-rest quintic: up to 9.4 rad/s², about 5 m/s²
/// sideways at the tool), then rest to 2 s. The cube slips; the guard corrects it on six
/// joints. Returns the grasp file (naming `ur5e.urdf` beside it), the URDF text and the joint
/// trajectory at 1 kHz.
pub fn ur5e_swing() -> Result<(&'static str, &'static str, JointTrajectory), ScenarioError> {
    use std::f64::consts::FRAC_PI_2;
    let q_down = [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0];
    let n = (2.0 / DT).round() as usize + 1;
    let (mut q, mut dq, mut ddq) = (
        Vec::with_capacity(n * 6),
        Vec::with_capacity(n * 6),
        Vec::with_capacity(n * 6),
    );
    for i in 0..n {
        let x = ((i as f64 * DT - 0.2) / 0.8).clamp(0.0, 1.0);
        let (p, v, a) = (
            10.0 * x.powi(3) - 15.0 * x.powi(4) + 6.0 * x.powi(5),
            (30.0 * x * x - 60.0 * x.powi(3) + 30.0 * x.powi(4)) / 0.8,
            (60.0 * x - 180.0 * x * x + 120.0 * x.powi(3)) / 0.64,
        );
        for (j, &qj) in q_down.iter().enumerate() {
            let base = j == 0;
            q.push(if base { qj - p } else { qj });
            dq.push(if base { -v } else { 0.0 });
            ddq.push(if base { -a } else { 0.0 });
        }
    }
    let t = JointTrajectory::new(0.0, DT, 6, q, Some(dq), Some(ddq))?;
    Ok((
        include_str!("data/ur5e_cube.toml"),
        include_str!("data/ur5e.urdf"),
        t,
    ))
}
