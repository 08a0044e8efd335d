//! Grasp and trajectory files: parsing, validation messages, round trips, and the
//! finite-difference scheme.

mod common;

use std::path::Path;

use nalgebra::{Rotation3, Translation3, Vector3};
use slipguard::io::{ReadOptions, cartesian_csv, joint_csv, parse_trajectory};
use slipguard::io::{RobotSpec, parse_grasp, read_grasp};
use slipguard::robot::panda;
use slipguard::spatial::Pose;
use slipguard::trajectory::{
    CartesianTrajectory, DerivativeSource, JointTrajectory, Trajectory, first_derivative,
    second_derivative,
};

fn p() -> &'static Path {
    Path::new("traj.csv")
}

fn header(derivs: bool) -> String {
    let mut h = "t,q1,q2,q3,q4,q5,q6,q7".to_string();
    if derivs {
        h += ",dq1,dq2,dq3,dq4,dq5,dq6,dq7,ddq1,ddq2,ddq3,ddq4,ddq5,ddq6,ddq7";
    }
    h
}

fn ready_rows(n: usize, dt: f64) -> String {
    (0..n)
        .map(|i| {
            let q: Vec<String> = panda::Q_READY.iter().map(|q| format!("{q}")).collect();
            format!("{},{}\n", i as f64 * dt, q.join(","))
        })
        .collect()
}

fn read_err(text: &str) -> String {
    parse_trajectory(text, p(), &panda::chain(), ReadOptions::default())
        .unwrap_err()
        .to_string()
}

#[test]
fn task1_grasp_file_parses() {
    let g = read_grasp(&common::data("task1_cube.toml")).unwrap();
    assert_eq!(g.robot, RobotSpec::Panda);
    assert_eq!(g.contacts.len(), 4);
    assert!(
        g.contacts
            .iter()
            .all(|c| c.is_unbounded() && c.mu == 0.35 && c.torsion == 0.0)
    );
    assert_eq!(g.gsfs.edges, 8);
    assert_eq!(g.gsfs.torque_scale, 0.025);
    assert!((g.inertia.rot_com[(0, 0)] - 0.037 * 2.0 * 0.0025 / 12.0).abs() < 1e-15);
}

#[test]
fn urdf_grasp_resolves_the_urdf_next_to_the_file() {
    let path = common::data("panda_urdf_grasp.toml");
    let g = read_grasp(&path).unwrap();
    match &g.robot {
        RobotSpec::Urdf { path, tip, .. } => {
            assert!(path.ends_with("tests/data/panda_arm.urdf"));
            assert_eq!(tip, "panda_link8");
        }
        other => panic!("expected a URDF robot, found {other:?}"),
    }
    assert_eq!(g.chain(&path).unwrap().dof(), 7);
    assert_eq!(g.contacts[0].torsion, 0.005);
    assert_eq!(g.contacts[0].normal_force, 20.0);
}

fn grasp_err(text: &str) -> String {
    parse_grasp(text, Path::new("g.toml"))
        .unwrap_err()
        .to_string()
}

const MINIMAL: &str = "[object]\nmass = 0.1\nbox = [0.1, 0.1, 0.1]\n";

#[test]
fn unknown_grasp_keys_are_errors_that_name_the_key() {
    let e = grasp_err(&format!("{MINIMAL}colour = 3\n"));
    assert!(
        e.contains("g.toml") && e.contains("line 4") && e.contains("colour"),
        "{e}"
    );
    let e = grasp_err(&format!(
        "{MINIMAL}[[contact]]\nposition = [0,0,0]\nnormal = [0,0,1]\nmu = 0.3\nnormal_force = inf\nfriction = 2\n"
    ));
    assert!(e.contains("friction") && e.contains("line"), "{e}");
}

