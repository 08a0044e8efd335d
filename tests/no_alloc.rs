//! The per-sample prediction (forward recursion, object state, required wrench, Jacobian)
//! allocates nothing once its buffers exist: counted by a global allocator.

#![allow(clippy::needless_range_loop)] // parallel per-joint arrays read clearer by index

use nalgebra::{Translation3, Vector3};
use slipguard::dynamics::GraspedObject;
use slipguard::predict::Predictor;
use slipguard::robot::{ChainData, panda};
use slipguard::spatial::{Inertia, Pose};

use slipguard_test_support::{CountingAlloc, counted};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn prediction_allocates_nothing_per_sample() {
    let chain = panda::chain();
    let obj = GraspedObject::new(
        Inertia::solid_box(0.5, Vector3::new(0.1, 0.05, 0.02)),
        Pose::from_parts(
            Translation3::new(0.0, 0.0, 0.1),
            nalgebra::Rotation3::identity(),
        ),
    );
    let mut p = Predictor::new(&chain, &obj);
    let mut data = ChainData::new(&chain);
    let (mut q, mut dq, mut ddq) = (panda::Q_READY, [0.0; 7], [0.0; 7]);
    let (acc, allocs, _) = counted(|| {
        let mut acc = 0.0;
        for k in 0..10_000 {
            let s = k as f64 * 1e-3;
            for j in 0..7 {
                q[j] = panda::Q_READY[j] + 0.2 * (s + j as f64).sin();
                dq[j] = 0.2 * (s + j as f64).cos();
                ddq[j] = -0.2 * (s + j as f64).sin();
            }
            if let Ok(r) = p.predict(&q, &dq, &ddq) {
                acc += r.wrench.linear.z;
            }
            if chain.jacobian(&mut data, &q).is_ok() {
                acc += data.jacobian[(5, 1)];
            }
            // A wrong-sized input is a status, not a panic and not an allocation.
            assert!(p.predict(&q[..6], &dq, &ddq).is_err());
        }
        acc
    });
    assert!(acc.is_finite());
    assert_eq!(allocs, 0, "{allocs} allocations in 10 000 predictions");
}

#[test]
fn gsfs_evaluation_allocates_nothing() {
    use slipguard::grasp::Gsfs;
    use slipguard::io::read_grasp;
    use slipguard::spatial::Force;
    let data = |name: &str| slipguard_test_support::data_file(name);
    let mut checked = 0;
    for name in ["task1_cube.toml", "task2_pinch.toml", "three_finger.toml"] {
        let spec = read_grasp(&data(name)).unwrap();
        let (g, _) = Gsfs::build(&spec.contacts, &spec.gsfs).unwrap();
        let horizon: Vec<Force> = (0..512)
            .map(|k| {
                let s = k as f64 * 0.01;
                Force::new(
                    Vector3::new(0.01 * s.sin(), -0.01 * s.cos(), 0.005 * s),
                    Vector3::new(0.2 * s.cos(), 0.1 * s.sin(), 0.3 + 0.1 * s.sin()),
                )
            })
            .collect();
        let mut out = vec![0.0; 512];
        let mut acc = 0.0;
        let ((), allocs, _) = counted(|| {
            for _ in 0..20 {
                for w in &horizon {
                    acc += g.margin(w);
                    acc += g.contains(w, 0.0) as u8 as f64;
                    for axis in 0..6 {
                        if let Some((lo, hi)) = g.safe_interval(w, axis) {
                            acc += lo.max(-1e9) + hi.min(1e9);
                        }
                    }
                }
                acc += g.margins(&horizon, &mut out) as f64;
                // Bad input is a value, not a panic or an allocation.
                acc += g
                    .margin(&Force::new(
                        Vector3::new(f64::NAN, 0.0, 0.0),
                        Vector3::zeros(),
                    ))
                    .min(1.0);
                assert!(g.safe_interval(&horizon[0], 9).is_none());
            }
        });
        assert!(acc.is_finite());
        assert_eq!(allocs, 0, "{name}: {allocs} allocations");
        checked += 1;
    }
    assert_eq!(checked, 3);
}

