//! # slipguard
//!
//! Predicts the inertial wrench on an object held by a robot along the robot's trajectory
//! and tests it against the set of wrenches the grasp can resist (the method of Martucci,
//! Bimbo, Prattichizzo, Malvezzi, "Maintaining stable grasps during highly dynamic robot
//! trajectories"; the docs in `docs/` follow it and say where slipguard departs from it).
//!
//! The data flow is one way: joint samples ([`trajectory`]) → object motion ([`robot`]) →
//! required wrench ([`dynamics`]) → margin → correction → setpoints. This crate is the
//! algorithmic core; it never touches IPC or threads (those live in `slipguard-rt`).
//!
//! Conventions: spatial vectors are Featherstone/Plücker with the angular part first
//! (see [`spatial`]); frames `W` (robot base), `F` (flange, `panda_link8`), `B` (object,
//! origin at its centre of mass); quaternions Hamilton `[w, x, y, z]`; SI units.

//!
//! # Example: find and fix the paper's Task 1 slip offline
//!
//! ```
//! use slipguard::grasp::Gsfs;
//! use slipguard::guard::{GuardOptions, optimize};
//! use slipguard::io::parse_grasp;
//! use slipguard::margin::evaluate;
//! use slipguard::predict::Predictor;
//! use slipguard::robot::panda;
//! use slipguard::scenario::{Task, scenario};
//!
//! // The cube on a plate, moved fast enough to slide.
//! let s = scenario(Task::Task1)?;
//! let grasp = parse_grasp(s.grasp_toml, std::path::Path::new("task1_cube.toml"))?;
//! let (gsfs, _stats) = Gsfs::build(&grasp.contacts, &grasp.gsfs)?;
//! let chain = panda::chain();
//! let object = grasp.object();
//! let mut predictor = Predictor::new(&chain, &object);
//!
//! // Margin > 0: the required wrench is outside what the grasp can resist.
//! let before = evaluate(&gsfs, &predictor.predict_joint_trajectory(&s.trajectory)?);
//! assert!(before.worst_margin > 0.0);
//!
//! // Reorient the object where it would slip, re-time around it, keep the duration.
//! let fixed = optimize(&chain, &object, &gsfs, &s.trajectory, &GuardOptions::default())?;
//! let after = evaluate(&gsfs, &predictor.predict_joint_trajectory(&fixed.trajectory)?);
//! assert!(after.worst_margin <= 0.0 && fixed.limits_ok);
//! assert_eq!(fixed.trajectory.duration(), s.trajectory.duration());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The online guard is [`online::OnlineGuard`] (one `ingest` of the lookahead and one `step`
//! per control cycle, allocation-free); `slipguard-rt` runs it as a 1 kHz process on
//! iceoryx2 shared memory.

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
