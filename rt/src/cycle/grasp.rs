//! Grasp changes handed to the cycle by the grasp thread: swapped in ahead of the cycle's
//! own work, refusals recorded.

use super::*;

impl GuardCycle {
    /// Swaps the grasp of `swap` in between two cycles (call it before [`GuardCycle::run`]):
    /// the whole horizon is judged against it at once, and that cycle corrects what is now
    /// unsafe ([`OnlineGuard::swap_grasp`]), within its work budget less what the swap took; `swap` then holds the old model, to be dropped
    /// off the cycle. `seq` and `build_ns` are the message's and its build's, `friction`
    /// whether it is a friction estimate applied, for the log and `Status`. Allocation-free.
    pub fn swap_grasp(
        &mut self,
        swap: &mut GraspSwap,
        seq: u64,
        build_ns: u64,
        friction: bool,
    ) -> Result<SwapReport, SwapError> {
        let revision = swap.revision();
        let t = std::time::Instant::now();
        let r = self.guard.swap_grasp(swap);
        // Held back from this cycle's work budget (the swap comes before `run`).
        self.swap_ns = i64::try_from(t.elapsed().as_nanos()).unwrap_or(i64::MAX);
        let outcome = match r {
            Ok(rep) => GraspOutcome::Swapped {
                build_ns,
                repredicted: rep.repredicted,
                worst_margin: rep.worst_margin,
            },
            Err(_) => GraspOutcome::Refused(GraspFault::Model),
        };
        self.grasp.record(GraspEvent {
            cycle: self.cycle + 1,
            seq,
            revision,
            friction,
            outcome,
        });
        r
    }

    /// Deals with what the grasp thread built ([`crate::grasp::GraspService::poll`]): a
    /// grasp is swapped in ([`GuardCycle::swap_grasp`]) and the swap returned, holding the
    /// old model, to be handed back; a refusal is recorded (and counted in `Status`).
    /// Allocation-free.
    pub fn take_grasp(&mut self, built: Built) -> Option<Box<GraspSwap>> {
        match built {
            Built::Swap {
                mut swap,
                seq,
                build_ns,
                friction,
            } => {
                let _ = self.swap_grasp(&mut swap, seq, build_ns, friction);
                Some(swap)
            }
            Built::Refused {
                revision,
                seq,
                fault,
                friction,
            } => {
                self.grasp.record(GraspEvent {
                    cycle: self.cycle + 1,
                    seq,
                    revision,
                    friction,
                    outcome: GraspOutcome::Refused(fault),
                });
                None
            }
        }
    }

    /// The grasp changes dealt with (the last [`crate::grasp::GRASP_EVENTS_KEPT`]).
    pub fn grasp_log(&self) -> &GraspLog {
        &self.grasp
    }
}
