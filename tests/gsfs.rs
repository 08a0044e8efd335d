//! The grasp spatial force space against independent facts: an LP oracle on the generator
//! weights, brute-force generator sums, exact friction cones (SOCP), and the physics of the
//! paper's Task 1.

mod common;

use nalgebra::{Rotation3, Vector3};
use slipguard::grasp::FACET_TOLERANCE;
use slipguard::grasp::{Contact, Generators, Gsfs, GsfsKind, GsfsOptions, ScaledWrench};
use slipguard::grasp::{ExactOracle, PyramidOracle, Ray};
use slipguard::io::{GraspSpec, read_grasp};
use slipguard::spatial::Force;

type W = ScaledWrench;

fn dot(a: &W, b: &W) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn grasp(name: &str) -> GraspSpec {
    read_grasp(&common::data(name)).unwrap()
}

struct Case {
    name: &'static str,
    gsfs: Gsfs,
    gens: Generators,
    spec: GraspSpec,
}

fn case(name: &'static str) -> Case {
    let spec = grasp(name);
    let (gsfs, stats) = Gsfs::build(&spec.contacts, &spec.gsfs).unwrap();
    println!(
        "{name}: {:?}, {} facets, {} vertices, dim {}, built in {:?}",
        gsfs.kind(),
        stats.facets,
        stats.vertices,
        stats.dim,
        stats.build_time
    );
    let gens = Generators::new(&spec.contacts, &spec.gsfs).unwrap();
    Case {
        name,
        gsfs,
        gens,
        spec,
    }
}

fn cases() -> Vec<Case> {
    vec![
        case("task1_cube.toml"),
        case("task2_pinch.toml"),
        case("three_finger.toml"),
    ]
}

/// An interior point: the sum of each contact's generator centroid (with the origin for a
/// bounded pyramid).
fn centre(c: &Case) -> W {
    let mut out = [0.0; 6];
    for s in &c.gens.sets {
        let k = s.len() as f64
            + if c.gens.kind == GsfsKind::Polytope {
                1.0
            } else {
                0.0
            };
        for g in s {
            for i in 0..6 {
                out[i] += g[i] / k;
            }
        }
    }
    out
}

/// Distance along `d` from `c` to the boundary, from the H-representation.
fn h_ray(g: &Gsfs, c: &W, d: &W) -> f64 {
    g.rows()
        .filter(|(a, _)| dot(a, d) > 1e-15)
        .map(|(a, b)| (b - dot(&a, c)) / dot(&a, d))
        .fold(f64::INFINITY, f64::min)
}

fn unit(rng: &mut common::Rng) -> W {
    let v: W = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
    let n = dot(&v, &v).sqrt();
    v.map(|x| x / n)
}

fn h_contains(g: &Gsfs, w: &W) -> bool {
    g.margin_scaled(w) <= 0.0
}

fn agreement(c: &Case, near: bool, count: usize, seed: u64) -> (usize, usize) {
    let oracle = PyramidOracle::new(c.gens.clone());
    let ctr = centre(c);
    let mut rng = common::Rng::new(seed);
    let (mut inside, mut disagree) = (0, 0);
    let mut done = 0;
    while done < count {
        let d = unit(&mut rng);
        let rho = h_ray(&c.gsfs, &ctr, &d);
        if !rho.is_finite() {
            continue; // a cone's recession direction: no boundary along it
        }
        let t = if near {
            1.0 + rng.uniform(-0.05, 0.05)
        } else {
            rng.uniform(0.0, 2.0)
        };
        let w: W = std::array::from_fn(|i| ctr[i] + t * rho * d[i]);
        let ours = h_contains(&c.gsfs, &w);
        let theirs = oracle.contains(&w).unwrap();
        inside += ours as usize;
        if ours != theirs {
            disagree += 1;
            eprintln!(
                "{}: disagreement at t = {t}: H-rep {ours}, LP {theirs}",
                c.name
            );
        }
        done += 1;
    }
    (inside, disagree)
}

#[test]
fn lp_oracle_agrees_on_random_wrenches() {
    for (k, c) in cases().iter().enumerate() {
        let (inside, bad) = agreement(c, false, 2000, 100 + k as u64);
        println!(
            "{}: 2000 random wrenches, {inside} inside, {bad} disagreements",
            c.name
        );
        assert!(inside > 500 && inside < 1500, "{}: {inside} inside", c.name);
        assert_eq!(bad, 0, "{}", c.name);
    }
}

