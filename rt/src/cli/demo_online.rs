//! The online demo: `slipguard sidecar` and `slipguard sim` as two processes on a private
//! service prefix, then the executed trajectory analysed again offline.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use slipguard::grasp::Gsfs;
use slipguard::io::InputError;

use super::CliError;
use slipguard::io::parse_grasp;
use slipguard::io::{ReadOptions, joint_csv, read_trajectory, write_text};
use slipguard::margin::{MarginSeries, evaluate};
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::{JointTrajectory, Trajectory};

use slipguard_rt::sidecar::SidecarStats;
use slipguard_rt::sim::SimSummary;

fn fail(msg: impl Into<String>) -> CliError {
    CliError::Demo(msg.into())
}

/// Largest step between consecutive samples relative to what the limits allow in one step:
/// `max |Δq|/(q̇_max dt)`, `max |Δq̇|/(q̈_max dt)`, `max |Δq̈|/(jerk_max dt)` over joints.
pub fn continuity(t: &JointTrajectory) -> [f64; 3] {
    let l = panda::limits();
    let dt = t.dt();
    let (q, dq, ddq) = (t.positions(), t.velocities(), t.accelerations());
    let mut worst = [0.0f64; 3];
    for i in 1..t.len() {
        for j in 0..7 {
            let k = i * 7 + j;
            worst[0] = worst[0].max((q[k] - q[k - 7]).abs() / (l.dq_max[j] * dt));
            worst[1] = worst[1].max((dq[k] - dq[k - 7]).abs() / (l.ddq_max[j] * dt));
            worst[2] = worst[2].max((ddq[k] - ddq[k - 7]).abs() / (l.dddq_max[j] * dt));
        }
    }
    worst
}

