//! The grasp: the contacts through which the hand holds the object, and the grasp spatial
//! force space (GSFS) — the set of wrenches they can apply — with its independent oracle.

mod contact;
pub mod gsfs;
mod hull;
pub mod oracle;
pub mod utilisation;

pub use contact::{Contact, ScaledWrench};
pub use gsfs::{BuildStats, Generators, Gsfs, GsfsError, GsfsKind, GsfsOptions};
pub use hull::{HullError, Row6};
