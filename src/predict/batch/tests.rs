use super::*;
use nalgebra::Rotation3;

/// Joint frames are sorted into the kinds their `R0ᵀ u` is compiled for, from rotations
/// built the way chains build them (so with `cos(π/2) ≈ 6e-17` entries).
#[test]
fn joint_frames_are_sorted_by_kind() {
    let kind = |r: Rotation3<f64>| Frame0::of(&mat3(r.matrix()));
    let x = |a: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), a);
    let half = std::f64::consts::FRAC_PI_2;
    assert!(matches!(kind(x(0.0)), Frame0::Identity));
    assert!(matches!(kind(x(half)), Frame0::RxPlus90));
    assert!(matches!(kind(x(-half)), Frame0::RxMinus90));
    assert!(matches!(kind(x(std::f64::consts::PI)), Frame0::Rx180));
    let z90 = Rotation3::from_axis_angle(&Vector3::z_axis(), half);
    assert!(matches!(kind(z90 * x(half)), Frame0::Perm(_)));
    assert!(matches!(kind(x(0.3)), Frame0::General));
    // The permutation applied is R0ᵀ's.
    let Frame0::Perm(p) = kind(z90 * x(half)) else {
        unreachable!()
    };
    let u = Vector3::new(1.0, 2.0, 3.0);
    let want = (z90 * x(half)).transpose() * u;
    let got = p.apply_t(V3 {
        x: s(u.x),
        y: s(u.y),
        z: s(u.z),
    });
    let got = got.lanes()[0];
    assert!((got - want).abs().max() < 1e-15, "{got} vs {want}");
}

/// The four-lane sine and cosine against libm's, in units of the larger of 1e-16 and
/// the value: every quadrant, its edges, and angles far past a joint's range.
#[test]
fn four_lane_sin_cos_matches_libm() {
    let mut worst = 0.0f64;
    let mut check = |xs: [f64; 4]| {
        let (sn, cs) = sin_cos4(f64x4::new(xs));
        for ((x, s4), c4) in xs.iter().zip(sn.to_array()).zip(cs.to_array()) {
            let (s1, c1) = x.sin_cos();
            worst = worst.max((s4 - s1).abs()).max((c4 - c1).abs());
        }
    };
    let step = std::f64::consts::FRAC_PI_4;
    for i in -4000..4000 {
        let base = i as f64 * step;
        check([base, base + 1e-9, base - 1e-9, base * 0.999_999]);
    }
    for i in 0..100_000 {
        let x = (i as f64 - 50_000.0) * 1.234_567e-3;
        check([x, -x, x * 7.1, x * 0.03]);
    }
    assert!(worst <= 4e-16, "worst difference {worst:e}");
    // NaN stays NaN; infinities give NaN (no panic, no finite garbage).
    let (sn, cs) = sin_cos4(f64x4::new([f64::NAN, f64::INFINITY, 0.0, -0.0]));
    let (sn, cs) = (sn.to_array(), cs.to_array());
    assert!(sn[0].is_nan() && cs[0].is_nan() && sn[1].is_nan() && cs[1].is_nan());
    assert_eq!((sn[2], cs[2], cs[3]), (0.0, 1.0, 1.0));
}
