//! What a Franka control box commands, cycle by cycle: the commands a robot loop sent, and
//! for each cycle it lost (a `Duration` of 2 ms or more, or a command it did not send because
//! it was late) the box's own substitute — the last command extrapolated at frozen
//! acceleration, `q₀ + (v + a·Δt)·Δt = 3q₀ − 3q₁ + q₂` on the backward differences
//! (libfranka's "Packet Handling": "keep acceleration constant and integrate"). The record a
//! loop keeps of what the robot executed, judged afterwards by backward differences and by
//! `slipguard analyze`.

use super::input::Joints;

/// The commanded joint positions at every cycle of the robot (rad), the lost ones as the
/// control box extrapolated them, with the robot's time of each (ns).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CommandedCycles {
    t_ns: Vec<u64>,
    q: Vec<Joints>,
    extrapolated: usize,
}

impl CommandedCycles {
    /// An empty record.
    pub fn new() -> Self {
        Self::default()
    }

    /// The box's substitute for the next cycle: `3q₀ − 3q₁ + q₂`, or the last command while
    /// there are fewer than three (none: zeros).
    fn extrapolation(&self) -> Joints {
        let n = self.q.len();
        match n {
            0 => [0.0; 7],
            1 | 2 => self.q[n - 1],
            _ => {
                let (a, b, c) = (&self.q[n - 1], &self.q[n - 2], &self.q[n - 3]);
                std::array::from_fn(|k| 3.0 * a[k] - 3.0 * b[k] + c[k])
            }
        }
    }

    /// Records the command `q` sent at the robot's time `t_ns`, `cycles` cycles of `dt_ns`
    /// after the last (1 on time; the `cycles − 1` in between were lost and extrapolated).
    pub fn sent(&mut self, t_ns: u64, q: &Joints, cycles: u64, dt_ns: u64) {
        if !self.q.is_empty() {
            for _ in 1..cycles {
                let x = self.extrapolation();
                let t = self.t_ns.last().copied().unwrap_or(0).saturating_add(dt_ns);
                self.t_ns.push(t);
                self.q.push(x);
                self.extrapolated += 1;
            }
        }
        self.t_ns.push(t_ns);
        self.q.push(*q);
    }

    /// The last command recorded was not sent after all (it was late): the box extrapolated
    /// that cycle. The first command cannot be taken back (the box holds its pose then).
    pub fn not_sent(&mut self) {
        if self.q.len() >= 2 {
            self.q.pop();
            let x = self.extrapolation();
            self.q.push(x);
            self.extrapolated += 1;
        }
    }

    /// The commanded positions, one row per cycle (rad).
    pub fn positions(&self) -> &[Joints] {
        &self.q
    }

    /// The robot's time of each row (ns).
    pub fn times_ns(&self) -> &[u64] {
        &self.t_ns
    }

    /// Rows that are the box's extrapolations.
    pub fn extrapolated(&self) -> usize {
        self.extrapolated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lost_cycle_of_a_constant_acceleration_is_the_next_sample_of_it() {
        // q = t² (a = 2 rad/s² per joint) at 1 ms: the box's substitute is the parabola's
        // next sample exactly, and so is an unsent command's replacement.
        let q = |i: u64| [(i as f64 * 1e-3).powi(2); 7];
        let mut c = CommandedCycles::new();
        for i in 0..4 {
            c.sent(i * 1_000_000, &q(i), 1, 1_000_000);
        }
        c.sent(6_000_000, &q(6), 3, 1_000_000);
        c.sent(7_000_000, &[9.0; 7], 1, 1_000_000);
        c.not_sent();
        assert_eq!(c.positions().len(), 8);
        assert_eq!(c.extrapolated(), 3);
        for (i, row) in c.positions().iter().enumerate() {
            assert!((row[0] - q(i as u64)[0]).abs() < 1e-15, "row {i}: {row:?}");
        }
        assert_eq!(c.times_ns()[4], 4_000_000);
    }
}
