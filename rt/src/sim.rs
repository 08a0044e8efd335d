//! `slipguard sim`: a simulated robot on the guard's services. It plays a joint trajectory
//! at its own rate (absolute deadlines on `CLOCK_MONOTONIC`): every tick it executes the
//! sample due — taken from the newest `Corrected` that covers it (quintic Hermite
//! interpolation between the guard's samples, which may be coarser than the tick), or from
//! its own plan when none does or the guard flagged the samples `UNCHECKED` — then
//! publishes the executed state as its `JointState` and a sliding window of the *plan* as
//! its `Lookahead`, on the plan's own clock: once the guard has slowed the plan down, the
//! robot runs `Corrected.lag_ns` behind it, and the window starts where the robot is in
//! the plan. It logs what it executed, as a joint trajectory file that `analyze` reads.
//!
//! The lookahead holds `horizon` samples (default 1024, the payload's capacity), every
//! `lookahead_step`-th plan sample (default 1: the 1 kHz plan as a robot loop sends it, 1.024 s
//! ahead; 2 sends 2.048 s at 2 ms).

use std::path::PathBuf;

use slipguard::io::InputError;
use slipguard::io::trajectory_csv::{ReadOptions, joint_csv, read_trajectory, write_text};
use slipguard::online::Joints;
use slipguard::robot::panda;
use slipguard::trajectory::{JointTrajectory, Trajectory, hermite5_joints};

use crate::ipc::{self, IpcError, Received, RobotPorts};
use crate::messages::{Corrected, H, JointState, Lookahead, VERSION, flags, state};
use crate::realtime;

