//! The output: the corrected plan on the robot's wall-time grid, time-scaled where a
//! slow-down runs (copies elsewhere).

use super::*;

impl OnlineGuard {
    /// Absolute index of the first plan sample of the output: the horizon's first, or an
    /// earlier one still cached when the robot's own plan position at the guard's last
    /// cycle lies before it (a planner that follows the lag a few cycles late starts its
    /// lookahead too far on; the output must still cover the robot's next tick).
    fn out_first(&self) -> i64 {
        let mut a = self.base;
        if self.dt_ns == 0 || self.now_ns == 0 {
            return a;
        }
        let tau = self.speed.plan_time(self.now_ns) - self.epoch_ns as f64;
        let want = (tau / self.dt_ns as f64).floor() as i64;
        while a > want
            && a > 0
            && self.ring.holds(idx(a - 1), a - 1)
            && self.base + self.len as i64 - (a - 1) <= SLOTS as i64
        {
            a -= 1;
        }
        a
    }

    /// Wall time of the first output sample (ns): the first time on the horizon's grid at
    /// which the robot reaches the output's first plan sample, given the speed profile
    /// (equal to the plan's own time until a slow-down has added lag).
    pub fn output_t0_ns(&self) -> u64 {
        let t0p = self.t_abs(self.out_first());
        if self.dt_ns == 0 {
            return t0p;
        }
        let w = self.speed.wall_time(t0p as f64) - t0p as f64;
        let steps = (w / self.dt_ns as f64 - 1e-6).ceil().max(0.0) as u64;
        t0p.saturating_add(steps.saturating_mul(self.dt_ns))
    }

    /// Writes the corrected horizon as the robot is to execute it into `q`, `dq`, `ddq`
    /// (rad, rad/s, rad/s²) and `flags` ([`flags`] bits): sample `j` is for wall time
    /// [`OnlineGuard::output_t0_ns`]` + j·dt`, the corrected plan at the plan time the
    /// speed profile maps it to (time-scaled during a slow-down), from the robot's plan
    /// position at the last cycle when it is still cached, else from the horizon's first
    /// sample. As many samples as fit (at most the plan samples held); returns how many
    /// were written.
    pub fn write_output(
        &self,
        q: &mut [Joints],
        dq: &mut [Joints],
        ddq: &mut [Joints],
        flags: &mut [u8],
    ) -> usize {
        match self.mapped.try_borrow_mut() {
            Ok(mut memo) => self.write_mapped(true, q, dq, ddq, Some(flags), Some(&mut memo)),
            Err(_) => self.write_mapped(true, q, dq, ddq, Some(flags), None),
        }
    }

    /// [`OnlineGuard::write_output`] computed afresh, without the memo of time-scaled
    /// samples it reuses from earlier cycles: the same bit for bit (for checking that).
    pub fn write_output_fresh(
        &self,
        q: &mut [Joints],
        dq: &mut [Joints],
        ddq: &mut [Joints],
        flags: &mut [u8],
    ) -> usize {
        self.write_mapped(true, q, dq, ddq, Some(flags), None)
    }

    /// The plan's positions (rad) at wall time `t_ns` (ns), interpolated between the
    /// horizon's input samples (the plan as received); `None` outside the horizon.
    pub fn input_at(&self, t_ns: u64) -> Option<Joints> {
        self.input_state_at(t_ns).map(|s| s[0])
    }

    /// The plan's state at wall time `t_ns` (ns): positions, velocities and accelerations
    /// (rad, rad/s, rad/s², with respect to plan time: the same as wall time unless a
    /// slow-down is in progress), interpolated between the horizon's input samples (quintic
    /// Hermite); `None` outside the horizon.
    pub fn input_state_at(&self, t_ns: u64) -> Option<[Joints; 3]> {
        if self.len == 0 || self.dt_ns == 0 {
            return None;
        }
        let tau = self.speed.plan_time(t_ns) - self.t_ns(0) as f64;
        if tau < 0.0 {
            return None;
        }
        let x = tau / self.dt_ns as f64;
        let i = x.floor() as usize;
        let s = x - i as f64;
        if i >= self.len {
            return None;
        }
        let r = &self.ring;
        let a = self.k(i);
        if i + 1 >= self.len || s == 0.0 {
            return Some([r.in_q[a], r.in_dq[a], r.in_ddq[a]]);
        }
        let b = self.k(i + 1);
        Some(crate::trajectory::hermite5_joints(
            &[r.in_q[a], r.in_dq[a], r.in_ddq[a]],
            &[r.in_q[b], r.in_dq[b], r.in_ddq[b]],
            self.dt_ns as f64 * 1e-9,
            s,
        ))
    }

