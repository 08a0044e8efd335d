//! A `Grasp` or `FrictionEstimate` message checked field by field and built into a grasp the
//! guard can swap in ([`build_swap`]); a grasp file as a message ([`grasp_message`]).

use std::sync::Arc;

use nalgebra::{Matrix3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use slipguard::dynamics::GraspedObject;
use slipguard::grasp::{Contact, Gsfs, GsfsOptions};
use slipguard::io::GraspSpec;
use slipguard::online::{GraspSwap, GuardModel};
use slipguard::spatial::{Inertia, Pose};

use crate::messages::{FrictionEstimate, Grasp, GraspContact, MAX_CONTACTS, VERSION};

/// How far a normal's or a quaternion's norm may be from 1 (the grasp file's tolerance).
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// Why a [`Grasp`] message was refused (the grasp in force stays). Plain values: the cycle
/// records it without allocating.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GraspFault {
    /// The layout version is not this sidecar's.
    #[error("version is {found}, expected {expected}")]
    Version {
        /// The message's.
        found: u32,
        /// This sidecar's ([`VERSION`]).
        expected: u32,
    },
    /// `n_contacts` is 0 or more than [`MAX_CONTACTS`].
    #[error("n_contacts is {0}, expected 1 to {MAX_CONTACTS}")]
    ContactCount(u32),
    /// `revision` is 0 or below the one in force.
    #[error("revision {found} is not above the grasp in force ({in_force})")]
    Revision {
        /// The message's.
        found: u64,
        /// The grasp in force.
        in_force: u64,
    },
    /// A value is not finite (or not a number where one is needed).
    #[error("{field} is not finite")]
    NotFinite {
        /// The field, e.g. `contacts[2].position`.
        field: Field,
    },
    /// The mass or the inertia is not a physical rigid body.
    #[error(
        "{field} is not a rigid body's (mass > 0; inertia symmetric positive definite, its principal moments satisfying the triangle inequality)"
    )]
    Body {
        /// `mass` or `inertia`.
        field: Field,
    },
    /// A unit vector or quaternion is not of norm 1 within [`UNIT_TOLERANCE`].
    #[error("{field} has norm {norm}, expected 1 within {UNIT_TOLERANCE}")]
    NotUnit {
        /// `mount_rotation` or `contacts[k].normal`.
        field: Field,
        /// Its norm.
        norm: f64,
    },
    /// A friction range is not `0 < lo ≤ hi` (μ) or `0 ≤ lo ≤ hi` (torsion).
    #[error("{field} is [{lo}, {hi}], expected {}", if matches!(field, Field::Mu(_)) { "0 < lo ≤ hi" } else { "0 ≤ lo ≤ hi (m)" })]
    Range {
        /// `contacts[k].mu` or `contacts[k].torsion`.
        field: Field,
        /// Its bottom.
        lo: f64,
        /// Its top.
        hi: f64,
    },
    /// A value that must be ≥ 0 is negative.
    #[error("{field} is {value}, expected a value ≥ 0")]
    Negative {
        /// e.g. a friction estimate's `sigma[k]`.
        field: Field,
        /// Its value.
        value: f64,
    },
    /// A normal force is not > 0 (or `+∞`).
    #[error("{field} is {value}, expected a force > 0 N (inf: a resting contact)")]
    NormalForce {
        /// `contacts[k].normal_force`.
        field: Field,
        /// Its value.
        value: f64,
    },
    /// `torque_scale` is negative.
    #[error("torque_scale is {0}, expected a length > 0 (m), or 0 to keep the sidecar's")]
    TorqueScale(f64),
    /// The contacts do not make a grasp space the guard can use: no hull, a flat one
    /// (degenerate contacts, e.g. all at one point), or bounded and resting contacts mixed.
    #[error("the contacts make no usable grasp space ({0})")]
    Degenerate(Degeneracy),
    /// The guard refused the model (another chain or settings; not expected).
    #[error("the guard refused the new model")]
    Model,
    /// A friction estimate about another grasp than the one in force.
    #[error("the estimate is about grasp revision {found}, the grasp in force is {in_force}")]
    OtherGrasp {
        /// The estimate's `grasp_revision`.
        found: u64,
        /// The grasp in force.
        in_force: u64,
    },
    /// A friction estimate whose contact count is not the grasp's.
    #[error("the estimate has {found} contacts, the grasp in force {expected}")]
    ContactMismatch {
        /// The estimate's `n_contacts`.
        found: u32,
        /// The grasp's.
        expected: u32,
    },
    /// A friction estimate with no grasp to apply it to (the grasp file has more contacts
    /// than a message carries).
    #[error("no grasp in force that a message can describe (more than {MAX_CONTACTS} contacts)")]
    NoBase,
}

