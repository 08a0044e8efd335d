//! `slipguard sim`: a simulated robot on the guard's services, through the robot-side
//! library ([`crate::robot_side`], the code the C library and the Python client run too). It
//! plays a joint trajectory at its own rate (absolute deadlines on `CLOCK_MONOTONIC`): every
//! tick it executes the setpoint the library picks — the guard's sample when the guard is
//! live and valid, its own plan otherwise, a jerk-limited blend between the two, never a
//! step — then publishes the executed state as its `JointState` and a sliding window of the
//! *plan* as its `Lookahead`, on the plan's own clock (once the guard has slowed the plan
//! down, the robot runs `Corrected.lag_ns` behind it). It logs what it executed, as a joint
//! trajectory file that `analyze` reads. `--fault` injects a fault into its messages (or into
//! the `Corrected` it reads) for commissioning and tests.
//!
//! The lookahead holds `horizon` samples (default 1024, the payload's capacity), every
//! `lookahead_step`-th plan sample (default 1: the 1 kHz plan as a robot loop sends it, 1.024 s
//! ahead; 2 sends 2.048 s at 2 ms).

use std::path::PathBuf;

use slipguard::io::{InputError, OutputError};
use slipguard::io::{ReadOptions, joint_csv, read_trajectory, write_text};
use slipguard::online::{FollowOptions, Joints};
use slipguard::trajectory::{JointTrajectory, Trajectory};

use crate::ipc::IpcError;
use crate::messages::{Corrected, Grasp, H, JointState, Lookahead};
use crate::realtime;
use crate::robot_side::{Inject, MAX_LAG_NS, RobotError, RobotNode, RobotOptions, RobotSide};

/// Arguments of `slipguard sim`.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct SimArgs {
    /// Joint trajectory CSV (`t,q1..qN[,dq1..dqN,ddq1..ddqN]`, N the robot's joints), played at
    /// its own step.
    #[cfg_attr(feature = "cli", arg(long))]
    pub trajectory: PathBuf,
    /// Service prefix (as the sidecar's).
    #[cfg_attr(feature = "cli", arg(long, default_value = crate::ipc::DEFAULT_PREFIX))]
    pub prefix: String,
    /// The robot whose limits the robot side checks and blends within: `panda`, `fr3`, or
    /// a grasp file (its robot and `[limits]`; a 6-joint arm is carried in the payloads'
    /// first six slots, the seventh 0).
    #[cfg_attr(feature = "cli", arg(long, default_value = "panda"))]
    pub robot: String,
    /// Plan samples per lookahead sample.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 1))]
    pub lookahead_step: usize,
    /// Lookahead samples sent (at most the payload's capacity, 1024).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = H))]
    pub horizon: usize,
    /// Time at the start pose before playing (ms), with the lookahead already published.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 300))]
    pub preroll_ms: u64,
    /// How long to wait for the guard's first status before playing anyway (ms).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 5000))]
    pub wait_guard_ms: u64,
    /// Write the executed trajectory (joint CSV with derivatives, t from 0) here.
    #[cfg_attr(feature = "cli", arg(long))]
    pub log: Option<PathBuf>,
    /// Write the run's summary (JSON) here.
    #[cfg_attr(feature = "cli", arg(long))]
    pub summary: Option<PathBuf>,
    /// Ticks without a fresh valid `Corrected` after which the guard counts as silent
    /// and the robot blends back to its plan.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 20))]
    pub silent_ticks: u64,
    /// Inject a fault into the messages (commissioning and tests): what the guard and the
    /// robot side do when a message goes bad while the guard is busy.
    #[cfg_attr(feature = "cli", arg(long, value_enum))]
    pub fault: Option<SimFault>,
    /// When the fault starts (ms on the plan clock, from the plan's t = 0).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 0))]
    pub fault_at_ms: u64,
    /// For how many ticks the fault lasts (`seq-forward` jumps once and stays jumped).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 4))]
    pub fault_ticks: u64,
    /// Replan every N ticks, as a model-predictive planner does: each replan adds a smooth
    /// bump (`--replan-amplitude`, `--replan-duration`) to one joint of the plan from
    /// `--replan-lead-ms` ahead of the robot on (the joints in turn, alternating sign),
    /// halved until it stays within the limits. 0: never.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 0))]
    pub replan_every: u64,
    /// Peak of a replan's bump (rad).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 0.02))]
    pub replan_amplitude: f64,
    /// Duration of a replan's bump (s).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 0.4))]
    pub replan_duration: f64,
    /// How far ahead of the robot's plan position a replan starts (ms). Changes that
    /// start nearer than about 0.4 s leave the guard too little time on Task 1 (`docs/online.md`,
    /// "Replanning").
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 400))]
    pub replan_lead_ms: u64,
    /// How long past the plan's end (and the lag the guard added) the robot goes on at the
    /// plan's last pose, as `docs/protocol.md` says, until its command is there at rest (ms):
    /// the time the guard has to bring back an offset it still holds.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 3000))]
    pub overtime_ms: u64,
    /// Change the grasp while playing, as a cell that picks another object or learns a lower
    /// friction does: `MS:FILE` sends the object and contacts of grasp file `FILE` on
    /// `PREFIX/grasp` at `MS` ms on the plan clock (repeatable; revisions 1, 2, … in the
    /// order given).
    #[cfg_attr(feature = "cli", arg(long = "grasp-at", value_name = "MS:FILE"))]
    pub grasp_at: Vec<String>,
    /// Print nothing but errors.
    #[cfg_attr(feature = "cli", arg(long))]
    pub quiet: bool,
}

