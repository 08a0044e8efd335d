//! slipguard-rt: the shared-memory messages of the online guard (and, in the binary, the
//! `slipguard` command line).

#![warn(missing_docs)]

pub mod messages;
