//! The grasp file (TOML) of docs/formats.md: robot, object, mount, GSFS options, contacts.
//!
//! Every key is checked: an unknown key is an error that names it, and every value is
//! validated with the file's line in the message.

use std::ops::Range;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use serde::Deserialize;
use toml::Spanned;

use super::InputError;
use super::error::line_of;
use crate::dynamics::GraspedObject;
use crate::grasp::Contact;
use crate::robot::{Chain, panda};
use crate::spatial::{Inertia, Pose};

/// Which robot holds the object.
#[derive(Debug, Clone, PartialEq)]
pub enum RobotSpec {
    /// The built-in Franka Panda, flange `panda_link8`.
    Panda,
    /// The built-in Franka Research 3 (the Panda's kinematics, its own limits), flange
    /// `fr3_link8`.
    Fr3,
    /// A chain from a URDF file, from link `base` (default: the root link) to link `tip`.
    Urdf {
        /// The URDF file (relative paths in the grasp file are relative to its folder).
        path: PathBuf,
        /// Base link, or the root link when `None`.
        base: Option<String>,
        /// Tip (flange) link.
        tip: String,
    },
}

use crate::grasp::GsfsOptions;

/// Which joint limit a grasp file's `[limits]` table sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitQuantity {
    /// `velocity` (rad/s).
    Velocity,
    /// `acceleration` (rad/s²).
    Acceleration,
    /// `jerk` (rad/s³).
    Jerk,
}

impl LimitQuantity {
    /// The key in the `[limits]` table.
    pub fn key(&self) -> &'static str {
        match self {
            Self::Velocity => "velocity",
            Self::Acceleration => "acceleration",
            Self::Jerk => "jerk",
        }
    }

    fn unit(&self) -> &'static str {
        match self {
            Self::Velocity => "rad/s",
            Self::Acceleration => "rad/s²",
            Self::Jerk => "rad/s³",
        }
    }
}

/// One entry of the grasp file's `[limits]` table: a velocity, acceleration or jerk limit
/// for every joint (one value) or per joint (one value each), which the robot's own limits
/// are replaced by where they are absent (a URDF carries no acceleration or jerk limits) or
/// higher. A value above a limit the robot has is refused: the file may only tighten.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitSetting {
    /// Which limit.
    pub quantity: LimitQuantity,
    /// One positive value for every joint, or one per joint (rad/s, rad/s² or rad/s³).
    pub values: Vec<f64>,
    /// The line of the grasp file it is on (1-based).
    pub line: usize,
}

/// A parsed and validated grasp file.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspSpec {
    /// The robot.
    pub robot: RobotSpec,
    /// Object mass (kg).
    pub mass: f64,
    /// Object spatial inertia about its centre of mass, in `B`.
    pub inertia: Inertia,
    /// `F_T_B`: the object frame's pose in the flange frame.
    pub mount: Pose,
    /// GSFS options.
    pub gsfs: GsfsOptions,
    /// Contacts in `B`, each at the bottom of its friction range (`mu = [lo, hi]` in the
    /// file: `lo`; an exact `mu`: that value) — what every GSFS of the grasp is built from.
    /// A contact's friction cone (pyramid, and soft-finger torsion) grows with μ and μ_r,
    /// and the GSFS is the sum of the contacts' cones mapped to the object, so the GSFS of
    /// the bottoms is contained in the GSFS of every μ in the ranges: a wrench it holds is
    /// held for every friction in them (`docs/friction.md`).
    pub contacts: Vec<Contact>,
    /// The same contacts at the top of their ranges (equal to `contacts` when every
    /// coefficient is exact): the best case, for reports.
    pub contacts_top: Vec<Contact>,
    /// The `[limits]` table's settings, applied by [`GraspSpec::chain`].
    pub limits: Vec<LimitSetting>,
}

impl GraspSpec {
    /// True when some contact's μ or μ_r is given as a range wider than a point.
    pub fn has_friction_range(&self) -> bool {
        self.contacts != self.contacts_top
    }

    /// The object as the dynamics sees it.
    pub fn object(&self) -> GraspedObject {
        GraspedObject::new(self.inertia, self.mount)
    }

