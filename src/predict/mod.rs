//! Prediction: joint samples (or flange poses) → object motion → required wrench, one
//! sample at a time ([`Predictor`]) or four per pass ([`BatchPredictor`]).

mod batch;

pub use batch::{BatchPredictor, LANES, SampleRef};

use crate::dynamics::{GraspedObject, ObjectState};
use crate::robot::{Chain, ChainData, ChainError};
use crate::spatial::Force;
use crate::trajectory::{JointTrajectory, Trajectory};

/// One prediction: the object's state and required wrench for joint positions `q` (rad),
/// velocities `dq` (rad/s) and accelerations `ddq` (rad/s²) of `chain` holding `object`, with
/// `data` as the recursion's workspace. The model (`chain`, `object`) is read only; `data` is
/// the only thing written, so one model can serve any number of workspaces (the Model/Data
/// split of [`Chain`]/[`ChainData`], one level up). Allocates nothing.
#[inline]
pub fn predict_sample(
    chain: &Chain,
    object: &GraspedObject,
    data: &mut ChainData,
    q: &[f64],
    dq: &[f64],
    ddq: &[f64],
) -> Result<Prediction, ChainError> {
    chain.forward_motion(data, q, dq, ddq)?;
    let state = object.state(data);
    Ok(Prediction {
        state,
        wrench: object.required_wrench(&state),
    })
}

/// A workspace for predictions of `object` held by `chain`: it borrows the model and owns
/// the recursion's buffers, allocated once. [`Predictor::predict`] allocates nothing.
///
/// # Example
///
/// The Panda standing still in its ready pose holds the cube level: the required wrench
/// (in the object frame `B`, angular part first) is the weight, `m·g` along `z_B`.
///
/// ```
/// use slipguard::io::parse_grasp;
/// use slipguard::predict::Predictor;
/// use slipguard::robot::panda;
/// use slipguard::scenario::{Task, scenario};
///
/// let s = scenario(Task::Task1)?;
/// let grasp = parse_grasp(s.grasp_toml, std::path::Path::new("task1_cube.toml"))?;
/// let (chain, object) = (panda::chain(), grasp.object());
/// let mut p = Predictor::new(&chain, &object);
/// let start = s.trajectory.samples().next().ok_or("empty trajectory")?;
/// let rest = p.predict(start.q, &[0.0; 7], &[0.0; 7])?;
/// let weight = grasp.object().inertia.mass * 9.81;
/// assert!((rest.wrench.linear.norm() - weight).abs() < 1e-9);
/// assert!(rest.wrench.linear.z > 0.99 * weight, "the plate is level at the start");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Predictor<'m> {
    chain: &'m Chain,
    object: &'m GraspedObject,
    data: ChainData,
}

/// What is predicted for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// The object's pose, velocity and acceleration.
    pub state: ObjectState,
    /// The required wrench in `B` (N·m about the centre of mass, N).
    pub wrench: Force,
}

/// Predictions for every sample of a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedSeries {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Per-sample predictions.
    pub samples: Vec<Prediction>,
}

impl<'m> Predictor<'m> {
    /// A predictor for `object` held by `chain` (both borrowed for the predictor's life).
    pub fn new(chain: &'m Chain, object: &'m GraspedObject) -> Self {
        let data = ChainData::new(chain);
        Self {
            chain,
            object,
            data,
        }
    }

    /// The chain.
    pub fn chain(&self) -> &'m Chain {
        self.chain
    }

    /// The object.
    pub fn object(&self) -> &'m GraspedObject {
        self.object
    }

    /// The object's state and required wrench for joint positions `q` (rad), velocities
    /// `dq` (rad/s) and accelerations `ddq` (rad/s²): one forward recursion, no allocation.
    #[inline]
    pub fn predict(
        &mut self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
    ) -> Result<Prediction, ChainError> {
        predict_sample(self.chain, self.object, &mut self.data, q, dq, ddq)
    }

    /// Predictions for every sample of a joint trajectory (borrowed, not copied).
    pub fn predict_joint_trajectory(
        &mut self,
        traj: &JointTrajectory,
    ) -> Result<PredictedSeries, ChainError> {
        let mut t = Vec::with_capacity(traj.len());
        let mut samples = Vec::with_capacity(traj.len());
        for s in traj.samples() {
            t.push(s.t);
            samples.push(self.predict(s.q, s.dq, s.ddq)?);
        }
        Ok(PredictedSeries { t, samples })
    }

    /// Predictions for every sample of a joint or Cartesian trajectory.
    pub fn predict_trajectory(&mut self, traj: &Trajectory) -> Result<PredictedSeries, ChainError> {
        let n = traj.len();
        let mut t = Vec::with_capacity(n);
        let mut samples = Vec::with_capacity(n);
        match traj {
            Trajectory::Joint(j) => return self.predict_joint_trajectory(j),
            Trajectory::Cartesian(c) => {
                for (i, ((pose, v), a)) in c
                    .poses()
                    .iter()
                    .zip(c.velocities())
                    .zip(c.accelerations())
                    .enumerate()
                {
                    t.push(c.time(i));
                    let state = self.object.state_from_flange(pose, v, a);
                    samples.push(Prediction {
                        state,
                        wrench: self.object.required_wrench(&state),
                    });
                }
            }
        }
        Ok(PredictedSeries { t, samples })
    }
}
