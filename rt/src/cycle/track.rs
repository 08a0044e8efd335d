//! Sequence and time per service: the publisher followed, jumps forward confirmed or taken
//! for glitches, and the verdict on each message.

use super::*;

/// The sequence and time of the messages followed on one service.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Track {
    pub(super) publisher: Option<u128>,
    pub(super) seq: u64,
    pub(super) t_ns: u64,
    /// Cycle of the last accepted message (0 = never).
    pub(super) cycle: u64,
    /// A forward jump being confirmed: the newest message continuing from it, and how many.
    pub(super) jump: Option<Jump>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Jump {
    pub(super) seq: u64,
    pub(super) t_ns: u64,
    pub(super) count: u64,
}

/// What the track makes of a message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Verdict {
    /// Take it (a new publisher, the next one of the followed, or a confirmed jump).
    Take,
    /// Reject it, and record the rejection (`true`) or not (a jump still being confirmed:
    /// it was reported when it began).
    Reject(InputFault, bool),
}

impl Track {
    /// Checks a message from `publisher` at `cycle`: a new publisher is followed when none
    /// is, or when the followed one has been silent for `stale_cycles`; the followed one's
    /// `seq` and time must increase, by no more than the allowances. A forward jump is
    /// reported once and followed once `jump_confirm` messages in a row have continued from
    /// it; a message that continues from before the jump drops it (a glitch). `time_field`
    /// names the time in the report.
    pub(super) fn check(
        &mut self,
        cfg: &CycleConfig,
        cycle: u64,
        publisher: u128,
        seq: u64,
        t_ns: u64,
        time_field: &'static str,
    ) -> Verdict {
        match self.publisher {
            None => return Verdict::Take,
            Some(p) if p != publisher => {
                return if cycle.saturating_sub(self.cycle) >= cfg.stale_cycles {
                    Verdict::Take
                } else {
                    Verdict::Reject(InputFault::Publisher, true)
                };
            }
            Some(_) => {}
        }
        if seq <= self.seq {
            let f = InputFault::Sequence {
                last: self.seq,
                found: seq,
            };
            return Verdict::Reject(f, true);
        }
        if t_ns < self.t_ns {
            let f = InputFault::Time {
                last: self.t_ns,
                found: t_ns,
            };
            return Verdict::Reject(f, true);
        }
        let since = cycle.saturating_sub(self.cycle);
        let seq_ok =
            |from: u64| seq.saturating_sub(from) <= cfg.max_seq_jump.saturating_add(2 * since);
        let t_ok = |from: u64| {
            t_ns.saturating_sub(from)
                <= cfg
                    .max_time_jump_ns
                    .saturating_add(since.saturating_mul(2 * cfg.cycle_ns))
        };
        if seq_ok(self.seq) && t_ok(self.t_ns) {
            self.jump = None;
            return Verdict::Take;
        }
        // Continues from a jump seen before: the publisher's counter or clock really moved
        // once it has done so `jump_confirm` times.
        if let Some(j) = self.jump
            && seq > j.seq
            && t_ns >= j.t_ns
            && seq_ok(j.seq)
            && t_ok(j.t_ns)
        {
            let count = j.count + 1;
            if count >= cfg.jump_confirm {
                self.jump = None;
                return Verdict::Take;
            }
            self.jump = Some(Jump { seq, t_ns, count });
            let f = InputFault::Jump {
                field: if seq_ok(self.seq) { time_field } else { "seq" },
                last: if seq_ok(self.seq) {
                    self.t_ns
                } else {
                    self.seq
                },
                found: if seq_ok(self.seq) { t_ns } else { seq },
            };
            return Verdict::Reject(f, false);
        }
        let f = if seq_ok(self.seq) {
            InputFault::Jump {
                field: time_field,
                last: self.t_ns,
                found: t_ns,
            }
        } else {
            InputFault::Jump {
                field: "seq",
                last: self.seq,
                found: seq,
            }
        };
        self.jump = Some(Jump {
            seq,
            t_ns,
            count: 1,
        });
        Verdict::Reject(f, true)
    }

    pub(super) fn accept(&mut self, publisher: u128, seq: u64, t_ns: u64, cycle: u64) {
        *self = Track {
            publisher: Some(publisher),
            seq,
            t_ns,
            cycle,
            jump: None,
        };
    }
}

/// A rejected message, and whether it is recorded (see [`Verdict::Reject`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Refusal {
    pub(super) fault: InputFault,
    pub(super) record: bool,
}

impl From<InputFault> for Refusal {
    fn from(fault: InputFault) -> Self {
        Self {
            fault,
            record: true,
        }
    }
}

pub(super) fn verdict(v: Verdict) -> Result<(), Refusal> {
    match v {
        Verdict::Take => Ok(()),
        Verdict::Reject(fault, record) => Err(Refusal { fault, record }),
    }
}

pub(super) fn version(v: u32) -> Result<(), InputFault> {
    if v == VERSION {
        Ok(())
    } else {
        Err(InputFault::Version {
            found: v,
            expected: VERSION,
        })
    }
}
