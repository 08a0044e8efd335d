//! The friction a wrench needs, against analytic cases: one point contact at the origin
//! with normal z and friction μ, pushed by a force f = (f_t cos φ, f_t sin φ, f_n). Under the
//! exact cone it is resisted iff f_t ≤ κ μ f_n, so it needs κ = f_t / (μ f_n) whatever φ;
//! the inscribed pyramid of `e` edges (edges at φ = 2πj/e) reaches μ along its edges and
//! μ cos(π/e) between them, so it needs the same κ along an edge and κ / cos(π/e) midway.

use nalgebra::{Unit, Vector3};
use slipguard::grasp::Contact;
use slipguard::grasp::GsfsOptions;
use slipguard::grasp::{FrictionModel, Utilisation, friction_utilisation};

fn contact(mu: f64) -> Contact {
    Contact {
        position: Vector3::zeros(),
        normal: Unit::new_normalize(Vector3::z()),
        mu,
        torsion: 0.0,
        normal_force: f64::INFINITY,
    }
}

fn needs(mu: f64, edges: usize, ft: f64, phi: f64, fnorm: f64, model: FrictionModel) -> f64 {
    let opts = GsfsOptions {
        edges,
        torque_scale: 0.05,
    };
    let w = [0.0, 0.0, 0.0, ft * phi.cos(), ft * phi.sin(), fnorm];
    match friction_utilisation(&[contact(mu)], &opts, &w, model).unwrap() {
        Utilisation::Needs(k) => k,
        Utilisation::Beyond => f64::INFINITY,
    }
}

#[test]
fn the_exact_cone_needs_ft_over_mu_fn_in_every_direction() {
    for phi in [0.0, 0.3, 1.0, 2.5] {
        let k = needs(0.5, 8, 0.3, phi, 1.0, FrictionModel::Exact);
        assert!((k - 0.6).abs() < 1e-5, "φ {phi}: κ {k}");
    }
    // Past the friction available: 1.5 × μ.
    let k = needs(0.4, 8, 0.6, 0.2, 1.0, FrictionModel::Exact);
    assert!((k - 1.5).abs() < 1e-5, "κ {k}");
}

#[test]
fn the_pyramid_needs_as_much_along_an_edge_and_more_between_edges() {
    let e = 4;
    let along = needs(0.5, e, 0.3, 0.0, 1.0, FrictionModel::Pyramid);
    assert!((along - 0.6).abs() < 1e-5, "along an edge κ {along}");
    let mid = std::f64::consts::PI / e as f64;
    let between = needs(0.5, e, 0.3, mid, 1.0, FrictionModel::Pyramid);
    let expect = 0.6 / mid.cos();
    assert!(
        (between - expect).abs() < 1e-5,
        "between edges κ {between}, expected {expect}"
    );
}

#[test]
fn a_pull_away_from_the_contact_is_beyond_any_friction() {
    let k = needs(0.5, 8, 0.1, 0.0, -1.0, FrictionModel::Exact);
    assert!(k.is_infinite(), "{k}");
}
