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
    pub worst_margin: f64,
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
    MarginSeries::from_times(margins, |i| series.t.get(i).copied().unwrap_or(f64::NAN))
}

impl MarginSeries {
    /// The series of per-sample `margins` of samples at `t0 + i·dt` (s): the violating runs,
    /// the least safe margin and the first violation.
    pub fn from_margins(margins: Vec<f64>, t0: f64, dt: f64) -> Self {
        Self::from_times(margins, |i| t0 + i as f64 * dt)
    }

    fn from_times(margins: Vec<f64>, time: impl Fn(usize) -> f64) -> Self {
        let mut violations: Vec<Violation> = Vec::new();
        let mut open: Option<Violation> = None;
        for (i, &m) in margins.iter().enumerate() {
            let t = time(i);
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
        let worst_margin = margins.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let first_violation = violations.first().map(|v| v.start);
        MarginSeries {
            margins,
            violations,
            worst_margin,
            first_violation,
        }
    }
}

/// A sample checked under the exact friction cones ([`exact_checks`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExactCheck {
    /// Sample index.
    pub index: usize,
    /// Its time (s).
    pub t: f64,
    /// Its margin on the GSFS (the pyramid model).
    pub margin: f64,
    /// The friction factor its wrench needs under the pyramids (`κ ≤ 1`: resisted;
    /// `null` in JSON: beyond [`crate::grasp::utilisation::KAPPA_MAX`]).
    pub kappa_pyramid: f64,
    /// The friction factor it needs under the exact Coulomb cones.
    pub kappa_exact: f64,
}

/// Samples within this of the boundary (`margin > −NEAR_BOUNDARY`) are checked with the
/// flagged ones by [`exact_checks`].
pub const NEAR_BOUNDARY: f64 = 0.02;

/// The samples [`exact_checks`] looks at: the least safe sample, the worst of each
/// violating run, and then, evenly spread, the others that are flagged or within
/// [`NEAR_BOUNDARY`] of the boundary — `max` in all at most, in time order.
pub fn samples_to_check(m: &MarginSeries, max: usize) -> Vec<usize> {
    let n = m.margins.len();
    let mut pick: Vec<usize> = Vec::new();
    if n == 0 || max == 0 {
        return pick;
    }
    let worst = (0..n)
        .max_by(|&a, &b| m.margins[a].total_cmp(&m.margins[b]))
        .unwrap_or(0);
    pick.push(worst);
    // The worst sample of each run of violating samples.
    let mut run: Option<usize> = None;
    for (i, &x) in m.margins.iter().enumerate() {
        if x > 0.0 {
            run = Some(match run {
                Some(r) if m.margins[r] >= x => r,
                _ => i,
            });
        } else if let Some(r) = run.take() {
            pick.push(r);
        }
    }
    pick.extend(run);
    let near: Vec<usize> = (0..n).filter(|&i| m.margins[i] > -NEAR_BOUNDARY).collect();
    let room = max.saturating_sub(pick.len());
    if room > 0 && !near.is_empty() {
        let step = (near.len() as f64 / room as f64).max(1.0);
        let mut x = 0.0;
        while (x as usize) < near.len() && pick.len() < max {
            pick.push(near[x as usize]);
            x += step;
        }
    }
    pick.sort_unstable();
    pick.dedup();
    pick.truncate(max);
    pick
}

/// At the samples `indices` of `series` (with margins `m` on `gsfs`), the friction the
/// required wrench needs under the pyramids and under the exact cones of `contacts`
/// ([`crate::grasp::utilisation::friction_utilisation`]): how conservative the pyramid
/// model is on this trajectory. Offline (clarabel; every solve allocates).
pub fn exact_checks(
    contacts: &[crate::grasp::Contact],
    opts: &crate::grasp::GsfsOptions,
    gsfs: &Gsfs,
    series: &PredictedSeries,
    m: &MarginSeries,
    indices: &[usize],
) -> Result<Vec<ExactCheck>, crate::grasp::oracle::OracleError> {
    use crate::grasp::utilisation::{FrictionModel, friction_utilisation};
    let mut out = Vec::with_capacity(indices.len());
    for &i in indices {
        let (Some(p), Some(&t), Some(&margin)) =
            (series.samples.get(i), series.t.get(i), m.margins.get(i))
        else {
            continue;
        };
        let w = gsfs.scale(&p.wrench);
        let k = |model| friction_utilisation(contacts, opts, &w, model).map(|u| u.factor());
        out.push(ExactCheck {
            index: i,
            t,
            margin,
            kappa_pyramid: k(FrictionModel::Pyramid)?,
            kappa_exact: k(FrictionModel::Exact)?,
        });
    }
    Ok(out)
}

/// Bisection steps of [`friction_needed`] (κ then known to `KAPPA_MAX / 2^20`, 1e-5).
const FRICTION_STEPS: usize = 20;

/// The smallest factor `κ` on every contact's friction coefficients (μ and μ_r) at which every
/// sample of `series` is held under the pyramids (`κ ≤ 1`: the trajectory is held; `1.2`: it
/// needs 20 % more friction everywhere) — the largest per-sample `κ` of `analyze --exact`'s
/// pyramid column, for the whole trajectory. By bisection on GSFS built at scaled
/// coefficients: the GSFS grows with every coefficient (`docs/friction.md`), so "every
/// sample inside" holds from the answer up. Offline (each step builds a GSFS).
pub fn friction_needed(
    contacts: &[crate::grasp::Contact],
    opts: &crate::grasp::GsfsOptions,
    series: &PredictedSeries,
) -> crate::grasp::utilisation::Utilisation {
    use crate::grasp::utilisation::{KAPPA_MAX, Utilisation};
    let held = |kappa: f64| {
        let scaled: Vec<crate::grasp::Contact> = contacts
            .iter()
            .map(|c| c.with_friction_scaled(kappa))
            .collect();
        // A set too thin to build (friction near 0) holds nothing that needs friction.
        Gsfs::build(&scaled, opts).is_ok_and(|(g, _)| evaluate(&g, series).worst_margin <= 0.0)
    };
    if !held(KAPPA_MAX) {
        return Utilisation::Beyond;
    }
    let (mut lo, mut hi) = (0.0, KAPPA_MAX);
    for _ in 0..FRICTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if held(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Utilisation::Needs(hi)
}
