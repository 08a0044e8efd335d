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
//!
//! An event under way can be *deepened* ([`Deeper`]): a second level `s₂ < s_min` inside its
//! hold, reached and left along the same smoothsteps, so that `s` stays C2 and the lag the
//! integral of `1 − s` (the deeper level adds `(s_min − s₂)·(ramp_down/2 + hold + ramp_up/2)`
//! of its own durations).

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

/// A deeper level inside a slow-down's hold: from `at` seconds after the event's start, `s`
/// ramps from the event's `s_min` down to `s_min` here over `ramp_down`, holds it for
/// `hold`, and ramps back over `ramp_up` (seconds), all before the event's ramp back up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deeper {
    /// Its start, seconds after the event's start (within the event's hold).
    pub at: f64,
    /// The speed factor held (0 < s_min < the event's).
    pub s_min: f64,
    /// Ramp from the event's level down to `s_min` (s).
    pub ramp_down: f64,
    /// Time at `s_min` (s).
    pub hold: f64,
    /// Ramp back to the event's level (s).
    pub ramp_up: f64,
}

impl Deeper {
    /// Its whole duration (s).
    pub fn duration(&self) -> f64 {
        self.ramp_down + self.hold + self.ramp_up
    }

    /// `(−Δs, −Δṡ, extra lag)` `t` seconds after the event's start, below the event's level
    /// `s1`: what it takes from the speed factor, from its rate (1/s), and the lag it has
    /// added so far (s).
    fn below(&self, t: f64, s1: f64) -> (f64, f64, f64) {
        let d = s1 - self.s_min;
        let t = t - self.at;
        let (td, th, tu) = (self.ramp_down, self.hold, self.ramp_up);
        if t <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if t < td {
            let x = t / td;
            (
                d * smooth(x),
                d * smooth_rate(x) / td,
                d * td * smooth_integral(x),
            )
        } else if t < td + th {
            (d, 0.0, d * (0.5 * td + (t - td)))
        } else if t < td + th + tu {
            let x = (t - td - th) / tu;
            (
                d * (1.0 - smooth(x)),
                -d * smooth_rate(x) / tu,
                d * (0.5 * td + th + tu * (x - smooth_integral(x))),
            )
        } else {
            (0.0, 0.0, d * (0.5 * td + th + 0.5 * tu))
        }
    }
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
    /// A deeper level inside the hold, if any.
    pub deeper: Option<Deeper>,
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
        Self {
            start_ns,
            s_min,
            ramp_down,
            hold,
            ramp_up,
            deeper: None,
        }
        .quantize(dt_ns)
    }

    /// This event with its hold lengthened (by less than one step) so that its lag is a
    /// whole number of steps of `dt_ns`.
    fn quantize(mut self, dt_ns: u64) -> Self {
        let dt = dt_ns.max(1) as f64 * 1e-9;
        let steps = (self.lag_s() / dt).ceil();
        let extra = steps * dt - self.lag_s();
        self.hold += extra / (1.0 - self.s_min).max(1e-9);
        self
    }

    /// The same event with its hold lengthened by `more` seconds (and quantized again).
    pub fn held_longer(&self, more: f64, dt_ns: u64) -> Self {
        Self {
            hold: self.hold + more,
            ..*self
        }
        .quantize(dt_ns)
    }

    /// The same event deepened by `d` (replacing a deeper level it had), its hold lengthened
    /// to hold `d` when `d` would end after it (and quantized again). `None` when `d` does
    /// not start within the hold or is not slower than the event.
    pub fn deepened(&self, d: Deeper, dt_ns: u64) -> Option<Self> {
        let ok = d.at >= self.ramp_down
            && d.at <= self.ramp_down + self.hold
            && d.s_min > 0.0
            && d.s_min < self.s_min
            && d.ramp_down > 0.0
            && d.ramp_up > 0.0
            && d.hold >= 0.0;
        if !ok {
            return None;
        }
        let hold = self.hold.max(d.at + d.duration() - self.ramp_down);
        Some(
            Self {
                hold,
                deeper: Some(d),
                ..*self
            }
            .quantize(dt_ns),
        )
    }

    /// The same event without its deeper level (its hold kept, quantized again).
    pub fn shallower(&self, dt_ns: u64) -> Self {
        Self {
            deeper: None,
            ..*self
        }
        .quantize(dt_ns)
    }

    /// Wall time where its ramp back up to full speed begins (ns).
    pub fn up_ns(&self) -> u64 {
        self.start_ns
            .saturating_add(((self.ramp_down + self.hold) * 1e9) as u64)
    }

    /// The lag the whole event adds (s).
    pub fn lag_s(&self) -> f64 {
        let deeper = self
            .deeper
            .map_or(0.0, |d| d.below(f64::INFINITY, self.s_min).2);
        (1.0 - self.s_min) * (0.5 * self.ramp_down + self.hold + 0.5 * self.ramp_up) + deeper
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
        self.at_s((w_ns - self.start_ns) as f64 * 1e-9)
    }

    /// [`SlowDown::at`] `t` seconds after its start (`t > 0`), not rounded to whole ns.
    fn at_s(&self, t: f64) -> (f64, f64, f64) {
        let (s, ds, lag) = self.outer_at(t);
        match self.deeper {
            Some(d) => {
                let (ms, mds, mlag) = d.below(t, self.s_min);
                (s - ms, ds - mds, lag + mlag)
            }
            None => (s, ds, lag),
        }
    }

    /// [`SlowDown::at`] of the event without its deeper level, `t` seconds after its start.
    fn outer_at(&self, t: f64) -> (f64, f64, f64) {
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
            (1.0, 0.0, (1.0 - self.s_min) * (0.5 * td + th + 0.5 * tu))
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

    /// The wall time (ns) at which the plan reaches plan time `tau_ns`: the root of
    /// `w − lag(w) = τ`, exact to a thousandth of a ns within the event (the lag read at
    /// fractional ns), whole-ns lags outside it as [`SpeedProfile::plan_time`] adds them.
    pub fn wall_time(&self, tau_ns: f64) -> f64 {
        let free = tau_ns + self.lag_done_ns as f64;
        let Some(e) = self.event else {
            return free;
        };
        let start = e.start_ns as f64;
        let end = e.end_ns();
        let after = free + e.lag_ns() as f64;
        if free <= start {
            return free;
        }
        if after >= end as f64 {
            return after;
        }
        // Newton on h(t) = start + t − lag(t) − τ − lag_done over the event's time t (s),
        // h′ = s ∈ (0, 1]; kept inside the bracket [lo, hi] where h changes sign (a step
        // that would leave it bisects instead). From the lag-free guess h ≤ 0, and h is
        // smooth within each ramp and hold, so it takes a few steps; at most 64.
        // (A fixed-point iteration w = τ + lag(w) converges like (1 − s)ⁿ: 50 or more
        // evaluations a call at s ≈ 0.3, most of a slowed cycle.)
        let h = |t: f64| {
            let (s, _, lag) = e.at_s(t);
            ((start - free) + (t - lag) * 1e9, s * 1e9)
        };
        let (mut lo, mut hi) = (0.0_f64, (end - e.start_ns) as f64 * 1e-9);
        let mut t = (free - start) * 1e-9;
        for _ in 0..64 {
            let (v, dv) = h(t);
            if v.abs() < 1e-3 {
                break;
            }
            if v < 0.0 {
                lo = t;
            } else {
                hi = t;
            }
            let newton = t - v / dv;
            t = if dv > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
        }
        start + t * 1e9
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
    fn a_deepened_event_keeps_its_lag_the_integral_of_one_minus_s_and_s_continuous() {
        let e = SlowDown::quantized(1_000_000_000, 0.9, 0.25, 0.3, 0.25, 1_000_000);
        let d = Deeper {
            at: 0.3,
            s_min: 0.6,
            ramp_down: 0.1,
            hold: 0.2,
            ramp_up: 0.15,
        };
        // Outside the hold, or not slower: refused.
        assert!(e.deepened(Deeper { at: 0.1, ..d }, 1_000_000).is_none());
        assert!(e.deepened(Deeper { s_min: 0.95, ..d }, 1_000_000).is_none());
        let e = e.deepened(d, 1_000_000).unwrap();
        assert_eq!(e.lag_ns() % 1_000_000, 0);
        // The hold was lengthened to hold the deeper level, which ends before the ramp up.
        assert!(e.ramp_down + e.hold >= d.at + d.duration() - 1e-12);
        let mut sum = 0.0;
        let mut w = e.start_ns;
        let mut prev = e.at(w).0;
        let mut lowest: f64 = 1.0;
        while w < e.end_ns() + 10_000 {
            let (s, _, _) = e.at(w);
            sum += (1.0 - s) * 10e-6;
            assert!((s - prev).abs() < 1e-3, "a step in s at {w}: {prev} → {s}");
            lowest = lowest.min(s);
            prev = s;
            w += 10_000;
        }
        assert!((lowest - 0.6).abs() < 1e-12, "{lowest}");
        assert!((sum - e.lag_s()).abs() < 1e-5, "{sum} vs {}", e.lag_s());
        // The lag each instant reports is the integral so far, and ṡ the derivative of s.
        let mut integral = 0.0;
        let mut w = e.start_ns;
        for k in 1..1500u64 {
            let w1 = e.start_ns + k * 1_000_000;
            let (s0, ds, lag) = e.at(w);
            let (s1, _, _) = e.at(w + 1000);
            assert!(((s1 - s0) / 1e-6 - ds).abs() < 1e-3, "ṡ at {k} ms");
            assert!(
                (lag - integral).abs() < 1e-6,
                "lag at {k} ms: {lag} vs {integral}"
            );
            // Simpson's rule over the next millisecond.
            let mid = (w + w1) / 2;
            integral += (6.0 - e.at(w).0 - 4.0 * e.at(mid).0 - e.at(w1).0) / 6.0 * 1e-3;
            w = w1;
        }
    }

    #[test]
    fn wall_time_inverts_plan_time() {
        let plain = SlowDown::quantized(2_000_000_000, 0.6, 0.2, 0.4, 0.2, 1_000_000);
        // Slow and deepened: s down to 0.12, where a fixed-point iteration needs 100 steps.
        let deep = SlowDown::quantized(2_000_000_000, 0.3, 0.15, 0.6, 0.2, 1_000_000)
            .deepened(
                Deeper {
                    at: 0.25,
                    s_min: 0.12,
                    ramp_down: 0.1,
                    hold: 0.2,
                    ramp_up: 0.1,
                },
                1_000_000,
            )
            .unwrap();
        for e in [plain, deep] {
            let p = SpeedProfile {
                lag_done_ns: 3_000_000,
                event: Some(e),
            };
            // Every 0.5 ms from before the event to after it, and a fractional ns off it.
            for k in 0..8000u64 {
                let w = 1_500_000_000 + k * 500_000;
                let tau = p.plan_time(w);
                let back = p.wall_time(tau);
                assert!((back - w as f64).abs() < 1.0, "at {w}: {back}");
                let shifted = p.wall_time(tau + 0.25);
                assert!(
                    shifted > back && shifted - back < 0.25 / 0.12 + 1.0,
                    "at {w}"
                );
            }
        }
    }
}
