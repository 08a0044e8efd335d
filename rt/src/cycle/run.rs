//! One cycle: the inputs taken, the guard's ingest and step within the budget, the output
//! and the status written.

use super::*;

impl GuardCycle {
    /// Runs one cycle on `input`, writing `corrected` (when the outcome says so) and
    /// `status` completely. The guard's "now" — the commit window, the robot's plan
    /// position, the lag — is the robot's clock: the time of its newest accepted joint
    /// state (its last tick), carried on by a cycle per cycle only once the robot has been
    /// silent for `stale_cycles`; the sidecar's `now_ns` counts only before the first joint
    /// state.
    pub fn run(
        &mut self,
        input: CycleInput<'_>,
        corrected: &mut Corrected,
        status: &mut Status,
    ) -> CycleOutcome {
        // The cycle's budget, less what writing the output has recently cost (it comes last).
        // ... and less what a grasp swapped in ahead of it took (the same cycle's time).
        let budget = Deadline {
            start: std::time::Instant::now(),
            budget_ns: i64::try_from(self.cfg.budget_ns)
                .unwrap_or(i64::MAX)
                .saturating_sub(self.output_cost.0)
                .saturating_sub(std::mem::take(&mut self.swap_ns)),
        };
        let unbounded = self.cfg.budget_ns == 0;
        let budget: &dyn Budget = if unbounded { &Unbounded } else { &budget };
        self.cycle += 1;
        let mut bad = false;
        if let Some((js, publisher)) = input.joint_state
            && let Err(r) = self.take_joint_state(js, publisher)
        {
            if r.record {
                self.reject(Source::JointState, js.seq, r.fault);
            }
            bad = true;
        }
        let now = self.clock(input.now_ns);
        if let Some((la, publisher)) = input.lookahead
            && let Err(r) = self.take_lookahead(la, publisher, now, budget)
        {
            if r.record {
                self.reject(Source::Lookahead, la.seq, r.fault);
            }
            bad = true;
        }
        let waiting = self.adopt(input.executing);
        let reaches = self.guard.reaches_past_commit(now);
        let stale =
            self.stale(&self.js, true) || self.stale(&self.la, self.cfg.lookahead_ages) || !reaches;
        let mut report = None;
        let mut written = false;
        corrected.version = VERSION;
        corrected._pad = 0;
        corrected.source_seq = self.la.seq;
        // The guard keeps its word: whatever this cycle's input, the horizon it holds (the
        // last accepted plan with its corrections) goes on being checked, corrected and
        // published; nothing inside the commit window changes. After a bad or stale input
        // its samples are flagged HELD.
        // A starting guard waiting for what the robot executes publishes nothing yet.
        if let Some((_, dt, _)) = self.guard.horizon().filter(|_| !waiting) {
            // Before the first joint state no robot executes anything: the guard only
            // predicts (it corrects from the first cycle a robot is there).
            if self.js.cycle > 0 {
                let r = self.guard.step_within(now, budget);
                if let Some(c) = r.last_correction {
                    self.corrections.push(c);
                }
                report = Some(r);
            }
            let out_start = budget.left_ns();
            let n = self.guard.write_output(
                &mut corrected.q,
                &mut corrected.dq,
                &mut corrected.ddq,
                &mut corrected.flags,
            );
            if bad || stale {
                for f in corrected.flags.iter_mut().take(n) {
                    *f |= flags::HELD;
                }
            }
            // Samples past `len` are zero.
            for ((q, dq), ddq) in corrected
                .q
                .iter_mut()
                .zip(corrected.dq.iter_mut())
                .zip(corrected.ddq.iter_mut())
                .skip(n)
            {
                *q = [0.0; DOF];
                *dq = [0.0; DOF];
                *ddq = [0.0; DOF];
            }
            corrected.flags.iter_mut().skip(n).for_each(|f| *f = 0);
            if !unbounded {
                self.output_cost
                    .record(out_start.saturating_sub(budget.left_ns()));
            }
            corrected.len = n as u32;
            // After the cycle's step: the output's first sample depends on its time.
            let t0 = self.guard.output_t0_ns();
            corrected.t0_ns = t0;
            corrected.lag_ns = self.guard.lag_ns(t0);
            corrected.dt_ns = dt;
            written = n > 0;
            if written {
                self.keep_published(corrected);
            }
        }
        let horizon_state = report.map(|r| match r.state {
            HorizonState::Ok => state::OK,
            HorizonState::Corrected => state::CORRECTED,
            HorizonState::Unresolved => state::UNRESOLVED,
        });
        let st = if bad {
            state::BAD_INPUT
        } else if stale {
            state::STALE_INPUT
        } else {
            horizon_state.unwrap_or(state::STALE_INPUT)
        };
        if written {
            self.corrected_seq += 1;
            corrected.seq = self.corrected_seq;
            corrected.state = st;
        }
        self.status_seq += 1;
        *status = Status {
            version: VERSION,
            state: st,
            seq: self.status_seq,
            cycle: self.cycle,
            t_ns: now,
            last_cycle_ns: self.last_cycle_ns,
            max_cycle_ns: self.max_cycle_ns,
            overruns: self.overruns,
            min_margin: report.map_or(f64::NAN, |r| r.worst_margin),
            first_violation_ns: report
                .and_then(|r| r.first_violation_ns)
                .map_or(-1, |t| i64::try_from(t).unwrap_or(i64::MAX)),
            corrections: self.guard.total_corrections(),
            rejected_inputs: self.rejected,
            lag_ns: self.guard.lag_ns(now),
            skipped_ticks: self.breaches.skipped_ticks,
            off_clock_lookaheads: self.breaches.off_clock_lookaheads,
            off_stream_ticks: self.breaches.off_stream_ticks,
            grasp_revision: self.guard.grasp_revision(),
            grasp_build_ns: self.grasp.build_ns(),
            grasp_refused: self.grasp.refused(),
            friction_estimates: self.grasp.estimates(),
        };
        CycleOutcome {
            state: st,
            corrected: written,
            report,
        }
    }
}
