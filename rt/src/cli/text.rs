//! Numbers in the commands' text output, for people: times to the sample (as many decimals
//! as the step has), margins to 4 decimals. Files (CSV, JSON) keep Rust's round-trip floats.

/// Decimals that resolve a step of `dt` seconds (1 ms → 3, 0.5 ms → 4), 0 to 9.
pub fn decimals(dt: f64) -> usize {
    if !(dt.is_finite() && dt > 0.0) {
        return 3;
    }
    let mut d = 0;
    while d < 9 && ((dt * 10f64.powi(d as i32)).round() - dt * 10f64.powi(d as i32)).abs() > 1e-6 {
        d += 1;
    }
    d
}

/// A time (s) to the sample of a trajectory stepped by `dt` (s): `0.69` at 1 ms is `0.690`.
pub fn secs(t: f64, dt: f64) -> String {
    format!("{t:.*}", decimals(dt))
}

/// A margin (dimensionless, ≤ 0 inside the GSFS) to 4 decimals, signed.
pub fn margin(m: f64) -> String {
    format!("{m:+.4}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_given_to_the_sample_and_margins_to_four_decimals() {
        assert_eq!(decimals(1e-3), 3);
        assert_eq!(decimals(5e-4), 4);
        assert_eq!(decimals(0.01), 2);
        assert_eq!(decimals(1.0), 0);
        assert_eq!(secs(0.6900000000000001, 1e-3), "0.690");
        assert_eq!(secs(45.803000000000004, 1e-3), "45.803");
        assert_eq!(secs(1.2345, 5e-4), "1.2345");
        assert_eq!(margin(0.08338529719803583), "+0.0834");
        assert_eq!(margin(-0.02868620220837098), "-0.0287");
    }
}
