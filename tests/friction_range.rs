//! Friction known only as a range (`mu = [lo, hi]`, `torsion = [lo, hi]` in a grasp file,
//! `docs/friction.md`): the guard keeps the bottoms, and that is right — a wrench the
//! bottoms' GSFS holds is held by the LP oracle (not the GSFS code) at every friction in the
//! ranges, soft fingers included; the whole trajectory's friction factor agrees with the
//! oracle's per-sample factors; and Task 1 planned for `mu = [0.25, 0.35]` keeps the cube on
//! its plate in rapier (an independent physics engine) at μ = 0.25, where the plan made for
//! μ = 0.35 does not.

mod common;

use common::Rng;
use slipguard::grasp::{
    Contact, FrictionModel, Generators, Gsfs, PyramidOracle, ScaledWrench, friction_utilisation,
};
use slipguard::guard::{GuardOptions, optimize};
use slipguard::io::parse_grasp;
use slipguard::margin::{evaluate, friction_needed};
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use std::path::Path;

/// Task 1's grasp file with every `mu = 0.35` replaced by `mu`.
fn task1_with(mu: &str) -> String {
    let s = scenario(Task::Task1).unwrap();
    s.grasp_toml.replace("\nmu = 0.35", &format!("\nmu = {mu}"))
}

#[test]
fn a_range_is_read_as_its_bottom_and_top_and_a_bad_one_is_refused_naming_the_field() {
    let g = parse_grasp(&task1_with("[0.25, 0.35]"), Path::new("g.toml")).unwrap();
    assert!(g.has_friction_range());
    assert!(g.contacts.iter().all(|c| c.mu == 0.25));
    assert!(g.contacts_top.iter().all(|c| c.mu == 0.35));
    let exact = parse_grasp(&task1_with("0.35"), Path::new("g.toml")).unwrap();
    assert!(!exact.has_friction_range() && exact.contacts == exact.contacts_top);
    let point = parse_grasp(&task1_with("[0.3, 0.3]"), Path::new("g.toml")).unwrap();
    assert!(!point.has_friction_range());
    for bad in [
        "[0.35, 0.25]",
        "[-0.1, 0.2]",
        "[0.2]",
        "[0.1, 0.2, 0.3]",
        "[0.1, nan]",
        "nan",
    ] {
        let e = parse_grasp(&task1_with(bad), Path::new("g.toml")).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("contact[0].mu") && text.contains("line") && text.contains("0 ≤ lo ≤ hi"),
            "{bad}: {text}"
        );
    }
    let soft =
        task1_with("0.35").replacen("\nmu = 0.35", "\nmu = 0.35\ntorsion = [0.004, 0.002]", 1);
    let e = parse_grasp(&soft, Path::new("g.toml")).unwrap_err();
    assert!(e.to_string().contains("contact[0].torsion"), "{e}");
}

/// The contacts with every μ and μ_r at `u` ∈ [0, 1] of the way from `lo` to `hi`.
fn between(lo: &[Contact], hi: &[Contact], u: f64) -> Vec<Contact> {
    lo.iter()
        .zip(hi)
        .map(|(a, b)| Contact {
            mu: a.mu + u * (b.mu - a.mu),
            torsion: a.torsion + u * (b.torsion - a.torsion),
            ..*a
        })
        .collect()
}

#[test]
fn what_the_bottoms_hold_the_lp_oracle_holds_at_every_friction_in_the_ranges() {
    // Task 1's point contacts, and the same as soft fingers (μ_r in [1, 4] mm), bounded
    // (20 N) and resting.
    let g = parse_grasp(&task1_with("[0.2, 0.5]"), Path::new("g.toml")).unwrap();
    let soft = |cs: &[Contact], r: f64, fmax: f64| -> Vec<Contact> {
        cs.iter()
            .map(|c| Contact {
                torsion: r,
                normal_force: fmax,
                ..*c
            })
            .collect()
    };
    let grasps = [
        ("point, resting", g.contacts.clone(), g.contacts_top.clone()),
        (
            "soft finger, 20 N",
            soft(&g.contacts, 0.001, 20.0),
            soft(&g.contacts_top, 0.004, 20.0),
        ),
    ];
    let mut rng = Rng::new(28);
    for (name, lo, hi) in grasps {
        let (gs, _) = Gsfs::build(&lo, &g.gsfs).unwrap();
        let oracles: Vec<PyramidOracle> = [0.0, 0.3, 0.7, 1.0]
            .iter()
            .map(|&u| PyramidOracle::new(Generators::new(&between(&lo, &hi, u), &g.gsfs).unwrap()))
            .collect();
        let top = Gsfs::build(&hi, &g.gsfs).unwrap().0;
        let (mut held, mut only_top) = (0, 0);
        for _ in 0..400 {
            // Wrenches around the weight of a few hundred grams, scaled (N).
            let w: ScaledWrench = [
                rng.uniform(-2.0, 2.0),
                rng.uniform(-2.0, 2.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-3.0, 3.0),
                rng.uniform(-3.0, 3.0),
                rng.uniform(0.0, 8.0),
            ];
            let m = gs.margin_scaled(&w);
            if m <= -1e-6 {
                held += 1;
                for (k, o) in oracles.iter().enumerate() {
                    assert!(
                        o.contains(&w).unwrap(),
                        "{name}: {w:?} held by the bottoms (margin {m:e}) but not at step {k} of the range"
                    );
                }
            } else if top.margin_scaled(&w) <= -1e-6 {
                only_top += 1;
            }
        }
        println!(
            "{name}: {held} of 400 wrenches held at the bottoms, {only_top} more only at the tops"
        );
        assert!(held > 20 && only_top > 20, "{name}: {held} {only_top}");
    }
}

