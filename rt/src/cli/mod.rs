//! Command-line parsing and dispatch. Exit codes (INTERFACES.md): 0 success, 1 the guard
//! could not make the trajectory safe, 2 bad input; 3 shared memory could not be set up
//! (sidecar, sim).

mod analyze;
mod demo;
mod demo_online;
mod gsfs;
mod optimize;
mod plot;
mod scenario;
mod text;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// slipguard: predicts the inertial wrench on a grasped object along a robot trajectory and
/// keeps it inside what the grasp can resist.
#[derive(Parser, Debug)]
#[command(name = "slipguard", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Build the grasp spatial force space (H-representation) and store it.
    Gsfs(GsfsArgs),
    /// Predict the object's motion, required wrench and slip margin along a trajectory.
    Analyze(AnalyzeArgs),
    /// Correct a trajectory so that the object does not slip (paper Fig. 3).
    Optimize(optimize::OptimizeArgs),
    /// Write a built-in scenario (the paper's tasks): grasp.toml and trajectory.csv.
    Scenario(scenario::ScenarioArgs),
    /// The 1 kHz online guard process on the shared-memory services.
    Sidecar(slipguard_rt::sidecar::SidecarArgs),
    /// A simulated robot that plays a trajectory on the same services.
    Sim(slipguard_rt::sim::SimArgs),
    /// Run the guard end to end on a built-in scenario: sidecar and simulated robot as two
    /// processes (or, with --offline, the offline guard).
    Demo {
        /// Scenario: task1 or task2.
        #[arg(default_value = "task1")]
        task: String,
        /// Run the offline guard (optimize) instead of the online sidecar.
        #[arg(long)]
        offline: bool,
    },
}

/// Arguments of `slipguard gsfs`.
#[derive(clap::Args, Debug)]
pub struct GsfsArgs {
    /// Grasp file (TOML, INTERFACES.md).
    pub grasp: PathBuf,
    /// Write the H-representation (JSON, INTERFACES.md) here.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

/// Arguments of `slipguard analyze`.
#[derive(clap::Args, Debug)]
pub struct AnalyzeArgs {
    /// Grasp file (TOML, INTERFACES.md).
    #[arg(long)]
    pub grasp: PathBuf,
    /// Joint (`t,q1..q7[,dq..,ddq..]`) or Cartesian (`t,x,y,z,qw,qx,qy,qz`) trajectory CSV.
    #[arg(long)]
    pub trajectory: PathBuf,
    /// Write the machine-readable report (JSON) here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Use this stored GSFS (from `slipguard gsfs -o`) instead of building it from the grasp.
    #[arg(long)]
    pub gsfs: Option<PathBuf>,
    /// Draw velocities, wrenches with their safe bands, and the margin (.png or .svg).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Report joint position, velocity and acceleration limit violations as warnings
    /// instead of rejecting the trajectory.
    #[arg(long)]
    pub allow_limit_violations: bool,
    /// Also check the flagged and near-boundary samples under the exact (second-order)
    /// friction cones: the friction each needs under the pyramid model and under the exact
    /// cones, to show how conservative the pyramid is on this trajectory.
    #[arg(long)]
    pub exact: bool,
    /// Samples checked by `--exact` at most.
    #[arg(long, default_value_t = 64)]
    pub exact_samples: usize,
    /// Step (s) a joint file with irregular time stamps is resampled to (default: its
    /// smallest step).
    #[arg(long)]
    pub dt: Option<f64>,
}

/// Parses the command line, runs the command and maps its outcome to an exit code.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Gsfs(a) => gsfs::run(&a),
        Command::Scenario(a) => scenario::run(&a),
        Command::Optimize(a) => match optimize::run(&a) {
            Ok(true) => Ok(()),
            Ok(false) => return ExitCode::from(1),
            Err(e) => Err(e),
        },
        Command::Analyze(a) => analyze::run(&a),
        Command::Demo { task, offline } => {
            let r = if offline {
                demo::run_offline(&task)
            } else {
                demo_online::run(&task)
            };
            match r {
                Ok(true) => Ok(()),
                Ok(false) => return ExitCode::from(1),
                Err(e) => Err(e),
            }
        }
        Command::Sidecar(a) => match slipguard_rt::sidecar::run(&a) {
            Ok(_) => Ok(()),
            Err(slipguard_rt::sidecar::SidecarError::Input(e)) => Err(e),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(3);
            }
        },
        Command::Sim(a) => match slipguard_rt::sim::run(&a) {
            Ok(_) => Ok(()),
            Err(slipguard_rt::sim::SimError::Input(e)) => Err(e),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(3);
            }
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
