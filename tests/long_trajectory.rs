//! The offline guard on a long trajectory (issue 10): 600 s at 1 kHz of random fast moves
//! with the Task 1 cube, ~180 predicted slips. The result must be clean in a re-analysis
//! from scratch, inside every limit, continuous step by step, and the guard's heap must stay
//! within three times the input trajectory's own memory. (Its time is measured by the
//! criterion bench `optimize_long`, not here.)

mod common;

use slipguard::grasp::Gsfs;
use slipguard::guard::{GuardOptions, optimize};
use slipguard::io::parse_grasp;
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::pick_and_place;
use slipguard_test_support::{CountingAlloc, live_bytes, peak_bytes, reset_peak};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn six_hundred_seconds_with_many_slips_end_clean_in_bounded_memory() {
    let s = pick_and_place(600.0, 1).unwrap();
    let t = &s.trajectory;
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let chain = panda::chain();
    let obj = g.object();
    let input_bytes = 3 * t.len() * t.dof() * std::mem::size_of::<f64>();
    let before = {
        let mut p = Predictor::new(&chain, &obj);
        evaluate(&gs, &p.predict_joint_trajectory(t).unwrap())
    };
    let slips = before.violations.len();
    assert!(slips > 100, "{slips} predicted slips");

    let base = live_bytes();
    reset_peak();
    let r = optimize(&chain, &obj, &gs, t, &GuardOptions::default()).unwrap();
    let peak = peak_bytes();
    let added: f64 = r.slowdowns.iter().map(|s| s.added).sum();
    println!(
        "{} samples, {slips} slips: {} corrections, {} slow-downs (+{added:.3} s), {} iterations; \
         heap peak {:.1} MB with everything alive (input {:.1} MB, {:.2}×), {:.1} MB above it",
        t.len(),
        r.corrections.len(),
        r.slowdowns.len(),
        r.iterations,
        peak as f64 / 1e6,
        input_bytes as f64 / 1e6,
        peak as f64 / input_bytes as f64,
        (peak - base) as f64 / 1e6
    );
    assert!(
        peak <= 3 * input_bytes,
        "heap peak {peak} B > 3 × the input's {input_bytes} B"
    );

    // Resolved, and clean in a re-analysis from scratch.
    assert!(
        r.unresolved.is_empty() && r.slowdown.is_none(),
        "{:?}",
        r.unresolved
    );
    let out = &r.trajectory;
    let mut p = Predictor::new(&chain, &obj);
    let after = evaluate(&gs, &p.predict_joint_trajectory(out).unwrap());
    let safety = GuardOptions::default().reorient.safety;
    assert!(
        after.margins.iter().all(|&m| m <= -safety),
        "worst margin {}",
        after.worst_margin
    );
    // Inside every joint limit, and every step within limit·dt.
    common::assert_within_limits_and_steps(&chain, out);
    let dt = out.dt();
    // The time added is what the slow-downs say, in whole samples; the path still ends where
    // the input ends, at rest.
    assert!((r.duration_after - r.duration_before - added).abs() < 1e-6);
    assert_eq!(out.len(), t.len() + (added / dt).round() as usize);
    let (end_in, end_out) = (
        t.sample(t.len() - 1).unwrap(),
        out.sample(out.len() - 1).unwrap(),
    );
    assert_eq!(end_in.q, end_out.q);
}
