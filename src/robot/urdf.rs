use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Rotation3, Translation3, Unit, Vector3};

use super::{Chain, ChainError, JointLimits, RevoluteJoint};
use crate::spatial::Pose;

/// Why a URDF could not become a [`Chain`].
#[derive(Debug, thiserror::Error)]
pub enum UrdfError {
    /// The file could not be read or parsed.
    #[error("{path}: cannot read URDF: {message}")]
    Read {
        /// The file.
        path: String,
        /// What urdf-rs reported.
        message: String,
    },
    /// A named link does not exist.
    #[error("URDF has no link named `{0}`")]
    NoSuchLink(String),
    /// The tip is not below the base.
    #[error("link `{tip}` is not a descendant of `{base}`")]
    NotConnected {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// The path holds a joint type a revolute chain cannot represent.
    #[error(
        "joint `{joint}` is {kind}; slipguard chains hold revolute, continuous and fixed joints only"
    )]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A joint's axis is zero or not finite.
    #[error("joint `{0}` has a zero or non-finite axis")]
    BadAxis(String),
    /// The chain could not be built.
    #[error(transparent)]
    Chain(#[from] ChainError),
}

fn urdf_pose(p: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    // URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll), which is nalgebra's from_euler_angles.
    Pose::from_parts(
        Translation3::new(x, y, z),
        Rotation3::from_euler_angles(r, pi, ya),
    )
}

impl Chain {
    /// Reads a URDF file and extracts the chain from link `base` (the base frame `W`) to
    /// link `tip` (the flange `F`). See [`Chain::from_urdf`].
    pub fn from_urdf_file(path: &Path, base: Option<&str>, tip: &str) -> Result<Chain, UrdfError> {
        let robot = urdf_rs::read_file(path).map_err(|e| UrdfError::Read {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf(&robot, base, tip)
    }

    /// Extracts the serial chain from link `base` (default: the URDF's root link) to link
    /// `tip`. Fixed joints are folded into the next joint's origin (or into the tip);
    /// revolute and continuous joints become [`RevoluteJoint`]s; any other joint type on
    /// the path is an error. Position and velocity limits come from `<limit>`
    /// (continuous joints: unbounded); acceleration and jerk limits are taken from the
    /// URDF's optional `acceleration`/`jerk` attributes and are unbounded when absent.
    pub fn from_urdf(
        robot: &urdf_rs::Robot,
        base: Option<&str>,
        tip: &str,
    ) -> Result<Chain, UrdfError> {
        let by_child: HashMap<&str, &urdf_rs::Joint> = robot
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j))
            .collect();
        let has_link = |name: &str| robot.links.iter().any(|l| l.name == name);
        if !has_link(tip) {
            return Err(UrdfError::NoSuchLink(tip.into()));
        }
        let root = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .find(|l| !by_child.contains_key(l))
            .unwrap_or(tip);
        let base = base.unwrap_or(root);
        if !has_link(base) {
            return Err(UrdfError::NoSuchLink(base.into()));
        }
        // Walk up from the tip to the base.
        let mut path = Vec::new();
        let mut link = tip;
        while link != base {
            let joint = by_child.get(link).ok_or_else(|| UrdfError::NotConnected {
                base: base.into(),
                tip: tip.into(),
            })?;
            path.push(*joint);
            link = joint.parent.link.as_str();
        }
        path.reverse();

        let mut joints = Vec::new();
        let mut lim = JointLimits::unlimited(0);
        let mut pending = Pose::identity();
        for j in path {
            let origin = pending * urdf_pose(&j.origin);
            let continuous = match j.joint_type {
                urdf_rs::JointType::Fixed => {
                    pending = origin;
                    continue;
                }
                urdf_rs::JointType::Revolute => false,
                urdf_rs::JointType::Continuous => true,
                ref other => {
                    return Err(UrdfError::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            let axis = Vector3::from(j.axis.xyz.0);
            if !(axis.iter().all(|x| x.is_finite()) && axis.norm() > 1e-12) {
                return Err(UrdfError::BadAxis(j.name.clone()));
            }
            joints.push(RevoluteJoint {
                name: j.name.clone(),
                origin,
                axis: Unit::new_normalize(axis),
            });
            pending = Pose::identity();
            let l = &j.limit;
            let or_inf = |x: f64| if x > 0.0 { x } else { f64::INFINITY };
            if continuous {
                lim.q_min.push(f64::NEG_INFINITY);
                lim.q_max.push(f64::INFINITY);
            } else {
                lim.q_min.push(l.lower);
                lim.q_max.push(l.upper);
            }
            lim.dq_max.push(or_inf(l.velocity));
            lim.ddq_max.push(or_inf(l.acceleration));
            lim.dddq_max.push(or_inf(l.jerk));
        }
        Ok(Chain::new(robot.name.clone(), joints, pending, tip, lim)?)
    }
}
