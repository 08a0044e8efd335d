//! The online slow-down: a speed factor `s(w) ∈ (0, 1]` over wall time `w`, with which the
//! robot follows the plan: plan time `τ(w) = w − lag(w)`, `dτ/dw = s`. The executed motion of
//! a plan `p(τ)` is `q = p(τ)`, `q̇ = p′·s`, `q̈ = p″·s² + p′·ṡ` — continuous in q, q̇, q̈
//! because `s` is C2: it leaves 1 and comes back to 1 along quintic smoothsteps (bounded `s̈`,
//! so the executed jerk stays bounded too), like a jerk-limited speed override.
//!
//! A slow-down *event* ramps `s` from 1 to `s_min` over `ramp_down` seconds from wall time
//! `start`, holds it for `hold`, and ramps back over `ramp_up`. The lag it adds,
//! `(1 − s_min)·(ramp_down/2 + hold + ramp_up/2)`, is made a whole number of time steps
//! (by lengthening `hold`), so that after the event the plan's samples fall on the executed
//! grid again and are copied, not interpolated. Times are ns (u64, CLOCK_MONOTONIC) for
//! instants and seconds (f64) for durations.

/// The integral of the quintic smoothstep `σ(x) = 6x⁵ − 15x⁴ + 10x³` from 0 to `x`.
fn smooth_integral(x: f64) -> f64 {
    x * x * x * x * (x * (x - 3.0) + 2.5)
}

fn smooth(x: f64) -> f64 {
    x * x * x * (x * (6.0 * x - 15.0) + 10.0)
}

fn smooth_rate(x: f64) -> f64 {
    30.0 * x * x * (x - 1.0) * (x - 1.0)
}

/// One slow-down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlowDown {
    /// Wall time where `s` starts to leave 1 (ns).
    pub start_ns: u64,
    /// The speed factor held (0 < s_min < 1).
    pub s_min: f64,
    /// Ramp from 1 to `s_min` (s).
    pub ramp_down: f64,
    /// Time at `s_min` (s).
    pub hold: f64,
    /// Ramp from `s_min` back to 1 (s).
    pub ramp_up: f64,
}

impl SlowDown {
    /// A slow-down whose `hold` is lengthened (by less than one step) so that its lag is a
    /// whole number of steps of `dt_ns`.
    pub fn quantized(
        start_ns: u64,
        s_min: f64,
        ramp_down: f64,
        hold: f64,
        ramp_up: f64,
        dt_ns: u64,
    ) -> Self {
        let mut e = Self {
            start_ns,
            s_min,
            ramp_down,
            hold,
            ramp_up,
        };
        let dt = dt_ns.max(1) as f64 * 1e-9;
        let steps = (e.lag_s() / dt).ceil();
        let extra = steps * dt - e.lag_s();
        e.hold += extra / (1.0 - s_min).max(1e-9);
        e
    }

    /// The same event with its hold lengthened by `more` seconds (and quantized again).
    pub fn held_longer(&self, more: f64, dt_ns: u64) -> Self {
        Self::quantized(
            self.start_ns,
            self.s_min,
            self.ramp_down,
            self.hold + more,
            self.ramp_up,
            dt_ns,
        )
    }

    /// The lag the whole event adds (s).
    pub fn lag_s(&self) -> f64 {
        (1.0 - self.s_min) * (0.5 * self.ramp_down + self.hold + 0.5 * self.ramp_up)
    }

    /// The lag it adds, rounded to ns.
    pub fn lag_ns(&self) -> u64 {
        (self.lag_s() * 1e9).round() as u64
    }

    /// Wall time where it ends (ns).
    pub fn end_ns(&self) -> u64 {
        self.start_ns
            .saturating_add(((self.ramp_down + self.hold + self.ramp_up) * 1e9).ceil() as u64)
    }

    /// `(s, ṡ, lag)` at wall time `w_ns`: the speed factor, its rate (1/s), and the lag added
    /// so far (s).
    pub fn at(&self, w_ns: u64) -> (f64, f64, f64) {
        if w_ns <= self.start_ns {
            return (1.0, 0.0, 0.0);
        }
        let t = (w_ns - self.start_ns) as f64 * 1e-9;
        let d = 1.0 - self.s_min;
        let (td, th, tu) = (self.ramp_down, self.hold, self.ramp_up);
        if t < td {
            let x = t / td;
            (
                1.0 - d * smooth(x),
                -d * smooth_rate(x) / td,
                d * td * smooth_integral(x),
            )
        } else if t < td + th {
            (self.s_min, 0.0, d * (0.5 * td + (t - td)))
        } else if t < td + th + tu {
            let x = (t - td - th) / tu;
            (
                self.s_min + d * smooth(x),
                d * smooth_rate(x) / tu,
                d * (0.5 * td + th + tu * (x - smooth_integral(x))),
            )
        } else {
            (1.0, 0.0, self.lag_s())
        }
    }
}

