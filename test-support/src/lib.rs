//! Test machinery shared by slipguard's tests (a dev-dependency only): [`Rng`], the one
//! deterministic generator, and [`CountingAlloc`], the one counting global allocator.

#![warn(missing_docs)]

mod alloc;
mod rng;

pub use alloc::{CountingAlloc, counted, live_bytes, peak_bytes, reset_peak};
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
