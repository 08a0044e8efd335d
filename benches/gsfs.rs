//! GSFS evaluation and build latency. Compares three layouts for the margin: the stored
//! structure-of-arrays rows with four independent lanes (what `Gsfs::margin` does), a plain
//! array-of-structs loop, and (batched) a faer matrix product `A·W` followed by column maxima.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::{Accum, Mat, Par};
use nalgebra::Vector3;
use slipguard::grasp::{Gsfs, GsfsKind};
use slipguard::io::read_grasp;
use slipguard::spatial::Force;

fn data(name: &str) -> std::path::PathBuf {
    slipguard_test_support::data_file(name)
}

/// A synthetic polytope of `n` random unit rows with `b = 1` (it contains the unit ball):
/// the evaluation cost depends only on the row count.
fn synthetic(n: usize) -> Gsfs {
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let a: Vec<[f64; 6]> = (0..n)
        .map(|_| {
            let r: [f64; 6] = std::array::from_fn(|_| rnd());
            let m = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            r.map(|x| x / m)
        })
        .collect();
    Gsfs::from_rows(GsfsKind::Polytope, 0.025, &a, &vec![1.0; n], &[], &[], 0)
}

fn horizon(n: usize) -> Vec<Force> {
    (0..n)
        .map(|k| {
            let s = k as f64 * 0.01;
            Force::new(
                Vector3::new(0.003 * s.sin(), -0.002 * s.cos(), 0.001 * s.sin()),
                Vector3::new(0.2 * s.cos(), 0.1 * s.sin(), 0.3 + 0.1 * s.sin()),
            )
        })
        .collect()
}

/// The margins of `ws` four at a time through `margins` (a `Gsfs::margins4` variant), into
/// `out`; returns the first, for `black_box`.
fn by_fours(
    ws: &[Force],
    out: &mut [f64],
    mut margins: impl FnMut(&[Force; 4]) -> [f64; 4],
) -> f64 {
    for (w, o) in ws.as_chunks::<4>().0.iter().zip(out.as_chunks_mut::<4>().0) {
        *o = margins(black_box(w));
    }
    black_box(out[0])
}

fn aos_margin(rows: &[([f64; 6], f64)], w: &[f64; 6]) -> f64 {
    let mut m = f64::NEG_INFINITY;
    for (a, b) in rows {
        let v =
            a[0] * w[0] + a[1] * w[1] + a[2] * w[2] + a[3] * w[3] + a[4] * w[4] + a[5] * w[5] - b;
        m = m.max(v);
    }
    m
}

fn gsfs_cases() -> Vec<(String, Gsfs)> {
    let mut v = Vec::new();
    for name in ["task2_pinch.toml", "task1_cube.toml", "three_finger.toml"] {
        let spec = read_grasp(&data(name)).unwrap();
        let (g, _) = Gsfs::build(&spec.contacts, &spec.gsfs).unwrap();
        v.push((
            format!("{}_{}", name.trim_end_matches(".toml"), g.facets()),
            g,
        ));
    }
    for n in [36, 260, 1000] {
        v.push((format!("synthetic_{n}"), synthetic(n)));
    }
    v
}

fn bench(c: &mut Criterion) {
    let cases = gsfs_cases();
    let ws = horizon(512);

    let mut group = c.benchmark_group("margin_per_wrench");
    for (name, g) in &cases {
        let mut k = 0;
        group.bench_function(BenchmarkId::new("soa_lanes", name), |b| {
            b.iter(|| {
                k = (k + 1) % ws.len();
                black_box(g.margin(black_box(&ws[k])))
            })
        });
        let rows: Vec<([f64; 6], f64)> = g.rows().collect();
        let mut k = 0;
        group.bench_function(BenchmarkId::new("aos_plain", name), |b| {
            b.iter(|| {
                k = (k + 1) % ws.len();
                black_box(aos_margin(&rows, &g.scale(black_box(&ws[k]))))
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("safe_intervals_6_axes");
    for (name, g) in cases.iter().filter(|(n, _)| !n.starts_with("synthetic_36")) {
        let mut k = 0;
        group.bench_function(name.as_str(), |b| {
            b.iter(|| {
                k = (k + 1) % ws.len();
                let w = &ws[k];
                let mut acc = 0.0;
                for axis in 0..6 {
                    if let Some((lo, hi)) = g.safe_interval(black_box(w), axis) {
                        acc += lo + hi;
                    }
                }
                black_box(acc)
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("margins_horizon_512");
    for (name, g) in &cases {
        let mut out = vec![0.0; ws.len()];
        group.bench_function(BenchmarkId::new("soa_lanes", name), |b| {
            b.iter(|| black_box(g.margins(black_box(&ws), &mut out)))
        });
        // Four wrenches per 4-wide fused multiply-add pass (the batched prediction path's).
        let mut out4 = vec![0.0; ws.len()];
        group.bench_function(BenchmarkId::new("fma_4wide", name), |b| {
            b.iter(|| by_fours(&ws, &mut out4, |w| g.margins4(w)))
        });
        // The same margins bit for bit through an exact scan that skips the rows that cannot
        // bind (`Gsfs::margins4_scan`, the guard's since issue 11); its reference is kept
        // from one pass to the next, so each pass starts with a jump back to wrench 0.
        let mut scan = g.margin_scan();
        group.bench_function(BenchmarkId::new("fma_4wide_scan", name), |b| {
            b.iter(|| by_fours(&ws, &mut out4, |w| g.margins4_scan(w, &mut scan)))
        });
        // faer: A (F×6) · W (6×512), then the maximum of each column.
        let rows: Vec<([f64; 6], f64)> = g.rows().collect();
        let a = Mat::<f64>::from_fn(rows.len(), 6, |i, j| rows[i].0[j]);
        let scaled: Vec<[f64; 6]> = ws.iter().map(|w| g.scale(w)).collect();
        let wm = Mat::<f64>::from_fn(6, ws.len(), |i, j| scaled[j][i]);
        let mut prod = Mat::<f64>::zeros(rows.len(), ws.len());
        let mut out2 = vec![0.0; ws.len()];
        group.bench_function(BenchmarkId::new("faer_matmul", name), |b| {
            b.iter(|| {
                faer::linalg::matmul::matmul(
                    prod.as_mut(),
                    Accum::Replace,
                    a.as_ref(),
                    wm.as_ref(),
                    1.0,
                    Par::Seq,
                );
                for (j, o) in out2.iter_mut().enumerate() {
                    let mut m = f64::NEG_INFINITY;
                    for (i, r) in rows.iter().enumerate() {
                        m = m.max(prod[(i, j)] - r.1);
                    }
                    *o = m;
                }
                black_box(out2[0])
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("gsfs_build");
    group.sample_size(10);
    for name in ["task1_cube.toml", "task2_pinch.toml", "three_finger.toml"] {
        let spec = read_grasp(&data(name)).unwrap();
        group.bench_function(name.trim_end_matches(".toml"), |b| {
            b.iter(|| black_box(Gsfs::build(&spec.contacts, &spec.gsfs).unwrap().0.facets()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
