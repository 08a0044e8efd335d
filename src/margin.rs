//! Margins along a predicted trajectory: where the required wrench leaves the GSFS.

use serde::Serialize;

use crate::grasp::Gsfs;
use crate::predict::PredictedSeries;

/// A run of consecutive samples whose margin is `> 0` (outside the GSFS: slip predicted).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Violation {
    /// Time of the first violating sample (s).
    pub start: f64,
    /// Time of the last violating sample (s).
    pub end: f64,
    /// Time of the largest margin in the run (s).
    pub worst_t: f64,
    /// The largest margin in the run.
    pub worst_margin: f64,
}

/// Margins of every sample and what they add up to.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginSeries {
    /// Per-sample margin (≤ 0 inside; see [`Gsfs::margin`]).
    pub margins: Vec<f64>,
    /// The runs of violating samples, in time order.
    pub violations: Vec<Violation>,
    /// The margin of the least safe sample, `max_t margin(t)`: the trajectory's smallest
    /// safety margin (negative when every sample is inside).
    pub min_margin: f64,
    /// Time of the first violating sample, if any (s).
    pub first_violation: Option<f64>,
}

/// Evaluates the margin of every predicted wrench against `gsfs`.
pub fn evaluate(gsfs: &Gsfs, series: &PredictedSeries) -> MarginSeries {
    let margins: Vec<f64> = series
        .samples
        .iter()
        .map(|p| gsfs.margin(&p.wrench))
        .collect();
    let mut violations: Vec<Violation> = Vec::new();
    let mut open: Option<Violation> = None;
    for (&t, &m) in series.t.iter().zip(&margins) {
        if m > 0.0 {
            let v = open.get_or_insert(Violation {
                start: t,
                end: t,
                worst_t: t,
                worst_margin: m,
            });
            v.end = t;
            if m > v.worst_margin {
                v.worst_margin = m;
                v.worst_t = t;
            }
        } else if let Some(v) = open.take() {
            violations.push(v);
        }
    }
    violations.extend(open);
    let min_margin = margins.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let first_violation = violations.first().map(|v| v.start);
    MarginSeries {
        margins,
        violations,
        min_margin,
        first_violation,
    }
}