#[test]
fn lp_oracle_agrees_on_near_boundary_wrenches() {
    for (k, c) in cases().iter().enumerate() {
        let (inside, bad) = agreement(c, true, 2000, 200 + k as u64);
        println!(
            "{}: 2000 wrenches within 5% of the boundary, {inside} inside, {bad} disagreements",
            c.name
        );
        assert_eq!(bad, 0, "{}", c.name);
    }
}

#[test]
fn lp_ray_distances_match_the_h_representation() {
    for c in cases() {
        let oracle = PyramidOracle::new(c.gens.clone());
        let ctr = centre(&c);
        let mut rng = common::Rng::new(7);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let d = unit(&mut rng);
            let rho = h_ray(&c.gsfs, &ctr, &d);
            match oracle.ray(&ctr, &d).unwrap() {
                Ray::Finite(s) => worst = worst.max((s - rho).abs() / rho.abs().max(1e-3)),
                Ray::Unbounded => {
                    assert!(rho.is_infinite(), "{}: LP unbounded, H-rep {rho}", c.name)
                }
                Ray::Infeasible => panic!("{}: centre outside", c.name),
            }
        }
        println!(
            "{}: largest relative ray-distance difference H-rep vs LP {worst:.1e}",
            c.name
        );
        assert!(worst < 1e-6, "{}: {worst}", c.name);
    }
}

#[test]
fn every_facet_is_a_real_facet_and_no_generator_violates_it() {
    for c in cases() {
        let mut worst_violation = f64::NEG_INFINITY;
        // Brute force: every sum of one generator (or the origin) per contact.
        let mut sums: Vec<W> = vec![[0.0; 6]];
        for s in &c.gens.sets {
            let mut opts: Vec<W> = s.clone();
            if c.gens.kind == GsfsKind::Polytope {
                opts.push([0.0; 6]);
            }
            sums = match c.gens.kind {
                GsfsKind::Polytope => sums
                    .iter()
                    .flat_map(|a| {
                        opts.iter()
                            .map(move |g| std::array::from_fn(|i| a[i] + g[i]))
                    })
                    .collect(),
                GsfsKind::Cone => sums.iter().chain(opts.iter()).copied().collect(),
            };
        }
        for (k, (a, b)) in c.gsfs.rows().enumerate() {
            let top = sums
                .iter()
                .map(|v| dot(&a, v))
                .fold(f64::NEG_INFINITY, f64::max);
            worst_violation = worst_violation.max(top - b);
            assert!(
                (top - b).abs() <= FACET_TOLERANCE,
                "{}: facet {k} is {} from the generators",
                c.name,
                top - b
            );
            assert_eq!(
                c.gens.face_dimension(&a),
                5,
                "{}: facet {k} is not 5-dimensional",
                c.name
            );
            assert!((dot(&a, &a) - 1.0).abs() < 1e-12);
        }
        println!(
            "{}: {} facets, all 5-D faces; worst generator excess {worst_violation:.1e}",
            c.name,
            c.gsfs.facets()
        );
    }
}

fn task1() -> Case {
    case("task1_cube.toml")
}

fn force(f: Vector3<f64>) -> Force {
    Force::new(Vector3::zeros(), f)
}

#[test]
fn resting_cube_is_inside_with_a_margin() {
    let c = task1();
    let w = force(Vector3::new(0.0, 0.0, 0.037 * 9.81));
    let m = c.gsfs.margin(&w);
    println!("resting margin {m}");
    assert!(m < -0.1, "{m}");
}

#[test]
fn paper_slip_instant_is_outside() {
    let c = task1();
    let m = c.gsfs.margin(&force(Vector3::new(-0.105, 0.0, 0.279)));
    assert!(m > 0.0, "{m}");
    assert!(
        !PyramidOracle::new(c.gens.clone())
            .contains(&[0.0, 0.0, 0.0, -0.105, 0.0, 0.279])
            .unwrap()
    );
}

#[test]
fn x_safe_interval_is_mu_times_fz() {
    let c = task1();
    let mu_fz = 0.35 * 0.279;
    let (lo, hi) = c
        .gsfs
        .safe_interval(&force(Vector3::new(-0.105, 0.0, 0.279)), 3)
        .unwrap();
    println!(
        "f_x safe interval at f_z = 0.279 N: [{lo}, {hi}] N (μ f_z = {mu_fz}; paper: |f_x| ≤ 0.096 N)"
    );
    assert!((hi - mu_fz).abs() <= 0.02 * mu_fz && (lo + mu_fz).abs() <= 0.02 * mu_fz);
    // And f_z at f_x = −0.105 N: resisted for f_z ≥ |f_x|/μ (the paper reads 0.317 N).
    let (zlo, zhi) = c
        .gsfs
        .safe_interval(&force(Vector3::new(-0.105, 0.0, 0.279)), 5)
        .unwrap();
    println!(
        "f_z safe interval at f_x = −0.105 N: [{zlo}, {zhi}] N (|f_x|/μ = {})",
        0.105 / 0.35
    );
    assert!((zlo - 0.3).abs() <= 0.02 * 0.3 && zhi.is_infinite());
    // No moment and no f_y makes this load safe (paper Fig. 6).
    for axis in [0, 1, 2, 4] {
        assert!(
            c.gsfs
                .safe_interval(&force(Vector3::new(-0.105, 0.0, 0.279)), axis)
                .is_none(),
            "axis {axis}"
        );
    }
}