/// The grasp messages of `--grasp-at`: (plan time in ns, message), in the order given.
fn grasp_changes(args: &SimArgs) -> Result<Vec<(u64, Grasp)>, InputError> {
    let mut out = Vec::new();
    for (i, g) in args.grasp_at.iter().enumerate() {
        let bad = |m: String| InputError::argument("--grasp-at", m);
        let (ms, file) = g
            .split_once(':')
            .ok_or_else(|| bad(format!("expected MS:FILE, found {g:?}")))?;
        let ms: u64 = ms.trim().parse().map_err(|_| {
            bad(format!(
                "expected a time in whole ms before ':', found {ms:?} in {g:?}"
            ))
        })?;
        let path = std::path::Path::new(file);
        let spec = slipguard::io::read_grasp(path)?;
        let msg = crate::grasp::grasp_message(&spec, i as u64 + 1)
            .map_err(|e| InputError::file(path, e.to_string()))?;
        out.push((ms * 1_000_000, msg));
    }
    Ok(out)
}

/// A fault `sim` injects (`--fault`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum SimFault {
    /// A NaN in the lookahead's velocities.
    NanLookahead,
    /// A lookahead position past joint 4's upper limit.
    LimitLookahead,
    /// A lookahead `len` past the capacity.
    LenLookahead,
    /// The lookahead's `seq` 5 back.
    SeqBack,
    /// The lookahead's `seq` jumps forward by 1000 and continues from there.
    SeqForward,
    /// The joint state's `t_ns` 5 s ahead.
    TimeJump,
    /// No lookahead sent.
    StaleLookahead,
    /// A NaN in the joint state.
    NanJointState,
    /// A NaN in the `Corrected` the robot side receives (memory corruption on its side).
    CorruptCorrected,
}

/// The injection of `--fault` over wall times `[from_ns, until_ns)`.
struct Faults {
    kind: Option<SimFault>,
    from_ns: u64,
    until_ns: u64,
    /// Ticks at which a fault was injected.
    injected: u64,
}

impl Faults {
    fn on(&mut self, t_ns: u64, kind: SimFault) -> bool {
        let on = self.kind == Some(kind)
            && t_ns >= self.from_ns
            && (t_ns < self.until_ns || kind == SimFault::SeqForward);
        self.injected += u64::from(on && t_ns < self.until_ns);
        on
    }
}

