use super::*;
use slipguard_test_support::Rng;

/// Every row-maximum kernel gives, bit for bit, the maximum of the rows' values computed
/// one at a time with the same fused chain, for row counts that fill no block exactly.
#[test]
fn row_maximum_kernels_equal_the_fused_chain_row_by_row() {
    let mut rng = Rng::new(7);
    for rows in [1, 5, 8, 37, 108, WIDE8_MIN_ROWS + 3] {
        let a: Vec<Row6> = (0..rows)
            .map(|_| std::array::from_fn(|_| rng.uniform(-1.0, 1.0)))
            .collect();
        let b: Vec<f64> = (0..rows).map(|_| rng.uniform(-1.0, 1.0) + 1.0).collect();
        let g = Gsfs::from_rows(GsfsKind::Polytope, 1.0, &a, &b, &[], &[], 0);
        for _ in 0..50 {
            let x: [Row6; 4] =
                std::array::from_fn(|_| std::array::from_fn(|_| 3.0 * rng.uniform(-1.0, 1.0)));
            let want = x.map(|x| {
                a.iter().zip(&b).fold(f64::NEG_INFINITY, |m, (r, bk)| {
                    let v = r[0].mul_add(x[0], -bk);
                    let v = r[1..]
                        .iter()
                        .zip(&x[1..])
                        .fold(v, |v, (c, xj)| c.mul_add(*xj, v));
                    m.max(v)
                })
            });
            assert_eq!(g.max_rows4_avx2(&x), want, "4-wide, {rows} rows");
            assert_eq!(g.max_rows4(&x.map(Ok)), want, "dispatched, {rows} rows");
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx512f") {
                let g8 = row_blocks::<8>(&a, &b)
                    .into_iter()
                    .map(RowBlock8)
                    .collect::<Vec<_>>();
                // SAFETY: the CPU has AVX-512F, checked on the line above.
                let got = unsafe { avx512::max_affine_fused4(&g8, &x) };
                assert_eq!(got, want, "8-wide, {rows} rows");
            }
        }
    }
}
