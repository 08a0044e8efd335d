//! `slipguard scenario task1|task2|fast-start1..6|pick-and-place --out DIR [--robot
//! panda|fr3] [--duration S --seed N]`: write a built-in scenario's grasp and trajectory.

use crate::cli::CliError;
use std::path::PathBuf;

use slipguard::io::InputError;
use slipguard::io::{joint_csv, write_text};
use slipguard::scenario::{FAST_STARTS, Scenario, Task, fast_start, pick_and_place, scenario};

/// Arguments of `slipguard scenario`.
#[derive(clap::Args, Debug)]
pub struct ScenarioArgs {
    /// task1 (cube on a plate), task2 (pinched cube), fast-start1 … fast-start6 (Task 1's
    /// cube, a fast move soon after rest), or pick-and-place (Task 1's cube, a long
    /// workload of random fast moves; see --duration and --seed), or ur5e-swing (Task 1's
    /// cube on a UR5e from its URDF, written beside the grasp).
    pub task: String,
    /// Duration of pick-and-place (s, default 60).
    #[arg(long, default_value_t = 60.0)]
    pub duration: f64,
    /// Seed of pick-and-place's moves (default 1).
    #[arg(long, default_value_t = 1)]
    pub seed: usize,
    /// Folder to write grasp.toml and trajectory.csv into (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// The built-in robot: `panda` or `fr3` (the same kinematics, so the same joint
    /// trajectory; the FR3's own limits, which the trajectory is checked against).
    #[arg(long, default_value = "panda")]
    pub robot: String,
}

/// The scenario `args.task` names.
fn build(args: &ScenarioArgs) -> Result<Scenario, InputError> {
    let failed = |e: slipguard::scenario::ScenarioError| {
        InputError::file(&args.out, format!("built-in scenario failed: {e}"))
    };
    if let Some(task) = Task::parse(&args.task) {
        return scenario(task).map_err(failed);
    }
    if args.task == "ur5e-swing" {
        // Written with its URDF: see `run`.
        return Err(InputError::file(
            &args.out,
            "ur5e-swing is written by `run`",
        ));
    }
    if args.task == "pick-and-place" {
        if !(args.duration.is_finite() && (3.0..=3600.0).contains(&args.duration)) {
            return Err(InputError::argument(
                "--duration",
                format!("expected 3 to 3600 s, found {}", args.duration),
            ));
        }
        return pick_and_place(args.duration, args.seed).map_err(failed);
    }
    if let Some(k) = args
        .task
        .strip_prefix("fast-start")
        .and_then(|k| k.parse::<usize>().ok())
        .filter(|k| (1..=FAST_STARTS).contains(k))
    {
        return fast_start(k - 1).map_err(failed);
    }
    Err(InputError::field(
        &args.out,
        None,
        "task",
        format!(
            "expected task1, task2, fast-start1 … fast-start{FAST_STARTS}, pick-and-place or ur5e-swing, found `{}`",
            args.task
        ),
    ))
}

/// Writes the UR5e scenario: grasp.toml, ur5e.urdf beside it, trajectory.csv.
fn run_ur5e(args: &ScenarioArgs) -> Result<(), CliError> {
    let (grasp_text, urdf, traj) = slipguard::scenario::ur5e_swing()
        .map_err(|e| InputError::file(&args.out, format!("built-in scenario failed: {e}")))?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| InputError::file(&args.out, format!("cannot create folder: {e}")))?;
    let grasp = args.out.join("grasp.toml");
    let urdf_path = args.out.join("ur5e.urdf");
    let path = args.out.join("trajectory.csv");
    write_text(&grasp, grasp_text)?;
    write_text(&urdf_path, urdf)?;
    write_text(&path, &joint_csv(&traj, true))?;
    println!("grasp       {}", grasp.display());
    println!("robot       {} (6 joints)", urdf_path.display());
    println!(
        "trajectory  {} ({} samples, {} s)",
        path.display(),
        traj.len(),
        traj.duration()
    );
    Ok(())
}

/// Runs `slipguard scenario`.
pub fn run(args: &ScenarioArgs) -> Result<(), CliError> {
    if args.task == "ur5e-swing" {
        return run_ur5e(args);
    }
    let s = build(args)?;
    let chain = slipguard::robot::builtin(&args.robot).ok_or_else(|| {
        InputError::argument(
            "--robot",
            format!("expected panda or fr3, found `{}`", args.robot),
        )
    })?;
    let line = "robot = \"panda\"";
    if s.grasp_toml.matches(line).count() != 1 {
        return Err(InputError::file(
            &args.out,
            "the built-in grasp has no single `robot = \"panda\"` line to change",
        )
        .into());
    }
    let grasp_text = s
        .grasp_toml
        .replacen(line, &format!("robot = \"{}\"", args.robot), 1);
    if let Some((i, v)) = slipguard::guard::first_limit_violation(&chain, &s.trajectory) {
        return Err(InputError::file(
            &args.out,
            format!(
                "the built-in trajectory breaks a limit of {} at sample {i}: {v}",
                chain.name()
            ),
        )
        .into());
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| InputError::file(&args.out, format!("cannot create folder: {e}")))?;
    let grasp = args.out.join("grasp.toml");
    let traj = args.out.join("trajectory.csv");
    write_text(&grasp, &grasp_text)?;
    write_text(&traj, &joint_csv(&s.trajectory, true))?;
    println!("grasp       {}", grasp.display());
    println!(
        "trajectory  {} ({} samples, {} s)",
        traj.display(),
        s.trajectory.len(),
        s.trajectory.duration()
    );
    Ok(())
}