    /// The robot's chain: the built-in Panda or FR3, or the URDF chain (with its file's
    /// limits), with the `[limits]` table applied; a per-joint list of the wrong length or a
    /// value above the robot's own limit is an error naming the grasp file's line.
    pub fn chain(&self, grasp_file: &Path) -> Result<Chain, InputError> {
        let mut chain = match &self.robot {
            RobotSpec::Panda => panda::chain(),
            RobotSpec::Fr3 => crate::robot::fr3::chain(),
            RobotSpec::Urdf { path, base, tip } => {
                Chain::from_urdf_file(path, base.as_deref(), tip)
                    .map_err(|e| InputError::field(grasp_file, None, "urdf", e.to_string()))?
            }
        };
        if self.limits.is_empty() {
            return Ok(chain);
        }
        let mut lim = chain.limits().clone();
        let dof = chain.dof();
        for set in &self.limits {
            let field = format!("limits.{}", set.quantity.key());
            let err = |msg: String| InputError::field(grasp_file, Some(set.line), &field, msg);
            if set.values.len() != 1 && set.values.len() != dof {
                return Err(err(format!(
                    "expected one value or {dof} (one per joint of the {dof}-joint robot), found {}",
                    set.values.len()
                )));
            }
            let have = match set.quantity {
                LimitQuantity::Velocity => &mut lim.dq_max,
                LimitQuantity::Acceleration => &mut lim.ddq_max,
                LimitQuantity::Jerk => &mut lim.dddq_max,
            };
            for (j, h) in have.iter_mut().enumerate() {
                let v = set
                    .values
                    .get(j)
                    .or(set.values.first())
                    .copied()
                    .unwrap_or(*h);
                if v > *h {
                    return Err(err(format!(
                        "joint {}: {v} {} is above the robot's own limit of {} {}; the grasp file may only tighten a limit",
                        j + 1,
                        set.quantity.unit(),
                        *h,
                        set.quantity.unit()
                    )));
                }
                *h = v;
            }
        }
        chain
            .set_limits(lim)
            .map_err(|e| InputError::field(grasp_file, None, "limits", e.to_string()))?;
        Ok(chain)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GraspToml {
    robot: Option<Spanned<String>>,
    urdf: Option<Spanned<String>>,
    base: Option<Spanned<String>>,
    tip: Option<Spanned<String>>,
    object: Spanned<ObjectToml>,
    mount: Option<Spanned<MountToml>>,
    gsfs: Option<Spanned<GsfsToml>>,
    #[serde(default)]
    contact: Vec<Spanned<ContactToml>>,
    limits: Option<Spanned<LimitsToml>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsToml {
    velocity: Option<Spanned<PerJoint>>,
    acceleration: Option<Spanned<PerJoint>>,
    jerk: Option<Spanned<PerJoint>>,
}

/// One value for every joint, or a list with one per joint.
#[derive(Deserialize)]
#[serde(untagged)]
enum PerJoint {
    All(f64),
    Each(Vec<f64>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectToml {
    mass: Spanned<f64>,
    #[serde(rename = "box")]
    box_: Option<Spanned<[f64; 3]>>,
    inertia: Option<Spanned<[[f64; 3]; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MountToml {
    translation: Option<Spanned<[f64; 3]>>,
    rotation: Option<Spanned<[f64; 4]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GsfsToml {
    edges: Option<Spanned<i64>>,
    torque_scale: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactToml {
    position: Spanned<[f64; 3]>,
    normal: Spanned<[f64; 3]>,
    mu: Spanned<Coefficient>,
    #[serde(default)]
    torsion: Option<Spanned<Coefficient>>,
    normal_force: Spanned<f64>,
}

/// A friction coefficient known exactly, or only as a range `[lo, hi]`.
#[derive(Deserialize)]
#[serde(untagged)]
enum Coefficient {
    Exact(f64),
    Range(Vec<f64>),
}

impl Coefficient {
    /// `(lo, hi)`, when a finite range with `0 ≤ lo ≤ hi` (an exact value: `lo = hi`).
    fn bounds(&self) -> Option<(f64, f64)> {
        let (lo, hi) = match self {
            Coefficient::Exact(x) => (*x, *x),
            Coefficient::Range(r) => match r.as_slice() {
                [lo, hi] => (*lo, *hi),
                _ => return None,
            },
        };
        (lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi).then_some((lo, hi))
    }

    fn describe(&self) -> String {
        match self {
            Coefficient::Exact(x) => format!("{x}"),
            Coefficient::Range(r) => format!("{r:?}"),
        }
    }
}

/// Tolerance on the norm of a unit normal or quaternion before it is normalised.
const UNIT_TOLERANCE: f64 = 1e-3;

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: Range<usize>, field: &str, msg: impl Into<String>) -> InputError {
        InputError::field(self.path, Some(line_of(self.text, span.start)), field, msg)
    }
}

/// The robot named by `robot`: a built-in one (`panda`, `fr3`) or the robot of a grasp
/// file (a path; its `robot` or `urdf`, with its `[limits]`), for the robot side of the
/// online guard, which checks and blends within that robot's limits.
pub fn robot_chain(robot: &str) -> Result<Chain, InputError> {
    if let Some(chain) = crate::robot::builtin(robot) {
        return Ok(chain);
    }
    let path = Path::new(robot);
    if !path.is_file() {
        return Err(InputError::field(
            path,
            None,
            "robot",
            format!(
                "expected a built-in robot (panda, fr3) or a grasp file, found `{robot}`, which is neither"
            ),
        ));
    }
    read_grasp(path)?.chain(path)
}

/// Reads and validates a grasp file.
pub fn read_grasp(path: &Path) -> Result<GraspSpec, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::file(path, format!("cannot read grasp file: {e}")))?;
    parse_grasp(&text, path)
}

/// Parses and validates grasp-file text; `path` names the file in errors and anchors a
/// relative `urdf` path.
pub fn parse_grasp(text: &str, path: &Path) -> Result<GraspSpec, InputError> {
    let raw: GraspToml = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, s.start));
        InputError {
            file: Some(path.to_path_buf()),
            line,
            field: None,
            message: e.message().trim().to_string(),
        }
    })?;
    let cx = Ctx { path, text };

    let robot = match (&raw.robot, &raw.urdf) {
        (Some(_), Some(u)) => {
            return Err(cx.err(u.span(), "urdf", "give either `robot` or `urdf`, not both"));
        }
        (Some(r), None) => {
            let spec = match r.get_ref().as_str() {
                "panda" => RobotSpec::Panda,
                "fr3" => RobotSpec::Fr3,
                other => {
                    return Err(cx.err(r.span(), "robot", format!(
                            "expected \"panda\" or \"fr3\" (the built-in robots) or a `urdf` path, found \"{other}\""
                        )));
                }
            };
            if let Some(t) = raw.tip.as_ref().or(raw.base.as_ref()) {
                return Err(cx.err(
                    t.span(),
                    "tip",
                    "`base`/`tip` go with `urdf`, not with the built-in robot",
                ));
            }
            spec
        }
        (None, Some(u)) => {
            let tip = raw.tip.as_ref().ok_or_else(|| {
                cx.err(
                    u.span(),
                    "tip",
                    "a `urdf` robot needs `tip = \"<flange link name>\"`",
                )
            })?;
            let p = PathBuf::from(u.get_ref());
            let p = if p.is_relative() {
                path.parent().map(|d| d.join(&p)).unwrap_or(p)
            } else {
                p
            };
            RobotSpec::Urdf {
                path: p,
                base: raw.base.as_ref().map(|b| b.get_ref().clone()),
                tip: tip.get_ref().clone(),
            }
        }
        (None, None) => RobotSpec::Panda,
    };

    // Object.
    let obj = raw.object.get_ref();
    let mass = *obj.mass.get_ref();
    if !(mass.is_finite() && mass > 0.0) {
        return Err(cx.err(
            obj.mass.span(),
            "object.mass",
            format!("expected a positive mass in kg, found {mass}"),
        ));
    }
    let inertia = match (&obj.box_, &obj.inertia) {
        (Some(_), Some(i)) => {
            return Err(cx.err(
                i.span(),
                "object.inertia",
                "give either `box` or `inertia`, not both",
            ));
        }
        (None, None) => {
            return Err(cx.err(
                raw.object.span(),
                "object",
                "expected `box = [x, y, z]` (m) or `inertia = [[...], [...], [...]]` (kg·m²)",
            ));
        }
        (Some(b), None) => {
            let e = *b.get_ref();
            if !e.iter().all(|x| x.is_finite() && *x > 0.0) {
                return Err(cx.err(
                    b.span(),
                    "object.box",
                    format!("expected three positive extents in m, found {e:?}"),
                ));
            }
            Inertia::solid_box(mass, Vector3::from(e))
        }
        (None, Some(i)) => {
            let m = i.get_ref();
            let rot = Matrix3::from_fn(|r, c| m[r][c]);
            let inertia = Inertia::new(mass, Vector3::zeros(), rot);
            inertia
                .validate()
                .map_err(|e| cx.err(i.span(), "object.inertia", e.to_string()))?;
            inertia
        }
    };

    // Mount.
    let mut mount = Pose::identity();
    if let Some(m) = &raw.mount {
        let m = m.get_ref();
        if let Some(t) = &m.translation {
            let v = *t.get_ref();
            if !v.iter().all(|x| x.is_finite()) {
                return Err(cx.err(
                    t.span(),
                    "mount.translation",
                    format!("expected finite metres, found {v:?}"),
                ));
            }
            mount.translation = Translation3::new(v[0], v[1], v[2]);
        }
        if let Some(r) = &m.rotation {
            let q = *r.get_ref();
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !(n.is_finite() && (n - 1.0).abs() <= UNIT_TOLERANCE) {
                return Err(cx.err(
                    r.span(),
                    "mount.rotation",
                    format!("expected a unit quaternion [w, x, y, z], found {q:?} with norm {n}"),
                ));
            }
            let uq = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
            mount.rotation = uq.to_rotation_matrix();
        }
    }

    // Contacts.
    let mut contacts = Vec::with_capacity(raw.contact.len());
    let mut contacts_top = Vec::with_capacity(raw.contact.len());
    let mut max_dist: f64 = 0.0;
    for (k, c) in raw.contact.iter().enumerate() {
        let name = |f: &str| format!("contact[{k}].{f}");
        let c = c.get_ref();
        let p = *c.position.get_ref();
        if !p.iter().all(|x| x.is_finite()) {
            return Err(cx.err(
                c.position.span(),
                &name("position"),
                format!("expected finite metres, found {p:?}"),
            ));
        }
        let nv = Vector3::from(*c.normal.get_ref());
        let nn = nv.norm();
        if !(nn.is_finite() && (nn - 1.0).abs() <= UNIT_TOLERANCE) {
            return Err(cx.err(
                c.normal.span(),
                &name("normal"),
                format!(
                    "expected a unit vector pointing into the object, found {:?} with norm {nn}",
                    c.normal.get_ref()
                ),
            ));
        }
        let bounds = |v: &Spanned<Coefficient>, field: &str, what: &str| {
            v.get_ref().bounds().ok_or_else(|| {
                cx.err(
                    v.span(),
                    &name(field),
                    format!(
                        "expected {what}, or a range [lo, hi] with 0 ≤ lo ≤ hi, found {}",
                        v.get_ref().describe()
                    ),
                )
            })
        };
        let (mu, mu_top) = bounds(&c.mu, "mu", "a friction coefficient ≥ 0")?;
        let (torsion, torsion_top) = match &c.torsion {
            Some(t) => bounds(t, "torsion", "a torsional coefficient ≥ 0 (m)")?,
            None => (0.0, 0.0),
        };
        let fn_max = *c.normal_force.get_ref();
        if fn_max.is_nan() || fn_max <= 0.0 {
            return Err(cx.err(c.normal_force.span(), &name("normal_force"), format!(
                "expected a positive normal force in N (or inf for a resting contact), found {fn_max}"
            )));
        }
        max_dist = max_dist.max(Vector3::from(p).norm());
        let contact = Contact {
            position: Vector3::from(p),
            normal: Unit::new_normalize(nv),
            mu,
            torsion,
            normal_force: fn_max,
        };
        contacts_top.push(Contact {
            mu: mu_top,
            torsion: torsion_top,
            ..contact
        });
        contacts.push(contact);
    }

    // GSFS options.
    let default_scale = match &obj.box_ {
        Some(b) => b.get_ref().iter().fold(0.0f64, |a, &x| a.max(x)) / 2.0,
        None if max_dist > 0.0 => max_dist,
        None => 1.0,
    };
    let mut gsfs = GsfsOptions {
        edges: 8,
        torque_scale: default_scale,
    };
    if let Some(g) = &raw.gsfs {
        let g = g.get_ref();
        if let Some(e) = &g.edges {
            let v = *e.get_ref();
            if !(3..=64).contains(&v) {
                return Err(cx.err(
                    e.span(),
                    "gsfs.edges",
                    format!("expected an integer from 3 to 64, found {v}"),
                ));
            }
            gsfs.edges = v as usize;
        }
        if let Some(s) = &g.torque_scale {
            let v = *s.get_ref();
            if !(v.is_finite() && v > 0.0) {
                return Err(cx.err(
                    s.span(),
                    "gsfs.torque_scale",
                    format!("expected a positive length in m, found {v}"),
                ));
            }
            gsfs.torque_scale = v;
        }
    }

    // Joint limits the robot does not carry (a URDF has no acceleration or jerk limits).
    let mut limits = Vec::new();
    if let Some(l) = &raw.limits {
        let l = l.get_ref();
        for (quantity, v) in [
            (LimitQuantity::Velocity, &l.velocity),
            (LimitQuantity::Acceleration, &l.acceleration),
            (LimitQuantity::Jerk, &l.jerk),
        ] {
            let Some(v) = v else { continue };
            let values = match v.get_ref() {
                PerJoint::All(x) => vec![*x],
                PerJoint::Each(xs) => xs.clone(),
            };
            if values.is_empty() || !values.iter().all(|x| x.is_finite() && *x > 0.0) {
                return Err(cx.err(
                    v.span(),
                    &format!("limits.{}", quantity.key()),
                    format!(
                        "expected a positive limit in {} (one for every joint, or a list with one per joint), found {values:?}",
                        quantity.unit()
                    ),
                ));
            }
            limits.push(LimitSetting {
                quantity,
                values,
                line: line_of(text, v.span().start),
            });
        }
    }

    Ok(GraspSpec {
        robot,
        mass,
        inertia,
        mount,
        gsfs,
        contacts,
        contacts_top,
        limits,
    })
}