/// Arguments of `slipguard sim`.
#[derive(clap::Args, Debug, Clone)]
pub struct SimArgs {
    /// Joint trajectory CSV (`t,q1..q7[,dq1..dq7,ddq1..ddq7]`), played at its own step.
    #[arg(long)]
    pub trajectory: PathBuf,
    /// Service prefix (as the sidecar's).
    #[arg(long, default_value = ipc::DEFAULT_PREFIX)]
    pub prefix: String,
    /// Plan samples per lookahead sample.
    #[arg(long, default_value_t = 1)]
    pub lookahead_step: usize,
    /// Lookahead samples sent (at most the payload's capacity, 1024).
    #[arg(long, default_value_t = H)]
    pub horizon: usize,
    /// Time at the start pose before playing (ms), with the lookahead already published.
    #[arg(long, default_value_t = 300)]
    pub preroll_ms: u64,
    /// How long to wait for the guard's first status before playing anyway (ms).
    #[arg(long, default_value_t = 5000)]
    pub wait_guard_ms: u64,
    /// Write the executed trajectory (joint CSV with derivatives, t from 0) here.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Write the run's summary (JSON) here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

/// Why the simulation could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Bad trajectory or argument (exit code 2).
    #[error(transparent)]
    Input(#[from] InputError),
    /// Shared memory could not be set up (exit code 3).
    #[error("shared memory: {0}")]
    Ipc(#[from] IpcError),
}

/// What a run did.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct SimSummary {
    /// Samples executed.
    pub samples: usize,
    /// Samples taken from the guard's corrected stream.
    pub from_corrected: usize,
    /// Samples taken from the plan (no corrected stream covering them, or flagged
    /// unchecked).
    pub from_plan: usize,
    /// Executed samples the guard had modified.
    pub modified: usize,
    /// Whether a guard status was seen before playing.
    pub guard_seen: bool,
    /// `Corrected` messages received.
    pub corrected_received: u64,
    /// Ticks that woke more than half a step late.
    pub late_ticks: u64,
    /// Latest wake-up (ns).
    pub max_late_ns: u64,
    /// The guard's last status state (INTERFACES.md), if any.
    pub last_status_state: Option<u32>,
    /// Corrections the guard reported.
    pub guard_corrections: u64,
    /// When the plan's first sample was due (ns, CLOCK_MONOTONIC): the plan's t = 0.
    pub t_plan_ns: u64,
    /// How far behind its plan clock the robot finished (ns): the duration the guard's
    /// slow-downs added.
    #[serde(default)]
    pub lag_ns: u64,
}

/// Samples the lookahead starts before the robot's plan position: the lag is read from the
/// newest `Corrected` or `Status`, which may be a cycle old while a slow-down makes the lag
/// grow (the guard's output also starts from where the robot is when it still has those
/// samples).
const LAG_SLACK: u64 = 10;

/// The largest lag followed (ns): a guard reporting more is not believed.
const MAX_LAG_NS: u64 = 10_000_000_000;

struct Plan {
    q: Vec<Joints>,
    dq: Vec<Joints>,
    ddq: Vec<Joints>,
}

fn rows(v: &[f64]) -> Vec<Joints> {
    v.chunks_exact(7)
        .map(|c| std::array::from_fn(|k| c[k]))
        .collect()
}

/// The sample at `t_ns` from `c`, interpolated; `None` when `c` does not cover it with
/// checked samples. Also says whether the guard modified it.
fn from_corrected(c: &Corrected, t_ns: u64) -> Option<([Joints; 3], bool)> {
    if c.state == state::STALE_INPUT || t_ns < c.t0_ns || c.dt_ns == 0 {
        return None;
    }
    let len = (c.len as usize).min(H);
    let off = t_ns - c.t0_ns;
    let i = (off / c.dt_ns) as usize;
    let rem = off % c.dt_ns;
    let ok = |i: usize| c.flags.get(i).is_some_and(|f| f & flags::UNCHECKED == 0);
    if rem == 0 && i < len && ok(i) {
        return Some((
            [c.q[i], c.dq[i], c.ddq[i]],
            c.flags[i] & flags::MODIFIED != 0,
        ));
    }
    if i + 1 >= len || !ok(i) || !ok(i + 1) {
        return None;
    }
    let s = rem as f64 / c.dt_ns as f64;
    let out = hermite5_joints(
        &[c.q[i], c.dq[i], c.ddq[i]],
        &[c.q[i + 1], c.dq[i + 1], c.ddq[i + 1]],
        c.dt_ns as f64 * 1e-9,
        s,
    );
    let modified = (c.flags[i] | c.flags[i + 1]) & flags::MODIFIED != 0;
    Some((out, modified))
}

fn load(args: &SimArgs) -> Result<(JointTrajectory, u64), InputError> {
    if args.lookahead_step == 0 {
        return Err(InputError::field(
            std::path::Path::new("command line"),
            None,
            "--lookahead-step",
            "expected at least 1, found 0",
        ));
    }
    if !(2..=H).contains(&args.horizon) {
        return Err(InputError::field(
            std::path::Path::new("command line"),
            None,
            "--horizon",
            format!("expected 2 to {H} samples, found {}", args.horizon),
        ));
    }
    let chain = panda::chain();
    let traj = match read_trajectory(&args.trajectory, &chain, ReadOptions::default())?.trajectory {
        Trajectory::Joint(j) => j,
        Trajectory::Cartesian(_) => {
            return Err(InputError::file(
                &args.trajectory,
                "sim plays joint trajectories (t,q1..q7[,dq..,ddq..]); convert a Cartesian one with `slipguard optimize` or IK first",
            ));
        }
    };
    let dt_ns = (traj.dt() * 1e9).round() as u64;
    if dt_ns == 0 || ((dt_ns as f64) * 1e-9 - traj.dt()).abs() > 1e-12 {
        return Err(InputError::file(
            &args.trajectory,
            format!(
                "the time step {} s is not a whole number of nanoseconds",
                traj.dt()
            ),
        ));
    }
    Ok((traj, dt_ns))
}

/// Runs the simulated robot; returns what it did.
pub fn run(args: &SimArgs) -> Result<SimSummary, SimError> {
    let (traj, dt_ns) = load(args)?;
    let plan = Plan {
        q: rows(traj.positions()),
        dq: rows(traj.velocities()),
        ddq: rows(traj.accelerations()),
    };
    let n = plan.q.len();
    let step = args.lookahead_step;
    let ports = RobotPorts::open(&args.prefix, "slipguard-sim")?;
    realtime::install_stop_handler();
    let mut sum = SimSummary::default();
    // Wait for the guard.
    let wait_until = realtime::now_ns() + args.wait_guard_ms * 1_000_000;
    while realtime::now_ns() < wait_until && !realtime::stop_requested() {
        if ipc::newest(&ports.status).is_some() {
            sum.guard_seen = true;
            break;
        }
        realtime::sleep_until(realtime::now_ns() + 1_000_000);
    }
    if !args.quiet && !sum.guard_seen {
        eprintln!(
            "slipguard sim: no guard status within {} ms; playing the plan",
            args.wait_guard_ms
        );
    }
    let preroll = (args.preroll_ms * 1_000_000).div_ceil(dt_ns) as usize;
    let t_begin = realtime::now_ns() + dt_ns;
    let t_plan = t_begin + preroll as u64 * dt_ns;
    sum.t_plan_ns = t_plan;
    let mut exec = Plan {
        q: Vec::with_capacity(n),
        dq: Vec::with_capacity(n),
        ddq: Vec::with_capacity(n),
    };
    let mut held: Option<Received<Corrected>> = None;
    let (mut js_seq, mut la_seq) = (0u64, 0u64);
    // The plan clock runs `lag` behind the wall clock once the guard has slowed the plan
    // down (Corrected.lag_ns); the plan is done when its last sample has been executed.
    let mut lag = 0u64;
    let mut last_first = 0usize;
    let max_ticks = preroll + n + (MAX_LAG_NS / dt_ns) as usize;
    for tick in 0..max_ticks {
        if realtime::stop_requested() {
            break;
        }
        let t = t_begin + tick as u64 * dt_ns;
        if t >= t_plan + lag + n as u64 * dt_ns {
            break;
        }
        realtime::sleep_until(t);
        let late = realtime::now_ns().saturating_sub(t);
        sum.max_late_ns = sum.max_late_ns.max(late);
        sum.late_ticks += u64::from(late > dt_ns / 2);
        if let Some(c) = ipc::newest(&ports.corrected) {
            sum.corrected_received += 1;
            if c.payload().version == VERSION {
                lag = u64::try_from(c.payload().lag_ns)
                    .unwrap_or(0)
                    .min(MAX_LAG_NS);
            }
            // Keep executing the one held when the new one starts after this tick (the
            // lag grew faster than the lookahead followed) and the held one covers it.
            let covers = |c: &Corrected| from_corrected(c, t).is_some();
            if covers(c.payload()) || !held.as_ref().is_some_and(|h| covers(h.payload())) {
                held = Some(c);
            }
        }
        if let Some(s) = ipc::newest(&ports.status) {
            sum.last_status_state = Some(s.payload().state);
            sum.guard_corrections = s.payload().corrections;
            if s.payload().version == VERSION {
                // The lag at the guard's latest cycle: never less than the Corrected's.
                let l = u64::try_from(s.payload().lag_ns)
                    .unwrap_or(0)
                    .min(MAX_LAG_NS);
                lag = lag.max(l);
            }
        }
        // The state executed now.
        let now_state = if tick >= preroll {
            let k = ((t - t_plan).saturating_sub(lag) / dt_ns).min(n as u64 - 1) as usize;
            let got = held.as_ref().and_then(|c| from_corrected(c.payload(), t));
            let st = match got {
                Some((s, modified)) => {
                    sum.from_corrected += 1;
                    sum.modified += usize::from(modified);
                    s
                }
                None => {
                    sum.from_plan += 1;
                    [plan.q[k], plan.dq[k], plan.ddq[k]]
                }
            };
            exec.q.push(st[0]);
            exec.dq.push(st[1]);
            exec.ddq.push(st[2]);
            st
        } else {
            [plan.q[0], [0.0; 7], [0.0; 7]]
        };
        js_seq += 1;
        let _ = ipc::publish(&ports.joint_state, |m: &mut JointState| {
            m.version = VERSION;
            m.seq = js_seq;
            m.t_ns = t;
            m.q = now_state[0];
            m.dq = now_state[1];
            m.ddq = now_state[2];
        });
        // The plan ahead, from the grid sample at or before the one the robot reaches next
        // (a few samples earlier: during a slow-down the lag grows between two ticks).
        let next =
            ((t + dt_ns).saturating_sub(t_plan + lag) / dt_ns).saturating_sub(LAG_SLACK) as usize;
        // Never back: the lag is read from the newest `Corrected`, which may lag a cycle.
        let first = (next / step * step).max(last_first);
        last_first = first;
        let len = ((n.saturating_sub(first)).div_ceil(step)).min(args.horizon);
        if len >= 2 {
            la_seq += 1;
            let _ = ipc::publish(&ports.lookahead, |m: &mut Lookahead| {
                m.version = VERSION;
                m.len = len as u32;
                m.seq = la_seq;
                m.t0_ns = t_plan + first as u64 * dt_ns;
                m.dt_ns = step as u64 * dt_ns;
                for (i, k) in (first..n).step_by(step).take(len).enumerate() {
                    m.q[i] = plan.q[k];
                    m.dq[i] = plan.dq[k];
                    m.ddq[i] = plan.ddq[k];
                }
            });
        }
    }
    sum.samples = exec.q.len();
    sum.lag_ns = lag;
    if !args.quiet {
        eprintln!(
            "slipguard sim: executed {} samples, {} from the guard's stream ({} modified), {} from the plan; {} late ticks (max {:.0} µs late)",
            sum.samples,
            sum.from_corrected,
            sum.modified,
            sum.from_plan,
            sum.late_ticks,
            sum.max_late_ns as f64 / 1e3
        );
    }
    if let Some(p) = &args.log
        && sum.samples >= 4
    {
        let flat = |v: &[Joints]| v.iter().flatten().copied().collect::<Vec<_>>();
        let t = JointTrajectory::new(
            0.0,
            traj.dt(),
            7,
            flat(&exec.q),
            Some(flat(&exec.dq)),
            Some(flat(&exec.ddq)),
        )
        .map_err(|e| InputError::file(p, e.to_string()))?;
        write_text(p, &joint_csv(&t, true))?;
    }
    if let Some(p) = &args.summary {
        let text =
            serde_json::to_string_pretty(&sum).map_err(|e| InputError::file(p, e.to_string()))?;
        write_text(p, &text)?;
    }
    Ok(sum)
}
