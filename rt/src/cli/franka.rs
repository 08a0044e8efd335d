//! `slipguard franka`: libfranka's 1 kHz joint-position loop on franka-rs (the pure-Rust FCI
//! client), with the robot side of the guard in-process choosing every command.
//!
//! The arm first moves to the plan's first pose (a quintic of `--move-s` from the commanded
//! position `q_d`), holds it for `--preroll-ms`, then plays the plan, all of it through the
//! robot side (the guard checks the move too). Each tick's time is the robot's — the sum of
//! the `Duration`s `read_once` returns, 2 ms or more after lost commands — and the command is
//! the setpoint the robot side returns for that time. A command not ready within
//! `--send-within-ms` of its state's arrival is late (the next state is out and the control
//! box drops it): it is not sent, and the robot side continues from the box's extrapolation.
//! With `--grasp` it starts its own `slipguard sidecar` on `--prefix`; without it, a sidecar
//! already running there (or none: then the plan is played as it is, after
//! `--wait-guard-ms`).
//!
//! It prints a JSON summary (ticks, late ticks, unsent commands, where the setpoints came
//! from, the guard's state and corrections, the lowest `control_command_success_rate`, the
//! reflex if any) and, with `--log`, writes the commanded trajectory at every 1 ms cycle (the
//! lost ones as the box extrapolated them) as a joint CSV that `slipguard analyze` reads.
//! Exit code 0 when the motion finished without a reflex, 1 when the robot stopped it, 2 for
//! bad input, 3 when the robot or the services could not be reached.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

use franka::{FrankaError, JointPositions, MoveControllerMode, RealtimeConfig, Robot};
use slipguard::io::{InputError, OutputError, ReadOptions, joint_csv, read_trajectory, write_text};
use slipguard::online::{CommandedCycles, Joints};
use slipguard::trajectory::{JointTrajectory, Trajectory, hermite5_joints};
use slipguard_rt::messages::state;
use slipguard_rt::realtime::{self, RtRequest};
use slipguard_rt::robot_side::{RobotNode, RobotOptions, RobotSide};

const DT_NS: u64 = 1_000_000;
/// A `read_once` that returned sooner than this had its state waiting (the loop is behind).
const WAITED_NS: u64 = 100_000;

/// Arguments of `slipguard franka`.
#[derive(clap::Args, Debug)]
pub struct FrankaArgs {
    /// The robot's (or franka-sim's) address.
    #[arg(long, default_value = "127.0.0.1")]
    pub robot_ip: String,
    /// The plan: a joint CSV at 1 ms (t,q1..q7[,dq..,ddq..]).
    #[arg(long)]
    pub trajectory: PathBuf,
    /// Start `slipguard sidecar` on this grasp (TOML) for the run; without it, use a sidecar
    /// already running on `--prefix`.
    #[arg(long)]
    pub grasp: Option<PathBuf>,
    /// fr3 or panda (the robot side's joint limits).
    #[arg(long, default_value = "fr3")]
    pub robot: String,
    /// The services' prefix.
    #[arg(long, default_value = "slipguard")]
    pub prefix: String,
    /// Time to reach the plan's first pose (s).
    #[arg(long, default_value_t = 3.0)]
    pub move_s: f64,
    /// Time at the first pose before the plan starts (ms).
    #[arg(long, default_value_t = 300)]
    pub preroll_ms: u64,
    /// How long to wait for the guard's first status (ms).
    #[arg(long, default_value_t = 3000)]
    pub wait_guard_ms: u64,
    /// Command the plan itself (the same loop without slipguard).
    #[arg(long)]
    pub no_guard: bool,
    /// Require a real-time kernel (franka-rs's RealtimeConfig::Enforce).
    #[arg(long)]
    pub realtime: bool,
    /// Run the loop at SCHED_FIFO at this priority (1–99); falls back with a warning.
    #[arg(long)]
    pub rt_priority: Option<i32>,
    /// A command not ready this long after its state arrived is late and not sent (ms).
    #[arg(long, default_value_t = 0.9)]
    pub send_within_ms: f64,
    /// Commissioning: be `--late-ms` late on every N-th tick of the plan (0: never).
    #[arg(long, default_value_t = 0)]
    pub late_every: u64,
    /// How late (ms) for `--late-every`.
    #[arg(long, default_value_t = 1.5)]
    pub late_ms: f64,
    /// Write the commanded trajectory here (joint CSV, every 1 ms cycle).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Write the summary here (JSON) as well as to stdout.
    #[arg(long)]
    pub summary: Option<PathBuf>,
}

