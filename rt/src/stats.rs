//! Cycle-time statistics without allocation: a histogram of 100 ns bins up to 20 ms
//! (allocated once and written through at start-up, so that recording a duration never
//! touches a page for the first time), plus the exact maximum.

/// Width of a bin (ns).
pub const BIN_NS: u64 = 100;
/// Bins (the last one collects everything from 20 ms on).
pub const BINS: usize = 200_000;

/// A histogram of durations (ns).
#[derive(Debug, Clone)]
pub struct Histogram {
    bins: Vec<u32>,
    count: u64,
    max: u64,
    sum: u128,
}

/// Percentiles of a histogram (ns); each is the upper edge of its bin, except `max`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Summary {
    /// Samples.
    pub count: u64,
    /// Median.
    pub p50: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Largest (exact).
    pub max: u64,
    /// Mean.
    pub mean: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

impl Histogram {
    /// An empty histogram, its 800 kB of bins resident: `vec![0; n]` comes from `calloc`,
    /// whose zero pages the kernel maps only when first written — a sidecar without
    /// `--lock-memory` then grew its resident memory by a page each time a cycle took a
    /// duration it had not taken before (the soak's slow growth), and took a page fault in
    /// that cycle. Every page is written here, volatile so that the writes are not elided.
    pub fn new() -> Self {
        let mut bins = vec![0u32; BINS];
        for b in bins.iter_mut() {
            // SAFETY: `b` is a valid, aligned, exclusive reference.
            unsafe { std::ptr::write_volatile(b, 0) };
        }
        Self {
            bins,
            count: 0,
            max: 0,
            sum: 0,
        }
    }

    /// Adds one duration (ns). No allocation.
    pub fn record(&mut self, ns: u64) {
        let i = ((ns / BIN_NS) as usize).min(BINS - 1);
        if let Some(b) = self.bins.get_mut(i) {
            *b = b.saturating_add(1);
        }
        self.count += 1;
        self.max = self.max.max(ns);
        self.sum += u128::from(ns);
    }

    /// The largest duration recorded (ns).
    pub fn max(&self) -> u64 {
        self.max
    }

    /// Samples recorded.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Samples recorded above `ns` (to the bin: those in bins that start at or above it).
    pub fn count_above(&self, ns: u64) -> u64 {
        let first = usize::try_from(ns.div_ceil(BIN_NS)).unwrap_or(BINS);
        self.bins.iter().skip(first).map(|&b| u64::from(b)).sum()
    }

    fn quantile(&self, p: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((p * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0u64;
        for (i, &b) in self.bins.iter().enumerate() {
            seen += u64::from(b);
            if seen >= rank {
                return ((i as u64 + 1) * BIN_NS).min(self.max);
            }
        }
        self.max
    }

    /// Median, p99, p99.9, max and mean.
    pub fn summary(&self) -> Summary {
        Summary {
            count: self.count,
            p50: self.quantile(0.5),
            p99: self.quantile(0.99),
            p999: self.quantile(0.999),
            max: self.max,
            mean: if self.count == 0 {
                0
            } else {
                (self.sum / u128::from(self.count)) as u64
            },
        }
    }
}
