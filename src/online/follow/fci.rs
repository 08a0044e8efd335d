//! What the Franka Control Interface does with setpoints it did not receive: the lost ticks
//! it bridges and the extrapolation it checks the next setpoint against.

use super::*;

/// The most ticks in a row the control box extrapolates: at the 20th lost command in a row
/// it stops the motion (`communication_constraints_violation`, libfranka's
/// `docs/overview.rst`), so a longer gap ends no motion that goes on.
pub const MAX_LOST_TICKS: u64 = 19;

/// The commanded positions as a Franka control box differences them: the last command and
/// its first and second backward differences over one tick (libfranka's FCI; franka-sim's
/// `limits/differencing.py` does the same). A command is judged by the three differences it
/// makes with this history (velocity, acceleration, jerk against the joint limits), and a
/// lost one is replaced by extrapolating the history at frozen acceleration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct FciHistory {
    /// The last command (rad).
    pub(super) q: Joints,
    /// Its first backward difference (rad/s).
    pub(super) v: Joints,
    /// Its second backward difference (rad/s²).
    pub(super) a: Joints,
    /// Whether there is a history (a first command has been recorded).
    pub(super) seeded: bool,
}

impl FciHistory {
    /// Records the command `s[0]` executed one tick (`dt_ns`) after the last. The first
    /// command seeds the differences from the state's own velocity and acceleration (zero
    /// for a robot at rest, where a libfranka motion starts).
    pub(super) fn advance(&mut self, s: &[Joints; 3], dt_ns: u64) {
        let h = dt_ns as f64 * 1e-9;
        let [q, dq, ddq] = s;
        let seeded = self.seeded;
        let hist = self.q.iter_mut().zip(&mut self.v).zip(&mut self.a);
        for (((hq, hv), ha), ((q, dq), ddq)) in hist.zip(q.iter().zip(dq).zip(ddq)) {
            if seeded {
                let v = (q - *hq) / h;
                *ha = (v - *hv) / h;
                *hv = v;
            } else {
                // The backward difference of a smooth motion is its velocity half a tick ago.
                *hv = dq - 0.5 * h * ddq;
                *ha = *ddq;
            }
            *hq = *q;
        }
        self.seeded = true;
    }

    /// The command the control box substitutes for a lost one after `last` (the state one
    /// tick of `h` s earlier): velocity advanced by the frozen acceleration, then position by
    /// the velocity (`v += a·h; q += v·h`), recorded as the history. Returned as a state
    /// (the quadratic's velocity at the sample, and its acceleration).
    pub(super) fn extrapolate(&mut self, last: &[Joints; 3], h: f64) -> [Joints; 3] {
        if !self.seeded {
            self.advance(last, (h * 1e9) as u64);
        }
        let hist = self.q.iter_mut().zip(&mut self.v).zip(&self.a);
        for ((hq, hv), ha) in hist {
            *hv += ha * h;
            *hq += *hv * h;
        }
        self.state(h)
    }

    /// The state of the quadratic through the last three commands, at the last (ticks of
    /// `h` s): position, the velocity `v + a·h/2` and the acceleration `a` of the
    /// differences. A jerk-limited move from it samples to commands whose third differences
    /// (with these three) stay within its jerk limit: the path is that quadratic over the
    /// last two ticks, then the move.
    pub(super) fn state(&self, h: f64) -> [Joints; 3] {
        [
            self.q,
            std::array::from_fn(|k| self.v[k] + 0.5 * h * self.a[k]),
            self.a,
        ]
    }

    /// Whether the last three commands are a path to the state `s` (at the last command)
    /// whose jerk stays within `f`'s limits: per joint, the constant jerks `j₂` over the
    /// last tick and `j₁` over the one before it that make the path through the three
    /// commands end in `s` (`j₂ = 6(v − ṡ + s̈·h/2)/h²`, `j₁ = 6(s̈ − a)/h − 5·j₂`, with the
    /// differences `v`, `a`) are within the jerk limit. A move from `s` whose jerk is
    /// within the limit then keeps the box's third differences within it too (each is a
    /// weighted mean of the path's jerk). Sufficient, not necessary: other jerk profiles
    /// may reach `s`.
    pub(super) fn leads_to(&self, s: &[Joints; 3], f: &Follower) -> bool {
        let h = f.dt_ns as f64 * 1e-9;
        (0..DOF).all(|k| {
            let j2 = 6.0 * (self.v[k] - s[1][k] + 0.5 * h * s[2][k]) / (h * h);
            let j1 = 6.0 * (s[2][k] - self.a[k]) / h - 5.0 * j2;
            let lim = f.j[k] * (1.0 + 1e-6) + 1e-6;
            j1.abs() <= lim && j2.abs() <= lim
        })
    }

    /// Whether the command `q` one tick after the history passes the control box's checks:
    /// per joint, the first, second and third backward differences within `f`'s velocity,
    /// acceleration and jerk limits (to rounding).
    pub(super) fn accepts(&self, q: &Joints, f: &Follower) -> bool {
        if !self.seeded {
            return true;
        }
        let h = f.dt_ns as f64 * 1e-9;
        let within = |x: f64, lim: f64| x.abs() <= lim * (1.0 + 1e-6) + 1e-9;
        (0..DOF).all(|k| {
            let v = (q[k] - self.q[k]) / h;
            let a = (v - self.v[k]) / h;
            let j = (a - self.a[k]) / h;
            within(v, f.v[k]) && within(a, f.a[k]) && within(j, f.j[k])
        })
    }
}