#[test]
fn tilting_by_8_degrees_brings_the_slip_load_inside() {
    let c = task1();
    let f_w = Vector3::new(-0.105, 0.0, 0.279);
    // Tilt the plate 8° about y towards the load: B's z turns towards −x.
    let r = Rotation3::from_axis_angle(&Vector3::y_axis(), -8f64.to_radians());
    let f_b = r.inverse() * f_w;
    let m = c.gsfs.margin(&force(f_b));
    println!("tilted by 8°: f_B = {f_b:?}, margin {m}");
    assert!(m < 0.0);
    let r = Rotation3::from_axis_angle(&Vector3::y_axis(), 8f64.to_radians());
    assert!(
        c.gsfs.margin(&force(r.inverse() * f_w)) > 0.0,
        "tilting away makes it worse"
    );
}

#[test]
fn pyramid_is_conservative_and_its_gap_is_measured() {
    for c in cases() {
        let exact = ExactOracle::new(&c.spec.contacts, c.spec.gsfs.torque_scale);
        let ctr = centre(&c);
        let mut rng = common::Rng::new(31);
        let (mut min_ratio, mut sum, mut n) = (f64::INFINITY, 0.0, 0);
        let mut inside_checked = 0;
        for _ in 0..300 {
            let d = unit(&mut rng);
            let rho = h_ray(&c.gsfs, &ctr, &d);
            if !rho.is_finite() {
                continue;
            }
            // A point inside the pyramid GSFS is inside the exact set.
            let t = rng.uniform(0.0, 1.0);
            let w: W = std::array::from_fn(|i| ctr[i] + t * rho * d[i]);
            assert!(
                exact.contains(&w).unwrap(),
                "{}: pyramid point outside the exact cones",
                c.name
            );
            inside_checked += 1;
            if let Ray::Finite(s) = exact.ray(&ctr, &d).unwrap() {
                assert!(
                    rho <= s * (1.0 + 1e-6),
                    "{}: pyramid reaches further ({rho}) than the exact cones ({s})",
                    c.name
                );
                min_ratio = min_ratio.min(rho / s);
                sum += rho / s;
                n += 1;
            }
        }
        println!(
            "{}: {inside_checked} pyramid points inside the exact cones; pyramid/exact boundary distance: min {min_ratio:.3}, mean {:.3} ({} directions; cos(π/8) = {:.3})",
            c.name,
            sum / n as f64,
            n,
            (std::f64::consts::PI / 8.0).cos()
        );
        assert!(n > 50);
    }
}

fn point_contact(x: f64, nx: f64) -> Contact {
    Contact {
        position: Vector3::new(x, 0.0, 0.0),
        normal: nalgebra::Unit::new_normalize(Vector3::new(nx, 0.0, 0.0)),
        mu: 0.4,
        torsion: 0.0,
        normal_force: 2.0,
    }
}

#[test]
fn single_point_contact_is_a_3d_set_with_equality_rows() {
    let opts = GsfsOptions {
        edges: 8,
        torque_scale: 0.05,
    };
    let contacts = [point_contact(0.05, -1.0)];
    let (g, st) = Gsfs::build(&contacts, &opts).unwrap();
    assert_eq!((st.dim, st.equalities), (3, 3));
    let oracle = PyramidOracle::new(Generators::new(&contacts, &opts).unwrap());
    // A push along the normal through the contact point: inside (on the boundary in 6-D).
    let w: W = [0.0, 0.0, 0.0, -1.0, 0.0, 0.0];
    assert!(g.margin_scaled(&w).abs() < 1e-12 && oracle.contains(&w).unwrap());
    // The same force with a moment it cannot produce: outside, for both.
    let w2: W = [0.0, 0.0, 0.1, -1.0, 0.0, 0.0];
    assert!(g.margin_scaled(&w2) > 0.05 && !oracle.contains(&w2).unwrap());
    // No safe interval for a moment it cannot make; the normal force interval is (0, 2] N.
    let (lo, hi) = g
        .safe_interval(
            &Force::new(Vector3::zeros(), Vector3::new(-1.0, 0.0, 0.0)),
            3,
        )
        .unwrap();
    assert!((lo + 2.0).abs() < 1e-9 && hi.abs() < 1e-9, "[{lo}, {hi}]");
}

