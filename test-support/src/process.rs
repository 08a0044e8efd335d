//! Child processes and joint rows as the tests use them.

use std::process::Child;

/// A child process killed (and reaped) when dropped, so that a failing test leaves no
/// sidecar or simulated robot behind.
#[derive(Debug)]
pub struct Proc(pub Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl std::ops::Deref for Proc {
    type Target = Child;
    fn deref(&self) -> &Child {
        &self.0
    }
}

impl std::ops::DerefMut for Proc {
    fn deref_mut(&mut self) -> &mut Child {
        &mut self.0
    }
}

/// Rows of the payloads' 7 joint slots from a flat slice of `dof` joints a row (rad, rad/s
/// or rad/s²; unused slots 0, a trailing partial row dropped).
pub fn rows_of(v: &[f64], dof: usize) -> Vec<[f64; 7]> {
    v.chunks_exact(dof.max(1))
        .map(|c| std::array::from_fn(|k| c.get(k).copied().unwrap_or(0.0)))
        .collect()
}

/// Rows of 7 joints from a flat slice of 7 a row ([`rows_of`] with 7).
pub fn rows(v: &[f64]) -> Vec<[f64; 7]> {
    rows_of(v, 7)
}
