//! Grasp changes while the guard runs: a new model (object, grasp space) built off the
//! cycle, swapped in between two cycles, and the whole horizon judged against it.

use super::*;

/// A grasp ready to be swapped into a running guard ([`OnlineGuard::swap_grasp`]): its
/// model and the margin scans sized for its grasp space, all allocated by
/// [`GraspSwap::new`] — on any thread but the cycle's. After a swap it holds the model the
/// guard gave up, to be dropped off the cycle too.
#[derive(Debug)]
pub struct GraspSwap {
    model: Arc<GuardModel>,
    scans: [MarginScan; 3],
    revision: u64,
}

impl GraspSwap {
    /// A swap to `model`, the grasp's `revision` (the sender's number; the guard only
    /// reports it). Allocates the margin scans.
    pub fn new(model: Arc<GuardModel>, revision: u64) -> Self {
        let scans = std::array::from_fn(|_| model.gsfs.margin_scan());
        Self {
            model,
            scans,
            revision,
        }
    }

    /// The model it holds: the new one before a swap, the old one after.
    pub fn model(&self) -> &Arc<GuardModel> {
        &self.model
    }

    /// The grasp revision it holds (before a swap: the new one's; after: the old one's).
    pub fn revision(&self) -> u64 {
        self.revision
    }
}

/// Why a grasp could not be swapped in (the guard keeps the one it has).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SwapError {
    /// The new model's chain is not the guard's: a grasp change may change the object and
    /// the contacts, not the robot.
    #[error("the new grasp's robot chain differs from the running guard's")]
    OtherChain,
    /// The new model's settings are not the guard's.
    #[error("the new grasp's guard settings differ from the running guard's")]
    OtherOptions,
}

/// What a swap did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwapReport {
    /// Horizon samples predicted again against the new grasp (their output's and their
    /// plan's margins).
    pub repredicted: usize,
    /// The horizon's worst margin against the new grasp (`−∞` with an empty horizon).
    pub worst_margin: f64,
}

impl OnlineGuard {
    /// The grasp revision in force: 0 for the one the guard was built with, else the
    /// [`GraspSwap::revision`] of the last swap.
    pub fn grasp_revision(&self) -> u64 {
        self.grasp_revision
    }

    /// Swaps the grasp of `swap` in (its object and grasp space; the chain and settings must
    /// be the guard's) and judges the whole horizon against it now: every sample's output
    /// and plan are predicted again, so that the next [`OnlineGuard::step`] corrects what is
    /// now unsafe, as after a replan. A search in progress (a reorientation, a reach not yet
    /// applied) is dropped — it was judged against the old grasp — and the runs a correction
    /// failed on are tried again. When the robot is not yet committed to any correction (the
    /// last sample inside the commit window is the plan's, and no slow-down is under way),
    /// the corrections written for the old grasp are taken back, to be made afresh for the
    /// new one as a guard started with it would make them; otherwise what is written stays
    /// and is judged like everything else. `swap` then holds the old model, for the caller
    /// to drop off the cycle. Allocation-free (no drop of a model happens here).
    pub fn swap_grasp(&mut self, swap: &mut GraspSwap) -> Result<SwapReport, SwapError> {
        if swap.model.chain != self.model.chain {
            return Err(SwapError::OtherChain);
        }
        if swap.model.opts != self.model.opts {
            return Err(SwapError::OtherOptions);
        }
        std::mem::swap(&mut self.model, &mut swap.model);
        let [a, b, c] = &mut swap.scans;
        std::mem::swap(&mut self.scan_out, a);
        std::mem::swap(&mut self.scan_in, b);
        std::mem::swap(&mut self.scan_slow, c);
        std::mem::swap(&mut self.grasp_revision, &mut swap.revision);
        self.flush_predictions();
        let free = self.first_free(self.now_ns);
        // The last sample the robot is committed to: the one before `free` (before the
        // horizon, in the ring's history, when `free` is its first sample).
        let committed = self.base + free as i64 - 1;
        let kc = idx(committed);
        let committed_modified = self.ring.holds(kc, committed) && self.ring.modified[kc];
        let fresh = self.speed.event.is_none() && !committed_modified;
        if fresh {
            // Nothing the robot has been committed to is corrected yet: the corrections made
            // for the old grasp are taken back and made afresh for the new one, as a guard
            // started with it would (composed on top of the old ones they come out larger,
            // and so do the releases they need).
            for i in free..self.len {
                let k = self.k(i);
                self.ring.revert(k);
            }
            self.cancel_work();
            self.plan_reach.check = None;
            self.releasing.from = None;
            self.releasing.after = i64::MIN;
        } else if matches!(self.phase, Phase::Reorienting | Phase::Targeted(_)) {
            self.cancel_work();
        }
        self.reorienting = None;
        self.reaching = None;
        self.failed.clear();
        self.plan_reach.blocked_to = i64::MIN;
        // Its saved margins are of the old grasp.
        self.stacked.active = false;
        self.releasing.min = 0;
        self.releasing.wait = 0;
        let mut repredicted = 0;
        let mut worst = f64::NEG_INFINITY;
        for i in 0..self.len {
            let abs = self.base + i as i64;
            let k = idx(abs);
            if self.ring.holds(k, abs) {
                self.queue_prediction(k, true);
                repredicted += 1;
            }
        }
        self.flush_predictions();
        for i in 0..self.len {
            worst = worst.max(self.margin_at(i));
        }
        Ok(SwapReport {
            repredicted,
            worst_margin: worst,
        })
    }
}
