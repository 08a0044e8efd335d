//! Taking the inputs: a joint state and a lookahead checked field by field (version, `len`,
//! sequence and time, values), rejections recorded, the robot's contract checked.

use super::*;

impl GuardCycle {
    /// Counts the contract breaches an accepted joint state shows, against the one before
    /// it from the same robot (`last`: its `seq` and time) and what the guard published.
    pub(super) fn check_joint_state(&mut self, js: &JointState, last: Option<(u64, u64)>) {
        if let (Some((seq, t_ns)), Some((_, dt, _))) = (last, self.guard.horizon())
            && dt > 0
        {
            let ticks = (js.t_ns.saturating_sub(t_ns) + dt / 2) / dt;
            self.breaches.skipped_ticks += ticks.saturating_sub(js.seq.saturating_sub(seq));
        }
        let dt = self.published_dt_ns;
        if dt == 0 {
            return;
        }
        let slot = usize::try_from((js.t_ns / dt) % STREAM_KEPT as u64).unwrap_or(0);
        if let Some(Some(p)) = self.published.get(slot)
            && p.t_ns == js.t_ns
            && p.q
                .iter()
                .zip(&js.q)
                .any(|(a, b)| (a - b).abs() > OFF_STREAM_TOL)
        {
            self.breaches.off_stream_ticks += 1;
        }
    }

    /// Counts a lookahead (`len` ≥ 2 samples from `t0_ns`, `dt_ns` apart, on the plan clock)
    /// that is off the robot's clock (the robot's, from a joint state of this cycle): it ends
    /// more than a tick before the robot's tick (a plan's last lookahead ends at it, or
    /// within a tick of it under a lag of a fraction of a tick), or its sample 0
    /// moved on from the last lookahead's (`last_t0_ns`) to more than [`OFF_CLOCK_TICKS`]
    /// ticks past the robot's next tick.
    pub(super) fn check_lookahead_clock(
        &mut self,
        la: (u64, u64, usize),
        last_t0_ns: Option<u64>,
        now_ns: u64,
    ) {
        let (t0_ns, dt_ns, len) = la;
        // Judged against a joint state of this cycle only: the robot's clock is then known
        // (after a refused one it is a tick or more behind the lookahead).
        if self.js.cycle != self.cycle || dt_ns == 0 || len < 2 {
            return;
        }
        let moved = last_t0_ns.is_some_and(|t| t0_ns > t);
        let lag = u64::try_from(self.guard.lag_ns(now_ns)).unwrap_or(0);
        let first = t0_ns.saturating_add(lag);
        let last = first.saturating_add(dt_ns.saturating_mul(len as u64 - 1));
        let next = self.robot_now_ns.saturating_add(dt_ns);
        let ahead = first > next.saturating_add(OFF_CLOCK_TICKS.saturating_mul(dt_ns));
        // A plan's last lookahead ends at the robot's tick, or within a tick before it
        // when the lag is not a whole number of ticks.
        let ended = last.saturating_add(dt_ns) < self.robot_now_ns;
        if (moved && ahead) || ended {
            self.breaches.off_clock_lookaheads += 1;
        }
    }

    /// Keeps the first samples of the `Corrected` just written, for the robot's next ticks.
    pub(super) fn keep_published(&mut self, c: &Corrected) {
        if c.dt_ns == 0 {
            return;
        }
        if c.dt_ns != self.published_dt_ns {
            self.published = [None; STREAM_KEPT];
            self.published_dt_ns = c.dt_ns;
        }
        let n = (c.len as usize).min(STREAM_SAMPLES);
        for (i, q) in c.q.iter().take(n).enumerate() {
            let t_ns = c.t0_ns.saturating_add(c.dt_ns.saturating_mul(i as u64));
            let slot = usize::try_from((t_ns / c.dt_ns) % STREAM_KEPT as u64).unwrap_or(0);
            if let Some(p) = self.published.get_mut(slot) {
                *p = Some(Published { t_ns, q: *q });
            }
        }
    }

    pub(super) fn reject(&mut self, source: Source, seq: u64, fault: InputFault) {
        self.rejections.push(Rejection {
            cycle: self.cycle,
            source,
            seq,
            fault,
        });
        self.rejected += 1;
    }

