//! Failure behaviour of the sidecar process, each case against a running `slipguard
//! sidecar` with the test as the robot: a NaN in a joint state, a lookahead `len` past the
//! capacity, a sequence number going backwards, a lookahead stale for 20 cycles, and a
//! publisher (`slipguard sim`) killed and restarted. After each the sidecar is still running,
//! its status says what happened, and good input brings it back.

mod common;

use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use common::{bin, data, tmp};
use slipguard::robot::panda;
use slipguard_rt::ipc::{self, RobotPorts};
use slipguard_rt::messages::{Corrected, H, JointState, Lookahead, Status, VERSION, flags, state};
use slipguard_rt::realtime::now_ns;

struct Sidecar {
    child: Child,
}

impl Sidecar {
    fn start(prefix: &str) -> Self {
        let child = bin()
            .args(["sidecar", "--quiet", "--prefix", prefix, "--grasp"])
            .arg(data("task1_cube.toml"))
            .stdin(Stdio::null())
            .spawn()
            .unwrap();
        Self { child }
    }

    fn assert_alive(&mut self) {
        assert!(
            self.child.try_wait().unwrap().is_none(),
            "the sidecar exited"
        );
    }
}

impl Drop for Sidecar {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The test as a robot holding still at the ready pose.
struct Robot {
    ports: RobotPorts,
    js_seq: u64,
    la_seq: u64,
}

const DT: u64 = 1_000_000;

impl Robot {
    fn new(prefix: &str) -> Self {
        Self {
            ports: RobotPorts::open(prefix, "slipguard-test-robot").unwrap(),
            js_seq: 0,
            la_seq: 0,
        }
    }

    fn joint_state(&mut self, edit: impl FnOnce(&mut JointState)) {
        self.js_seq += 1;
        let seq = self.js_seq;
        ipc::publish(&self.ports.joint_state, |m: &mut JointState| {
            m.version = VERSION;
            m.seq = seq;
            m.t_ns = now_ns();
            m.q = panda::Q_READY;
            edit(m);
        })
        .unwrap();
    }

    fn lookahead(&mut self, edit: impl FnOnce(&mut Lookahead)) {
        self.la_seq += 1;
        let seq = self.la_seq;
        ipc::publish(&self.ports.lookahead, |m: &mut Lookahead| {
            m.version = VERSION;
            m.len = 512;
            m.seq = seq;
            let t = now_ns();
            m.t0_ns = t - t % DT;
            m.dt_ns = DT;
            for q in m.q.iter_mut() {
                *q = panda::Q_READY;
            }
            edit(m);
        })
        .unwrap();
    }

    /// One good cycle's worth of input.
    fn good(&mut self) {
        self.joint_state(|_| {});
        self.lookahead(|_| {});
    }

