//! Why the robot side refused a `Corrected`, or could not start.

use super::*;

/// Why a `Corrected` was not taken.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CorrectedFault {
    /// Another layout version.
    #[error("version is {0}, expected {VERSION}")]
    Version(u32),
    /// `len` is 0 or past the capacity.
    #[error("len is {0}, expected 1 to {H}")]
    Length(u32),
    /// `seq` did not increase (the guard's publisher restarted when it is smaller: taken).
    #[error("seq went from {last} to {found}")]
    Sequence {
        /// The last taken.
        last: u64,
        /// This one.
        found: u64,
    },
    /// A value fails the checks (non-finite, past a joint limit, zero step).
    #[error("{0}")]
    Value(slipguard::online::InputFault),
    /// It answers a lookahead this robot did not send (`source_seq` outside its own): a
    /// robot before it, or garbage.
    #[error("source_seq {source_seq} is not one of this robot's lookaheads (from {first})")]
    NotOurs {
        /// What the message says.
        source_seq: u64,
        /// This robot's first lookahead `seq`.
        first: u64,
    },
    /// `lag_ns` is negative or past [`MAX_LAG_NS`].
    #[error("lag_ns is {0}, expected 0 to {MAX_LAG_NS}")]
    Lag(i64),
}

/// Why a robot side cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The plan or the options are unusable.
    #[error("{0}")]
    Plan(String),
    /// Shared memory could not be set up.
    #[error("shared memory: {0}")]
    Ipc(#[from] IpcError),
}
