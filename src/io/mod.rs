//! File formats (docs/formats.md): the grasp file (TOML), trajectory files (CSV) and the
//! analysis report (JSON), with errors that name the file, line and field.
//!
//! The submodules (one per format) are private; what they hold is used from here
//! (`slipguard::io::read_grasp`).

mod error;
pub(crate) mod grasp_file;
pub(crate) mod gsfs_file;
pub(crate) mod report;
pub(crate) mod resample;
pub(crate) mod trajectory_csv;

pub use error::{InputError, OutputError};
pub use grasp_file::{
    GraspSpec, LimitQuantity, LimitSetting, RobotSpec, parse_grasp, read_grasp, robot_chain,
};
pub use gsfs_file::{GSFS_VERSION, gsfs_json, parse_gsfs, read_gsfs};
pub use report::{AnalysisReport, REPORT_VERSION, Series};
pub use resample::{Method, Uniform, resample_joints, smallest_step};
pub use trajectory_csv::{
    LoadedTrajectory, ReadOptions, SourceRows, cartesian_csv, joint_csv, mixed_joint_csv,
    parse_ros_json, parse_ros_yaml, parse_trajectory, quaternion_wxyz, read_trajectory, write_text,
};