impl Inject for Faults {
    fn corrupts_corrected(&mut self, t_ns: u64) -> bool {
        self.on(t_ns, SimFault::CorruptCorrected)
    }

    fn corrupt_corrected(&mut self, c: &mut Corrected) {
        c.q[3][3] = f64::NAN;
    }

    fn joint_state(&mut self, t_ns: u64, m: &mut JointState) {
        if self.on(t_ns, SimFault::TimeJump) {
            m.t_ns += 5_000_000_000;
        }
        if self.on(t_ns, SimFault::NanJointState) {
            m.dq[2] = f64::NAN;
        }
    }

    fn sends_lookahead(&mut self, t_ns: u64) -> bool {
        !self.on(t_ns, SimFault::StaleLookahead)
    }

    fn lookahead(&mut self, t_ns: u64, m: &mut Lookahead) {
        // A planner that publishes a bad sample has changed it: such a message cannot
        // vouch for its samples with the plan's revision (the guard does not read the
        // samples a revision vouches for, it uses the copies it checked), so it is sent
        // without one, as a planner that does not count its revisions sends every message.
        if self.on(t_ns, SimFault::NanLookahead) {
            m.dq[5][1] = f64::NAN;
            m.revision = 0;
        }
        if self.on(t_ns, SimFault::LimitLookahead) {
            m.q[7][3] = 0.5;
            m.revision = 0;
        }
        if self.on(t_ns, SimFault::LenLookahead) {
            m.len = H as u32 + 1;
        }
        if self.on(t_ns, SimFault::SeqBack) {
            m.seq = m.seq.saturating_sub(5);
        }
        if self.on(t_ns, SimFault::SeqForward) {
            m.seq += 1000;
        }
    }
}

/// Why the simulation could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Bad trajectory or argument (exit code 2).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The log or summary could not be written (exit code 2).
    #[error(transparent)]
    Output(#[from] OutputError),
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
    /// Samples taken from the plan (no live guard stream covering them).
    pub from_plan: usize,
    /// Samples of a jerk-limited blend between the guard's stream and the plan.
    #[serde(default)]
    pub blended: usize,
    /// Blends started (the guard went silent, came back, or its stream differed from what
    /// was executed).
    #[serde(default)]
    pub blends: u64,
    /// Times the guard went silent (no fresh valid `Corrected` for `--silent-ticks`).
    #[serde(default)]
    pub guard_lost: u64,
    /// `Corrected` messages refused (version, `len`, `seq`, values).
    #[serde(default)]
    pub corrected_refused: u64,
    /// Ticks at which `--fault` was injected.
    #[serde(default)]
    pub faults_injected: u64,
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
    /// The guard's last status state (`messages::state`), if any.
    pub last_status_state: Option<u32>,
    /// Corrections the guard reported.
    pub guard_corrections: u64,
    /// When the plan's first sample was due (ns, CLOCK_MONOTONIC): the plan's t = 0.
    pub t_plan_ns: u64,
    /// How far behind its plan clock the robot finished (ns): the duration the guard's
    /// slow-downs added.
    #[serde(default)]
    pub lag_ns: u64,
    /// Replans made (`--replan-every`).
    #[serde(default)]
    pub replans: u64,
    /// How long the robot went on past the plan's end (and the lag) until its command was the
    /// plan's last pose at rest (ns; `--overtime-ms` at most).
    #[serde(default)]
    pub overtime_ns: u64,
    /// How far the last command is from the plan's last pose (rad, largest over the joints).
    #[serde(default)]
    pub end_error: f64,
    /// Grasp messages sent (`--grasp-at`): (plan time in ms, revision).
    #[serde(default)]
    pub grasps_sent: Vec<(u64, u64)>,
    /// The grasp revision in force and the grasp messages refused, by the guard's last
    /// status.
    #[serde(default)]
    pub grasp_revision: u64,
    /// See `grasp_revision`.
    #[serde(default)]
    pub grasp_refused: u64,
}