/// A field of a [`Grasp`] message, for [`GraspFault`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Field {
    /// `mass`.
    Mass,
    /// `inertia`.
    Inertia,
    /// `mount_translation`.
    MountTranslation,
    /// `mount_rotation`.
    MountRotation,
    /// `torque_scale`.
    TorqueScale,
    /// `contacts[k].position`.
    Position(usize),
    /// `contacts[k].normal`.
    Normal(usize),
    /// `contacts[k].mu`.
    Mu(usize),
    /// `contacts[k].torsion`.
    Torsion(usize),
    /// `contacts[k].normal_force`.
    NormalForce(usize),
    /// A friction estimate's `sigma[k]`.
    Sigma(usize),
}

impl std::fmt::Display for Field {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Field::Mass => write!(f, "mass"),
            Field::Inertia => write!(f, "inertia"),
            Field::MountTranslation => write!(f, "mount_translation"),
            Field::MountRotation => write!(f, "mount_rotation"),
            Field::TorqueScale => write!(f, "torque_scale"),
            Field::Position(k) => write!(f, "contacts[{k}].position"),
            Field::Normal(k) => write!(f, "contacts[{k}].normal"),
            Field::Mu(k) => write!(f, "contacts[{k}].mu"),
            Field::Torsion(k) => write!(f, "contacts[{k}].torsion"),
            Field::NormalForce(k) => write!(f, "contacts[{k}].normal_force"),
            Field::Sigma(k) => write!(f, "sigma[{k}]"),
        }
    }
}

/// Why the contacts made no usable grasp space.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Degeneracy {
    /// Qhull found no hull (or lost precision).
    Hull,
    /// The grasp space is flat: of this dimension below 6 (e.g. every contact at one point
    /// with point friction resists no torque of its own), so no wrench is strictly inside.
    Flat(usize),
    /// Bounded and resting contacts mixed.
    Mixed,
}

impl std::fmt::Display for Degeneracy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Degeneracy::Hull => "Qhull found no hull",
            Degeneracy::Flat(d) => return write!(f, "flat: of dimension {d}, not 6"),
            Degeneracy::Mixed => "bounded and resting contacts mixed",
        })
    }
}

/// The object, the contacts at the bottom of their friction ranges and the torque scale
/// (`None`: keep the sidecar's) of `msg`, checked field by field.
pub fn grasp_parts(msg: &Grasp) -> Result<(GraspedObject, Vec<Contact>, Option<f64>), GraspFault> {
    if msg.version != VERSION {
        return Err(GraspFault::Version {
            found: msg.version,
            expected: VERSION,
        });
    }
    let n = msg.n_contacts as usize;
    if !(1..=MAX_CONTACTS).contains(&n) {
        return Err(GraspFault::ContactCount(msg.n_contacts));
    }
    let finite = |v: &[f64], field: Field| {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(GraspFault::NotFinite { field })
        }
    };
    finite(&[msg.mass], Field::Mass)?;
    finite(&msg.inertia, Field::Inertia)?;
    finite(&msg.mount_translation, Field::MountTranslation)?;
    finite(&msg.mount_rotation, Field::MountRotation)?;
    finite(&[msg.torque_scale], Field::TorqueScale)?;
    if msg.mass <= 0.0 {
        return Err(GraspFault::Body { field: Field::Mass });
    }
    let [ixx, iyy, izz, ixy, ixz, iyz] = msg.inertia;
    let rot = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let inertia = Inertia::new(msg.mass, Vector3::zeros(), rot);
    if inertia.validate().is_err() {
        return Err(GraspFault::Body {
            field: Field::Inertia,
        });
    }
    let [w, x, y, z] = msg.mount_rotation;
    let qn = (w * w + x * x + y * y + z * z).sqrt();
    if (qn - 1.0).abs() > UNIT_TOLERANCE {
        return Err(GraspFault::NotUnit {
            field: Field::MountRotation,
            norm: qn,
        });
    }
    let [tx, ty, tz] = msg.mount_translation;
    let mount = Pose::from_parts(
        Translation3::new(tx, ty, tz),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).to_rotation_matrix(),
    );
    if msg.torque_scale < 0.0 {
        return Err(GraspFault::TorqueScale(msg.torque_scale));
    }
    let torque_scale = (msg.torque_scale > 0.0).then_some(msg.torque_scale);
    let mut contacts = Vec::with_capacity(n);
    for (k, c) in msg.contacts.iter().take(n).enumerate() {
        contacts.push(contact(k, c)?);
    }
    Ok((GraspedObject::new(inertia, mount), contacts, torque_scale))
}