#[test]
fn two_point_contacts_span_5d_and_agree_with_the_lp() {
    let opts = GsfsOptions {
        edges: 8,
        torque_scale: 0.05,
    };
    let contacts = [point_contact(0.05, -1.0), point_contact(-0.05, 1.0)];
    let (g, st) = Gsfs::build(&contacts, &opts).unwrap();
    // They cannot resist a moment about the line through them (the x axis).
    assert_eq!((st.dim, st.equalities), (5, 1));
    let (e, _) = g.equalities();
    assert!(
        (e[0][0].abs() - 1.0).abs() < 1e-9,
        "equality row {:?}",
        e[0]
    );
    let gens = Generators::new(&contacts, &opts).unwrap();
    let oracle = PyramidOracle::new(gens);
    let mut rng = common::Rng::new(9);
    let mut agree = 0;
    for _ in 0..300 {
        let mut w: W = std::array::from_fn(|_| rng.uniform(-1.5, 1.5));
        w[0] = 0.0; // in the subspace
        let ours = g.margin_scaled(&w) <= 1e-9;
        assert_eq!(ours, oracle.contains(&w).unwrap(), "{w:?}");
        agree += 1;
        w[0] = 0.01; // off it: always outside
        assert!(g.margin_scaled(&w) > 0.0 && !oracle.contains(&w).unwrap());
    }
    assert_eq!(agree, 300);
}

#[test]
fn mixed_resting_and_finger_contacts_are_rejected_clearly() {
    let mut a = point_contact(0.05, -1.0);
    a.normal_force = f64::INFINITY;
    let e = Gsfs::build(
        &[a, point_contact(-0.05, 1.0)],
        &GsfsOptions {
            edges: 8,
            torque_scale: 0.05,
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("normal_force"), "{e}");
}

#[test]
fn stored_gsfs_round_trips_bit_for_bit() {
    use slipguard::io::{gsfs_json, parse_gsfs};
    for c in cases() {
        let text = gsfs_json(&c.gsfs).unwrap();
        let back = parse_gsfs(&text, std::path::Path::new("g.json")).unwrap();
        assert_eq!(back, c.gsfs, "{}", c.name);
    }
}

#[test]
fn four_wide_margins_agree_with_single_margins_to_rounding() {
    for c in cases() {
        let mut rng = common::Rng::new(78);
        let mut ws: Vec<Force> = (0..400)
            .map(|_| Force::new(rng.vec3(0.02), rng.vec3(1.0)))
            .collect();
        ws[3] = Force::ZERO;
        ws[6] = Force::new(Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros());
        ws[9] = Force::new(Vector3::zeros(), Vector3::new(f64::INFINITY, 0.0, 0.0));
        let mut worst = 0.0f64;
        for (i, w) in ws.chunks_exact(4).enumerate() {
            let w: &[Force; 4] = w.try_into().unwrap();
            let got = c.gsfs.margins4(w);
            for (l, (w, m)) in w.iter().zip(got).enumerate() {
                let single = c.gsfs.margin(w);
                if !single.is_finite() || single == 0.0 && i * 4 + l == 3 {
                    assert_eq!(single, m, "{}: special case {}", c.name, i * 4 + l);
                    continue;
                }
                worst = worst.max((m - single).abs() / single.abs().max(1.0));
            }
        }
        assert!(worst <= 1e-12, "{}: {worst:e}", c.name);
    }
}

#[test]
fn batched_margins_equal_single_margins() {
    for c in cases() {
        let mut rng = common::Rng::new(77);
        let mut ws: Vec<Force> = (0..515)
            .map(|_| Force::new(rng.vec3(0.02), rng.vec3(1.0)))
            .collect();
        ws[3] = Force::ZERO;
        ws[6] = Force::new(Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros());
        ws[514] = Force::new(Vector3::zeros(), Vector3::new(f64::INFINITY, 0.0, 0.0));
        let mut out = vec![0.0; 515];
        assert_eq!(c.gsfs.margins(&ws, &mut out), 515);
        for (w, m) in ws.iter().zip(&out) {
            let single = c.gsfs.margin(w);
            assert!(single == *m, "{}: batch {m} vs single {single}", c.name);
        }
        assert_eq!(out[6], f64::INFINITY);
    }
}
