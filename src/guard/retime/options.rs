//! The re-timer's settings and the windows it re-times.

/// Settings, with the defaults of [`RetimeOptions::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RetimeOptions {
    /// Fraction of the velocity, acceleration and jerk limits the segments may use
    /// (default 0.9).
    pub limit_factor: f64,
    /// Half-width of the first window tried around a violation (s, default 0.25).
    pub half_window: f64,
    /// Largest half-width tried before giving up (s, default 2.0).
    pub max_half_window: f64,
}

impl Default for RetimeOptions {
    fn default() -> Self {
        Self {
            limit_factor: 0.9,
            half_window: 0.25,
            max_half_window: 2.0,
        }
    }
}

/// A window of samples: `start < slip < end`; samples `start` and `end` keep their state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// First sample of the window (unchanged).
    pub start: usize,
    /// The corrected sample.
    pub slip: usize,
    /// Last sample of the window (unchanged).
    pub end: usize,
}

/// A window whose middle holds a constant offset: `start < hold_start ≤ hold_end < end`;
/// samples `start` and `end` keep their state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HoldWindow {
    /// First sample of the window (unchanged).
    pub start: usize,
    /// First sample at the full offset.
    pub hold_start: usize,
    /// Last sample at the full offset.
    pub hold_end: usize,
    /// Last sample of the window (unchanged).
    pub end: usize,
}