    /// Keeps sending good input until a status satisfies `pred` (or 5 s pass).
    fn until(&mut self, what: &str, send: bool, pred: impl Fn(&Status) -> bool) -> Status {
        let t = Instant::now();
        let mut last = None;
        while t.elapsed() < Duration::from_secs(5) {
            if send {
                self.good();
            }
            // Every status, not only the newest: a fault shows in one cycle's status.
            while let Ok(Some(s)) = self.ports.status.receive() {
                let s = *s.payload();
                if pred(&s) {
                    return s;
                }
                last = Some(s);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        panic!("no status {what} within 5 s; last {last:?}");
    }

    fn corrected(&self) -> Option<Box<Corrected>> {
        ipc::newest(&self.ports.corrected).map(|s| Box::new(*s.payload()))
    }
}

fn setup(name: &str) -> (Sidecar, Robot) {
    let prefix = format!("slipguard_fail_{name}_{}", std::process::id());
    let sidecar = Sidecar::start(&prefix);
    let mut robot = Robot::new(&prefix);
    robot.until("OK", true, |s| s.state == state::OK);
    (sidecar, robot)
}

/// After a fault: the sidecar is alive, and good input brings the state back to OK.
fn recovers(sidecar: &mut Sidecar, robot: &mut Robot, rejected: u64) {
    sidecar.assert_alive();
    let s = robot.until("OK again", true, |s| s.state == state::OK);
    assert_eq!(s.rejected_inputs, rejected, "{s:?}");
    sidecar.assert_alive();
}

#[test]
fn nan_in_a_joint_state_is_rejected_and_reported() {
    let (mut sidecar, mut robot) = setup("nan");
    robot.joint_state(|m| m.dq[3] = f64::NAN);
    robot.lookahead(|_| {});
    let s = robot.until("BAD_INPUT", false, |s| s.state == state::BAD_INPUT);
    assert_eq!(s.rejected_inputs, 1);
    // The lookahead of that cycle was fine: the corrected stream is the guard's.
    recovers(&mut sidecar, &mut robot, 1);
}

#[test]
fn len_past_capacity_is_rejected_and_the_held_horizon_published() {
    let (mut sidecar, mut robot) = setup("len");
    // The robot keeps sending the bad lookahead (with good joint states): every cycle that
    // sees one is BAD_INPUT and publishes the horizon the guard holds from the last good
    // one (512 samples at the ready pose), checked and flagged HELD.
    let t = Instant::now();
    let c = loop {
        robot.joint_state(|_| {});
        robot.lookahead(|m| m.len = (H + 1) as u32);
        std::thread::sleep(Duration::from_millis(1));
        if let Some(c) = robot.corrected()
            && c.state == state::BAD_INPUT
        {
            break c;
        }
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "no BAD_INPUT Corrected"
        );
    };
    let n = c.len as usize;
    assert!(n > 400 && n <= 512, "{n} samples held");
    assert!(
        c.flags[..n].iter().all(|&f| f == flags::HELD),
        "{:?}",
        &c.flags[..n]
    );
    assert!(c.q[..n].iter().all(|q| *q == panda::Q_READY));
    let s = robot.until("BAD_INPUT", false, |s| s.state == state::BAD_INPUT);
    assert!(s.rejected_inputs >= 1);
    let rejected = robot
        .until("the last rejection counted", false, |s| {
            s.state == state::STALE_INPUT
        })
        .rejected_inputs;
    recovers(&mut sidecar, &mut robot, rejected);
}

#[test]
fn a_sequence_going_backwards_is_rejected() {
    let (mut sidecar, mut robot) = setup("seq");
    // Wait until the sidecar has taken our newest lookahead (it reports it as the
    // corrected stream's source), so that the next one is older than what it accepted.
    let t = Instant::now();
    loop {
        robot.good();
        std::thread::sleep(Duration::from_millis(3));
        if robot.la_seq > 5
            && robot
                .corrected()
                .is_some_and(|c| c.source_seq == robot.la_seq)
        {
            break;
        }
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "the sidecar never caught up"
        );
    }
    robot.la_seq -= 5;
    robot.lookahead(|_| {});
    let s = robot.until("BAD_INPUT", false, |s| s.state == state::BAD_INPUT);
    assert_eq!(s.rejected_inputs, 1);
    robot.la_seq += 10;
    recovers(&mut sidecar, &mut robot, 1);
}

#[test]
fn a_lookahead_stale_for_20_cycles_is_reported_and_its_horizon_held() {
    let (mut sidecar, mut robot) = setup("stale");
    // Joint states keep coming, the lookahead stops.
    let t = Instant::now();
    let s = loop {
        robot.joint_state(|_| {});
        if let Some(s) = ipc::newest(&robot.ports.status)
            && s.payload().state == state::STALE_INPUT
        {
            break *s.payload();
        }
        assert!(t.elapsed() < Duration::from_secs(5), "never STALE_INPUT");
        std::thread::sleep(Duration::from_millis(1));
    };
    assert_eq!(s.rejected_inputs, 0);
    // Not before 20 cycles without a lookahead (the sidecar runs at 1 kHz).
    assert!(
        t.elapsed() >= Duration::from_millis(19),
        "{:?}",
        t.elapsed()
    );
    let c = robot.corrected().unwrap();
    assert_eq!(c.state, state::STALE_INPUT);
    assert!(c.len > 0);
    assert!(c.flags[..c.len as usize].iter().all(|&f| f == flags::HELD));
    recovers(&mut sidecar, &mut robot, 0);
}

#[test]
fn a_publisher_killed_and_restarted_is_picked_up_again() {
    let prefix = format!("slipguard_fail_restart_{}", std::process::id());
    let mut sidecar = Sidecar::start(&prefix);
    // A still trajectory for the simulated robot: 20 s at the ready pose.
    let csv = tmp("failures", "still.csv");
    let mut text = String::from("t,q1,q2,q3,q4,q5,q6,q7\n");
    for i in 0..20_000 {
        text.push_str(&format!("{}", i as f64 * 1e-3));
        for q in panda::Q_READY {
            text.push_str(&format!(",{q}"));
        }
        text.push('\n');
    }
    std::fs::write(&csv, text).unwrap();
    let node = ipc::node("slipguard-test-observer").unwrap();
    let observer = ipc::subscriber::<Status>(&node, &prefix, "status").unwrap();
    let wait = |what: &str, pred: &dyn Fn(&Status) -> bool| -> Status {
        let t = Instant::now();
        loop {
            while let Ok(Some(s)) = observer.receive() {
                if pred(s.payload()) {
                    return *s.payload();
                }
            }
            assert!(t.elapsed() < Duration::from_secs(10), "no status {what}");
            std::thread::sleep(Duration::from_millis(1));
        }
    };
    let sim = || {
        bin()
            .args([
                "sim",
                "--quiet",
                "--preroll-ms",
                "0",
                "--prefix",
                &prefix,
                "--trajectory",
            ])
            .arg(&csv)
            .stdin(Stdio::null())
            .spawn()
            .unwrap()
    };
    let mut first = sim();
    wait("OK from the first sim", &|s| s.state == state::OK);
    first.kill().unwrap(); // SIGKILL: no clean-up
    first.wait().unwrap();
    wait("STALE_INPUT after the kill", &|s| {
        s.state == state::STALE_INPUT
    });
    sidecar.assert_alive();
    let mut second = sim();
    let s = wait("OK from the restarted sim", &|s| s.state == state::OK);
    // The new publisher's sequence starts again at 1: not a "sequence going backwards".
    assert_eq!(s.rejected_inputs, 0, "{s:?}");
    sidecar.assert_alive();
    second.kill().unwrap();
    second.wait().unwrap();
}
