//! Per-sample prediction latency: the forward recursion (pose, spatial velocity and
//! acceleration of the object) and the required wrench.

#![allow(clippy::needless_range_loop)] // parallel per-joint arrays read clearer by index

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use slipguard::dynamics::GraspedObject;
use slipguard::predict::{BatchPredictor, Predictor};
use slipguard::robot::{ChainData, panda};
use slipguard::spatial::{Inertia, Pose};

fn inputs(k: usize) -> ([f64; 7], [f64; 7], [f64; 7]) {
    let s = k as f64 * 0.001;
    let mut q = panda::Q_READY;
    let mut dq = [0.0; 7];
    let mut ddq = [0.0; 7];
    for j in 0..7 {
        q[j] += 0.3 * (s + j as f64).sin();
        dq[j] = 0.5 * (2.0 * s + j as f64).cos();
        ddq[j] = 3.0 * (3.0 * s + j as f64).sin();
    }
    (q, dq, ddq)
}

fn object() -> GraspedObject {
    GraspedObject::new(
        Inertia::solid_box(0.037, Vector3::new(0.05, 0.05, 0.05)),
        Pose::from_parts(
            Translation3::new(0.0, 0.0, 0.1284),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0).to_rotation_matrix(),
        ),
    )
}

fn bench(c: &mut Criterion) {
    let chain = panda::chain();
    let mut data = ChainData::new(&chain);
    let samples: Vec<_> = (0..64).map(inputs).collect();
    let obj = object();

    let mut k = 0;
    c.bench_function("forward_recursion_object_motion_per_sample", |b| {
        b.iter(|| {
            let (q, dq, ddq) = &samples[k % samples.len()];
            k += 1;
            chain
                .forward_motion(&mut data, black_box(q), black_box(dq), black_box(ddq))
                .ok();
            black_box(obj.state(&data))
        })
    });

    chain
        .forward_motion(&mut data, &samples[0].0, &samples[0].1, &samples[0].2)
        .ok();
    let state = obj.state(&data);
    c.bench_function("required_wrench_per_sample", |b| {
        b.iter(|| black_box(obj.required_wrench(black_box(&state))))
    });

    let mut p = Predictor::new(&chain, &obj);
    let mut k = 0;
    c.bench_function("predict_per_sample_motion_and_wrench", |b| {
        b.iter(|| {
            let (q, dq, ddq) = &samples[k % samples.len()];
            k += 1;
            black_box(p.predict(black_box(q), black_box(dq), black_box(ddq)).ok())
        })
    });

    // The batched path: the wrenches of four samples per pass (criterion's time is for the
    // four).
    let batch = BatchPredictor::new(&chain, &obj).unwrap();
    let mut k = 0;
    c.bench_function("batched_prediction_4_samples", |b| {
        b.iter(|| {
            let n = samples.len();
            let s = |i: usize| {
                let (q, dq, ddq) = &samples[i % n];
                (&q[..], &dq[..], &ddq[..])
            };
            let refs = [s(k), s(k + 1), s(k + 2), s(k + 3)];
            k += 4;
            black_box(batch.wrenches4(black_box(refs)).ok())
        })
    });

    let mut k = 0;
    c.bench_function("jacobian_per_sample", |b| {
        b.iter(|| {
            let (q, _, _) = &samples[k % samples.len()];
            k += 1;
            chain.jacobian(&mut data, black_box(q)).ok();
            black_box(data.jacobian[(0, 0)])
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