/// The speed profile: the lag of slow-downs that are over (a whole number of ns) and the one
/// in progress or planned, if any.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpeedProfile {
    /// Lag of the slow-downs that are over (ns).
    pub lag_done_ns: u64,
    /// The slow-down in progress or planned.
    pub event: Option<SlowDown>,
}

impl SpeedProfile {
    /// Folds an event that ended before `now_ns` into `lag_done_ns`.
    pub fn settle(&mut self, now_ns: u64) {
        if let Some(e) = self.event
            && e.end_ns() < now_ns
        {
            self.lag_done_ns = self.lag_done_ns.saturating_add(e.lag_ns());
            self.event = None;
        }
    }

    /// `(s, ṡ)` at wall time `w_ns`.
    pub fn speed(&self, w_ns: u64) -> (f64, f64) {
        self.event.map_or((1.0, 0.0), |e| {
            let (s, ds, _) = e.at(w_ns);
            (s, ds)
        })
    }

    /// The lag at wall time `w_ns` (ns, fractional during an event).
    pub fn lag_at(&self, w_ns: u64) -> f64 {
        let ev = self.event.map_or(0.0, |e| {
            if w_ns >= e.end_ns() {
                e.lag_ns() as f64
            } else {
                e.at(w_ns).2 * 1e9
            }
        });
        self.lag_done_ns as f64 + ev
    }

    /// The whole-ns lag at `w_ns` outside an event.
    pub fn steady_lag_ns(&self, w_ns: u64) -> u64 {
        self.lag_done_ns.saturating_add(
            self.event
                .map_or(0, |e| if w_ns >= e.end_ns() { e.lag_ns() } else { 0 }),
        )
    }

    /// `(s, ṡ, τ)` at wall time `w_ns`: [`SpeedProfile::speed`] and
    /// [`SpeedProfile::plan_time`] from one evaluation of the event.
    pub fn state(&self, w_ns: u64) -> (f64, f64, f64) {
        let Some(e) = self.event else {
            return (1.0, 0.0, w_ns as f64 - self.lag_done_ns as f64);
        };
        let (s, ds, lag) = if w_ns >= e.end_ns() {
            (1.0, 0.0, e.lag_ns() as f64)
        } else {
            let (s, ds, lag) = e.at(w_ns);
            (s, ds, lag * 1e9)
        };
        (s, ds, w_ns as f64 - (self.lag_done_ns as f64 + lag))
    }

    /// Plan time at wall time `w_ns` (ns, fractional during an event).
    pub fn plan_time(&self, w_ns: u64) -> f64 {
        w_ns as f64 - self.lag_at(w_ns)
    }

    /// The wall time (ns) at which the plan reaches plan time `tau_ns`.
    pub fn wall_time(&self, tau_ns: f64) -> f64 {
        // w = τ + lag(w): a contraction (lag′ = 1 − s < 1), so the iteration converges.
        // (Newton on w − lag(w) − τ, tried, oscillated for ever around the root: lag is read
        // at whole ns, so its residual jumps by up to 1 − s there.)
        let mut w = tau_ns + self.lag_done_ns as f64;
        for _ in 0..60 {
            let next = tau_ns + self.lag_at(w.max(0.0) as u64);
            if (next - w).abs() < 0.5 {
                return next;
            }
            w = next;
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lag_is_the_integral_of_one_minus_s_and_whole_steps() {
        let e = SlowDown::quantized(1_000_000_000, 0.7, 0.2, 0.3, 0.25, 1_000_000);
        assert_eq!(e.lag_ns() % 1_000_000, 0);
        // Trapezoid integral of 1 − s over the event, 10 µs steps.
        let mut sum = 0.0;
        let mut w = e.start_ns;
        while w < e.end_ns() + 10_000 {
            sum += (1.0 - e.at(w).0) * 10e-6;
            w += 10_000;
        }
        assert!((sum - e.lag_s()).abs() < 1e-5, "{sum} vs {}", e.lag_s());
        // ṡ is the derivative of s.
        for k in 1..1000u64 {
            let w = e.start_ns + k * 1_000_000;
            let (s0, ds, _) = e.at(w);
            let (s1, _, _) = e.at(w + 1000);
            assert!(((s1 - s0) / 1e-6 - ds).abs() < 1e-3, "at {k} ms");
        }
    }

    #[test]
    fn wall_time_inverts_plan_time() {
        let p = SpeedProfile {
            lag_done_ns: 3_000_000,
            event: Some(SlowDown::quantized(
                2_000_000_000,
                0.6,
                0.2,
                0.4,
                0.2,
                1_000_000,
            )),
        };
        for k in 0..4000u64 {
            let w = 1_500_000_000 + k * 500_000;
            let tau = p.plan_time(w);
            assert!(
                (p.wall_time(tau) - w as f64).abs() < 1.0,
                "at {w}: {}",
                p.wall_time(tau)
            );
        }
    }
}
