//! The iceoryx2 publish-subscribe services of `docs/protocol.md`: `PREFIX/joint_state`,
//! `PREFIX/lookahead`, `PREFIX/corrected`, `PREFIX/status`, with the payloads of
//! [`crate::messages`] and no user header; and `PREFIX/executing` (payload `Corrected`,
//! robot → guard): the corrected horizon the robot is executing, which a restarted guard
//! takes over (see `docs/protocol.md`, "Restarts"). Everything here is set-up or a thin wrapper; the
//! per-cycle calls are [`newest`] (drains a subscriber, keeps the newest sample) and
//! [`publish`] (loans a sample, zeroes it, lets the caller fill it, sends it).
//!
//! Allocation inside iceoryx2 0.10, measured by `rt/tests/ipc_alloc.rs`: `receive()`
//! allocates nothing once connected; `loan_uninit()` allocates (48 bytes per loan in 0.10.0,
//! freed on send). That is the only allocation of a guard cycle.

use std::fmt::Debug;

use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::port::{LoanError, SendError};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::service_name::ServiceNameError;

use crate::messages::{Corrected, JointState, Lookahead, Status};

/// The default service prefix.
pub const DEFAULT_PREFIX: &str = "slipguard";

/// Publishers allowed per service (a restarted process gets a new one before the old one's
/// resources are cleaned up).
pub const MAX_PUBLISHERS: usize = 4;
/// Subscribers allowed per service.
pub const MAX_SUBSCRIBERS: usize = 8;
/// Samples a subscriber of `name` buffers (the oldest is dropped on overflow): the guard
/// and the robot only need the newest horizon, but an observer of the status wants every
/// cycle's, so that a one-cycle state (a rejected input) is not lost when it reads late.
pub fn buffer(name: &str) -> usize {
    match name {
        "grasp" | "friction" => 4,
        "status" => 16,
        "joint_state" => 4,
        _ => 2,
    }
}

/// Why the services could not be set up: what was being set up, with iceoryx2's own error
/// (its codes are kept, for a caller to match on, and shown in the message).
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// The node name is not a valid iceoryx2 name.
    #[error("node name {name:?}: {source}")]
    NodeName {
        /// The name given.
        name: String,
        /// iceoryx2's reason.
        #[source]
        source: SemanticStringError,
    },
    /// The node could not be created.
    #[error("creating the iceoryx2 node: {0}")]
    Node(#[source] NodeCreationFailure),
    /// `prefix/name` is not a valid service name.
    #[error("service name {service:?}: {source}")]
    ServiceName {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        #[source]
        source: ServiceNameError,
    },
    /// The service could not be opened or created (for example another process created it
    /// with a different payload layout or port limits).
    #[error("opening service {service:?}: {source}")]
    Service {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        #[source]
        source: PublishSubscribeOpenOrCreateError,
    },
    /// No publisher could be created on the service (for example all
    /// [`MAX_PUBLISHERS`] slots are taken).
    #[error("creating a publisher on {service}: {source}")]
    Publisher {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        #[source]
        source: PublisherCreateError,
    },
    /// A thread that holds ports of its own could not be started, or ended at start.
    #[error("starting a thread: {0}")]
    Thread(String),
    /// No subscriber could be created on the service.
    #[error("creating a subscriber on {service}: {source}")]
    Subscriber {
        /// The service name.
        service: String,
        /// iceoryx2's reason.
        #[source]
        source: SubscriberCreateError,
    },
}

/// A node with signal handling left to the caller (the loop installs its own handler).
/// iceoryx2's own log is limited to errors (it warns that no config file exists, and the
/// built-in defaults are what slipguard uses).
pub fn node(name: &str) -> Result<Node<ipc::Service>, IpcError> {
    quiet();
    let name = NodeName::new(name).map_err(|source| IpcError::NodeName {
        name: name.to_owned(),
        source,
    })?;
    NodeBuilder::new()
        .name(&name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(IpcError::Node)
}

/// Limits iceoryx2's log to errors.
fn quiet() {
    set_log_level(LogLevel::Error);
}

/// Removes what dead processes left behind (their nodes and ports), so that a restarted
/// process finds free publisher slots. Returns how many dead nodes were cleaned up.
pub fn cleanup_dead_nodes() -> usize {
    quiet();
    let mut n = 0;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::<ipc::Service>::Dead(view) = state
            && view.try_remove_stale_resources().is_ok()
        {
            n += 1;
        }
        CallbackProgression::Continue
    });
    n
}

/// A publish-subscribe service of payload `T` named `prefix/name`.
pub type PubSub<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;

