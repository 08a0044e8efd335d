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
//! - **Task 1** (`tests/data/task1_cube.toml`): the plate with the 37 g cube on it (μ = 0.35)
//!   moves down 10 cm, back up, and sideways 35 cm along −y (which is −x_B); the lateral acceleration
//!   (3.3 m/s²) peaks while the upward move decelerates, which unloads the contact, so the
//!   cube slips there. Duration 2 s.
//! - **Task 2** (`tests/data/task2_pinch.toml`): the cube pinched at μ = 0.15 moves forwards
//!   and down at about (0.33, 0, −0.42) m/s, then swings up at about (0, 0, 0.42) m/s; the
//!   upward acceleration of the reversal exceeds what the grip holds. Duration 2.5 s.

use rsruckig::prelude::*;

use crate::robot::ik::{IkError, joint_trajectory_through};
use crate::robot::{ChainData, panda};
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

/// Generates a built-in scenario.
pub fn scenario(task: Task) -> Result<Scenario, ScenarioError> {
    let chain = panda::chain();
    let mut data = ChainData::new(&chain);
    let ready = chain
        .forward_kinematics(&mut data, &panda::Q_READY)
        .copied()
        .unwrap_or_else(|_| Pose::identity());
    let (moves, start, duration, grasp_toml) = match task {
        Task::Task1 => (
            TASK1,
            TASK1_START,
            TASK1_DURATION,
            include_str!("../tests/data/task1_cube.toml"),
        ),
        Task::Task2 => (
            TASK2,
            TASK2_START,
            TASK2_DURATION,
            include_str!("../tests/data/task2_pinch.toml"),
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
