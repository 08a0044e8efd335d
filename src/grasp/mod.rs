//! The grasp: the contacts through which the hand holds the object, and the grasp spatial
//! force space (GSFS) — the set of wrenches they can apply — with its independent oracle.
//!
//! The submodules are private; what they hold is used from here (`slipguard::grasp::Gsfs`).

mod contact;
pub(crate) mod gsfs;
mod hull;
pub(crate) mod oracle;
pub(crate) mod utilisation;

pub use contact::{Contact, ScaledWrench};
pub use gsfs::{
    BuildStats, FACET_TOLERANCE, Generators, Gsfs, GsfsError, GsfsKind, GsfsOptions, MarginScan,
};
pub use hull::{HullError, Row6};
pub use oracle::{ExactOracle, OracleError, PyramidOracle, Ray};
pub use utilisation::{FrictionModel, KAPPA_MAX, Utilisation, friction_utilisation};
