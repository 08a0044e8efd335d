//! A starting guard that finds the robot off its plan takes its offset over: from the
//! horizon the robot executes, or from its joint state.

use super::*;

impl GuardCycle {
    /// The offset taken over from the robot when this guard started, if any (rad).
    pub fn adopted_offset(&self) -> Option<Joints> {
        self.adopted
    }

    /// How the offset was taken over at start, if it was.
    pub fn adopted_from(&self) -> Option<Adoption> {
        self.adopted_from
    }

    /// A guard that starts while the robot executes a correction made by an earlier one
    /// (a restarted sidecar) takes it over, so that its first output continues from what
    /// the robot does: on the first cycle with a horizon and a joint state of this cycle,
    /// before any correction of its own, when the robot is more than [`ADOPT_TOL`] (or
    /// [`ADOPT_TOL_DQ`]) off the plan at its time (less is tracking error; the joint state
    /// is the setpoint the robot executes, as the robot side writes it). What it takes is
    /// the horizon the robot executes, from `PREFIX/executing`
    /// ([`OnlineGuard::adopt_horizon`]): the earlier guard's correction itself. While none
    /// has arrived the cycle publishes no `Corrected` (the robot goes on executing that
    /// horizon) for up to [`ADOPT_WAIT_CYCLES`]; then, or when it disagrees with the joint
    /// state, the robot's offset state is settled to rest ([`OnlineGuard::adopt_state`]).
    /// Until a cycle brings both a horizon and a joint state the cycle waits too: a guard
    /// restarted mid-correction whose first lookahead arrived a cycle before the robot's
    /// joint state would otherwise publish the uncorrected plan, which the robot would
    /// blend to. Returns whether the cycle waits.
    pub(super) fn adopt(&mut self, executing: Option<&Corrected>) -> bool {
        if !self.adopt_pending || self.guard.horizon().is_none() {
            return false;
        }
        // A horizon, but no joint state of this cycle (none yet, or one that was refused):
        // whether the robot executes an earlier guard's correction cannot be told, so
        // nothing is published. What would be published is the plan as the guard holds it,
        // and a robot executing a correction would blend away from it toward the plan.
        if self.js.cycle != self.cycle {
            return true;
        }
        if self.guard.total_corrections() > 0 {
            self.adopt_pending = false;
            return false;
        }
        let Some([q, dq, ddq]) = self.guard.input_state_at(self.robot_now_ns) else {
            self.adopt_pending = false;
            return false;
        };
        let off = |r: &Joints, p: &Joints| -> Joints { std::array::from_fn(|j| r[j] - p[j]) };
        let d = [
            off(&self.robot_q, &q),
            off(&self.robot_dq, &dq),
            off(&self.robot_ddq, &ddq),
        ];
        let off_plan =
            d[0].iter().any(|x| x.abs() > ADOPT_TOL) || d[1].iter().any(|x| x.abs() > ADOPT_TOL_DQ);
        if !off_plan {
            self.adopt_pending = false;
            return false;
        }
        let limits = self.guard.chain().limits();
        let usable = executing
            .filter(|e| e.version == VERSION)
            .and_then(corrected_view)
            .filter(|v| check_corrected(limits, v).is_ok());
        let from = if let Some(v) = usable {
            if self.guard.adopt_horizon(&v, self.robot_now_ns, &d) {
                Adoption::ExecutedHorizon
            } else {
                Adoption::RobotState
            }
        } else if self.adopt_waited < ADOPT_WAIT_CYCLES {
            self.adopt_waited += 1;
            return true;
        } else {
            self.guard.adopt_state(self.robot_now_ns, &d);
            Adoption::RobotState
        };
        self.adopt_pending = false;
        self.adopted = Some(d[0]);
        self.adopted_from = Some(from);
        false
    }
}
