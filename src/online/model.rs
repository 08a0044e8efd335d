//! The online guard's model: everything that stays fixed while it runs (the chain, the
//! object, the grasp space, the settings and the chain's batch layout), built and checked
//! once. The guard ([`OnlineGuard`](super::OnlineGuard)) is the workspace beside it: the
//! ring, the predictor's recursion buffers, the IK and re-timing scratch, the state of the
//! corrections. The split is Pinocchio's Model/Data, which [`Chain`]/[`ChainData`] follow one
//! level down: the model is read only and can be shared (`Arc`) by any number of guards —
//! the sidecar's, a simulator's, a test's twin.

use crate::dynamics::GraspedObject;
use crate::grasp::Gsfs;
use crate::guard::plan::GuardError;
use crate::guard::retime::MIN_DOF;
use crate::online::guard::OnlineOptions;
use crate::online::input::DOF;
use crate::predict::{BatchPredictor, Prediction, predict_sample};
use crate::robot::{Chain, ChainData, ChainError};

/// The guard's immutable model: the chain, the object, the grasp space, the settings and the
/// chain's batch layout, built and checked once by [`GuardModel::new`] and never changed
/// after. The guard ([`OnlineGuard`](super::OnlineGuard)) is the workspace beside it (ring,
/// prediction buffers, IK and re-timing scratch, correction state) — Pinocchio's Model/Data
/// split, which [`Chain`]/[`ChainData`] follow one level down — so one model, behind an `Arc`,
/// can serve any number of guards.
#[derive(Debug, Clone)]
pub struct GuardModel {
    pub(super) chain: Chain,
    pub(super) object: GraspedObject,
    pub(super) gsfs: Gsfs,
    pub(super) opts: OnlineOptions,
    /// The chain and object laid out for four samples per pass (derived from the two).
    pub(super) batch: BatchPredictor,
    /// The chain's joints (6 or 7): the slots of [`Joints`](super::Joints) it uses.
    pub(super) dof: usize,
}

impl GuardModel {
    /// The model of a guard for `object` held by the 6- or 7-joint `chain` with grasp space
    /// `gsfs` and settings `opts`; [`GuardError::Dof`] for any other chain.
    pub fn new(
        chain: Chain,
        object: GraspedObject,
        gsfs: Gsfs,
        opts: OnlineOptions,
    ) -> Result<Self, GuardError> {
        let dof = chain.dof();
        if !(MIN_DOF..=DOF).contains(&dof) {
            return Err(GuardError::Dof(dof));
        }
        let batch = BatchPredictor::new(&chain, &object)?;
        Ok(Self {
            chain,
            object,
            gsfs,
            opts,
            batch,
            dof,
        })
    }

    /// The same chain and settings with another object and grasp space: the model of a
    /// grasp change ([`GraspSwap`](super::GraspSwap)). Allocates (the chain's copy, the
    /// batch layout): build it off the cycle.
    pub fn with_grasp(&self, object: GraspedObject, gsfs: Gsfs) -> Result<Self, GuardError> {
        Self::new(self.chain.clone(), object, gsfs, self.opts)
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The grasped object (its inertia in `B`, its mount `F_X_B`).
    pub fn object(&self) -> &GraspedObject {
        &self.object
    }

    /// The grasp space.
    pub fn gsfs(&self) -> &Gsfs {
        &self.gsfs
    }

    /// The settings.
    pub fn options(&self) -> &OnlineOptions {
        &self.opts
    }

    /// The chain's joints (6 or 7).
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// One scalar prediction with `data` as the workspace (see [`predict_sample`]); `q`,
    /// `dq`, `ddq` (rad, rad/s, rad/s²) at least the chain's joints long.
    #[inline]
    pub fn predict(
        &self,
        data: &mut ChainData,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
    ) -> Result<Prediction, ChainError> {
        predict_sample(&self.chain, &self.object, data, q, dq, ddq)
    }
}