    /// Writes the horizon's *input* (the plan as received, without the guard's offset, but
    /// on the robot's wall-time grid like [`OnlineGuard::write_output`]) into `q`, `dq`,
    /// `ddq` (rad, rad/s, rad/s²); returns how many samples were written. For passing the
    /// plan through when the guard cannot vouch for it.
    pub fn write_input(&self, q: &mut [Joints], dq: &mut [Joints], ddq: &mut [Joints]) -> usize {
        self.write_mapped(false, q, dq, ddq, None, None)
    }

    pub(super) fn write_mapped(
        &self,
        output: bool,
        q: &mut [Joints],
        dq: &mut [Joints],
        ddq: &mut [Joints],
        mut flags: Option<&mut [u8]>,
        mut memo: Option<&mut MappedMemo>,
    ) -> usize {
        if self.len == 0 || self.dt_ns == 0 {
            return 0;
        }
        let r = &self.ring;
        let (sq, sdq, sddq) = if output {
            (&r.out_q, &r.out_dq, &r.out_ddq)
        } else {
            (&r.in_q, &r.in_dq, &r.in_ddq)
        };
        let safety = self.model.opts.guard.reorient.safety;
        let any_slowed = !self.slow.slowed.is_empty();
        // Sample `i` of the output's plan samples is absolute `first + i`, `count` in all.
        let first = self.out_first();
        let count = (self.base + self.len as i64 - first).max(0) as usize;
        let slot = |i: usize| idx(first + i as i64);
        let flag = |i: usize| -> u8 {
            let k = slot(i);
            let abs = first + i as i64;
            (if self.ring.modified[k] && output {
                flags::MODIFIED
            } else {
                0
            }) | if output
                && self.ring.margin[k] > -safety
                && !self.is_dirty(abs)
                && !(any_slowed && self.slow.slowed.covers(abs))
            {
                flags::UNSAFE
            } else {
                0
            }
        };
        let t0p = self.t_abs(first);
        let w0 = self.output_t0_ns();

        let cap = q.len().min(dq.len()).min(ddq.len()).min(CAPACITY);
        let w_end = w0.saturating_add((cap as u64).saturating_mul(self.dt_ns));
        let steady = self
            .speed
            .event
            .is_none_or(|e| e.end_ns() <= w0 || e.start_ns >= w_end);
        if steady {
            // A whole number of steps behind the plan: copies.
            let lag = self.speed.steady_lag_ns(w0);
            let skip = (w0.saturating_sub(lag).saturating_sub(t0p) / self.dt_ns) as usize;
            let n = count.saturating_sub(skip);
            let k0 = slot(skip.min(count));
            let n = copy_ring(sq, k0, n, q)
                .min(copy_ring(sdq, k0, n, dq))
                .min(copy_ring(sddq, k0, n, ddq));
            if let Some(f) = flags.as_deref_mut() {
                for (j, f) in f.iter_mut().take(n).enumerate() {
                    *f = flag(skip + j);
                }
            }
            return n;
        }
        let dt = self.dt_ns as f64 * 1e-9;
        let mut n = 0;
        // Consecutive outputs mostly fall between the same or the next plan samples: a
        // sample's flag is computed once.
        let mut known = [(usize::MAX, 0u8); 2];
        let mut flag_once = |i: usize| -> u8 {
            if let Some(&(_, f)) = known.iter().find(|(k, _)| *k == i) {
                return f;
            }
            let f = flag(i);
            // Replaces the entry of the earlier sample (or an empty one).
            let old = usize::from(known[1].0.wrapping_add(1) < known[0].0.wrapping_add(1));
            if let Some(e) = known.get_mut(old) {
                *e = (i, f);
            }
            f
        };
        if let Some(m) = memo.as_deref_mut() {
            m.keep_if_made_with(&self.speed, self.epoch_ns, self.dt_ns);
        }
        let end = first + count as i64;
        for j in 0..cap {
            let w = w0.saturating_add((j as u64).saturating_mul(self.dt_ns));
            let (Some(oq), Some(odq), Some(oddq)) = (q.get_mut(j), dq.get_mut(j), ddq.get_mut(j))
            else {
                break;
            };
            let hit = memo
                .as_deref()
                .and_then(|m| m.get(w, &self.ring, first, end));
            let (a, sp) = if let Some((a, sp, v)) = hit {
                [*oq, *odq, *oddq] = *v;
                (a, sp)
            } else {
                let (sp, ds, tau) = self.speed.state(w);
                // The plan sample on the time grid, from the grid's epoch (not from the
                // output's first sample, which moves every cycle), so that what the memo
                // kept is what this computes again.
                let x = (tau - self.epoch_ns as f64) / self.dt_ns as f64;
                let clamped = x.is_nan() || x < first as f64;
                let x = if clamped { first as f64 } else { x };
                let a = x.floor() as i64;
                if a >= end {
                    break;
                }
                let f = x - a as f64;
                let interp = f >= 1e-9 && a + 1 < end;
                let (ka, kb) = (idx(a), idx(a + 1));
                let pa = [sq[ka], sdq[ka], sddq[ka]];
                let [pq, pdq, pddq] = if interp {
                    hermite5_joints(&pa, &[sq[kb], sdq[kb], sddq[kb]], dt, f)
                } else {
                    pa
                };
                *oq = pq;
                *odq = std::array::from_fn(|m| pdq[m] * sp);
                *oddq = std::array::from_fn(|m| pddq[m] * sp * sp + pdq[m] * ds);
                // Kept unless it depends on where the output starts or ends: before the
                // first sample, or past the last one it would interpolate to.
                if let Some(m) = memo.as_deref_mut()
                    && !clamped
                    && (interp || f < 1e-9)
                {
                    m.put(w, &self.ring, a, interp, sp, [*oq, *odq, *oddq]);
                }
                (a, sp)
            };
            let i = (a - first) as usize;
            if let Some(fl) = flags.as_deref_mut().and_then(|fl| fl.get_mut(j)) {
                let slowed = if sp < 1.0 && output {
                    flags::MODIFIED
                } else {
                    0
                };
                let this = flag_once(i);
                *fl = this | flag_once((i + 1).min(count - 1)) | slowed;
            }
            n += 1;
        }
        n
    }
}