#[test]
fn bad_grasp_values_name_file_line_and_field() {
    let cases = [
        (
            "[object]\nmass = -1\nbox = [0.1, 0.1, 0.1]\n",
            "object.mass",
            2,
        ),
        (
            "[object]\nmass = 1\nbox = [0.1, 0.0, 0.1]\n",
            "object.box",
            3,
        ),
        (
            "[object]\nmass = 1\ninertia = [[1,0,0],[0,1,0],[0,0,3]]\n",
            "object.inertia",
            3,
        ),
        (
            &format!("{MINIMAL}[mount]\nrotation = [1.0, 1.0, 0.0, 0.0]\n"),
            "mount.rotation",
            5,
        ),
        (
            &format!(
                "{MINIMAL}[[contact]]\nposition = [0,0,0]\nnormal = [0,0,2]\nmu = 0.3\nnormal_force = inf\n"
            ),
            "contact[0].normal",
            6,
        ),
        (
            &format!(
                "{MINIMAL}[[contact]]\nposition = [0,0,0]\nnormal = [0,0,1]\nmu = -0.3\nnormal_force = inf\n"
            ),
            "contact[0].mu",
            7,
        ),
        (
            &format!(
                "{MINIMAL}[[contact]]\nposition = [0,0,0]\nnormal = [0,0,1]\nmu = 0.3\nnormal_force = 0\n"
            ),
            "contact[0].normal_force",
            8,
        ),
        (&format!("{MINIMAL}[gsfs]\nedges = 2\n"), "gsfs.edges", 5),
        (&format!("robot = \"ur5\"\n{MINIMAL}"), "robot", 1),
    ];
    for (text, field, line) in cases {
        let e = grasp_err(text);
        assert!(
            e.contains(&format!("`{field}`")) && e.contains(&format!("line {line}")),
            "{field}: {e}"
        );
    }
}

#[test]
fn a_limits_table_tightens_or_adds_limits_and_bad_ones_name_the_line() {
    // On the Panda: one value for every joint, or one per joint.
    let text = format!(
        "{MINIMAL}[limits]\nacceleration = 5.0\njerk = [1000, 1000, 1000, 1000, 1000, 1000, 900]\n"
    );
    let g = parse_grasp(&text, Path::new("g.toml")).unwrap();
    let l = g.chain(Path::new("g.toml")).unwrap().limits().clone();
    assert_eq!(l.ddq_max, vec![5.0; 7]);
    assert_eq!(l.dddq_max[6], 900.0);
    assert_eq!(l.dq_max, panda::limits().dq_max);
    let chain_err = |text: &str| {
        parse_grasp(text, Path::new("g.toml"))
            .unwrap()
            .chain(Path::new("g.toml"))
            .unwrap_err()
            .to_string()
    };
    // Above the Panda's own 15 rad/s² on joint 1: refused (a file may only tighten).
    let e = chain_err(&format!("{MINIMAL}[limits]\nacceleration = 16\n"));
    assert!(
        e.contains("`limits.acceleration`")
            && e.contains("line 5")
            && e.contains("joint 1")
            && e.contains("only tighten"),
        "{e}"
    );
    // A list whose length is not the robot's joints.
    let e = chain_err(&format!("{MINIMAL}[limits]\nvelocity = [1, 1]\n"));
    assert!(
        e.contains("`limits.velocity`") && e.contains("line 5") && e.contains("found 2"),
        "{e}"
    );
    // Not positive, not a number, an unknown key: at parse time.
    let e = grasp_err(&format!("{MINIMAL}[limits]\njerk = -3\n"));
    assert!(e.contains("`limits.jerk`") && e.contains("line 5"), "{e}");
    let e = grasp_err(&format!(
        "{MINIMAL}[limits]\njerk = [1, nan, 1, 1, 1, 1, 1]\n"
    ));
    assert!(e.contains("`limits.jerk`") && e.contains("line 5"), "{e}");
    let e = grasp_err(&format!("{MINIMAL}[limits]\nsnap = 3\n"));
    assert!(e.contains("snap") && e.contains("line"), "{e}");
    // The robot side names a robot or a grasp file; anything else says so.
    let e = slipguard::io::robot_chain("ur10").unwrap_err().to_string();
    assert!(e.contains("panda, fr3") && e.contains("ur10"), "{e}");
    let ur5e =
        slipguard::io::robot_chain(common::data("ur5e_cube.toml").to_str().unwrap()).unwrap();
    assert_eq!((ur5e.dof(), ur5e.limits().ddq_max[0]), (6, 15.0));
}

