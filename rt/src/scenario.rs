//! `slipguard scenario task1|task2 --out DIR`: write a built-in scenario's grasp and
//! trajectory.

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
    std::fs::create_dir_all(&args.out)
        .map_err(|e| InputError::file(&args.out, format!("cannot create folder: {e}")))?;
    let grasp = args.out.join("grasp.toml");
    let traj = args.out.join("trajectory.csv");
    write_text(&grasp, s.grasp_toml)?;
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
