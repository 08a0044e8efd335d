//! The batched prediction path (four samples per pass) against the scalar one: the required
//! wrench of every sample agrees to 1e-12 relative (of the wrench's size), on the Panda with
//! Task 1's cube, the UR5e with its cube, and a chain whose joint axes are not `z` (the
//! general Rodrigues path) holding an off-centre mass, and chains about `z` whose joint
//! frames are turned generally or by signed permutations (the two other paths); its margins agree with the scalar
//! margins to 1e-12; and a sample's result does not depend on its lane or on the other
//! samples of its batch.

mod common;

use nalgebra::{Rotation3, Unit, Vector3};
use slipguard::dynamics::GraspedObject;
use slipguard::grasp::Gsfs;
use slipguard::io::parse_grasp;
use slipguard::predict::{BatchPredictor, LANES, Predictor};
use slipguard::robot::{Chain, RevoluteJoint, panda};
use slipguard::scenario::{Task, scenario};
use slipguard::spatial::Force;

/// The largest difference of two wrenches relative to their size, floored at 1 N so that
/// wrenches near zero are compared absolutely.
fn rel_diff(a: &Force, b: &Force) -> f64 {
    let (x, y) = (a.to_vector(), b.to_vector());
    (x - y).abs().max() / x.abs().max().max(1.0)
}

/// Random states within ±`range` rad (positions), ±3 rad/s, ±20 rad/s².
fn states(dof: usize, n: usize, seed: u64, range: f64) -> Vec<[Vec<f64>; 3]> {
    let mut rng = common::Rng::new(seed);
    (0..n)
        .map(|_| {
            [
                (0..dof).map(|_| rng.uniform(-range, range)).collect(),
                (0..dof).map(|_| rng.uniform(-3.0, 3.0)).collect(),
                (0..dof).map(|_| rng.uniform(-20.0, 20.0)).collect(),
            ]
        })
        .collect()
}

/// Every sample batched against the scalar path; the worst relative difference.
fn compare(chain: &Chain, object: &GraspedObject, xs: &[[Vec<f64>; 3]]) -> f64 {
    let mut scalar = Predictor::new(chain, object);
    let batch = BatchPredictor::new(chain, object).unwrap();
    assert_eq!(batch.dof(), chain.dof());
    let mut worst = 0.0f64;
    for c in xs.chunks_exact(LANES) {
        let refs: [(&[f64], &[f64], &[f64]); LANES] =
            std::array::from_fn(|l| (&c[l][0][..], &c[l][1][..], &c[l][2][..]));
        let got = batch.wrenches4(refs).unwrap();
        for (x, g) in c.iter().zip(&got) {
            let want = scalar.predict(&x[0], &x[1], &x[2]).unwrap();
            worst = worst.max(rel_diff(&want.wrench, g));
        }
    }
    worst
}

fn task1_object() -> GraspedObject {
    let s = scenario(Task::Task1).unwrap();
    parse_grasp(s.grasp_toml, std::path::Path::new("g.toml"))
        .unwrap()
        .object()
}