#[test]
fn joint_file_round_trips_bit_for_bit() {
    let dt = 0.001;
    let n = 50;
    let q: Vec<f64> = (0..n)
        .flat_map(|i| {
            (0..7).map(move |j| panda::Q_READY[j] + 0.1 * ((i as f64) * dt * (j + 1) as f64).sin())
        })
        .collect();
    let traj = JointTrajectory::new(0.0, dt, 7, q, None, None).unwrap();
    let text = joint_csv(&traj, true);
    let back = parse_trajectory(&text, p(), &panda::chain(), ReadOptions::default()).unwrap();
    let Trajectory::Joint(b) = back.trajectory else {
        panic!("joint expected")
    };
    assert_eq!(b.positions(), traj.positions());
    assert_eq!(b.velocities(), traj.velocities());
    assert_eq!(b.accelerations(), traj.accelerations());
    assert_eq!(b.dq_source(), DerivativeSource::Given);
    assert!(back.warnings.is_empty(), "{:?}", back.warnings);
    // Positions only: derivatives come back as finite differences, identical to the ones
    // computed from the same positions.
    let text = joint_csv(&traj, false);
    let back = parse_trajectory(&text, p(), &panda::chain(), ReadOptions::default()).unwrap();
    let Trajectory::Joint(b) = back.trajectory else {
        panic!("joint expected")
    };
    assert_eq!(b.dq_source(), DerivativeSource::FiniteDifference);
    assert_eq!(b.velocities(), traj.velocities());
}

#[test]
fn cartesian_file_round_trips_and_is_recognised_by_its_header() {
    let poses: Vec<Pose> = (0..20)
        .map(|i| {
            let t = i as f64 * 0.01;
            Pose::from_parts(
                Translation3::new(0.3 + t, -0.1, 0.5 - t * t),
                Rotation3::new(Vector3::new(0.1, 2.0 * t, -0.3)),
            )
        })
        .collect();
    let traj = CartesianTrajectory::new(0.0, 0.01, poses).unwrap();
    let text = cartesian_csv(&traj);
    let back = parse_trajectory(&text, p(), &panda::chain(), ReadOptions::default()).unwrap();
    let Trajectory::Cartesian(b) = back.trajectory else {
        panic!("Cartesian expected")
    };
    for (a, c) in b.poses().iter().zip(traj.poses()) {
        assert!((a.to_homogeneous() - c.to_homogeneous()).abs().max() < 1e-15);
    }
}

#[test]
fn cartesian_derivatives_match_an_analytic_rotation() {
    // Constant body rate ω about a fixed axis: R(t) = R0 exp(t ω), and ω̇ = 0.
    let w = Vector3::new(0.3, -1.2, 0.8);
    let r0 = Rotation3::new(Vector3::new(0.4, 0.1, -0.7));
    let dt = 1e-3;
    let poses: Vec<Pose> = (0..30)
        .map(|i| {
            Pose::from_parts(
                Translation3::identity(),
                r0 * Rotation3::new(w * (i as f64 * dt)),
            )
        })
        .collect();
    let traj = CartesianTrajectory::new(0.0, dt, poses).unwrap();
    for (v, a) in traj.velocities().iter().zip(traj.accelerations()) {
        assert!((v.angular - w).norm() < 1e-9, "{:?}", v.angular);
        assert!(a.angular.norm() < 1e-5, "{:?}", a.angular);
    }
}

#[test]
fn finite_differences_are_exact_on_quadratics_and_second_order() {
    let h = 0.01;
    let x: Vec<f64> = (0..10)
        .map(|i| {
            let t = i as f64 * h;
            3.0 * t * t - 2.0 * t + 1.0
        })
        .collect();
    let d1 = first_derivative(&x, 1, h);
    let d2 = second_derivative(&x, 1, h);
    for (i, (a, b)) in d1.iter().zip(&d2).enumerate() {
        let t = i as f64 * h;
        assert!(
            (a - (6.0 * t - 2.0)).abs() < 1e-10 && (b - 6.0).abs() < 1e-8,
            "{i}: {a} {b}"
        );
    }
    // Halving h divides the error on sin by about four, at the ends too.
    let err = |h: f64| {
        let x: Vec<f64> = (0..=(1.0 / h).round() as usize)
            .map(|i| (i as f64 * h).sin())
            .collect();
        let d = first_derivative(&x, 1, h);
        let dd = second_derivative(&x, 1, h);
        let e1 = d
            .iter()
            .enumerate()
            .map(|(i, v)| (v - (i as f64 * h).cos()).abs())
            .fold(0.0, f64::max);
        let e2 = dd
            .iter()
            .enumerate()
            .map(|(i, v)| (v + (i as f64 * h).sin()).abs())
            .fold(0.0, f64::max);
        (e1, e2)
    };
    let (a1, a2) = err(0.02);
    let (b1, b2) = err(0.01);
    assert!(
        (3.5..4.5).contains(&(a1 / b1)) && (3.5..4.5).contains(&(a2 / b2)),
        "{} {}",
        a1 / b1,
        a2 / b2
    );
}