#[test]
fn the_whole_trajectorys_friction_factor_is_the_oracles_largest_per_sample_factor() {
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, Path::new("g.toml")).unwrap();
    let (chain, object) = (panda::chain(), g.object());
    let mut p = Predictor::new(&chain, &object);
    let series = p.predict_joint_trajectory(&s.trajectory).unwrap();
    let kappa = friction_needed(&g.contacts, &g.gsfs, &series).factor();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    // The samples that bind: outside the GSFS at 0.1 % less friction.
    let less: Vec<Contact> = g
        .contacts
        .iter()
        .map(|c| c.with_friction_scaled(kappa * 0.999))
        .collect();
    let (gl, _) = Gsfs::build(&less, &g.gsfs).unwrap();
    let binding: Vec<usize> = evaluate(&gl, &series)
        .margins
        .iter()
        .enumerate()
        .filter(|(_, m)| **m > 0.0)
        .map(|(i, _)| i)
        .collect();
    assert!(!binding.is_empty());
    let lp = |i: usize| {
        friction_utilisation(
            &g.contacts,
            &g.gsfs,
            &gs.scale(&series.samples[i].wrench),
            FrictionModel::Pyramid,
        )
        .unwrap()
        .factor()
    };
    let worst_lp = binding.iter().map(|&i| lp(i)).fold(0.0, f64::max);
    // Every 20th sample: none needs more than the whole trajectory.
    let most = (0..series.samples.len())
        .step_by(20)
        .map(lp)
        .fold(0.0, f64::max);
    println!(
        "Task 1 needs κ = {kappa:.5} of μ = 0.35 (μ {:.4}); the LP oracle: {worst_lp:.5} at the {} binding samples, at most {most:.5} at every 20th",
        0.35 * kappa,
        binding.len()
    );
    assert!(kappa > 1.0, "Task 1's plan slips: {kappa}");
    assert!(
        (worst_lp - kappa).abs() <= 1.5e-3 * kappa,
        "{worst_lp} against {kappa}"
    );
    assert!(most <= kappa + 1e-4, "{most} against {kappa}");
}

#[test]
fn task1_planned_for_a_friction_range_holds_the_cube_in_rapier_at_the_bottom_of_it() {
    let s = scenario(Task::Task1).unwrap();
    let chain = panda::chain();
    let mut results = vec![];
    for mu in ["0.35", "[0.25, 0.35]"] {
        let g = parse_grasp(&task1_with(mu), Path::new("g.toml")).unwrap();
        let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
        let r = optimize(
            &chain,
            &g.object(),
            &gs,
            &s.trajectory,
            &GuardOptions::default(),
        )
        .unwrap();
        let poses = common::object_poses(&r.trajectory, &g.object());
        let slides: Vec<f32> = [0.35f32, 0.30, 0.25]
            .iter()
            .map(|&m| slipguard_test_support::plate_slide(&poses, m, 1e-3))
            .collect();
        let angle = r
            .corrections
            .iter()
            .map(|c| c.angle_deg.abs())
            .fold(0.0, f64::max);
        println!(
            "planned for mu = {mu}: {} corrections (largest {angle:.1}°), {} slow-downs, duration {:.3} → {:.3} s, unresolved {}; rapier slide at μ 0.35 / 0.30 / 0.25: {:.2} / {:.2} / {:.2} mm",
            r.corrections.len(),
            r.slowdowns.len(),
            r.duration_before,
            r.duration_after,
            r.unresolved.len(),
            slides[0] * 1e3,
            slides[1] * 1e3,
            slides[2] * 1e3
        );
        assert!(
            r.unresolved.is_empty() && r.limits_ok,
            "{mu}: {:?}",
            r.unresolved
        );
        results.push(slides);
    }
    // The range's plan holds the cube at every friction in the range (rapier's creep under a
    // sudden load is ~0.6 mm; `tests/physics.rs`), the nominal plan does not at the bottom.
    assert!(results[1].iter().all(|&d| d < 1e-3), "{:?}", results[1]);
    assert!(results[0][0] < 1e-3);
    assert!(
        results[0][2] > 1e-3,
        "the nominal plan at μ 0.25: {:?}",
        results[0]
    );
}
