//! # slipguard
//!
//! Predicts the inertial wrench on an object held by a robot along the robot's trajectory
//! and tests it against the set of wrenches the grasp can resist (the method of Martucci,
//! Bimbo, Prattichizzo, Malvezzi, "Maintaining stable grasps during highly dynamic robot
//! trajectories"; the README's sections follow it and say where slipguard departs from it).
//!
//! The data flow is one way: joint samples ([`trajectory`]) → object motion ([`robot`]) →
//! required wrench ([`dynamics`]) → margin → correction → setpoints. This crate is the
//! algorithmic core; it never touches IPC or threads (those live in `slipguard-rt`).
//!
//! Conventions: spatial vectors are Featherstone/Plücker with the angular part first
//! (see [`spatial`]); frames `W` (robot base), `F` (flange, `panda_link8`), `B` (object,
//! origin at its centre of mass); quaternions Hamilton `[w, x, y, z]`; SI units.

#![warn(missing_docs)]

pub mod dynamics;
pub mod grasp;
pub mod guard;
pub mod io;
pub mod margin;
pub mod online;
pub mod perturb;
pub mod predict;
pub mod robot;
pub mod scenario;
pub mod spatial;
pub mod trajectory;