#[test]
fn missing_column_is_named() {
    let text = format!("t,q1,q2,q3,q4,q5,q6\n{}", "0,0,0,0,-1,0,1\n".repeat(5));
    let e = read_err(&text);
    assert!(
        e.contains("traj.csv")
            && e.contains("line 1")
            && e.contains("`q7`")
            && e.contains("missing"),
        "{e}"
    );
    let e = read_err(&format!("{},dq1\n{}", header(false), ready_rows(5, 0.001)));
    assert!(e.contains("line 1") && e.contains("`dq2`"), "{e}");
    let e = read_err(&format!("{},speed\n", header(false)));
    assert!(e.contains("`speed`") && e.contains("unexpected"), "{e}");
}

#[test]
fn time_going_back_is_reported_at_its_line() {
    let mut rows: Vec<String> = ready_rows(10, 0.001).lines().map(String::from).collect();
    rows[6] = rows[6].replacen("0.006", "0.0045", 1);
    let e = read_err(&format!("{}\n{}\n", header(false), rows.join("\n")));
    assert!(
        e.contains("line 8") && e.contains("`t`") && e.contains("time must increase"),
        "{e}"
    );
}

/// Irregular time stamps (steps of 1 and 1.5 ms in turn, as a time-parameterised planner
/// writes them) on a quintic polynomial per joint, `q(t) = q_ready + c·(t³ − 2t⁴ + t⁵)`:
/// with its exact velocities and accelerations given, the quintic Hermite reproduces the
/// polynomial exactly on the 1 ms grid; with positions only, the C2 spline through them is
/// within 1e-6 rad of it. Both warn that the file was resampled.
#[test]
fn irregular_time_is_resampled_to_a_uniform_grid() {
    let c = [0.3, -0.2, 0.25, 0.1, -0.3, 0.2, 0.4];
    let f = |t: f64| {
        (
            t.powi(3) - 2.0 * t.powi(4) + t.powi(5),
            3.0 * t * t - 8.0 * t.powi(3) + 5.0 * t.powi(4),
            6.0 * t - 24.0 * t * t + 20.0 * t.powi(3),
        )
    };
    let mut times: Vec<f64> = vec![0.0];
    while *times.last().unwrap() < 1.0 - 1e-9 {
        let step: f64 = if times.len() % 2 == 1 { 0.001 } else { 0.0015 };
        times.push((times.last().unwrap() + step).min(1.0));
    }
    let row = |t: f64, derivs: bool| {
        let (p, v, a) = f(t);
        let mut cells = vec![format!("{t}")];
        cells.extend((0..7).map(|j| format!("{}", panda::Q_READY[j] + c[j] * p)));
        if derivs {
            cells.extend((0..7).map(|j| format!("{}", c[j] * v)));
            cells.extend((0..7).map(|j| format!("{}", c[j] * a)));
        }
        cells.join(",")
    };
    for (derivs, tol) in [(true, 1e-12), (false, 1e-6)] {
        let text = format!(
            "{}\n{}\n",
            header(derivs),
            times
                .iter()
                .map(|&t| row(t, derivs))
                .collect::<Vec<_>>()
                .join("\n")
        );
        let l = parse_trajectory(&text, p(), &panda::chain(), ReadOptions::default()).unwrap();
        assert!(
            l.warnings
                .iter()
                .any(|w| w.contains("resampled to dt = 0.001 s")),
            "{:?}",
            l.warnings
        );
        let Trajectory::Joint(j) = l.trajectory else {
            panic!("a joint trajectory")
        };
        assert!((j.dt() - 0.001).abs() < 1e-15);
        assert_eq!(j.len(), 1001);
        let mut worst = 0.0f64;
        for (k, s) in j.samples().enumerate() {
            let (pp, _, _) = f(k as f64 * 0.001);
            for ((q, r), cj) in s.q.iter().zip(panda::Q_READY).zip(c) {
                worst = worst.max((q - (r + cj * pp)).abs());
            }
        }
        assert!(worst < tol, "derivatives given: {derivs}: {worst:e} rad");
    }
}

