//! Test machinery shared by slipguard's tests (a dev-dependency only): [`Rng`], the one
//! deterministic generator, [`CountingAlloc`], the one counting global allocator,
//! [`worst_backward_differences`], a command stream judged as a Franka control box judges it,
//! [`plate_slide`], the cube-on-a-plate judge in an independent physics engine, and the
//! helpers every process test needs ([`Proc`], [`rows`]), and [`compile_and_run`] for C.

#![warn(missing_docs)]

mod alloc;
mod c;
mod differences;
mod plate;
mod process;
mod rng;

pub use alloc::{CountingAlloc, counted, live_bytes, peak_bytes, reset_peak};
pub use c::compile_and_run;
pub use differences::worst_backward_differences;
pub use plate::{PLATE_HALF_T, Pose, plate_slide, plate_slide_series, rapier_pose};
pub use process::{Proc, rows, rows_of};
pub use rng::Rng;

use std::path::{Path, PathBuf};

/// A data file of the repository by name: the built-in scenarios' grasps and robots live
/// with the library that embeds them (`src/scenario/data/`), the test-only grasps and the
/// reference data in `tests/data/`; the first that has `name`, else the second's path.
pub fn data_file(name: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scenario = root.join("src/scenario/data").join(name);
    if scenario.exists() {
        scenario
    } else {
        root.join("tests/data").join(name)
    }
}