/// Contact `k` of a message, at the bottom of its friction ranges.
fn contact(k: usize, c: &GraspContact) -> Result<Contact, GraspFault> {
    for (v, field) in [
        (&c.position[..], Field::Position(k)),
        (&c.normal[..], Field::Normal(k)),
        (&c.mu[..], Field::Mu(k)),
        (&c.torsion[..], Field::Torsion(k)),
    ] {
        if !v.iter().all(|x| x.is_finite()) {
            return Err(GraspFault::NotFinite { field });
        }
    }
    let normal = Vector3::from(c.normal);
    let nn = normal.norm();
    if (nn - 1.0).abs() > UNIT_TOLERANCE {
        return Err(GraspFault::NotUnit {
            field: Field::Normal(k),
            norm: nn,
        });
    }
    let [mu, mu_hi] = c.mu;
    if !(mu > 0.0 && mu <= mu_hi) {
        return Err(GraspFault::Range {
            field: Field::Mu(k),
            lo: mu,
            hi: mu_hi,
        });
    }
    let [torsion, torsion_hi] = c.torsion;
    if !(torsion >= 0.0 && torsion <= torsion_hi) {
        return Err(GraspFault::Range {
            field: Field::Torsion(k),
            lo: torsion,
            hi: torsion_hi,
        });
    }
    if c.normal_force.is_nan() || c.normal_force <= 0.0 {
        return Err(GraspFault::NormalForce {
            field: Field::NormalForce(k),
            value: c.normal_force,
        });
    }
    Ok(Contact {
        position: Vector3::from(c.position),
        normal: Unit::new_normalize(normal),
        mu,
        torsion,
        normal_force: c.normal_force,
    })
}

/// The grasp of `msg` built for the guard whose model is `running`: checked
/// ([`grasp_parts`]), its GSFS built with `opts` (the torque scale replaced by the
/// message's when it gives one), and the model and its margin scans made ([`GraspSwap::new`]). Allocates: off the cycle.
pub fn build_swap(
    msg: &Grasp,
    running: &GuardModel,
    opts: &GsfsOptions,
) -> Result<GraspSwap, GraspFault> {
    let (object, contacts, torque_scale) = grasp_parts(msg)?;
    let opts = GsfsOptions {
        torque_scale: torque_scale.unwrap_or(opts.torque_scale),
        ..*opts
    };
    let gsfs = match Gsfs::build(&contacts, &opts) {
        // A lower-dimensional set (with equalities) holds no wrench strictly inside: every
        // sample would be judged on its boundary or past it.
        Ok((_, st)) if st.dim < 6 => {
            return Err(GraspFault::Degenerate(Degeneracy::Flat(st.dim)));
        }
        Ok((g, _)) => g,
        Err(slipguard::grasp::GsfsError::Mixed { .. }) => {
            return Err(GraspFault::Degenerate(Degeneracy::Mixed));
        }
        Err(_) => return Err(GraspFault::Degenerate(Degeneracy::Hull)),
    };
    let model = running
        .with_grasp(object, gsfs)
        .map_err(|_| GraspFault::Model)?;
    Ok(GraspSwap::new(Arc::new(model), msg.revision))
}