/// Why `slipguard franka` could not run (exit codes 2 and 3).
#[derive(Debug, thiserror::Error)]
pub enum FrankaRunError {
    /// A bad file or argument (exit code 2).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The log or the summary could not be written (exit code 2).
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The robot, the sidecar or the services could not be reached (exit code 3).
    #[error("{0}")]
    Setup(String),
}

/// The sidecar this run started (killed when the run ends).
struct OwnSidecar(Child);

impl Drop for OwnSidecar {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn read_plan(args: &FrankaArgs) -> Result<JointTrajectory, InputError> {
    let chain = slipguard::io::robot_chain(&args.robot)?;
    let traj = match read_trajectory(&args.trajectory, &chain, ReadOptions::default())?.trajectory {
        Trajectory::Joint(j) => j,
        Trajectory::Cartesian(_) => {
            return Err(InputError::file(
                &args.trajectory,
                "expected a joint trajectory (t,q1..q7[,dq..,ddq..]), found a Cartesian one",
            ));
        }
    };
    if (traj.dt() - 1e-3).abs() > 1e-9 || traj.dof() != 7 {
        return Err(InputError::file(
            &args.trajectory,
            format!(
                "expected 7 joints at 1 ms (the Franka's tick), found {} joints at {} s",
                traj.dof(),
                traj.dt()
            ),
        ));
    }
    Ok(traj)
}

/// The robot side's whole plan: a quintic from `from` (at rest) to the plan's first pose over
/// `move_s`, `hold` ticks there, then the plan.
fn full_plan(from: Joints, plan: &JointTrajectory, move_s: f64, hold: u64) -> [Vec<Joints>; 3] {
    let rows = |x: &[f64]| -> Vec<Joints> {
        x.chunks_exact(7)
            .map(|c| std::array::from_fn(|k| c[k]))
            .collect()
    };
    let (q, dq, ddq) = (
        rows(plan.positions()),
        rows(plan.velocities()),
        rows(plan.accelerations()),
    );
    let (mut fq, mut fdq, mut fddq) = (vec![], vec![], vec![]);
    let n_move = (move_s * 1e3).round().max(1.0) as usize;
    let start = [from, [0.0; 7], [0.0; 7]];
    let first = [q[0], [0.0; 7], [0.0; 7]];
    for i in 0..n_move {
        let s = hermite5_joints(&start, &first, move_s, i as f64 / n_move as f64);
        fq.push(s[0]);
        fdq.push(s[1]);
        fddq.push(s[2]);
    }
    for _ in 0..hold {
        fq.push(q[0]);
        fdq.push([0.0; 7]);
        fddq.push([0.0; 7]);
    }
    fq.extend(q);
    fdq.extend(dq);
    fddq.extend(ddq);
    [fq, fdq, fddq]
}

fn state_name(s: u32) -> &'static str {
    match s {
        state::OK => "OK",
        state::CORRECTED => "CORRECTED",
        state::UNRESOLVED => "UNRESOLVED",
        state::STALE_INPUT => "STALE_INPUT",
        state::BAD_INPUT => "BAD_INPUT",
        _ => "UNKNOWN",
    }
}

