//! Robot loops outside Rust against a real `slipguard sidecar`, through libslipguard_robot:
//! the C example (`rt/examples/c/robot_loop.c`, compiled here with the system's `cc`)
//! running a 1 kHz loop on Task 1 while the guard corrects it, and the Python client
//! (`rt/python/client.py`, ctypes) holding still and moving a little. Each checks every
//! commanded step against the Panda's limits itself; here its summary is checked too.
//!
//! The sidecar binary and the library are the workspace's (`cargo test --workspace` builds
//! both before running any test). The Python interpreter is `$SLIPGUARD_PYTHON` (`.ci/run`
//! sets it, and `SLIPGUARD_REQUIRE_PYTHON=1`, so that in CI the test cannot be skipped),
//! else `python3`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{Proc, library, sidecar, target_dir, tmp};

use slipguard::io::{joint_csv, write_text};
use slipguard::scenario::{Task, scenario};

fn task1_files() -> (PathBuf, PathBuf) {
    let s = scenario(Task::Task1).unwrap();
    let (g, p) = (tmp("grasp.toml"), tmp("plan.csv"));
    write_text(&g, s.grasp_toml).unwrap();
    write_text(&p, &joint_csv(&s.trajectory, true)).unwrap();
    (g, p)
}

/// The C example, compiled once.
fn robot_loop_exe() -> PathBuf {
    static BUILT: std::sync::Once = std::sync::Once::new();
    let exe = tmp("robot_loop");
    BUILT.call_once(|| compile_robot_loop(&exe));
    exe
}