/// The time-scaled output samples the last cycles wrote, by wall time (during a slow-down
/// every output sample is an interpolation and a scaling: about half of a replanning
/// cycle). Entry `e` is wall tick `w / dt mod SLOTS`: its wall time (`u64::MAX`: empty), the
/// plan sample `a` it starts from and whether it interpolates to `a + 1`, those samples'
/// write counts ([`Ring::touched`]) and its speed factor and values. It is reused only
/// while the speed profile, the time grid and both samples' outputs are what it was made
/// from, so it is the same bit for bit as computing it again
/// ([`OnlineGuard::write_output_fresh`]).
#[derive(Debug)]
pub(super) struct MappedMemo {
    speed: SpeedProfile,
    epoch_ns: u64,
    dt_ns: u64,
    entries: Vec<Mapped>,
}

/// One output sample of [`MappedMemo`] (one struct, so that checking it reads one place).
#[derive(Debug, Clone, Copy)]
struct Mapped {
    w: u64,
    a: i64,
    interp: bool,
    touched: [u64; 2],
    sp: f64,
    out: [Joints; 3],
}

impl MappedMemo {
    /// An empty memo; every buffer is allocated here.
    pub(super) fn new() -> Self {
        let empty = Mapped {
            w: u64::MAX,
            a: 0,
            interp: false,
            touched: [0; 2],
            sp: 1.0,
            out: [[0.0; DOF]; 3],
        };
        Self {
            speed: SpeedProfile::default(),
            epoch_ns: 0,
            dt_ns: 0,
            entries: vec![empty; SLOTS],
        }
    }

    /// Forgets every entry unless it was made with this speed profile and time grid.
    fn keep_if_made_with(&mut self, speed: &SpeedProfile, epoch_ns: u64, dt_ns: u64) {
        if self.speed != *speed || self.epoch_ns != epoch_ns || self.dt_ns != dt_ns {
            self.entries.iter_mut().for_each(|e| e.w = u64::MAX);
            (self.speed, self.epoch_ns, self.dt_ns) = (*speed, epoch_ns, dt_ns);
        }
    }

    fn entry(&self, w: u64) -> usize {
        ((w / self.dt_ns.max(1)) % SLOTS as u64) as usize
    }

    /// The entry for wall time `w` if the ring still holds what it was made from, with
    /// plan samples `first..end` (absolute) in the output: `(a, sp, values)`.
    fn get(&self, w: u64, ring: &Ring, first: i64, end: i64) -> Option<(i64, f64, &[Joints; 3])> {
        let e = self.entries.get(self.entry(w))?;
        if e.w != w {
            return None;
        }
        let same = |abs: i64, t: u64| {
            let k = idx(abs);
            ring.holds(k, abs) && ring.touched.get(k) == Some(&t)
        };
        let a = e.a;
        let ok = a >= first
            && a < end
            && same(a, e.touched[0])
            && (!e.interp || (a + 1 < end && same(a + 1, e.touched[1])));
        ok.then_some((a, e.sp, &e.out))
    }

    fn put(&mut self, w: u64, ring: &Ring, a: i64, interp: bool, sp: f64, out: [Joints; 3]) {
        let t = |abs: i64| ring.touched.get(idx(abs)).copied().unwrap_or(0);
        let touched = [t(a), if interp { t(a + 1) } else { 0 }];
        let k = self.entry(w);
        if let Some(e) = self.entries.get_mut(k) {
            *e = Mapped {
                w,
                a,
                interp,
                touched,
                sp,
                out,
            };
        }
    }
}
