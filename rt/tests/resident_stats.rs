//! The sidecar's cycle-time histograms are resident from the start: recording durations
//! over the whole range (every bin once, as a long soak eventually does) does not grow the
//! process's anonymous resident memory. A lazily mapped histogram grows it by its 800 kB
//! (the soak's slow growth before the fix). Linux only (`/proc/self/status`); one test in
//! its own binary, so that no other test allocates meanwhile.

use slipguard_rt::stats::{BIN_NS, BINS, Histogram};

fn rss_anon_kib() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    s.lines()
        .find_map(|l| l.strip_prefix("RssAnon:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("an RssAnon line")
}

#[test]
fn recording_every_bin_grows_no_resident_memory() {
    let bins_kib = (BINS * 4 / 1024) as u64;
    let mut h = Histogram::new();
    let before = rss_anon_kib();
    for i in 0..BINS as u64 {
        h.record(i * BIN_NS + BIN_NS / 2);
    }
    let after = rss_anon_kib();
    assert_eq!(h.count(), BINS as u64);
    println!(
        "RssAnon {before} kB → {after} kB after recording all {BINS} bins ({bins_kib} kB of bins)"
    );
    // A tenth of the bins' size: page-granular noise, not the bins being mapped.
    assert!(
        after <= before + bins_kib / 10,
        "recording grew RssAnon by {} kB (the bins are {bins_kib} kB)",
        after.saturating_sub(before)
    );
}