fn compile_robot_loop(exe: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    library();
    let lib_dir = target_dir();
    let cc = Command::new("cc")
        .args(["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(root.join("include"))
        .arg(root.join("examples/c/robot_loop.c"))
        .arg("-L")
        .arg(&lib_dir)
        .arg("-lslipguard_robot")
        .arg(format!("-Wl,-rpath,{}", lib_dir.display()))
        .args(["-lm", "-o"])
        .arg(exe)
        .output()
        .unwrap();
    assert!(
        cc.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&cc.stderr)
    );
}

/// Runs the C example against a sidecar on `grasp` (`prefix` is the services'), playing
/// `plan` with `robot_args` (none: the Panda); its JSON summary, after checking that it
/// exited 0, that the sidecar lives on and that no commanded step was past limit·dt.
fn run_robot_loop(
    prefix: &str,
    grasp: &Path,
    plan: &Path,
    robot_args: &[&str],
) -> serde_json::Value {
    let exe = robot_loop_exe();
    assert!(library().exists());
    let mut car = sidecar(prefix, grasp);
    let out = Command::new(&exe)
        .args([prefix, "0"])
        .arg(plan)
        .args(robot_args)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "robot_loop: {}\n{text}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(car.0.try_wait().unwrap().is_none(), "the sidecar died");
    println!("{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let worst: Vec<f64> = v["worst_step"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(worst.iter().all(|&x| x <= 1.0), "a step: {worst:?}");
    v
}

#[test]
fn the_c_example_runs_a_1_khz_loop_against_the_sidecar_while_it_corrects() {
    let (grasp, plan) = task1_files();
    let prefix = format!("slipguard_capi_c_{}", std::process::id());
    let v = run_robot_loop(&prefix, &grasp, &plan, &[]);
    // 300 ms at rest, then Task 1's 2001 samples, all from the guard's stream.
    assert_eq!(v["ticks"], 2301, "{v}");
    assert!(v["from_guard"].as_u64().unwrap() >= 2000, "{v}");
    assert_eq!(v["corrected_refused"], 0, "{v}");
    assert_eq!(v["status_version"], slipguard_rt::messages::VERSION, "{v}");
}

/// The Python client's JSON summary from its finished run `out`, after checking that it
/// exited 0 and that the sidecar `car` lives on.
fn client_summary(out: &std::process::Output, car: &mut Proc) -> serde_json::Value {
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "client failed: {}\n{text}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(car.0.try_wait().unwrap().is_none(), "the sidecar died");
    println!("{text}");
    serde_json::from_str(&text).unwrap()
}

/// The Python interpreter (`SLIPGUARD_PYTHON`, default `python3`), or `None` — the test is
/// then skipped, and says so — when there is none (an error with
/// `SLIPGUARD_REQUIRE_PYTHON` set, as CI sets it).
fn python() -> Option<String> {
    let py = std::env::var("SLIPGUARD_PYTHON").unwrap_or_else(|_| "python3".into());
    if Command::new(&py).arg("--version").output().is_err() {
        assert!(
            std::env::var("SLIPGUARD_REQUIRE_PYTHON").is_err(),
            "SLIPGUARD_REQUIRE_PYTHON is set but {py} does not run"
        );
        eprintln!("skipped: no Python interpreter (set SLIPGUARD_PYTHON)");
        return None;
    }
    Some(py)
}

#[test]
fn the_python_client_commands_the_guards_setpoints_through_the_library() {
    let Some(py) = python() else {
        return;
    };
    let (grasp, _) = task1_files();
    let prefix = format!("slipguard_capi_py_{}", std::process::id());
    let mut car = sidecar(&prefix, &grasp);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python/client.py");
    let out = Command::new(&py)
        .arg(&script)
        .arg("--lib")
        .arg(library())
        .args(["--prefix", &prefix])
        .output()
        .unwrap();
    let v = client_summary(&out, &mut car);
    assert_eq!(v["ok"], true);
    assert!(v["states"]["OK"].as_u64().unwrap() > 0, "{v}");
    assert!(v["sources"]["guard"].as_u64().unwrap() > 1000, "{v}");
    assert_eq!(v["last_status"]["rejected_inputs"], 0, "{v}");
    assert_eq!(
        v["last_status"]["version"],
        slipguard_rt::messages::VERSION,
        "{v}"
    );
    // A robot holding still and moving gently is never slowed down.
    assert_eq!(v["last_status"]["lag_ns"], 0, "{v}");
    assert_eq!(v["stats"]["lag_ns"], 0, "{v}");
    assert_eq!(v["stats"]["corrected_refused"], 0, "{v}");
}

/// An FR3 robot loop in Python through `slipguard_robot_open_on("fr3", …)` against an FR3
/// sidecar: joint 7 swings 2 rad at up to 3.0 rad/s — inside the FR3's 5.26 rad/s, past the
/// Panda's 2.61. Opened as an FR3, the robot side takes the guard's stream (nothing
/// refused); opened as a Panda (`slipguard_robot_open`), it refuses every `Corrected` that
/// carries the swing, so the robot's own limits are what the library checks. An unknown
/// robot name is refused at open, with a message.
#[test]
fn an_fr3_robot_side_checks_the_fr3_limits() {
    let Some(py) = python() else {
        return;
    };
    let s = scenario(Task::Task1).unwrap();
    let grasp = tmp("grasp_fr3.toml");
    write_text(
        &grasp,
        &s.grasp_toml
            .replacen("robot = \"panda\"", "robot = \"fr3\"", 1),
    )
    .unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python/client.py");
    let run = |robot: Option<&str>, tag: &str| -> serde_json::Value {
        let prefix = format!("slipguard_capi_fr3_{tag}_{}", std::process::id());
        let mut car = sidecar(&prefix, &grasp);
        let mut cmd = Command::new(&py);
        cmd.arg(&script)
            .arg("--lib")
            .arg(library())
            .args(["--prefix", &prefix])
            .args([
                "--swing-joint",
                "7",
                "--swing-rad",
                "2.0",
                "--swing-ms",
                "1250",
            ]);
        if let Some(r) = robot {
            cmd.args(["--robot", r]);
        }
        let out = cmd.output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(car.0.try_wait().unwrap().is_none(), "the sidecar died");
        println!("{tag}: {text}");
        serde_json::from_str(&text).unwrap_or_else(|e| {
            panic!(
                "{tag}: {e}: {text}\n{}",
                String::from_utf8_lossy(&out.stderr)
            )
        })
    };
    let fr3 = run(Some("fr3"), "fr3");
    assert_eq!(fr3["ok"], true, "{fr3}");
    assert_eq!(fr3["stats"]["corrected_refused"], 0, "{fr3}");
    assert!(fr3["sources"]["guard"].as_u64().unwrap() > 1000, "{fr3}");
    let panda = run(None, "panda");
    assert!(
        panda["stats"]["corrected_refused"].as_u64().unwrap() > 0,
        "{panda}"
    );
    // An unknown robot: null, with a message.
    let err = [0 as std::ffi::c_char; 256];
    let q = [0.0f64; 14];
    let h = unsafe {
        slipguard_robot::slipguard_robot_open_on(
            c"ur5e".as_ptr(),
            c"slipguard_capi_unknown".as_ptr(),
            c"test".as_ptr(),
            q.as_ptr(),
            q.as_ptr(),
            q.as_ptr(),
            2,
            1_000_000,
            std::ptr::null(),
            err.as_ptr() as *mut std::ffi::c_char,
            err.len(),
        )
    };
    assert!(h.is_null());
    let msg = unsafe { std::ffi::CStr::from_ptr(err.as_ptr()) }
        .to_string_lossy()
        .into_owned();
    assert!(
        msg.contains("built-in robot (panda, fr3) or a grasp file") && msg.contains("ur5e"),
        "{msg}"
    );
}

/// The UR5e swing (`scenario ur5e-swing`: the URDF beside its grasp file, whose `[limits]`
/// give the acceleration and jerk limits a URDF lacks) and its plan CSV with six joints.
fn ur5e_files() -> (PathBuf, PathBuf) {
    let (toml, urdf, traj) = slipguard::scenario::ur5e_swing().unwrap();
    let (g, p) = (tmp("ur5e_grasp.toml"), tmp("ur5e_plan.csv"));
    write_text(&g, &toml.replace("ur5e.urdf", "ur5e_arm.urdf")).unwrap();
    write_text(&tmp("ur5e_arm.urdf"), urdf).unwrap();
    write_text(&p, &joint_csv(&traj, true)).unwrap();
    (g, p)
}

/// The UR5e's limits as the grasp file gives them (velocity from the URDF).
const UR5E_LIMITS: [&str; 3] = ["3.141592653589793", "15", "1500"];

/// A 6-joint arm from C: the UR5e swing, whose cube slips (+0.128), played at 1 kHz by the C
/// loop through `slipguard_robot_open_on(<grasp file>, …)` against a sidecar running the
/// same grasp file. The plan rides in 7 slots per row with the seventh 0; the guard corrects
/// it on six joints; the C loop checks every step against the UR5e's limits and that the
/// seventh slot of every setpoint it commands is 0.
#[test]
fn a_six_joint_ur5e_runs_from_c_in_seven_slots_while_the_guard_corrects() {
    let (grasp, plan) = ur5e_files();
    let prefix = format!("slipguard_capi_c_ur5e_{}", std::process::id());
    let g = grasp.display().to_string();
    let mut args = vec![g.as_str(), "6"];
    args.extend(UR5E_LIMITS);
    let v = run_robot_loop(&prefix, &grasp, &plan, &args);
    assert_eq!(v["unused_slot_nonzero"], 0, "{v}");
    assert!(v["from_guard"].as_u64().unwrap() >= 2000, "{v}");
    assert_eq!(v["corrected_refused"], 0, "{v}");
    assert_eq!(v["rejected_inputs"], 0, "{v}");
    assert!(v["guard_corrections"].as_u64().unwrap() >= 1, "{v}");
}

/// A 6-joint arm from Python: the UR5e through `--robot <grasp file>` held still with the
/// tool down and its base joint moving a little; then a plan that moves the seventh slot is
/// refused at open, with a message that says why.
#[test]
fn a_six_joint_ur5e_runs_from_python_and_a_moving_seventh_slot_is_refused() {
    let Some(py) = python() else {
        return;
    };
    let (grasp, _) = ur5e_files();
    let prefix = format!("slipguard_capi_py_ur5e_{}", std::process::id());
    let mut car = sidecar(&prefix, &grasp);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python/client.py");
    let run = |swing_joint: &str| {
        Command::new(&py)
            .arg(&script)
            .arg("--lib")
            .arg(library())
            .args(["--prefix", &prefix, "--robot"])
            .arg(&grasp)
            .args([
                "--start",
                "0,-1.5707963267948966,1.5707963267948966,-1.5707963267948966,-1.5707963267948966,0",
                "--limits",
                &UR5E_LIMITS.join(","),
                "--swing-joint",
                swing_joint,
            ])
            .output()
            .unwrap()
    };
    let v = client_summary(&run("1"), &mut car);
    assert_eq!(v["ok"], true, "{v}");
    assert_eq!(v["unused_slot_nonzero"], 0, "{v}");
    assert!(v["sources"]["guard"].as_u64().unwrap() > 1000, "{v}");
    assert_eq!(v["last_status"]["rejected_inputs"], 0, "{v}");
    assert_eq!(v["stats"]["corrected_refused"], 0, "{v}");
    // Joint 7 of a 6-joint arm: the plan's seventh slot moves; refused at open.
    let out = run("7");
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["ok"], false, "{v}");
    let e = v["error"].as_str().unwrap();
    assert!(
        e.contains("q[6]") && e.contains("the robot has 6 joints: unused slots must be 0"),
        "{e}"
    );
}