/// Opens (or creates) `prefix/name` for payload `T`.
pub fn service<T: ZeroCopySend + Debug + 'static>(
    node: &Node<ipc::Service>,
    prefix: &str,
    name: &str,
) -> Result<PubSub<T>, IpcError> {
    let full = format!("{prefix}/{name}");
    let sname = match ServiceName::new(&full) {
        Ok(n) => n,
        Err(source) => {
            return Err(IpcError::ServiceName {
                service: full,
                source,
            });
        }
    };
    let open = || {
        node.service_builder(&sname)
            .publish_subscribe::<T>()
            .max_publishers(MAX_PUBLISHERS)
            .max_subscribers(MAX_SUBSCRIBERS)
            .subscriber_max_buffer_size(buffer(name))
            .history_size(0)
            .enable_safe_overflow(true)
            .open_or_create()
    };
    // A service a killed process was creating stays "in creation": each attempt waits for
    // it up to iceoryx2's creation timeout (1 s), and the patched static storage
    // (`vendor/iceoryx2-cal`) removes it once it is 2 s old, so that a later attempt
    // creates the service afresh.
    let mut result = open();
    for _ in 1..OPEN_ATTEMPTS {
        match result {
            Err(PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                PublishSubscribeOpenError::HangsInCreation,
            )) => {
                cleanup_dead_nodes();
                result = open();
            }
            _ => break,
        }
    }
    result.map_err(|source| IpcError::Service {
        service: full,
        source,
    })
}

/// Attempts to open a service that hangs in creation ([`service`]).
const OPEN_ATTEMPTS: usize = 5;

/// A publisher on `prefix/name`.
pub fn publisher<T: ZeroCopySend + Debug + 'static>(
    node: &Node<ipc::Service>,
    prefix: &str,
    name: &str,
) -> Result<Publisher<ipc::Service, T, ()>, IpcError> {
    service::<T>(node, prefix, name)?
        .publisher_builder()
        .create()
        .map_err(|source| IpcError::Publisher {
            service: format!("{prefix}/{name}"),
            source,
        })
}

/// A subscriber on `prefix/name`.
pub fn subscriber<T: ZeroCopySend + Debug + 'static>(
    node: &Node<ipc::Service>,
    prefix: &str,
    name: &str,
) -> Result<Subscriber<ipc::Service, T, ()>, IpcError> {
    service::<T>(node, prefix, name)?
        .subscriber_builder()
        .create()
        .map_err(|source| IpcError::Subscriber {
            service: format!("{prefix}/{name}"),
            source,
        })
}

/// A received sample of payload `T`.
pub type Received<T> = Sample<ipc::Service, T, ()>;

/// Drains `sub` and returns its newest sample (older ones are released); `None` when nothing
/// new arrived or on a receive error (counted by the caller as no input). No allocation.
pub fn newest<T: ZeroCopySend + Debug>(
    sub: &Subscriber<ipc::Service, T, ()>,
) -> Option<Received<T>> {
    let mut last = None;
    while let Ok(Some(s)) = sub.receive() {
        last = Some(s);
    }
    last
}

/// The id of the publisher that sent `s`.
pub fn origin<T: ZeroCopySend + Debug>(s: &Received<T>) -> u128 {
    s.header().publisher_id().value()
}

/// Why a sample could not be published, with iceoryx2's code (plain values: a cycle
/// handles it without allocating).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PublishError {
    /// No sample could be loaned (all in use, or out of shared memory).
    #[error("loaning a sample: {0}")]
    Loan(LoanError),
    /// Sending failed.
    #[error("sending a sample: {0}")]
    Send(SendError),
}

/// Marker for payloads that are valid when all bytes are zero (plain integers and floats).
///
/// # Safety
/// Implement only for `#[repr(C)]` types made of integers, floats and arrays of them.
pub unsafe trait Zeroable {}
// SAFETY: all four payloads are integers, floats and arrays of them.
unsafe impl Zeroable for JointState {}
// SAFETY: as above.
unsafe impl Zeroable for Lookahead {}
// SAFETY: as above.
unsafe impl Zeroable for Corrected {}
// SAFETY: as above.
unsafe impl Zeroable for Status {}
// SAFETY: as above (its contacts are plain floats too).
unsafe impl Zeroable for crate::messages::Grasp {}
// SAFETY: as above.
unsafe impl Zeroable for crate::messages::FrictionEstimate {}

/// A sample loaned from a publisher of `T`, ready to be written and sent.
pub type Loaned<T> = iceoryx2::sample_mut::SampleMut<ipc::Service, T, ()>;

