//! The counting global allocator of the allocation tests, installed in each test binary
//! that includes this module (the allocator itself is `slipguard-test-support`'s).
#![allow(dead_code)]

use slipguard_test_support::CountingAlloc;
pub use slipguard_test_support::counted;

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;