#[test]
fn nan_is_reported_with_line_and_column() {
    let mut rows: Vec<String> = ready_rows(10, 0.001).lines().map(String::from).collect();
    let mut f: Vec<String> = rows[3].split(',').map(String::from).collect();
    f[3] = "NaN".into();
    rows[3] = f.join(",");
    let e = read_err(&format!("{}\n{}\n", header(false), rows.join("\n")));
    assert!(
        e.contains("line 5") && e.contains("`q3`") && e.contains("finite"),
        "{e}"
    );
    let e = read_err(&format!(
        "{}\n{}0,1,2\n",
        header(false),
        ready_rows(4, 0.001)
    ));
    assert!(
        e.contains("line 6") && e.contains("expected 8 fields"),
        "{e}"
    );
}

#[test]
fn a_joint_past_its_limit_is_reported_not_clamped() {
    let mut rows: Vec<String> = ready_rows(10, 0.001).lines().map(String::from).collect();
    let mut f: Vec<String> = rows[4].split(',').map(String::from).collect();
    f[4] = "-0.05".into(); // q4 upper limit is −0.0698 rad
    rows[4] = f.join(",");
    let text = format!("{}\n{}\n", header(false), rows.join("\n"));
    let e = read_err(&text);
    assert!(
        e.contains("line 6") && e.contains("`q4`") && e.contains("-0.0698"),
        "{e}"
    );
    // With limits relaxed it loads, the value untouched, and the violation is a warning.
    let t = parse_trajectory(
        &text,
        p(),
        &panda::chain(),
        ReadOptions {
            enforce_limits: false,
            ..ReadOptions::default()
        },
    )
    .unwrap();
    let Trajectory::Joint(j) = &t.trajectory else {
        panic!()
    };
    assert_eq!(j.sample(4).unwrap().q[3], -0.05);
    assert!(
        t.warnings.iter().any(|w| w.contains("`q4`")),
        "{:?}",
        t.warnings
    );
}

#[test]
fn given_derivatives_that_disagree_with_positions_raise_a_warning() {
    let n = 10;
    let mut text = header(true) + "\n";
    for i in 0..n {
        let q: Vec<String> = panda::Q_READY.iter().map(|q| q.to_string()).collect();
        let dq = if i == 5 {
            "0.5,0,0,0,0,0,0"
        } else {
            "0,0,0,0,0,0,0"
        };
        text += &format!("{},{},{dq},0,0,0,0,0,0,0\n", i as f64 * 0.001, q.join(","));
    }
    let t = parse_trajectory(&text, p(), &panda::chain(), ReadOptions::default()).unwrap();
    assert!(
        t.warnings
            .iter()
            .any(|w| w.contains("line 7") && w.contains("`dq1`")),
        "{:?}",
        t.warnings
    );
}

/// The rest-to-rest quintic `s(t)` from 0 to 1 over `duration` seconds (held after): its value,
/// rate (1/s) and acceleration (1/s²).
fn rest_to_rest(t: f64, duration: f64) -> (f64, f64, f64) {
    let x = (t / duration).clamp(0.0, 1.0);
    (
        10.0 * x.powi(3) - 15.0 * x.powi(4) + 6.0 * x.powi(5),
        (30.0 * x * x - 60.0 * x.powi(3) + 30.0 * x.powi(4)) / duration,
        (60.0 * x - 180.0 * x * x + 120.0 * x.powi(3)) / (duration * duration),
    )
}

