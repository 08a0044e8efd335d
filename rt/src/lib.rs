//! slipguard-rt: the shared-memory messages of the online guard (and, in the binary, the
//! `slipguard` command line).

#![warn(missing_docs)]

pub mod cycle;
pub mod grasp;
pub mod ipc;
pub mod kept;
pub mod messages;
pub mod realtime;
pub mod robot_side;
pub mod sidecar;
#[cfg(feature = "testing")]
pub mod sim;
pub mod stats;