    pub(super) fn take_joint_state(
        &mut self,
        js: &JointState,
        publisher: u128,
    ) -> Result<(), Refusal> {
        version(js.version)?;
        let v = self
            .js
            .check(&self.cfg, self.cycle, publisher, js.seq, js.t_ns, "t_ns");
        verdict(v)?;
        check_joints(self.guard.chain().limits(), 0, &js.q, &js.dq, &js.ddq)?;
        if self.js.publisher.is_some_and(|p| p != publisher) {
            // A new robot: it executes nothing of what the old one was given (its horizon,
            // corrections and lag are dropped; its own first lookahead starts afresh).
            self.guard.reset();
            // Its clock is its own: the guard's follows it from its first joint state.
            self.clock_ns = 0;
            self.adopt_pending = true;
            self.adopt_waited = 0;
            self.robot_resets += 1;
            // What the guard published was for the old robot.
            self.published = [None; STREAM_KEPT];
        }
        if self.js.cycle == 0 {
            // The first robot: the guard's clock is its from now on.
            self.clock_ns = 0;
        }
        let last = (self.js.cycle > 0 && self.js.publisher == Some(publisher))
            .then_some((self.js.seq, self.js.t_ns));
        self.check_joint_state(js, last);
        self.js.accept(publisher, js.seq, js.t_ns, self.cycle);
        self.robot_now_ns = js.t_ns;
        self.robot_q = js.q;
        self.robot_dq = js.dq;
        self.robot_ddq = js.ddq;
        Ok(())
    }

    pub(super) fn take_lookahead(
        &mut self,
        la: &Lookahead,
        publisher: u128,
        now_ns: u64,
        budget: &dyn Budget,
    ) -> Result<(), Refusal> {
        version(la.version)?;
        let len = la.len as usize;
        if len > H {
            return Err(InputFault::Length {
                len: u64::from(la.len),
                capacity: H,
            }
            .into());
        }
        // The planner's account of what changed is about its own previous message: only
        // for the publisher whose lookahead was taken last.
        let same_publisher = self.la.publisher == Some(publisher);
        let v = self
            .la
            .check(&self.cfg, self.cycle, publisher, la.seq, la.t0_ns, "t0_ns");
        verdict(v)?;
        let (Some(q), Some(dq), Some(ddq)) = (la.q.get(..len), la.dq.get(..len), la.ddq.get(..len))
        else {
            return Err(InputFault::TooShort(len).into());
        };
        if len == 1 {
            let (t0_ns, dt_ns, n) = self.fill_hold(la)?;
            let (Some(q), Some(dq), Some(ddq)) = (
                self.hold.0.get(..n),
                self.hold.1.get(..n),
                self.hold.2.get(..n),
            ) else {
                return Err(InputFault::TooShort(len).into());
            };
            let view = LookaheadRef {
                t0_ns,
                dt_ns,
                q,
                dq,
                ddq,
                revision: None,
            };
            self.guard.ingest(&view, now_ns)?;
        } else {
            let view = LookaheadRef {
                t0_ns: la.t0_ns,
                dt_ns: la.dt_ns,
                q,
                dq,
                ddq,
                revision: (same_publisher && la.revision != 0).then_some(Revision {
                    number: la.revision,
                    changed_from: la.changed_from,
                }),
            };
            let budget = if self.cfg.split_replans {
                budget
            } else {
                &Unbounded
            };
            if self.guard.ingest_within(&view, now_ns, budget)?.postponed > 0 {
                self.partial_ingests += 1;
            }
            let last_t0 = (same_publisher && self.la.cycle > 0).then_some(self.la.t_ns);
            self.check_lookahead_clock((la.t0_ns, la.dt_ns, len), last_t0, now_ns);
        }
        self.la.accept(publisher, la.seq, la.t0_ns, self.cycle);
        Ok(())
    }

    /// A one-sample lookahead is a hold: fills `self.hold` with the sample repeated on its
    /// step (the guard's cycle when `dt_ns` is 0) until past the commit window and
    /// `stale_cycles` more cycles; returns the hold's first time, step and samples.
    pub(super) fn fill_hold(&mut self, la: &Lookahead) -> Result<(u64, u64, usize), InputFault> {
        let (Some(q), Some(dq), Some(ddq)) = (la.q.first(), la.dq.first(), la.ddq.first()) else {
            return Err(InputFault::TooShort(0));
        };
        check_joints(self.guard.chain().limits(), 0, q, dq, ddq)?;
        for (field, v) in [("dq", dq), ("ddq", ddq)] {
            if let Some(joint) = v.iter().position(|x| *x != 0.0) {
                return Err(InputFault::NotAHold { field, joint });
            }
        }
        let dt = if la.dt_ns > 0 {
            la.dt_ns
        } else {
            self.cfg.cycle_ns.max(1)
        };
        let reach = self
            .guard
            .options()
            .commit_ns
            .saturating_add(self.cfg.stale_cycles.saturating_mul(self.cfg.cycle_ns));
        let n = usize::try_from(reach / dt + 2).unwrap_or(H).clamp(2, H);
        self.hold.0.iter_mut().take(n).for_each(|v| *v = *q);
        self.hold.1.iter_mut().take(n).for_each(|v| *v = [0.0; DOF]);
        self.hold.2.iter_mut().take(n).for_each(|v| *v = [0.0; DOF]);
        Ok((la.t0_ns, dt, n))
    }

    pub(super) fn stale(&self, track: &Track, ages: bool) -> bool {
        track.cycle == 0 || (ages && self.cycle - track.cycle >= self.cfg.stale_cycles)
    }
}
