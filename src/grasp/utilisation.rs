//! How much of the grasp's friction a wrench needs, under either friction model: the
//! smallest factor `κ` on every contact's friction coefficients (μ and the torsional μ_r)
//! at which the contacts can still apply the wrench. `κ ≤ 1` means the wrench is resisted;
//! `κ = 1.2` means 20 % more friction would be needed. Under the exact second-order cones
//! (clarabel SOCPs, [`super::oracle::ExactOracle`]) and under the pyramids the GSFS is built
//! from (LPs on the generators, [`super::oracle::PyramidOracle`]), the two side by side
//! show how conservative the pyramid is for that wrench: the pyramid is inscribed in each
//! cone, so it never needs less friction. Offline only: every solve allocates.

use super::GsfsOptions;
use super::oracle::{ExactOracle, OracleError, PyramidOracle};
use super::{Contact, Generators, ScaledWrench};

/// Friction factors tried up to this (a wrench needing more is reported as beyond it).
pub const KAPPA_MAX: f64 = 10.0;

/// Bisection steps on `κ` (the factor is then known to `KAPPA_MAX / 2^30`, 1e-8).
const STEPS: usize = 30;

/// The friction model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrictionModel {
    /// Coulomb cones `‖f_t‖ ≤ μ f_n` (and `|τ_n| ≤ μ_r f_n`).
    Exact,
    /// The inscribed pyramids of the GSFS (its `edges`).
    Pyramid,
}

/// The friction a wrench needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Utilisation {
    /// The factor `κ` (dimensionless, ≥ 0) on the friction coefficients at which the
    /// wrench is just resisted.
    Needs(f64),
    /// Not resisted even with [`KAPPA_MAX`] times the friction (for bounded cones: the
    /// normal forces cannot supply it).
    Beyond,
}

impl Utilisation {
    /// `κ`, or `+∞` when beyond.
    pub fn factor(&self) -> f64 {
        match self {
            Self::Needs(k) => *k,
            Self::Beyond => f64::INFINITY,
        }
    }
}

/// The friction factor the scaled wrench `w` (`[n/s; f]`, N; the wrench the contacts must
/// apply, as [`super::Gsfs::margin`] takes it) needs at `contacts` under `model`, with the
/// GSFS options `opts` (pyramid edges, torque scale `s`).
pub fn friction_utilisation(
    contacts: &[Contact],
    opts: &GsfsOptions,
    w: &ScaledWrench,
    model: FrictionModel,
) -> Result<Utilisation, OracleError> {
    let resists = |kappa: f64| -> Result<bool, OracleError> {
        let scaled: Vec<Contact> = contacts
            .iter()
            .map(|c| c.with_friction_scaled(kappa))
            .collect();
        let answer = match model {
            FrictionModel::Exact => ExactOracle::new(&scaled, opts.torque_scale).contains(w),
            FrictionModel::Pyramid => {
                let gens = Generators::new(&scaled, opts)
                    .map_err(|e| OracleError::Status(e.to_string()))?;
                PyramidOracle::new(gens).contains(w)
            }
        };
        match answer {
            // A wrench on the boundary of the scaled set (where the bisection ends up) can
            // leave the interior-point solver without an answer: counted as not resisted,
            // which errs by at most the last bisection step, on the safe side.
            Err(OracleError::Status(_)) => Ok(false),
            other => other,
        }
    };
    if !resists(KAPPA_MAX)? {
        return Ok(Utilisation::Beyond);
    }
    // κ = 0 (no friction at all) is a degenerate cone; the smallest factor tried is 1e-9.
    if resists(1e-9)? {
        return Ok(Utilisation::Needs(0.0));
    }
    let (mut lo, mut hi) = (1e-9, KAPPA_MAX);
    for _ in 0..STEPS {
        let mid = 0.5 * (lo + hi);
        if resists(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Utilisation::Needs(hi))
}