/// Loans a sample from `publisher` and zeroes it (in place in shared memory: no copy of the
/// 170 kB horizons through the stack).
pub fn loan_zeroed<T: ZeroCopySend + Zeroable + Debug>(
    publisher: &Publisher<ipc::Service, T, ()>,
) -> Result<Loaned<T>, PublishError> {
    let mut sample = publisher.loan_uninit().map_err(PublishError::Loan)?;
    // SAFETY: `T: Zeroable`, so the zeroed bytes are a valid `T`.
    Ok(unsafe {
        std::ptr::write_bytes(sample.payload_mut().as_mut_ptr(), 0, 1);
        sample.assume_init()
    })
}

/// Loans a zeroed sample from `publisher`, lets `fill` write it, and sends it. Returns what
/// `fill` returned.
pub fn publish<T: ZeroCopySend + Zeroable + Debug, R>(
    publisher: &Publisher<ipc::Service, T, ()>,
    fill: impl FnOnce(&mut T) -> R,
) -> Result<R, PublishError> {
    let mut sample = loan_zeroed(publisher)?;
    let r = fill(sample.payload_mut());
    sample.send().map_err(PublishError::Send)?;
    Ok(r)
}

/// Loans a sample from `publisher`, copies `value` into it (in place in shared memory) and
/// sends it.
pub fn publish_copy<T: ZeroCopySend + Zeroable + Copy + Debug>(
    publisher: &Publisher<ipc::Service, T, ()>,
    value: &T,
) -> Result<(), PublishError> {
    let mut sample = publisher.loan_uninit().map_err(PublishError::Loan)?;
    // SAFETY: `value` is a valid `T` (`Copy`: plain bytes), copied whole into the loaned,
    // properly aligned payload, which is then initialised.
    let sample = unsafe {
        std::ptr::copy_nonoverlapping(value, sample.payload_mut().as_mut_ptr(), 1);
        sample.assume_init()
    };
    sample.send().map_err(PublishError::Send)?;
    Ok(())
}

/// The four services' ports as the guard uses them.
pub struct GuardPorts {
    /// Keeps the ports alive.
    pub node: Node<ipc::Service>,
    /// Joint states in.
    pub joint_state: Subscriber<ipc::Service, JointState, ()>,
    /// Lookaheads in.
    pub lookahead: Subscriber<ipc::Service, Lookahead, ()>,
    /// Corrected setpoints out.
    pub corrected: Publisher<ipc::Service, Corrected, ()>,
    /// Status out.
    pub status: Publisher<ipc::Service, Status, ()>,
    /// The horizon the robot executes, in.
    pub executing: Subscriber<ipc::Service, Corrected, ()>,
}

impl GuardPorts {
    /// Opens the guard's side of the services under `prefix`, after cleaning up what dead
    /// processes left behind (a sidecar killed before this one holds publisher slots).
    pub fn open(prefix: &str) -> Result<Self, IpcError> {
        cleanup_dead_nodes();
        let node = node("slipguard-sidecar")?;
        Ok(Self {
            joint_state: subscriber(&node, prefix, "joint_state")?,
            lookahead: subscriber(&node, prefix, "lookahead")?,
            corrected: publisher(&node, prefix, "corrected")?,
            status: publisher(&node, prefix, "status")?,
            executing: subscriber(&node, prefix, "executing")?,
            node,
        })
    }
}

/// The four services' ports as a robot (or planner) uses them.
pub struct RobotPorts {
    /// Keeps the ports alive.
    pub node: Node<ipc::Service>,
    /// Joint states out.
    pub joint_state: Publisher<ipc::Service, JointState, ()>,
    /// Lookaheads out.
    pub lookahead: Publisher<ipc::Service, Lookahead, ()>,
    /// Corrected setpoints in.
    pub corrected: Subscriber<ipc::Service, Corrected, ()>,
    /// Status in.
    pub status: Subscriber<ipc::Service, Status, ()>,
    /// The horizon the robot executes, out.
    pub executing: Publisher<ipc::Service, Corrected, ()>,
}

impl RobotPorts {
    /// Opens the robot's side of the services under `prefix`, after cleaning up what dead
    /// processes left behind.
    pub fn open(prefix: &str, node_name: &str) -> Result<Self, IpcError> {
        cleanup_dead_nodes();
        let node = node(node_name)?;
        Ok(Self {
            joint_state: publisher(&node, prefix, "joint_state")?,
            lookahead: publisher(&node, prefix, "lookahead")?,
            corrected: subscriber(&node, prefix, "corrected")?,
            status: subscriber(&node, prefix, "status")?,
            executing: publisher(&node, prefix, "executing")?,
            node,
        })
    }
}
