//! Why a re-timing failed: the window, the move (Ruckig's own verdict), the robot's limits.

use super::*;

/// Why a window could not be re-timed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RetimeError {
    /// Not a seven-joint trajectory, or a window outside it.
    #[error("re-timing needs a {DOF}-joint trajectory and a window inside it")]
    Shape,
    /// Ruckig found no profile (or only a longer one) within the limits.
    #[error(
        "no jerk-limited segment of {duration:.3} s reaches the target within the limits ({reason})"
    )]
    Infeasible {
        /// Requested duration (s).
        duration: f64,
        /// Why.
        reason: Infeasibility,
    },
}

/// Why a segment is infeasible. `Copy`, so that the real-time cycle can carry it without
/// allocating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Infeasibility {
    /// The original motion leaves no velocity, acceleration or jerk headroom on this joint
    /// (1-based).
    NoHeadroom(usize),
    /// The correction would take this joint (1-based) past a position limit.
    PositionLimit(usize),
    /// The fastest profile within the limits takes this long (s).
    Slower(f64),
    /// Ruckig found no profile; what it said.
    NoProfile(RuckigFailure),
}

/// What Ruckig said when it found no profile. `Copy` (no message: the real-time path's
/// [`QuietErrors`] formats none), so that a cycle carries it without allocating.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RuckigFailure {
    /// A result code other than `Working` and `Finished`: rsruckig's `RuckigResult` as its
    /// integer, Ruckig's own codes (−1 unclassified, −100 invalid input, −101 trajectory
    /// duration, −102 positional limits, −104 zero limits, −110 extreme-time calculation,
    /// −111 synchronisation calculation).
    Code(i32),
    /// Ruckig's input validation rejected the input.
    Validation,
    /// Ruckig's calculator failed.
    Calculator,
}

impl RuckigFailure {
    /// The failure of one `calculate` call's result; `None` when it found a profile.
    pub fn of(r: Result<RuckigResult, RuckigError>) -> Option<Self> {
        match r {
            Ok(RuckigResult::Working) | Ok(RuckigResult::Finished) => None,
            Ok(code) => Some(Self::Code(code as i32)),
            Err(RuckigError::ValidationError(_)) => Some(Self::Validation),
            Err(RuckigError::CalculatorError(_)) => Some(Self::Calculator),
        }
    }
}

impl std::fmt::Display for RuckigFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Code(c) => {
                let what = match c {
                    -1 => "unclassified error",
                    -100 => "invalid input",
                    -101 => "the duration exceeds its numerical limits",
                    -102 => "no profile within the position limits",
                    -104 => "a conflict with zero limits",
                    -110 => "the extreme-time calculation failed",
                    -111 => "the synchronisation calculation failed",
                    _ => "an unknown code",
                };
                write!(f, "Ruckig result {c}: {what}")
            }
            Self::Validation => write!(f, "Ruckig rejected the input"),
            Self::Calculator => write!(f, "Ruckig's calculation failed"),
        }
    }
}

impl std::fmt::Display for Infeasibility {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NoHeadroom(j) => write!(f, "the original motion leaves no headroom on joint {j}"),
            Self::PositionLimit(j) => write!(f, "joint {j} would pass a position limit"),
            Self::Slower(t) => write!(f, "the fastest profile takes {t:.3} s"),
            Self::NoProfile(why) => write!(f, "Ruckig found no profile: {why}"),
        }
    }
}

/// Ruckig's error handler for the real-time path: reports the failure kind with an empty
/// message, so that a failing call allocates nothing (with the vendored rsruckig, which
/// formats a message only when a handler asks; `vendor/rsruckig/README.slipguard.md`).
#[derive(Debug, Default, Clone, Copy)]
pub struct QuietErrors;

impl RuckigErrorHandler for QuietErrors {
    fn handle_validation_error(_message: std::fmt::Arguments<'_>) -> Result<(), RuckigError> {
        Err(RuckigError::ValidationError(String::new()))
    }

    fn handle_calculator_error(_message: std::fmt::Arguments<'_>) -> Result<(), RuckigError> {
        Err(RuckigError::CalculatorError(String::new()))
    }
}