/// The [`Grasp`] message of a parsed grasp file (its object, contacts with their friction
/// ranges, and torque scale), as revision `revision` — for a cell that keeps its grasps as
/// grasp files. `seq` is left 0 (the sender numbers its messages); contacts past
/// [`MAX_CONTACTS`] are an error.
pub fn grasp_message(spec: &GraspSpec, revision: u64) -> Result<Grasp, GraspFault> {
    let n = spec.contacts.len();
    if n == 0 || n > MAX_CONTACTS {
        return Err(GraspFault::ContactCount(n.min(u32::MAX as usize) as u32));
    }
    let r = &spec.inertia.rot_com;
    let q = UnitQuaternion::from_rotation_matrix(&spec.mount.rotation);
    let zero = GraspContact {
        position: [0.0; 3],
        normal: [0.0; 3],
        mu: [0.0; 2],
        torsion: [0.0; 2],
        normal_force: 0.0,
    };
    let mut contacts = [zero; MAX_CONTACTS];
    for ((dst, lo), hi) in contacts
        .iter_mut()
        .zip(&spec.contacts)
        .zip(&spec.contacts_top)
    {
        *dst = GraspContact {
            position: lo.position.into(),
            normal: lo.normal.into_inner().into(),
            mu: [lo.mu, hi.mu],
            torsion: [lo.torsion, hi.torsion],
            normal_force: lo.normal_force,
        };
    }
    let t = &spec.mount.translation;
    Ok(Grasp {
        version: VERSION,
        n_contacts: n as u32,
        seq: 0,
        revision,
        mass: spec.mass,
        inertia: [
            r[(0, 0)],
            r[(1, 1)],
            r[(2, 2)],
            r[(0, 1)],
            r[(0, 2)],
            r[(1, 2)],
        ],
        mount_translation: [t.x, t.y, t.z],
        mount_rotation: [q.w, q.i, q.j, q.k],
        torque_scale: spec.gsfs.torque_scale,
        contacts,
    })
}

/// The grasp `current` (revision `in_force`) with what the friction estimate `est` learned:
/// each contact's `mu` range bottom lowered to `mu − 2·sigma` where that is lower (never
/// raised; the top stays). `Ok(None)`: nothing lower than in force. Refused: another layout
/// version or grasp, another contact count, a value not finite, `sigma < 0`, a bottom that
/// would be ≤ 0.
pub fn lowered(
    current: &Grasp,
    est: &FrictionEstimate,
    in_force: u64,
) -> Result<Option<Grasp>, GraspFault> {
    if est.version != VERSION {
        return Err(GraspFault::Version {
            found: est.version,
            expected: VERSION,
        });
    }
    if est.grasp_revision != in_force {
        return Err(GraspFault::OtherGrasp {
            found: est.grasp_revision,
            in_force,
        });
    }
    if est.n_contacts != current.n_contacts {
        return Err(GraspFault::ContactMismatch {
            found: est.n_contacts,
            expected: current.n_contacts,
        });
    }
    let mut out = *current;
    let mut any = false;
    let n = (current.n_contacts as usize).min(MAX_CONTACTS);
    for (k, ((c, &mu), &sigma)) in out
        .contacts
        .iter_mut()
        .zip(&est.mu)
        .zip(&est.sigma)
        .take(n)
        .enumerate()
    {
        if mu.is_nan() {
            continue; // nothing learned of this contact
        }
        if !mu.is_finite() {
            return Err(GraspFault::NotFinite {
                field: Field::Mu(k),
            });
        }
        if !sigma.is_finite() {
            return Err(GraspFault::NotFinite {
                field: Field::Sigma(k),
            });
        }
        if sigma < 0.0 {
            return Err(GraspFault::Negative {
                field: Field::Sigma(k),
                value: sigma,
            });
        }
        let lo = mu - 2.0 * sigma;
        if lo <= 0.0 {
            return Err(GraspFault::Range {
                field: Field::Mu(k),
                lo,
                hi: mu,
            });
        }
        if lo < c.mu[0] {
            c.mu[0] = lo;
            any = true;
        }
    }
    Ok(any.then_some(out))
}
