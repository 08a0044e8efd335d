//! The robot side on the shared-memory services (`RobotNode`), and the faults a test can
//! inject into what it sends and reads.

use super::*;

/// A [`RobotSide`] on the guard's iceoryx2 services.
pub struct RobotNode {
    /// The robot side.
    pub side: RobotSide,
    pub(super) ports: RobotPorts,
    /// Received `Corrected` messages.
    pub corrected_received: u64,
    /// The guard's last status (state, corrections), if any.
    pub last_status: Option<Status>,
    /// Ticks run.
    pub(super) ticks: u64,
}

impl std::fmt::Debug for RobotNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotNode")
            .field("side", &self.side)
            .finish()
    }
}

impl RobotNode {
    /// Opens the services under `prefix` as node `node_name` for `side`.
    pub fn open(side: RobotSide, prefix: &str, node_name: &str) -> Result<Self, RobotError> {
        Ok(Self {
            side,
            ports: RobotPorts::open(prefix, node_name)?,
            corrected_received: 0,
            last_status: None,
            ticks: 0,
        })
    }

    /// Whether a guard status has arrived (without consuming anything else).
    pub fn guard_seen(&mut self) -> bool {
        if let Some(s) = ipc::newest(&self.ports.status) {
            self.last_status = Some(*s.payload());
            self.side.take_status(s.payload());
        }
        self.last_status.is_some()
    }

    /// One tick at the robot's time `t_ns`: takes the newest `Corrected` and `Status`, picks the
    /// setpoint, publishes the joint state (the setpoint) and the lookahead. Returns the
    /// setpoint.
    pub fn tick(&mut self, t_ns: u64) -> Setpoint {
        self.tick_injected(t_ns, &mut NoFaults)
    }

    /// [`RobotNode::tick`] with faults injected by `inject` (commissioning and tests: what
    /// the guard and this library do when a message is corrupted). With the `testing`
    /// feature only.
    #[cfg(feature = "testing")]
    pub fn tick_with(&mut self, t_ns: u64, inject: &mut dyn Inject) -> Setpoint {
        self.tick_injected(t_ns, inject)
    }

    fn tick_injected(&mut self, t_ns: u64, inject: &mut dyn Inject) -> Setpoint {
        if let Some(c) = ipc::newest(&self.ports.corrected) {
            self.corrected_received += 1;
            if inject.corrupts_corrected(t_ns) {
                let mut copy = Box::new(*c.payload());
                inject.corrupt_corrected(&mut copy);
                let _ = self.side.take_corrected(&copy, t_ns);
            } else {
                let _ = self.side.take_corrected(c.payload(), t_ns);
            }
        }
        if let Some(s) = ipc::newest(&self.ports.status) {
            self.last_status = Some(*s.payload());
            self.side.take_status(s.payload());
        }
        let sp = self.side.tick(t_ns);
        let side = &mut self.side;
        let _ = ipc::publish(&self.ports.joint_state, |m: &mut JointState| {
            side.write_joint_state(t_ns, &sp, m);
            inject.joint_state(t_ns, m);
        });
        if inject.sends_lookahead(t_ns) {
            let _ = ipc::publish(&self.ports.lookahead, |m: &mut Lookahead| {
                side.write_lookahead(t_ns, m);
                inject.lookahead(t_ns, m);
            });
        }
        self.ticks += 1;
        if self.ticks.is_multiple_of(EXECUTING_EVERY_TICKS)
            && let Some(e) = self.side.executing()
        {
            let _ = ipc::publish_copy(&self.ports.executing, e);
        }
        sp
    }
}

/// Faults a [`RobotNode`] injects into its messages (every method defaults to none).
pub trait Inject {
    /// Whether the `Corrected` received at `t_ns` is to be corrupted (it is then copied).
    fn corrupts_corrected(&mut self, _t_ns: u64) -> bool {
        false
    }
    /// Corrupts a copy of the received `Corrected`.
    fn corrupt_corrected(&mut self, _c: &mut Corrected) {}
    /// Edits the joint state about to be sent at `t_ns`.
    fn joint_state(&mut self, _t_ns: u64, _m: &mut JointState) {}
    /// Whether a lookahead is sent at `t_ns`.
    fn sends_lookahead(&mut self, _t_ns: u64) -> bool {
        true
    }
    /// Edits the lookahead about to be sent at `t_ns`.
    fn lookahead(&mut self, _t_ns: u64, _m: &mut Lookahead) {}
}

/// No faults.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoFaults;

impl Inject for NoFaults {}
