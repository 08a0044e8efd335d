//! `slipguard scenario task1|task2 --out DIR [--robot panda|fr3]`: write a built-in
//! scenario's grasp and trajectory.

use std::path::PathBuf;

use slipguard::io::InputError;
use slipguard::io::trajectory_csv::{joint_csv, write_text};
use slipguard::scenario::{Task, scenario};

/// Arguments of `slipguard scenario`.
#[derive(clap::Args, Debug)]
pub struct ScenarioArgs {
    /// task1 (cube on a plate) or task2 (pinched cube).
    pub task: String,
    /// Folder to write grasp.toml and trajectory.csv into (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// The built-in robot: `panda` or `fr3` (the same kinematics, so the same joint
    /// trajectory; the FR3's own limits, which the trajectory is checked against).
    #[arg(long, default_value = "panda")]
    pub robot: String,
}

/// Runs `slipguard scenario`.
pub fn run(args: &ScenarioArgs) -> Result<(), InputError> {
    let task = Task::parse(&args.task).ok_or_else(|| {
        InputError::field(
            &args.out,
            None,
            "task",
            format!("expected task1 or task2, found `{}`", args.task),
        )
    })?;
    let s = scenario(task)
        .map_err(|e| InputError::file(&args.out, format!("built-in scenario failed: {e}")))?;
    let chain = slipguard::robot::builtin(&args.robot).ok_or_else(|| {
        InputError::field(
            std::path::Path::new("command line"),
            None,
            "--robot",
            format!("expected panda or fr3, found `{}`", args.robot),
        )
    })?;
    let line = "robot = \"panda\"";
    if s.grasp_toml.matches(line).count() != 1 {
        return Err(InputError::file(
            &args.out,
            "the built-in grasp has no single `robot = \"panda\"` line to change",
        ));
    }
    let grasp_text = s
        .grasp_toml
        .replacen(line, &format!("robot = \"{}\"", args.robot), 1);
    if let Some((i, v)) = slipguard::guard::plan::first_limit_violation(&chain, &s.trajectory) {
        return Err(InputError::file(
            &args.out,
            format!(
                "the built-in trajectory breaks a limit of {} at sample {i}: {v}",
                chain.name()
            ),
        ));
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