/// A ROS `JointTrajectory` exported as JSON, its joint names in another order than the
/// chain's and its points irregularly spaced (ROS 2 `{sec, nanosec}`): mapped by name and
/// resampled; a missing joint and a short `positions` array are errors naming the field.
#[test]
fn a_ros_joint_trajectory_in_json_is_mapped_by_name_and_resampled() {
    use slipguard::io::parse_ros_json;
    let order = [3usize, 0, 6, 1, 5, 2, 4]; // message column → chain joint
    let names: Vec<String> = order
        .iter()
        .map(|j| format!("\"panda_joint{}\"", j + 1))
        .collect();
    // Joint j moves by 0.05·(j+1)·s(t), s a rest-to-rest quintic over 0.5 s.
    let s = |t: f64| rest_to_rest(t, 0.5);
    let mut pts = Vec::new();
    let mut t_ns: u64 = 0;
    let mut k = 0;
    while t_ns <= 500_000_000 {
        let t = t_ns as f64 * 1e-9;
        let (p, v, a) = s(t);
        let vals = |f: f64, base: bool| -> String {
            order
                .iter()
                .map(|&j| {
                    let b = if base { panda::Q_READY[j] } else { 0.0 };
                    format!("{}", b + 0.05 * (j + 1) as f64 * f)
                })
                .collect::<Vec<_>>()
                .join(",")
        };
        pts.push(format!(
            "{{\"positions\":[{}],\"velocities\":[{}],\"accelerations\":[{}],\"time_from_start\":{{\"sec\":{},\"nanosec\":{}}}}}",
            vals(p, true),
            vals(v, false),
            vals(a, false),
            t_ns / 1_000_000_000,
            t_ns % 1_000_000_000
        ));
        t_ns += if k % 3 == 2 { 4_000_000 } else { 2_000_000 };
        k += 1;
    }
    let json = format!(
        "{{\"joint_names\":[{}],\"points\":[{}]}}",
        names.join(","),
        pts.join(",")
    );
    let l = parse_ros_json(
        &json,
        Path::new("plan.json"),
        &panda::chain(),
        ReadOptions::default(),
    )
    .unwrap();
    assert!(
        l.warnings
            .iter()
            .any(|w| w.contains("resampled to dt = 0.002 s")),
        "{:?}",
        l.warnings
    );
    let Trajectory::Joint(j) = l.trajectory else {
        panic!("a joint trajectory")
    };
    assert_eq!(j.len(), 251);
    for (i, smp) in j.samples().enumerate() {
        let (p, _, _) = s(i as f64 * 0.002);
        for (jj, q) in smp.q.iter().enumerate() {
            let want = panda::Q_READY[jj] + 0.05 * (jj + 1) as f64 * p;
            assert!(
                (q - want).abs() < 1e-12,
                "sample {i} joint {jj}: {q} vs {want}"
            );
        }
    }
    // A joint missing, a short array.
    let missing = json.replace("\"panda_joint7\"", "\"gripper\"");
    let e = parse_ros_json(
        &missing,
        Path::new("plan.json"),
        &panda::chain(),
        ReadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("panda_joint7") && e.contains("joint_names"),
        "{e}"
    );
    let short = json.replacen("\"positions\":[", "\"positions\":[0.1,", 1);
    let e = parse_ros_json(
        &short,
        Path::new("plan.json"),
        &panda::chain(),
        ReadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("points[0].positions") && e.contains("7 numbers"),
        "{e}"
    );
}