#[test]
fn reorientation_ik_and_retiming_allocate_nothing_after_setup() {
    use slipguard::grasp::Gsfs;
    use slipguard::guard::{ReorientOptions, reorient};
    use slipguard::guard::{RetimeOptions, Retimer, Window};
    use slipguard::io::parse_grasp;
    use slipguard::robot::{IkOptions, IkSolver};
    use slipguard::scenario::{Task, scenario};
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let chain = panda::chain();
    let object = g.object();
    let mut p = Predictor::new(&chain, &object);
    let t = &s.trajectory;
    let k = 1003;
    let (a, b) = (t.sample(k - 1).unwrap(), t.sample(k).unwrap());
    let (pa, pb) = (
        p.predict(a.q, a.dq, a.ddq).unwrap(),
        p.predict(b.q, b.dq, b.ddq).unwrap(),
    );
    let prev_to_cur = pa.state.pose.rotation.inverse() * pb.state.pose.rotation;
    let mut ik = IkSolver::new(&chain, IkOptions::default());
    let mut retimer = Retimer::new(chain.limits(), t.dt(), RetimeOptions::default()).unwrap();
    let (q0, dq0, ddq0) = (
        t.positions().to_vec(),
        t.velocities().to_vec(),
        t.accelerations().to_vec(),
    );
    let (mut q, mut dq, mut ddq) = (q0.clone(), dq0.clone(), ddq0.clone());
    let mut q_new = [0.0; 7];
    let window = Window {
        start: 500,
        slip: k,
        end: 1450,
    };
    let opts = ReorientOptions::default();
    // Warm-up: the re-timer grows its scratch once for this window length.
    let r = reorient(&gs, &pb.wrench, &prev_to_cur, &opts);
    let mut target = pb.state.pose;
    target.rotation *= r.rotation;
    let target = target * g.mount.inverse();
    ik.solve(&chain, &target, b.q, b.q, &mut q_new).unwrap();
    retimer
        .retime(&mut q, &mut dq, &mut ddq, window, &q_new)
        .unwrap();
    let (ok, allocs, _) = counted(|| {
        let mut ok = 0;
        for _ in 0..5 {
            let r = reorient(&gs, &pb.wrench, &prev_to_cur, &opts);
            ok += r.success as usize;
            ok += ik.solve(&chain, &target, b.q, b.q, &mut q_new).is_ok() as usize;
            q.copy_from_slice(&q0);
            dq.copy_from_slice(&dq0);
            ddq.copy_from_slice(&ddq0);
            ok += retimer
                .retime(&mut q, &mut dq, &mut ddq, window, &q_new)
                .is_ok() as usize;
        }
        ok
    });
    assert_eq!(ok, 15);
    assert_eq!(allocs, 0, "{allocs} allocations");
}

/// A restarted guard taking the robot's correction over (the executed horizon, or the
/// robot's offset state settled to rest) allocates nothing: it runs inside a cycle.
#[test]
fn taking_a_correction_over_allocates_nothing() {
    use slipguard::grasp::Gsfs;
    use slipguard::io::parse_grasp;
    use slipguard::online::{CorrectedRef, LookaheadRef, OnlineGuard, OnlineOptions, Work};
    use slipguard::scenario::{Task, scenario};
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let make = || {
        OnlineGuard::new(
            panda::chain(),
            g.object(),
            gs.clone(),
            OnlineOptions::default(),
        )
        .unwrap()
    };
    let t = &s.trajectory;
    let rows = |v: &[f64]| -> Vec<[f64; 7]> {
        v.chunks_exact(7)
            .map(|c| std::array::from_fn(|k| c[k]))
            .collect()
    };
    let (q, dq, ddq) = (
        rows(t.positions()),
        rows(t.velocities()),
        rows(t.accelerations()),
    );
    let ms = 1_000_000u64;
    let la = |from: usize| LookaheadRef {
        t0_ns: from as u64 * ms,
        dt_ns: ms,
        q: &q[from..from + 1024],
        dq: &dq[from..from + 1024],
        ddq: &ddq[from..from + 1024],
        revision: None,
    };
    let mut a = make();
    a.ingest(&la(400), 400 * ms).unwrap();
    while a.step(400 * ms).work != Work::None {}
    let n = 1024;
    let (mut oq, mut odq, mut oddq, mut of) = (
        vec![[0.0; 7]; n],
        vec![[0.0; 7]; n],
        vec![[0.0; 7]; n],
        vec![0u8; n],
    );
    let n = a.write_output(&mut oq, &mut odq, &mut oddq, &mut of);
    let view = CorrectedRef {
        t0_ns: a.output_t0_ns(),
        dt_ns: ms,
        q: &oq[..n],
        dq: &odq[..n],
        ddq: &oddq[..n],
        flags: &of[..n],
    };
    let (s600, _) = view.at(600 * ms).unwrap();
    let offset: [[f64; 7]; 3] =
        std::array::from_fn(|d| std::array::from_fn(|j| s600[d][j] - [&q, &dq, &ddq][d][600][j]));
    let (mut b, mut c) = (make(), make());
    b.ingest(&la(590), 600 * ms).unwrap();
    c.ingest(&la(590), 600 * ms).unwrap();
    let ((took, settled), allocs, _) = counted(|| {
        (
            b.adopt_horizon(&view, 600 * ms, &offset),
            c.adopt_state(600 * ms, &offset),
        )
    });
    assert!(took && settled > 0);
    assert_eq!(allocs, 0, "{allocs} allocations taking a correction over");
}
