//! File formats of the README's "File formats": the grasp file (TOML), trajectory files (CSV) and the
//! analysis report (JSON), with errors that name the file, line and field.

mod error;
pub mod grasp_file;
pub mod gsfs_file;
pub mod report;
pub mod resample;
pub mod trajectory_csv;

pub use error::{InputError, OutputError};