/// The same kind of message as `ros2 topic echo` prints it (YAML, block style, a header,
/// an `effort` field, the `---` document end): mapped by name and resampled, each sample on
/// the analytic quintic; a syntax error names its line, a `.nan` names its field.
#[test]
fn a_ros_joint_trajectory_in_yaml_is_read_like_the_json_one() {
    use slipguard::io::parse_ros_yaml;
    let order = [2usize, 0, 1, 6, 5, 4, 3];
    let s = |t: f64| rest_to_rest(t, 0.4);
    let mut y = String::from(
        "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\njoint_names:\n",
    );
    for j in order {
        y += &format!("- panda_joint{}\n", j + 1);
    }
    y += "points:\n";
    let (mut t_ns, mut k) = (0u64, 0);
    while t_ns <= 400_000_000 {
        let (p, v, a) = s(t_ns as f64 * 1e-9);
        let list = |f: f64, base: bool| {
            order
                .iter()
                .map(|&j| {
                    let b = if base { panda::Q_READY[j] } else { 0.0 };
                    format!("  - {:?}\n", b + 0.04 * (j + 1) as f64 * f)
                })
                .collect::<String>()
        };
        y += &format!(
            "- positions:\n{}  velocities:\n{}  accelerations:\n{}  effort: []\n  time_from_start:\n    sec: {}\n    nanosec: {}\n",
            list(p, true),
            list(v, false),
            list(a, false),
            t_ns / 1_000_000_000,
            t_ns % 1_000_000_000
        );
        t_ns += if k % 2 == 1 { 3_000_000 } else { 1_000_000 };
        k += 1;
    }
    y += "---\n";
    let l = parse_ros_yaml(
        &y,
        Path::new("plan.yaml"),
        &panda::chain(),
        ReadOptions::default(),
    )
    .unwrap();
    assert!(
        l.warnings
            .iter()
            .any(|w| w.contains("resampled to dt = 0.001 s")),
        "{:?}",
        l.warnings
    );
    let Trajectory::Joint(j) = l.trajectory else {
        panic!("a joint trajectory")
    };
    assert_eq!(j.len(), 401);
    for (i, smp) in j.samples().enumerate() {
        let (p, v, _) = s(i as f64 * 0.001);
        for jj in 0..7 {
            let want = panda::Q_READY[jj] + 0.04 * (jj + 1) as f64 * p;
            assert!((smp.q[jj] - want).abs() < 1e-12, "sample {i} joint {jj}");
            assert!((smp.dq[jj] - 0.04 * (jj + 1) as f64 * v).abs() < 1e-9);
        }
    }
    // Read from a file by its extension (.yml or .yaml), the same trajectory.
    let file = std::env::temp_dir().join(format!("slipguard_plan_{}.yml", std::process::id()));
    std::fs::write(&file, &y).unwrap();
    let again =
        slipguard::io::read_trajectory(&file, &panda::chain(), ReadOptions::default()).unwrap();
    let Trajectory::Joint(again) = again.trajectory else {
        panic!("a joint trajectory")
    };
    assert_eq!(again.positions(), j.positions());
    // A syntax error names its line; a number that is not one names its field.
    let broken = y.replacen("points:\n", "points:\n  - [unclosed\n", 1);
    let e = parse_ros_yaml(
        &broken,
        Path::new("plan.yaml"),
        &panda::chain(),
        ReadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("plan.yaml") && e.contains("line") && e.contains("not YAML"),
        "{e}"
    );
    let nan = y.replacen("  velocities:\n  - 0.0\n", "  velocities:\n  - .nan\n", 1);
    assert_ne!(nan, y);
    let e = parse_ros_yaml(
        &nan,
        Path::new("plan.yaml"),
        &panda::chain(),
        ReadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("points[0].velocities"), "{e}");
}

/// A Cartesian file with irregular time (1 ms and 3 ms steps), its quaternion's sign
/// flipping on every other row: resampled onto the 1 ms grid, each pose on the analytic
/// rest-to-rest motion (a quintic along a line and about a tilted axis) within the spline's
/// error.
#[test]
fn an_irregular_cartesian_file_is_resampled_onto_the_analytic_motion() {
    let s = |t: f64| rest_to_rest(t, 0.6).0;
    let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
    let pose = |t: f64| {
        let r = nalgebra::UnitQuaternion::from_axis_angle(&axis, 0.6 * s(t));
        (
            Vector3::new(0.5, 0.1, 0.4) + Vector3::new(0.1, -0.2, 0.05) * s(t),
            r,
        )
    };
    let mut text = String::from("t,x,y,z,qw,qx,qy,qz\n");
    let (mut t_us, mut k) = (0u64, 0);
    while t_us <= 600_000 {
        let t = t_us as f64 * 1e-6;
        let (p, r) = pose(t);
        let sign = if k % 2 == 1 { -1.0 } else { 1.0 };
        text += &format!(
            "{t},{},{},{},{},{},{},{}\n",
            p.x,
            p.y,
            p.z,
            sign * r.w,
            sign * r.i,
            sign * r.j,
            sign * r.k
        );
        t_us += if k % 2 == 1 { 3000 } else { 1000 };
        k += 1;
    }
    let l = parse_trajectory(&text, p(), &panda::chain(), ReadOptions::default()).unwrap();
    assert!(
        l.warnings
            .iter()
            .any(|w| w.contains("the poses are resampled to dt = 0.001 s")),
        "{:?}",
        l.warnings
    );
    let Trajectory::Cartesian(c) = l.trajectory else {
        panic!("a Cartesian trajectory")
    };
    assert_eq!(c.len(), 601);
    let (mut ep, mut er) = (0.0f64, 0.0f64);
    for (i, got) in c.poses().iter().enumerate() {
        let (p, r) = pose(i as f64 * 0.001);
        ep = ep.max((got.translation.vector - p).norm());
        er = er.max(got.rotation.angle_to(&r.to_rotation_matrix()));
    }
    println!("largest errors: position {ep:.2e} m, rotation {er:.2e} rad");
    assert!(ep < 1e-6 && er < 1e-6, "position {ep} m, rotation {er} rad");
}
