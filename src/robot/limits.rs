use std::fmt;

/// Per-joint limits (SI: rad, rad/s, rad/s², rad/s³). An absent limit is `f64::INFINITY`
/// (or `-INFINITY` for a lower position bound).
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    /// Lower position limit per joint (rad).
    pub q_min: Vec<f64>,
    /// Upper position limit per joint (rad).
    pub q_max: Vec<f64>,
    /// Velocity limit magnitude per joint (rad/s).
    pub dq_max: Vec<f64>,
    /// Acceleration limit magnitude per joint (rad/s²).
    pub ddq_max: Vec<f64>,
    /// Jerk limit magnitude per joint (rad/s³).
    pub dddq_max: Vec<f64>,
}

/// Which limit a sample violates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitKind {
    /// Below `q_min`.
    PositionLow,
    /// Above `q_max`.
    PositionHigh,
    /// `|dq| > dq_max`.
    Velocity,
    /// `|ddq| > ddq_max`.
    Acceleration,
    /// `|dddq| > dddq_max`.
    Jerk,
}

impl LimitKind {
    /// The SI unit of the quantity (`rad`, `rad/s`, `rad/s²`, `rad/s³`).
    pub fn unit(&self) -> &'static str {
        match self {
            LimitKind::PositionLow | LimitKind::PositionHigh => "rad",
            LimitKind::Velocity => "rad/s",
            LimitKind::Acceleration => "rad/s²",
            LimitKind::Jerk => "rad/s³",
        }
    }

    /// The column-name prefix of the quantity (`q`, `dq`, `ddq`, `dddq`).
    pub fn quantity(&self) -> &'static str {
        match self {
            LimitKind::PositionLow | LimitKind::PositionHigh => "q",
            LimitKind::Velocity => "dq",
            LimitKind::Acceleration => "ddq",
            LimitKind::Jerk => "dddq",
        }
    }
}

/// A joint value outside its limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitViolation {
    /// Joint index, 0-based.
    pub joint: usize,
    /// Which limit.
    pub kind: LimitKind,
    /// The value found (SI).
    pub value: f64,
    /// The limit it passed (SI; the signed bound for positions, the magnitude otherwise).
    pub limit: f64,
}

impl fmt::Display for LimitViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unit = self.kind.unit();
        let rel = match self.kind {
            LimitKind::PositionLow => "below the lower limit",
            LimitKind::PositionHigh => "above the upper limit",
            _ => "past the limit ±",
        };
        let col = format!("{}{}", self.kind.quantity(), self.joint + 1);
        if matches!(self.kind, LimitKind::PositionLow | LimitKind::PositionHigh) {
            write!(
                f,
                "{col} = {} {unit} is {rel} {} {unit}",
                self.value, self.limit
            )
        } else {
            write!(
                f,
                "{col} = {} {unit} is {rel}{} {unit}",
                self.value, self.limit
            )
        }
    }
}

impl JointLimits {
    /// Limits for `n` joints that limit nothing.
    pub fn unlimited(n: usize) -> Self {
        Self {
            q_min: vec![f64::NEG_INFINITY; n],
            q_max: vec![f64::INFINITY; n],
            dq_max: vec![f64::INFINITY; n],
            ddq_max: vec![f64::INFINITY; n],
            dddq_max: vec![f64::INFINITY; n],
        }
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.q_min.len()
    }

    /// True when there are no joints.
    pub fn is_empty(&self) -> bool {
        self.q_min.is_empty()
    }

    /// The first position violation in `q` (rad), if any.
    pub fn check_position(&self, q: &[f64]) -> Option<LimitViolation> {
        q.iter()
            .zip(self.q_min.iter().zip(&self.q_max))
            .enumerate()
            .find_map(|(joint, (&value, (&lo, &hi)))| {
                if value < lo {
                    Some(LimitViolation {
                        joint,
                        kind: LimitKind::PositionLow,
                        value,
                        limit: lo,
                    })
                } else if value > hi {
                    Some(LimitViolation {
                        joint,
                        kind: LimitKind::PositionHigh,
                        value,
                        limit: hi,
                    })
                } else {
                    None
                }
            })
    }

    /// The first magnitude violation of `values` against `bound` with the given kind.
    fn check_magnitude(values: &[f64], bound: &[f64], kind: LimitKind) -> Option<LimitViolation> {
        values
            .iter()
            .zip(bound)
            .enumerate()
            .find_map(|(joint, (&value, &limit))| {
                (value.abs() > limit).then_some(LimitViolation {
                    joint,
                    kind,
                    value,
                    limit,
                })
            })
    }

    /// The first velocity violation in `dq` (rad/s), if any.
    pub fn check_velocity(&self, dq: &[f64]) -> Option<LimitViolation> {
        Self::check_magnitude(dq, &self.dq_max, LimitKind::Velocity)
    }

    /// The first acceleration violation in `ddq` (rad/s²), if any.
    pub fn check_acceleration(&self, ddq: &[f64]) -> Option<LimitViolation> {
        Self::check_magnitude(ddq, &self.ddq_max, LimitKind::Acceleration)
    }

    /// The first jerk violation in `dddq` (rad/s³), if any.
    pub fn check_jerk(&self, dddq: &[f64]) -> Option<LimitViolation> {
        Self::check_magnitude(dddq, &self.dddq_max, LimitKind::Jerk)
    }
}