/// Runs the loop; returns the exit code (0 finished, 1 a reflex).
pub fn run(args: &FrankaArgs) -> Result<u8, FrankaRunError> {
    if !(args.move_s > 0.0 && args.move_s.is_finite()) {
        return Err(InputError::argument(
            "--move-s",
            format!("expected a positive time, found {}", args.move_s),
        )
        .into());
    }
    if let Some(p) = args.rt_priority
        && !(1..=99).contains(&p)
    {
        return Err(
            InputError::argument("--rt-priority", format!("expected 1 to 99, found {p}")).into(),
        );
    }
    let plan = read_plan(args)?;
    let chain = slipguard::io::robot_chain(&args.robot)?;
    let _own_sidecar = match (&args.grasp, args.no_guard) {
        (Some(g), false) => {
            let exe = std::env::current_exe().map_err(|e| FrankaRunError::Setup(e.to_string()))?;
            let child = Command::new(exe)
                .args(["sidecar", "--quiet", "--prefix", &args.prefix, "--grasp"])
                .arg(g)
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .spawn()
                .map_err(|e| FrankaRunError::Setup(format!("starting the sidecar: {e}")))?;
            Some(OwnSidecar(child))
        }
        _ => None,
    };
    let sched_fifo = args.rt_priority.and_then(|p| {
        let rep = realtime::setup(&RtRequest {
            lock_memory: false,
            fifo_priority: Some(p),
            cpu: None,
        });
        match rep.fifo {
            Some(Ok(p)) => Some(p),
            Some(Err(e)) => {
                eprintln!("franka: SCHED_FIFO {p} refused ({e}); the loop runs at normal priority");
                None
            }
            None => None,
        }
    });
    let cfg = if args.realtime {
        RealtimeConfig::Enforce
    } else {
        RealtimeConfig::Ignore
    };
    let robot = Robot::new(&args.robot_ip, cfg)
        .map_err(|e| FrankaRunError::Setup(format!("{}: {e}", args.robot_ip)))?;
    let q_d = robot
        .read_once()
        .map_err(|e| FrankaRunError::Setup(format!("reading the robot's state: {e}")))?
        .q_d;
    let hold = args.preroll_ms;
    let n_move = (args.move_s * 1e3).round().max(1.0) as u64;
    let lead = n_move + hold;
    let [fq, fdq, fddq] = full_plan(q_d, &plan, args.move_s, hold);
    let side = RobotSide::new(
        fq.clone(),
        fdq,
        fddq,
        DT_NS,
        chain.limits(),
        RobotOptions::default(),
    )
    .map_err(|e| FrankaRunError::Setup(e.to_string()))?;
    let mut node = RobotNode::open(side, &args.prefix, "franka-rs-loop")
        .map_err(|e| FrankaRunError::Setup(e.to_string()))?;

    let mut guard_seen = false;
    if !args.no_guard {
        let until = realtime::now_ns() + args.wait_guard_ms * 1_000_000;
        while realtime::now_ns() < until {
            if node.guard_seen() {
                guard_seen = true;
                break;
            }
            realtime::sleep_until(realtime::now_ns() + 1_000_000);
        }
    }

    let mut log = CommandedCycles::new();
    let send_within_ns = (args.send_within_ms * 1e6) as u64;
    let (mut ticks, mut late, mut longest_ns, mut unsent) = (0u64, 0u64, 0u64, 0u64);
    let mut durations = std::collections::BTreeMap::<u64, u64>::new();
    let (mut lowest_rate, mut rate) = (None::<f64>, None::<f64>);
    let mut fresh: Option<(u64, u64)> = None;
    let t0 = realtime::now_ns();
    let wall0 = t0;
    let mut t_ns = t0;
    node.side.set_plan_start(t0 + DT_NS);
    let plan_start = t0 + DT_NS + lead * DT_NS;
    let mut reflex: Option<String> = None;
    let mut at_first_pose = false;
    let result = (|| -> Result<(), FrankaError> {
        let mut control = robot.start_joint_position_control(MoveControllerMode::JointImpedance)?;
        loop {
            let call_ns = realtime::now_ns();
            let (st, d) = control.read_once()?;
            let read_ns = realtime::now_ns();
            let cycles = d.as_millis().max(1);
            t_ns += cycles * DT_NS;
            ticks += 1;
            *durations.entry(cycles).or_default() += 1;
            if ticks > 1 {
                late += u64::from(cycles > 1);
                longest_ns = longest_ns.max(cycles * DT_NS);
            }
            // When the state arrived: as read_once returned if it waited for it; else (the
            // loop is behind) a tick per robot millisecond after the last one it waited for.
            let arrived_ns = match fresh {
                Some((f_ns, f_t)) if read_ns - call_ns < WAITED_NS => {
                    read_ns.min(f_ns + (t_ns - f_t))
                }
                _ => {
                    fresh = Some((read_ns, t_ns));
                    read_ns
                }
            };
            rate = Some(st.control_command_success_rate);
            if t_ns >= plan_start {
                lowest_rate = Some(lowest_rate.map_or(st.control_command_success_rate, |r| {
                    r.min(st.control_command_success_rate)
                }));
            }
            if !at_first_pose && t_ns + hold * DT_NS >= plan_start {
                at_first_pose = true;
                eprintln!("franka: at the first pose; the plan starts in {hold} ms");
            }
            let sp = node.tick(t_ns);
            let q = if args.no_guard {
                let i = ((t_ns - t0 - DT_NS) / DT_NS) as usize;
                fq[i.min(fq.len() - 1)]
            } else {
                sp.q
            };
            let finished = node.side.done(t_ns);
            log.sent(t_ns, &q, if ticks == 1 { 1 } else { cycles }, DT_NS);
            if args.late_every > 0 && t_ns >= plan_start && ticks % args.late_every == 0 {
                std::thread::sleep(std::time::Duration::from_secs_f64(args.late_ms * 1e-3));
            }
            if realtime::now_ns() - arrived_ns > send_within_ns && log.positions().len() >= 2 {
                // Late: the robot drops it and extrapolates the tick; so do we.
                node.side.not_sent();
                log.not_sent();
                unsent += 1;
                continue;
            }
            let mut cmd = JointPositions::new(q);
            cmd.motion_finished = finished;
            control.write_once(&cmd, None)?;
            if finished {
                return Ok(());
            }
        }
    })();
    match result {
        Ok(()) => {}
        Err(FrankaError::Control(e)) => reflex = Some(e.message.clone()),
        Err(e) => reflex = Some(e.to_string()),
    }
    let stats = node.side.stats();
    let follow = node.side.follow_stats();
    let status = node.last_status;
    let summary = serde_json::json!({
        "loop": "franka-rs",
        "trajectory": args.trajectory,
        "samples": plan.len(),
        "guard": !args.no_guard,
        "guard_seen": guard_seen,
        "sched_fifo_priority": sched_fifo,
        "reflex": reflex,
        "ticks": ticks,
        "late_ticks": late,
        "unsent_commands": unsent,
        "longest_tick_ms": longest_ns as f64 * 1e-6,
        "tick_ms_histogram": durations.iter().map(|(k, v)| (k.to_string(), *v)).collect::<std::collections::BTreeMap<_, _>>(),
        "robot_time_s": (t_ns - t0) as f64 * 1e-9,
        "wall_time_s": (realtime::now_ns() - wall0) as f64 * 1e-9,
        "control_command_success_rate_min": lowest_rate,
        "control_command_success_rate_last": rate,
        "setpoints": {
            "samples": stats.samples, "from_guard": stats.from_guard, "from_plan": stats.from_plan,
            "blended": stats.blended, "modified": stats.modified,
            "corrected_taken": stats.corrected_taken, "corrected_refused": stats.corrected_refused,
            "blends": stats.blends, "guard_lost": stats.guard_lost, "lag_ns": stats.lag_ns,
            "late_ticks": stats.late_ticks, "lost_ticks": stats.lost_ticks,
            "unsent_ticks": stats.unsent_ticks,
        },
        "follower": {
            "ticks": follow.ticks, "blends": follow.blends, "blend_ticks": follow.blend_ticks,
            "guard_lost": follow.guard_lost, "rebased_blends": follow.rebased_blends,
            "blend_failures": follow.blend_failures, "late_ticks": follow.late_ticks,
            "lost_ticks": follow.lost_ticks, "longest_tick_ns": follow.longest_tick_ns,
            "repeated_ticks": follow.repeated_ticks, "unsent_ticks": follow.unsent_ticks,
        },
        "commanded_cycles": log.positions().len(),
        "extrapolated_cycles": log.extrapolated(),
        "guard_last_state": status.map(|s| state_name(s.state)),
        "guard_corrections": status.map_or(0, |s| s.corrections),
    });
    if let Some(path) = &args.log {
        write_log(path, &log, plan_start)?;
    }
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    println!("{text}");
    if let Some(path) = &args.summary {
        write_text(path, &text)?;
    }
    Ok(u8::from(reflex.is_some()))
}

/// Writes the commanded cycles as a joint CSV on the plan's clock (t = 0 at the plan's start).
fn write_log(
    path: &std::path::Path,
    log: &CommandedCycles,
    plan_start_ns: u64,
) -> Result<(), FrankaRunError> {
    let q = log.positions();
    let t = log.times_ns();
    if q.is_empty() {
        return Ok(());
    }
    let t0 = t[0] as f64 * 1e-9 - plan_start_ns as f64 * 1e-9;
    let flat: Vec<f64> = q.iter().flatten().copied().collect();
    let traj = JointTrajectory::new(t0, 1e-3, 7, flat, None, None)
        .map_err(|e| InputError::file(path, e.to_string()))?;
    Ok(write_text(path, &joint_csv(&traj, false))?)
}