/// The flat `n × dof` values in the payloads' 7 slots (an unused seventh slot 0).
fn rows(v: &[f64], dof: usize) -> Vec<Joints> {
    v.chunks_exact(dof.max(1))
        .map(|c| std::array::from_fn(|k| c.get(k).copied().unwrap_or(0.0)))
        .collect()
}

fn load(args: &SimArgs) -> Result<(JointTrajectory, u64), InputError> {
    if args.lookahead_step == 0 {
        return Err(InputError::argument(
            "--lookahead-step",
            "expected at least 1, found 0",
        ));
    }
    if !(2..=H).contains(&args.horizon) {
        return Err(InputError::argument(
            "--horizon",
            format!("expected 2 to {H} samples, found {}", args.horizon),
        ));
    }
    let chain = robot_chain(args)?;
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

/// The chain `--robot` names.
fn robot_chain(args: &SimArgs) -> Result<slipguard::robot::Chain, InputError> {
    slipguard::io::robot_chain(&args.robot)
}

/// Runs the simulated robot; returns what it did.
pub fn run(args: &SimArgs) -> Result<SimSummary, SimError> {
    let (traj, dt_ns) = load(args)?;
    let mut grasps = grasp_changes(args)?;
    let grasp_ports = if grasps.is_empty() {
        None
    } else {
        let node = crate::ipc::node("slipguard-sim-grasp")?;
        let publisher = crate::ipc::publisher::<Grasp>(&node, &args.prefix, "grasp")?;
        Some((node, publisher))
    };
    let mut grasp_seq = 0u64;
    let chain = robot_chain(args)?;
    let opts = RobotOptions {
        lookahead_step: args.lookahead_step,
        horizon: args.horizon,
        follow: FollowOptions {
            silent_ticks: args.silent_ticks,
            ..FollowOptions::default()
        },
        ..RobotOptions::default()
    };
    let dof = chain.dof();
    let side = RobotSide::new(
        rows(traj.positions(), dof),
        rows(traj.velocities(), dof),
        rows(traj.accelerations(), dof),
        dt_ns,
        chain.limits(),
        opts,
    )
    .map_err(|e| match e {
        RobotError::Ipc(e) => SimError::Ipc(e),
        RobotError::Plan(m) => SimError::Input(InputError::file(&args.trajectory, m)),
    })?;
    let n = side.len();
    let mut node = RobotNode::open(side, &args.prefix, "slipguard-sim").map_err(|e| match e {
        RobotError::Ipc(e) => SimError::Ipc(e),
        RobotError::Plan(m) => SimError::Input(InputError::file(&args.trajectory, m)),
    })?;
    realtime::install_stop_handler();
    let mut sum = SimSummary::default();
    // Wait for the guard.
    let wait_until = realtime::now_ns() + args.wait_guard_ms * 1_000_000;
    while realtime::now_ns() < wait_until && !realtime::stop_requested() {
        if node.guard_seen() {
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
    let preroll = (args.preroll_ms * 1_000_000).div_ceil(dt_ns);
    let t_begin = realtime::now_ns() + dt_ns;
    let t_plan = t_begin + preroll * dt_ns;
    sum.t_plan_ns = t_plan;
    node.side.set_plan_start(t_plan);
    let mut faults = Faults {
        kind: args.fault,
        from_ns: t_plan + args.fault_at_ms * 1_000_000,
        until_ns: t_plan + args.fault_at_ms * 1_000_000 + args.fault_ticks * dt_ns,
        injected: 0,
    };
    let mut exec: Vec<[Joints; 3]> = Vec::with_capacity(n + (n >> 1));
    let overtime_ticks = args.overtime_ms * 1_000_000 / dt_ns;
    let max_ticks = preroll + n as u64 + MAX_LAG_NS / dt_ns + overtime_ticks;

    // SLIPGUARD_TRACE prints where the setpoints come from whenever that changes.
    let trace = std::env::var_os("SLIPGUARD_TRACE").is_some();
    let mut last_source = slipguard::online::SetpointSource::Plan;
    for tick in 0..max_ticks {
        if realtime::stop_requested() {
            break;
        }
        let t = t_begin + tick * dt_ns;
        if node.side.done(t) {
            // Past the end: on at the last pose until the command is there at rest.
            if exec.last().is_none_or(|c| node.side.at_plan_end(c))
                || sum.overtime_ns >= overtime_ticks * dt_ns
            {
                break;
            }
            sum.overtime_ns += dt_ns;
        }
        realtime::sleep_until(t);
        let late = realtime::now_ns().saturating_sub(t);
        sum.max_late_ns = sum.max_late_ns.max(late);
        sum.late_ticks += u64::from(late > dt_ns / 2);
        if args.replan_every > 0 && t >= t_plan && tick % args.replan_every == 0 {
            let bump = slipguard::perturb::Bump {
                joint: (sum.replans as usize) % dof,
                amplitude: if sum.replans % 2 == 0 { 1.0 } else { -1.0 } * args.replan_amplitude,
                duration_s: args.replan_duration,
            };
            if node
                .side
                .replan(t, args.replan_lead_ms * 1_000_000, &bump)
                .is_some()
            {
                sum.replans += 1;
            }
        }
        if let Some((_, publisher)) = &grasp_ports {
            for (at, msg) in grasps.iter_mut() {
                if *at != u64::MAX && t >= t_plan + *at {
                    grasp_seq += 1;
                    msg.seq = grasp_seq;
                    // A lost message is reported as not sent.
                    if crate::ipc::publish_copy(publisher, msg).is_ok() {
                        sum.grasps_sent.push((*at / 1_000_000, msg.revision));
                    }
                    *at = u64::MAX;
                }
            }
        }
        let sp = node.tick_with(t, &mut faults);
        if trace && sp.source != last_source {
            eprintln!(
                "sim trace: t {:.3} s: {:?} (guard silent: {})",
                (t as f64 - t_plan as f64) * 1e-9,
                sp.source,
                sp.guard_silent
            );
            last_source = sp.source;
        }
        if t >= t_plan {
            exec.push([sp.q, sp.dq, sp.ddq]);
        }
    }
    let st = node.side.stats();
    sum.samples = exec.len();
    sum.end_error = exec.last().map_or(0.0, |c| node.side.plan_end_error(&c[0]));
    sum.from_corrected = st.from_guard as usize;
    sum.from_plan = st.from_plan as usize;
    sum.blended = st.blended as usize;
    sum.blends = st.blends;
    sum.guard_lost = st.guard_lost;
    sum.corrected_refused = st.corrected_refused;
    sum.modified = st.modified as usize;
    sum.corrected_received = node.corrected_received;
    sum.last_status_state = node.last_status.map(|s| s.state);
    sum.guard_corrections = node.last_status.map_or(0, |s| s.corrections);
    sum.grasp_revision = node.last_status.map_or(0, |s| s.grasp_revision);
    sum.grasp_refused = node.last_status.map_or(0, |s| s.grasp_refused);
    sum.lag_ns = node.side.lag_ns();
    sum.faults_injected = faults.injected;
    if !args.quiet {
        eprintln!(
            "slipguard sim: executed {} samples, {} from the guard's stream ({} modified), {} from the plan, {} in {} blends; {} late ticks (max {:.0} µs late)",
            sum.samples,
            sum.from_corrected,
            sum.modified,
            sum.from_plan,
            sum.blended,
            sum.blends,
            sum.late_ticks,
            sum.max_late_ns as f64 / 1e3
        );
    }
    if let Some(p) = &args.log
        && sum.samples >= 4
    {
        let flat = |f: usize| {
            exec.iter()
                .flat_map(|s| s[f].into_iter().take(dof))
                .collect::<Vec<_>>()
        };
        let t = JointTrajectory::new(0.0, traj.dt(), dof, flat(0), Some(flat(1)), Some(flat(2)))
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
