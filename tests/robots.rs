//! The built-in robots against their sources. The FR3's limits are checked number for
//! number against Franka's own table (`tests/data/franka_fr3_joint_limits.csv`, a copy of
//! `source/control-parameters-joint-fr3.csv` in github.com/frankarobotics/docs, commit
//! a76efff7, the table "Limits for Franka Research 3 (FR3)" of the Control Interface
//! Specification); its kinematics are the Panda's.

use slipguard::io::parse_grasp;
use slipguard::robot::{ChainData, fr3, panda};

/// The rows of Franka's table: name → the seven joint values.
fn franka_table() -> Vec<(String, [f64; 7])> {
    let text = include_str!("data/franka_fr3_joint_limits.csv");
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            // `":math:`q_{max}`", 2.9007, …, unit`: the name may hold no comma.
            let cells: Vec<&str> = l.split(", ").collect();
            let name = cells[0].trim_matches('"').to_string();
            let v: [f64; 7] = std::array::from_fn(|j| cells[1 + j].trim().parse().unwrap());
            (name, v)
        })
        .collect()
}

fn row(name: &str) -> [f64; 7] {
    franka_table()
        .into_iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("row {name} in Franka's table"))
        .1
}

#[test]
fn fr3_limits_are_franka_s_table() {
    let l = fr3::limits();
    assert_eq!(l.q_max, row(":math:`q_{max}`"));
    assert_eq!(l.q_min, row(":math:`q_{min}`"));
    assert_eq!(l.dq_max, row(":math:`\\dot{q}_{max}`"));
    assert_eq!(l.ddq_max, row(":math:`\\ddot{q}_{max}`"));
    assert_eq!(l.dddq_max, row(":math:`\\dddot{q}_{max}`"));
    // What the issue remembered of them, as a sanity check of the table read.
    assert!(l.dq_max[..4].iter().all(|&v| v == 2.62));
    assert_eq!(l.dq_max[4], 5.26);
}

#[test]
fn fr3_has_the_panda_s_kinematics() {
    let (p, f) = (panda::chain(), fr3::chain());
    let (mut dp, mut df) = (ChainData::new(&p), ChainData::new(&f));
    for q in [panda::Q_READY, [0.3, 0.2, -0.4, -1.5, 0.7, 2.0, -0.5]] {
        let a = *p.forward_kinematics(&mut dp, &q).unwrap();
        let b = *f.forward_kinematics(&mut df, &q).unwrap();
        assert_eq!(a.translation, b.translation);
        assert_eq!(a.rotation, b.rotation);
    }
    assert_eq!(f.name(), "fr3");
}

#[test]
fn a_grasp_file_can_name_the_fr3_and_an_unknown_robot_is_refused() {
    let s = slipguard::scenario::scenario(slipguard::scenario::Task::Task1).unwrap();
    let text = s
        .grasp_toml
        .replacen("robot = \"panda\"", "robot = \"fr3\"", 1);
    let path = std::path::Path::new("fr3.toml");
    let g = parse_grasp(&text, path).unwrap();
    let chain = g.chain(path).unwrap();
    assert_eq!(chain.name(), "fr3");
    assert_eq!(chain.limits().ddq_max, vec![10.0; 7]);
    let bad = s
        .grasp_toml
        .replacen("robot = \"panda\"", "robot = \"ur5\"", 1);
    let e = parse_grasp(&bad, path).unwrap_err().to_string();
    assert!(
        e.contains("fr3") && e.contains("ur5") && e.contains("robot"),
        "{e}"
    );
}