fn wait(child: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let t = Instant::now();
    while t.elapsed() < limit {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

fn terminate(child: &mut Child) {
    // SAFETY: plain syscall on our own child.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    if wait(child, Duration::from_secs(5)).is_none() {
        let _ = child.kill();
        let _ = child.wait();
    }
}

fn margins(gsfs: &Gsfs, p: &mut Predictor, t: &JointTrajectory) -> Result<MarginSeries, CliError> {
    let s = p
        .predict_joint_trajectory(t)
        .map_err(|e| fail(e.to_string()))?;
    Ok(evaluate(gsfs, &s))
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1e3
}

/// Runs the online demo of `task`; `Ok(true)` when the executed trajectory is clean and
/// continuous.
pub fn run(task: &str) -> Result<bool, CliError> {
    let t = Task::parse(task).ok_or_else(|| {
        InputError::argument("task", format!("expected task1 or task2, found `{task}`"))
    })?;
    let s = scenario(t).map_err(|e| fail(e.to_string()))?;
    let dir: PathBuf = std::env::temp_dir().join(format!("slipguard-demo-{}", std::process::id()));
    std::fs::create_dir_all(&dir)
        .map_err(|e| fail(format!("cannot create {}: {e}", dir.display())))?;
    let (grasp_path, traj_path) = (dir.join("grasp.toml"), dir.join("trajectory.csv"));
    write_text(&grasp_path, s.grasp_toml)?;
    write_text(&traj_path, &joint_csv(&s.trajectory, true))?;
    let (stats_path, log_path, sum_path) = (
        dir.join("sidecar.json"),
        dir.join("executed.csv"),
        dir.join("sim.json"),
    );
    let grasp = parse_grasp(s.grasp_toml, &grasp_path)?;
    let (gsfs, gstats) =
        Gsfs::build(&grasp.contacts, &grasp.gsfs).map_err(|e| fail(e.to_string()))?;
    let (chain, object) = (panda::chain(), grasp.object());
    let mut p = Predictor::new(&chain, &object);
    let before = margins(&gsfs, &mut p, &s.trajectory)?;

    let exe = std::env::current_exe().map_err(|e| fail(format!("cannot find myself: {e}")))?;
    let prefix = format!("slipguard_demo_{}", std::process::id());
    let mut sidecar = Command::new(&exe)
        .args([
            "sidecar",
            "--quiet",
            "--lock-memory",
            "--priority",
            "80",
            "--cpu",
            "1",
        ])
        .args(["--prefix", &prefix, "--grasp"])
        .arg(&grasp_path)
        .arg("--stats")
        .arg(&stats_path)
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| fail(format!("cannot start the sidecar: {e}")))?;
    let sim = Command::new(&exe)
        .args(["sim", "--quiet", "--prefix", &prefix, "--trajectory"])
        .arg(&traj_path)
        .arg("--log")
        .arg(&log_path)
        .arg("--summary")
        .arg(&sum_path)
        .stdin(Stdio::null())
        .spawn();
    let mut sim = match sim {
        Ok(c) => c,
        Err(e) => {
            terminate(&mut sidecar);
            return Err(fail(format!("cannot start the simulated robot: {e}")));
        }
    };
    let sim_status = wait(&mut sim, Duration::from_secs(120));
    terminate(&mut sidecar);
    match sim_status {
        Some(st) if st.success() => {}
        Some(st) => return Err(fail(format!("the simulated robot failed: {st}"))),
        None => {
            let _ = sim.kill();
            return Err(fail("the simulated robot did not finish within 120 s"));
        }
    }
    let read = |p: &Path| {
        std::fs::read_to_string(p).map_err(|e| fail(format!("cannot read {}: {e}", p.display())))
    };
    let stats: SidecarStats =
        serde_json::from_str(&read(&stats_path)?).map_err(|e| fail(e.to_string()))?;
    let sum: SimSummary =
        serde_json::from_str(&read(&sum_path)?).map_err(|e| fail(e.to_string()))?;
    let executed = match read_trajectory(&log_path, &panda::chain(), ReadOptions::default())?
        .trajectory
    {
        Trajectory::Joint(j) => j,
        Trajectory::Cartesian(_) => return Err(fail("the executed log is not a joint trajectory")),
    };
    let after = margins(&gsfs, &mut p, &executed)?;
    let cont = continuity(&executed);
    let continuous = cont.iter().all(|&c| c <= 1.0 + 1e-9);
    // The executed trajectory is the plan's length plus what the slow-downs added, plus the
    // time past the end the robot went on at the last pose until it was there at rest.
    let added = executed.len() as i64 - s.trajectory.len() as i64;
    let lag_samples = (sum.lag_ns as f64 * 1e-9 / s.trajectory.dt()).round() as i64;
    let over_samples = (sum.overtime_ns as f64 * 1e-9 / s.trajectory.dt()).round() as i64;
    let on_plan = sum.end_error <= 1e-6;
    let clean = after.first_violation.is_none()
        && continuous
        && added == lag_samples + over_samples
        && on_plan;

    println!(
        "slipguard demo {task} — the online guard: sidecar and simulated robot as two processes on shared memory"
    );
    println!();
    println!(
        "  grasp            {} contacts, GSFS {:?} with {} facets",
        grasp.contacts.len(),
        gsfs.kind(),
        gstats.facets
    );
    println!(
        "  plan             {} samples at {} ms ({} s); lookahead 1024 samples at 1 ms (sim's defaults)",
        s.trajectory.len(),
        s.trajectory.dt() * 1e3,
        s.trajectory.duration()
    );
    match before.violations.first() {
        Some(v) => println!(
            "  slip predicted   {:.3}–{:.3} s, worst at {:.3} s (margin {:+.4}; offline analysis of the plan)",
            v.start, v.end, v.worst_t, v.worst_margin
        ),
        None => println!("  slip predicted   none"),
    }
    for c in &stats.correction_log {
        let rel = |ns: u64| (ns as f64 - sum.t_plan_ns as f64) * 1e-9;
        match c.kind.as_str() {
            "reach" => println!(
                "  corrected        t = {:.3} s: reoriented {:.1}°, offset reached over {:.3}–{:.3} s and held (margin {:+.4} → {:+.4})",
                rel(c.t_ns),
                c.angle_deg,
                rel(c.window_ns.0),
                rel(c.window_ns.1),
                c.margin_before,
                c.margin_after
            ),
            "release" => println!(
                "  released         the held offset over {:.3}–{:.3} s",
                rel(c.window_ns.0),
                rel(c.window_ns.1)
            ),
            "slow_down" => println!(
                "  slowed down      to {:.0}% of the plan's speed over {:.3}–{:.3} s (wall time), for the slip at plan time {:.3} s that no reorientation could reach in time",
                c.angle_deg * 100.0,
                rel(c.window_ns.0),
                rel(c.window_ns.1),
                rel(c.t_ns)
            ),
            _ => println!(
                "  release undone   it left t = {:.3} s at margin {:+.4} (the hold had {:+.4}); held again",
                rel(c.t_ns),
                c.margin_after,
                c.margin_before
            ),
        }
    }
    println!(
        "  executed         {} samples: {} from the guard's stream ({} modified), {} from the plan",
        sum.samples, sum.from_corrected, sum.modified, sum.from_plan
    );
    let c = &stats.cycle_ns;
    println!(
        "  cycle time       p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs ({} cycles)",
        us(c.p50),
        us(c.p99),
        us(c.p999),
        us(c.max),
        c.count
    );
    let (m, k) = (&stats.nominal_cycle_ns, &stats.correcting_cycle_ns);
    println!(
        "    nominal        p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs ({} cycles)",
        us(m.p50),
        us(m.p99),
        us(m.p999),
        us(m.max),
        m.count
    );
    if k.count > 0 {
        println!(
            "    correcting     p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs ({} cycles: reorientation, re-timing, re-prediction)",
            us(k.p50),
            us(k.p99),
            us(k.max),
            k.count
        );
    }
    println!(
        "  overruns         {} of {} cycles; {} rejected inputs; {}",
        stats.overruns, stats.cycles, stats.rejected_inputs, stats.realtime
    );
    println!(
        "  continuity       largest step / limit·dt: position {:.3}, velocity {:.3}, acceleration {:.3}",
        cont[0], cont[1], cont[2]
    );
    println!(
        "  re-analysed      executed min margin {:+.4} (plan {:+.4}), {}",
        after.worst_margin,
        before.worst_margin,
        if after.first_violation.is_none() {
            "no slip"
        } else {
            "SLIP"
        }
    );
    println!(
        "  duration         {:.3} s executed for a {:.3} s plan ({})",
        executed.duration(),
        s.trajectory.duration(),
        if lag_samples == 0 {
            "kept".to_string()
        } else {
            format!("+{:.0} ms by slowing down", sum.lag_ns as f64 * 1e-6)
        }
    );
    println!(
        "  end              {:.1e} rad from the plan's last pose, at rest{}",
        sum.end_error,
        if over_samples == 0 {
            String::new()
        } else {
            format!(
                ", {:.0} ms past the plan's end (the guard brought it back there)",
                sum.overtime_ns as f64 * 1e-6
            )
        }
    );
    println!("  files            {}", dir.display());
    println!();
    println!(
        "  result           {}",
        if clean {
            "clean: the executed trajectory keeps the object in the grasp and is continuous"
        } else {
            "NOT clean"
        }
    );
    Ok(clean)
}