#[test]
fn batched_and_scalar_predictions_agree_on_the_panda_the_ur5e_and_general_axes() {
    // The Panda with Task 1's cube.
    let panda = panda::chain();
    let w = compare(&panda, &task1_object(), &states(7, 4000, 1, 2.8));
    println!("Panda: worst relative difference {w:.2e}");
    assert!(w <= 1e-12, "Panda: {w:e}");

    // The UR5e with its cube (from the URDF).
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/scenario/data/ur5e_cube.toml");
    let g = slipguard::io::read_grasp(&path).unwrap();
    let ur5e = g.chain(&path).unwrap();
    let w = compare(&ur5e, &g.object(), &states(6, 4000, 2, 6.0));
    println!("UR5e: worst relative difference {w:.2e}");
    assert!(w <= 1e-12, "UR5e: {w:e}");

    // The Panda's joints with their axes tilted off z (unit axes in the joint frames).
    let axes = [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.3, -0.4, 0.866),
        Vector3::new(-0.6, 0.0, 0.8),
        Vector3::new(0.0, 0.0, -1.0),
        Vector3::new(0.577, 0.577, 0.577),
        Vector3::new(0.2, 0.9, -0.1),
    ];
    let joints: Vec<RevoluteJoint> = panda
        .joints()
        .iter()
        .zip(axes)
        .map(|(j, a)| RevoluteJoint {
            name: j.name.clone(),
            origin: j.origin,
            axis: Unit::new_normalize(a),
        })
        .collect();
    let tilted = Chain::new(
        "tilted",
        joints,
        *panda.tip(),
        panda.tip_name(),
        panda.limits().clone(),
    )
    .unwrap();
    let mut object = task1_object();
    // An off-centre inertia too (the general `Inertia::apply`).
    object.inertia.com = Vector3::new(0.01, -0.02, 0.005);
    let w = compare(&tilted, &object, &states(7, 4000, 3, 3.0));
    println!("tilted axes, off-centre mass: worst relative difference {w:.2e}");
    assert!(w <= 1e-12, "tilted: {w:e}");

    // Axes about z, joint frames turned: by a general rotation (the general `R0`), and by
    // signed permutations other than modified DH's `Rx(α)` (the permutation path).
    let turned = |name: &str, turn: &dyn Fn(usize) -> Rotation3<f64>| {
        let joints: Vec<RevoluteJoint> = panda
            .joints()
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let mut origin = j.origin;
                origin.rotation = turn(i) * origin.rotation;
                RevoluteJoint {
                    name: j.name.clone(),
                    origin,
                    axis: j.axis,
                }
            })
            .collect();
        Chain::new(
            name,
            joints,
            *panda.tip(),
            panda.tip_name(),
            panda.limits().clone(),
        )
        .unwrap()
    };
    let general = turned("general", &|i| {
        Rotation3::from_euler_angles(0.3 + 0.1 * i as f64, -0.7, 1.1 - 0.2 * i as f64)
    });
    let w = compare(&general, &object, &states(7, 4000, 4, 3.0));
    println!("z axes, general joint frames: worst relative difference {w:.2e}");
    assert!(w <= 1e-12, "general frames: {w:e}");
    let quarter = std::f64::consts::FRAC_PI_2;
    let permuted = turned("permuted", &|i| {
        Rotation3::from_euler_angles(quarter * i as f64, quarter * (i % 3) as f64, quarter)
    });
    let w = compare(&permuted, &object, &states(7, 4000, 5, 3.0));
    println!("z axes, signed-permutation joint frames: worst relative difference {w:.2e}");
    assert!(w <= 1e-12, "permuted frames: {w:e}");
}

#[test]
fn batched_margins_agree_with_scalar_margins_on_task1_and_the_three_finger_grasp() {
    let chain = panda::chain();
    let object = task1_object();
    let mut scalar = Predictor::new(&chain, &object);
    let batch = BatchPredictor::new(&chain, &object).unwrap();
    for name in ["task1_cube.toml", "three_finger.toml"] {
        let g = slipguard::io::read_grasp(&common::data(name)).unwrap();
        let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
        // Motions from rest to fast, so that Task 1's margins span both signs.
        let mut rng = common::Rng::new(5);
        let mut xs = states(7, 2000, 4, 2.8);
        for x in &mut xs {
            let k = rng.uniform(0.0, 1.0).powi(3);
            let [q, dq, ddq] = x;
            // Near the ready pose (the plate level), where the cube rests when still.
            for (qj, r) in q.iter_mut().zip(panda::Q_READY) {
                *qj = r + 0.05 * *qj;
            }
            dq.iter_mut().chain(ddq.iter_mut()).for_each(|v| *v *= k);
        }
        let mut worst = 0.0f64;
        let mut positive = 0;
        for c in xs.chunks_exact(LANES) {
            let refs: [(&[f64], &[f64], &[f64]); LANES] =
                std::array::from_fn(|l| (&c[l][0][..], &c[l][1][..], &c[l][2][..]));
            let ms = gs.margins4(&batch.wrenches4(refs).unwrap());
            for (x, m) in c.iter().zip(ms) {
                let want = gs.margin(&scalar.predict(&x[0], &x[1], &x[2]).unwrap().wrench);
                worst = worst.max((m - want).abs() / want.abs().max(1.0));
                positive += usize::from(want > 0.0);
            }
        }
        println!("{name}: worst margin difference {worst:.2e} ({positive} of 2000 unsafe)");
        assert!(worst <= 1e-12, "{name}: {worst:e}");
        if name == "task1_cube.toml" {
            assert!(positive > 100 && positive < 1900, "{name}: {positive}");
        }
    }
}

