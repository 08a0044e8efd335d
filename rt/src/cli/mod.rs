//! Command-line parsing and dispatch. Exit codes (docs/usage.md): 0 success, 1 the guard
//! could not make the trajectory safe, 2 bad input; 3 shared memory could not be set up
//! (sidecar, sim).

mod analyze;
mod demo;
mod demo_online;
#[cfg(feature = "franka")]
mod franka;
mod gsfs;
mod optimize;
mod plot;
mod scenario;
mod text;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use slipguard::io::{InputError, OutputError};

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
    /// A real Franka's 1 kHz joint-position loop (franka-rs) with the robot side in-process:
    /// moves to the plan's first pose and plays the plan through the guard.
    #[cfg(feature = "franka")]
    Franka(franka::FrankaArgs),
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
    /// Grasp file (TOML, docs/formats.md).
    pub grasp: PathBuf,
    /// Write the H-representation (JSON, docs/formats.md) here.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

/// Arguments of `slipguard analyze`.
#[derive(clap::Args, Debug)]
pub struct AnalyzeArgs {
    /// Grasp file (TOML, docs/formats.md).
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

/// Why a command failed, with the exit code it ends with (docs/usage.md: 2 bad input, 3
/// shared memory; 1, "not made safe", is an outcome, not an error).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A bad file, format or argument (exit code 2).
    #[error(transparent)]
    Input(#[from] InputError),
    /// An output file could not be written (exit code 2).
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A report could not be turned into JSON (exit code 2, as a bad value; serde_json
    /// fails only on a map with non-string keys, which no report has).
    #[error("{path}: cannot serialise the report: {source}")]
    Json {
        /// The report's file.
        path: PathBuf,
        /// serde_json's reason.
        #[source]
        source: serde_json::Error,
    },
    /// The sidecar stopped with an error (its own exit code).
    #[error(transparent)]
    Sidecar(#[from] slipguard_rt::sidecar::SidecarError),
    /// The simulated robot stopped with an error (its own exit code).
    #[error(transparent)]
    Sim(#[from] slipguard_rt::sim::SimError),
    /// The demo could not run to its end: a process it started failed or left no result
    /// (exit code 1: the demo did not show a clean run).
    #[error("demo: {0}")]
    Demo(String),
    /// `slipguard franka` could not run (2 bad input, 3 the robot or the services).
    #[cfg(feature = "franka")]
    #[error("franka: {0}")]
    Franka(#[from] franka::FrankaRunError),
}

impl CliError {
    /// The process's exit code for this error.
    pub fn exit_code(&self) -> u8 {
        use slipguard_rt::{sidecar::SidecarError, sim::SimError};
        match self {
            Self::Input(_) | Self::Output(_) | Self::Json { .. } => 2,
            Self::Sidecar(SidecarError::Input(_) | SidecarError::Output(_)) => 2,
            Self::Sim(SimError::Input(_) | SimError::Output(_)) => 2,
            Self::Sidecar(SidecarError::Ipc(_)) | Self::Sim(SimError::Ipc(_)) => 3,
            Self::Demo(_) => 1,
            #[cfg(feature = "franka")]
            Self::Franka(franka::FrankaRunError::Input(_) | franka::FrankaRunError::Output(_)) => 2,
            #[cfg(feature = "franka")]
            Self::Franka(franka::FrankaRunError::Setup(_)) => 3,
        }
    }

    /// The JSON text of `value` for the report at `path`, or why not.
    pub fn json<T: serde::Serialize>(path: &std::path::Path, value: &T) -> Result<String, Self> {
        serde_json::to_string_pretty(value).map_err(|source| Self::Json {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// Parses the command line, runs the command and maps its outcome to an exit code.
pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let safe = |r: Result<bool, CliError>| r.map(|ok| if ok { 0 } else { 1 });
    let done = |r: Result<(), CliError>| r.map(|()| 0);
    let result = match cli.command {
        Command::Gsfs(a) => done(gsfs::run(&a)),
        Command::Scenario(a) => done(scenario::run(&a)),
        Command::Optimize(a) => safe(optimize::run(&a)),
        Command::Analyze(a) => done(analyze::run(&a)),
        Command::Demo { task, offline } => safe(if offline {
            demo::run_offline(&task)
        } else {
            demo_online::run(&task)
        }),
        Command::Sidecar(a) => done(slipguard_rt::sidecar::run(&a).map(drop).map_err(Into::into)),
        Command::Sim(a) => done(slipguard_rt::sim::run(&a).map(drop).map_err(Into::into)),
        #[cfg(feature = "franka")]
        Command::Franka(a) => franka::run(&a).map_err(Into::into),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
