//! The online guard as two processes: `slipguard sidecar` and `slipguard sim` on a private
//! service prefix. The executed Task 1 trajectory is clean while the plan is not, and the
//! executed stream is continuous.

mod common;

use std::process::Stdio;
use std::time::{Duration, Instant};

use common::{bin, tmp};
use slipguard::grasp::Gsfs;
use slipguard::io::grasp_file::parse_grasp;
use slipguard::io::trajectory_csv::{ReadOptions, joint_csv, read_trajectory, write_text};
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};
use slipguard::trajectory::Trajectory;

#[test]
fn sidecar_and_sim_processes_make_task1_clean_and_continuous() {
    let s = scenario(Task::Task1).unwrap();
    let (grasp, plan, log) = (
        tmp("online", "grasp.toml"),
        tmp("online", "plan.csv"),
        tmp("online", "executed.csv"),
    );
    let stats = tmp("online", "sidecar.json");
    write_text(&grasp, s.grasp_toml).unwrap();
    write_text(&plan, &joint_csv(&s.trajectory, true)).unwrap();
    let prefix = format!("slipguard_test_online_{}", std::process::id());
    let mut sidecar = bin()
        .args(["sidecar", "--quiet", "--prefix", &prefix, "--grasp"])
        .arg(&grasp)
        .arg("--stats")
        .arg(&stats)
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let sim = bin()
        .args(["sim", "--quiet", "--prefix", &prefix, "--trajectory"])
        .arg(&plan)
        .arg("--log")
        .arg(&log)
        .status()
        .unwrap();
    assert!(sim.success());
    assert!(sidecar.try_wait().unwrap().is_none(), "the sidecar died");
    // SAFETY: plain syscall on our own child.
    unsafe { libc::kill(sidecar.id() as libc::pid_t, libc::SIGTERM) };
    let t = Instant::now();
    let st = loop {
        if let Some(st) = sidecar.try_wait().unwrap() {
            break st;
        }
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "the sidecar did not stop"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(st.success(), "sidecar exit: {st}");

    let g = parse_grasp(s.grasp_toml, &grasp).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let mut p = Predictor::new(panda::chain(), g.object());
    let before = evaluate(&gs, &p.predict_joint_trajectory(&s.trajectory).unwrap());
    let Trajectory::Joint(exec) = read_trajectory(&log, &panda::chain(), ReadOptions::default())
        .unwrap()
        .trajectory
    else {
        panic!("the log is not a joint trajectory")
    };
    let after = evaluate(&gs, &p.predict_joint_trajectory(&exec).unwrap());
    println!(
        "plan min margin {:+.4} ({} violations), executed {:+.4}",
        before.min_margin,
        before.violations.len(),
        after.min_margin
    );
    assert!(before.first_violation.is_some(), "the plan should slip");
    assert!(after.first_violation.is_none(), "{:?}", after.violations);
    assert_eq!(exec.len(), s.trajectory.len(), "duration kept");
    // Continuity: no jump between consecutive executed samples beyond what the limits allow
    // in one step (jerk limit × dt for the acceleration, and so on).
    let l = panda::limits();
    let (q, dq, ddq, dt) = (
        exec.positions(),
        exec.velocities(),
        exec.accelerations(),
        exec.dt(),
    );
    for i in 1..exec.len() {
        for j in 0..7 {
            let k = i * 7 + j;
            assert!(
                (q[k] - q[k - 7]).abs() <= l.dq_max[j] * dt,
                "q jump at {i} joint {j}"
            );
            assert!(
                (dq[k] - dq[k - 7]).abs() <= l.ddq_max[j] * dt,
                "dq jump at {i} joint {j}"
            );
            assert!(
                (ddq[k] - ddq[k - 7]).abs() <= l.dddq_max[j] * dt,
                "ddq jump at {i} joint {j}"
            );
        }
    }
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert!(stats["corrections"].as_u64().unwrap() >= 1);
    assert_eq!(stats["rejected_inputs"].as_u64(), Some(0));
}