#[test]
fn a_samples_batched_result_does_not_depend_on_its_lane_or_its_neighbours() {
    let chain = panda::chain();
    let batch = BatchPredictor::new(&chain, &task1_object()).unwrap();
    let xs = states(7, 8, 9, 2.5);
    let r = |i: usize| (&xs[i][0][..], &xs[i][1][..], &xs[i][2][..]);
    let a = batch.wrenches4([r(0), r(1), r(2), r(3)]).unwrap();
    let b = batch.wrenches4([r(5), r(0), r(7), r(6)]).unwrap();
    let c = batch.wrenches4([r(4), r(4), r(4), r(0)]).unwrap();
    assert!(a[0] == b[1] && a[0] == c[3], "sample 0 differs by lane");
    // A non-finite input spoils its own lane only.
    let mut bad = xs[2].clone();
    bad[0][3] = f64::NAN;
    let d = batch
        .wrenches4([r(0), (&bad[0][..], &bad[1][..], &bad[2][..]), r(1), r(3)])
        .unwrap();
    assert!(d[0] == a[0] && d[2] == a[1] && d[3] == a[3]);
    assert!(d[1].to_vector().iter().any(|x| x.is_nan()));
    // Too few joint values: an error, not a panic.
    let short = [0.0; 5];
    assert!(
        batch
            .wrenches4([r(0), (&short, &short, &short), r(1), r(2)])
            .is_err()
    );
}

/// The exact margin scan (`Gsfs::margins4_scan`) along Task 1's trajectory, forwards and
/// then backwards, with Task 1's grasp (a cone) and the three-finger grasp (a polytope):
/// every margin is `Gsfs::margins4`'s bit for bit, and few wrenches need every row.
#[test]
fn scanned_margins_along_task1_are_the_full_margins_bit_for_bit() {
    let chain = panda::chain();
    let traj = scenario(Task::Task1).unwrap().trajectory;
    let (q, dq, ddq) = (traj.positions(), traj.velocities(), traj.accelerations());
    let n = q.len() / 7;
    let sample = |i: usize| {
        let r = 7 * i..7 * i + 7;
        (&q[r.clone()], &dq[r.clone()], &ddq[r])
    };
    for name in ["task1_cube.toml", "three_finger.toml"] {
        let g = slipguard::io::read_grasp(&common::data(name)).unwrap();
        let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
        let batch = BatchPredictor::new(&chain, &g.object()).unwrap();
        let mut scan = gs.margin_scan();
        let (mut positive, mut count) = (0, 0);
        let order: Vec<usize> = (0..n - 3)
            .step_by(4)
            .chain((0..n - 3).step_by(4).rev())
            .collect();
        for k in order {
            let w = batch
                .wrenches4([sample(k), sample(k + 1), sample(k + 2), sample(k + 3)])
                .unwrap();
            let want = gs.margins4(&w);
            let got = gs.margins4_scan(&w, &mut scan);
            assert_eq!(
                want.map(f64::to_bits),
                got.map(f64::to_bits),
                "{name}, samples {k}..{}",
                k + 4
            );
            positive += want.iter().filter(|m| **m > 0.0).count();
            count += 4;
        }
        let full = scan.full_evaluations() as f64 / scan.scanned() as f64;
        println!(
            "{name} ({} rows): {count} wrenches, {positive} unsafe, {:.1} % evaluated over every row",
            gs.facets(),
            100.0 * full
        );
        assert_eq!(scan.scanned(), count as u64);
        assert!(full < 0.1, "{name}: {full}");
        if name == "task1_cube.toml" {
            assert!(positive > 0, "Task 1's plan slips");
        }
    }
}
