//! The analysis report (JSON) of docs/formats.md.

use serde::Serialize;

use crate::io::trajectory_csv::quaternion_wxyz;
use crate::margin::{MarginSeries, Violation};
use crate::predict::PredictedSeries;

/// Version of the report layout.
pub const REPORT_VERSION: u32 = 1;

/// Per-sample series of the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Object pose in the base, `[qw, qx, qy, qz, x, y, z]` (paper eq. 1; m).
    pub pose: Vec<[f64; 7]>,
    /// Object spatial velocity in `B`, `[wx, wy, wz, vx, vy, vz]` (rad/s, m/s).
    pub velocity: Vec<[f64; 6]>,
    /// Required wrench in `B`, `[nx, ny, nz, fx, fy, fz]` (N·m about the centre of mass, N).
    pub wrench: Vec<[f64; 6]>,
    /// Margin per sample on the scaled wrench (≤ 0 inside the GSFS); present once a GSFS
    /// is evaluated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin: Option<Vec<f64>>,
}

/// The `analyze` report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalysisReport {
    /// Layout version ([`REPORT_VERSION`]).
    pub version: u32,
    /// Number of samples.
    pub samples: usize,
    /// Time step (s).
    pub dt: f64,
    /// Duration (s).
    pub duration: f64,
    /// Warnings raised reading the inputs.
    pub warnings: Vec<String>,
    /// Inequality rows of the GSFS the margins were evaluated on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub facets: Option<usize>,
    /// The margin of the least safe sample, `max_t margin(t)` (negative: every sample inside).
    /// The report's key stays `min_margin` (docs/formats.md), a name from when it was read as
    /// "the smallest safety margin".
    #[serde(rename = "min_margin", skip_serializing_if = "Option::is_none")]
    pub worst_margin: Option<f64>,
    /// Time of the first violating sample (s), `null` when there is none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_violation: Option<Option<f64>>,
    /// Runs of violating samples.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub violations: Option<Vec<Violation>>,
    /// Samples checked under the exact friction cones (`analyze --exact`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exact: Option<Vec<crate::margin::ExactCheck>>,
    /// The smallest factor on every contact's μ and μ_r (the bottoms of their ranges) at which
    /// every sample is held under the pyramids ([`crate::margin::friction_needed`]); `null`
    /// when not even [`crate::grasp::KAPPA_MAX`] times the friction holds it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_needed: Option<Option<f64>>,
    /// With friction ranges in the grasp file: the least safe sample's margin at the top of
    /// the ranges (the best case; `min_margin` is at the bottom, what the guard keeps).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_margin_top: Option<f64>,
    /// The series.
    pub series: Series,
}

impl AnalysisReport {
    /// A report of predicted series with time step `dt` (s).
    pub fn from_prediction(pred: &PredictedSeries, dt: f64, warnings: Vec<String>) -> Self {
        let n = pred.t.len();
        let series = Series {
            t: pred.t.clone(),
            pose: pred
                .samples
                .iter()
                .map(|p| {
                    let [qw, qx, qy, qz] = quaternion_wxyz(&p.state.pose.rotation);
                    let c = p.state.pose.translation.vector;
                    [qw, qx, qy, qz, c.x, c.y, c.z]
                })
                .collect(),
            velocity: pred
                .samples
                .iter()
                .map(|p| p.state.velocity.to_array())
                .collect(),
            wrench: pred.samples.iter().map(|p| p.wrench.to_array()).collect(),
            margin: None,
        };
        Self {
            version: REPORT_VERSION,
            samples: n,
            dt,
            duration: dt * n.saturating_sub(1) as f64,
            warnings,
            facets: None,
            worst_margin: None,
            first_violation: None,
            violations: None,
            exact: None,
            friction_needed: None,
            min_margin_top: None,
            series,
        }
    }

    /// Adds the margins evaluated on a GSFS of `facets` rows.
    pub fn with_margins(mut self, facets: usize, m: &MarginSeries) -> Self {
        self.facets = Some(facets);
        self.worst_margin = Some(m.worst_margin);
        self.first_violation = Some(m.first_violation);
        self.violations = Some(m.violations.clone());
        self.series.margin = Some(m.margins.clone());
        self
    }

    /// Pretty JSON text (an error only if serde_json fails, which it does not for a report).
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }
}
