//! `slipguard scenario` and `slipguard optimize` end to end.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;

use common::bin;

fn tmp(name: &str) -> PathBuf {
    common::tmp("opt", name)
}

/// The scenario written into its own folder `tag` (tests run in parallel).
fn scenario_in(task: &str, tag: &str) -> PathBuf {
    let dir = tmp(tag);
    let out = bin()
        .args(["scenario", task, "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

fn optimize(dir: &Path, extra: &[&str], out: &Path) -> Output {
    bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(dir.join("trajectory.csv"))
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// `optimize` of the trajectory file `input` with the grasp in `dir`, written to `out`.
fn optimize_input(dir: &Path, input: &Path, out: &Path) -> Output {
    bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(input)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

/// `slipguard analyze`'s text for `traj` with the grasp in `dir`: a re-analysis from scratch.
fn analyzed(dir: &Path, traj: &Path) -> String {
    let a = bin()
        .arg("analyze")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(traj)
        .output()
        .unwrap();
    String::from_utf8_lossy(&a.stdout).into_owned()
}

#[test]
fn task1_optimizes_and_the_result_analyzes_clean() {
    let dir = scenario_in("task1", "task1_clean");
    let out = tmp("task1_opt.csv");
    let json = tmp("task1_opt.json");
    let o = optimize(&dir, &["--json", json.to_str().unwrap()], &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("correction  t = ") && stdout.contains("duration    2.000 s → 2.000 s"),
        "{stdout}"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(
        r["first_violation"].is_null()
            && r["limits_ok"] == true
            && r["unresolved"].as_array().unwrap().is_empty()
    );
    assert_eq!(r["duration_before"], r["duration_after"]);
    assert!(!r["corrections"].as_array().unwrap().is_empty());
    // The written file is read back by analyze (joint limits enforced) and is clean.
    let a = bin()
        .arg("analyze")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(&out)
        .output()
        .unwrap();
    let astdout = String::from_utf8_lossy(&a.stdout);
    assert!(
        a.status.success() && astdout.contains("slip        none predicted"),
        "{astdout}\n{}",
        String::from_utf8_lossy(&a.stderr)
    );
}

#[test]
fn unsaveable_grasp_exits_1_and_writes_no_trajectory() {
    let dir = scenario_in("task2", "task2_unsaveable");
    // A 0.5 kg object in the same weak pinch: no orientation, no speed saves it.
    let g = std::fs::read_to_string(dir.join("grasp.toml"))
        .unwrap()
        .replace("mass = 0.037", "mass = 0.5");
    std::fs::write(dir.join("grasp.toml"), g).unwrap();
    let out = tmp("heavy_opt.csv");
    let o = optimize(&dir, &[], &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("unresolved") && stdout.contains("nothing written"),
        "{stdout}"
    );
    assert!(!out.exists() && !out.with_extension("slowed.csv").exists());
}

#[test]
fn orientation_limit_falls_back_to_a_slower_trajectory_and_exits_1() {
    // The paper's loop: reorientation only, the whole trajectory slowed as the fallback.
    let dir = scenario_in("task2", "task2_fallback");
    let out = tmp("slow_opt.csv");
    let o = optimize(
        &dir,
        &["--max-angle-deg", "20", "--strategy", "reorient-only"],
        &out,
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("slowed down"), "{stdout}");
    assert!(!out.exists() && out.with_extension("slowed.csv").exists());
}

#[test]
fn orientation_limit_is_met_by_a_local_slow_down_that_says_where_and_how_much() {
    let dir = scenario_in("task2", "task2_local");
    let out = tmp("local_opt.csv");
    let json = tmp("local_opt.json");
    let o = optimize(
        &dir,
        &["--max-angle-deg", "20", "--json", json.to_str().unwrap()],
        &out,
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("slow-down"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        line.contains("t = 1.136 s") && line.contains("no reorientation within 20°"),
        "{line}"
    );
    assert!(stdout.contains("local slow-down"), "{stdout}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let s = &r["slowdowns"][0];
    let added = s["added"].as_f64().unwrap();
    let (before, after) = (
        r["duration_before"].as_f64().unwrap(),
        r["duration_after"].as_f64().unwrap(),
    );
    assert!((after - before - added).abs() < 1e-9 && added > 0.0);
    // The written file is clean when analysed again, from scratch.
    let text = analyzed(&dir, &out);
    assert!(text.contains("none predicted"), "{text}");
}

#[test]
fn bad_optimize_input_exits_2_with_a_clear_message() {
    let dir = scenario_in("task1", "task1_bad");
    // Unknown grasp field.
    let g = std::fs::read_to_string(dir.join("grasp.toml"))
        .unwrap()
        .replace("[gsfs]", "[gsfs]\nfriction = 1");
    let bad = tmp("bad_grasp.toml");
    std::fs::write(&bad, g).unwrap();
    let o = bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(&bad)
        .arg("--trajectory")
        .arg(dir.join("trajectory.csv"))
        .arg("-o")
        .arg(tmp("x.csv"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2) && e.contains("friction") && e.contains("bad_grasp.toml"),
        "{e}"
    );
    // Time going back.
    let t = std::fs::read_to_string(dir.join("trajectory.csv"))
        .unwrap()
        .replacen("\n0.003,", "\n0.0015,", 1);
    let badt = tmp("bad_time.csv");
    std::fs::write(&badt, t).unwrap();
    let o = bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(&badt)
        .arg("-o")
        .arg(tmp("y.csv"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2) && e.contains("line 5") && e.contains("time must increase"),
        "{e}"
    );
    // A bad option value.
    let o = optimize(&dir, &["--limit-factor", "1.5"], &tmp("z.csv"));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2) && e.contains("--limit-factor"),
        "{e}"
    );
}

#[test]
fn plots_are_written_as_png_and_svg() {
    let dir = scenario_in("task1", "task1_plots");
    for ext in ["png", "svg"] {
        let fig = tmp(&format!("fig.{ext}"));
        let o = optimize(
            &dir,
            &["--plot", fig.to_str().unwrap()],
            &tmp(&format!("o_{ext}.csv")),
        );
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let bytes = std::fs::read(&fig).unwrap();
        assert!(bytes.len() > 50_000, "{ext}: {} bytes", bytes.len());
        match ext {
            "png" => assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n"),
            _ => assert!(String::from_utf8_lossy(&bytes[..200]).contains("<svg")),
        }
    }
    let a = bin()
        .arg("analyze")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(dir.join("trajectory.csv"))
        .arg("--plot")
        .arg(tmp("a.gif"))
        .output()
        .unwrap();
    assert_eq!(a.status.code(), Some(2));
}

#[test]
fn demo_runs_the_main_job_and_reports_clean() {
    let o = bin().arg("demo").output().unwrap();
    let s = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{s}");
    assert!(
        s.contains("slip predicted   0.8")
            && s.contains("corrected")
            && s.contains("result           clean"),
        "{s}"
    );
    let o = bin().args(["demo", "task3"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn unreachable_cartesian_input_exits_2_naming_the_line() {
    let dir = scenario_in("task1", "task1_far");
    let mut s = String::from("t,x,y,z,qw,qx,qy,qz\n");
    for i in 0..10 {
        let x = if i == 6 { 2.5 } else { 0.4 };
        s += &format!(
            "{},{x},0,0.5,0,0.9238795325112867,-0.3826834323650898,0\n",
            i as f64 * 0.001
        );
    }
    let t = tmp("far.csv");
    std::fs::write(&t, s).unwrap();
    let o = bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(&t)
        .arg("-o")
        .arg(tmp("far_out.csv"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2)
            && e.contains("far.csv")
            && e.contains("line 8")
            && e.contains("not reachable"),
        "{e}"
    );
}

/// The optimized Task 1 is already safe: optimizing it again corrects nothing, exits 0 and
/// writes the input back byte for byte.
#[test]
fn an_already_safe_trajectory_is_written_back_unchanged_and_exits_0() {
    let dir = scenario_in("task1", "task1_safe");
    let fixed = tmp("safe_in.csv");
    let o = optimize(&dir, &[], &fixed);
    assert_eq!(o.status.code(), Some(0));
    let again = tmp("safe_out.csv");
    let o = bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(&fixed)
        .arg("-o")
        .arg(&again)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("already safe"), "{stdout}");
    assert!(!stdout.contains("correction  t"), "{stdout}");
    assert_eq!(
        std::fs::read(&fixed).unwrap(),
        std::fs::read(&again).unwrap(),
        "written back unchanged"
    );
}

/// Task 1's poses three times as fast: IK reaches every one, but the joints then move
/// faster than the Panda's velocity limits (Task 1 uses 52 % of them) on every joint
/// trajectory IK finds — infeasible input, exit 2 naming the best one's worst use of a limit
/// (joint, limit, time), before any slip is considered.
#[test]
fn a_cartesian_input_too_fast_for_the_joints_exits_2_naming_joint_limit_and_time() {
    use slipguard::robot::{ChainData, panda};
    use slipguard::trajectory::CartesianTrajectory;
    let dir = scenario_in("task1", "task1_fast");
    let plan = slipguard::io::read_trajectory(
        &dir.join("trajectory.csv"),
        &panda::chain(),
        Default::default(),
    )
    .unwrap();
    let slipguard::trajectory::Trajectory::Joint(j) = plan.trajectory else {
        panic!("a joint file")
    };
    let chain = panda::chain();
    let mut data = ChainData::new(&chain);
    let poses = j
        .samples()
        .map(|s| *chain.forward_kinematics(&mut data, s.q).unwrap())
        .collect();
    let fast = CartesianTrajectory::new(0.0, j.dt() / 3.0, poses).unwrap();
    let path = tmp("too_fast.csv");
    std::fs::write(&path, slipguard::io::cartesian_csv(&fast)).unwrap();
    let out = tmp("too_fast_out.csv");
    let _ = std::fs::remove_file(&out);
    let o = bin()
        .arg("optimize")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(&path)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    println!("{e}");
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("too_fast.csv")
            && ["`dq", "`ddq", "`dddq"].iter().any(|f| e.contains(f))
            && e.contains("infeasible")
            && e.contains("the best of them uses")
            && e.contains("at t = "),
        "{e}"
    );
    assert!(!out.exists(), "nothing written");
}

/// The text output gives times to the sample and margins to 4 decimals (no float noise
/// such as `0.6900000000000001`); the JSON keeps the round-trip floats.
#[test]
fn text_output_is_rounded_for_people() {
    let dir = scenario_in("task1", "task1_text");
    let out = tmp("rounded.csv");
    let o = optimize(&dir, &[], &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let a = bin()
        .arg("analyze")
        .arg("--grasp")
        .arg(dir.join("grasp.toml"))
        .arg("--trajectory")
        .arg(dir.join("trajectory.csv"))
        .output()
        .unwrap();
    let text = format!("{stdout}{}", String::from_utf8_lossy(&a.stdout));
    // No float noise: no number with more than 6 decimals (times at 1 ms have 3, margins
    // 4, the peak moment in N·m 6).
    for word in text.split(|c: char| !(c.is_ascii_digit() || c == '.')) {
        if let Some((_, frac)) = word.split_once('.') {
            assert!(frac.len() <= 6, "`{word}` in:\n{text}");
        }
    }
    assert!(
        text.contains("slip predicted first at t = 0.858 s, min margin +0.0834"),
        "{text}"
    );
    assert!(text.contains("worst margin +0.0834 at 1.003 s"), "{text}");
}

#[test]
fn generated_scenarios_are_written_and_bad_names_or_durations_exit_2() {
    // A fast start is corrected (exit 0) and the result is clean when analysed again.
    let dir = scenario_in("fast-start4", "fast_start4");
    let out = tmp("fast_start4_opt.csv");
    let o = optimize(&dir, &[], &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("verdict     safe"), "{stdout}");
    // The 6-joint UR5e from its URDF (written beside the grasp): corrected offline, the
    // result written with six joint columns.
    let dir = scenario_in("ur5e-swing", "ur5e_swing");
    assert!(dir.join("ur5e.urdf").exists());
    let out = tmp("ur5e_opt.csv");
    let o = optimize(&dir, &[], &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    let header = std::fs::read_to_string(&out).unwrap();
    assert!(
        header.starts_with("t,q1,q2,q3,q4,q5,q6,dq1,"),
        "{}",
        &header[..60]
    );
    let dir = scenario_in("pick-and-place", "pick_and_place");
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    assert_eq!(text.lines().count(), 60_002); // header + 60 s at 1 kHz (the default)
    for args in [
        vec!["scenario", "fast-start7"],
        vec!["scenario", "pick-and-place", "--duration", "1"],
        vec!["scenario", "pick-and-place", "--duration", "NaN"],
    ] {
        let o = bin()
            .args(&args)
            .arg("--out")
            .arg(tmp("bad_scenario"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("expected"), "{args:?}: {err}");
    }
}

#[test]
fn an_irregular_input_keeps_its_own_rows_where_nothing_changed() {
    // Task 1 with every other row dropped in its first 0.4 s and its last 0.15 s (2 ms steps
    // there), far from the corrections (0.48 s – 1.81 s).
    let dir = scenario_in("task1", "task1_irregular");
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let mut irregular = vec![lines.next().unwrap().to_string()];
    for (i, l) in lines.enumerate() {
        let t: f64 = l.split(',').next().unwrap().parse().unwrap();
        if !(0.4..=1.85).contains(&t) && i % 2 == 1 {
            continue;
        }
        irregular.push(l.to_string());
    }
    let input = dir.join("irregular.csv");
    std::fs::write(&input, irregular.join("\n") + "\n").unwrap();
    let out = tmp("irregular_opt.csv");
    let o = optimize_input(&dir, &input, &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("the input's own rows are kept"), "{stdout}");
    let written = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<&str> = written.lines().collect();
    assert_eq!(rows[0], irregular[0]);
    let times: Vec<f64> = rows[1..]
        .iter()
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "time goes back");
    // Before the first window and after the last one: the input's rows, verbatim (2 ms
    // steps included); in between, the 1 ms grid.
    let kept: Vec<&&str> = rows[1..]
        .iter()
        .zip(&times)
        .filter(|(_, t)| !(0.4..=1.85).contains(*t))
        .map(|(l, _)| l)
        .collect();
    let theirs: Vec<&String> = irregular[1..]
        .iter()
        .filter(|l| {
            let t: f64 = l.split(',').next().unwrap().parse().unwrap();
            !(0.4..=1.85).contains(&t)
        })
        .collect();
    assert_eq!(kept.len(), theirs.len());
    assert!(kept.iter().zip(&theirs).all(|(a, b)| **a == b.as_str()));
    assert!(times.windows(2).any(|w| (w[1] - w[0] - 0.002).abs() < 1e-9));
    let inside: Vec<f64> = times
        .iter()
        .copied()
        .filter(|t| (0.5..1.8).contains(t))
        .collect();
    assert!(
        inside
            .windows(2)
            .all(|w| (w[1] - w[0] - 0.001).abs() < 1e-9)
    );
    // And it is safe when analysed again from scratch (resampled again).
    let report = analyzed(&dir, &out);
    assert!(report.contains("none predicted"), "{report}");
}

/// Cartesian files of Task 1's cube on its plate that nobody tuned the guard for: straight
/// flange lines from the ready pose turned about the base axis and bent at the elbow (near
/// and far), the plate level at the start, 0.20–0.40 m in a horizontal direction with a tilt of up to 9° and some yaw, in
/// 0.45–1.2 s, fast enough to slip or not — each with a followable joint trajectory (IK
/// tracked from its start configuration stays within the limits), which `optimize`, solving
/// from the ready pose, must find: every one is accepted, and every slipping one comes back
/// safe (re-analysed from scratch: no violation), its duration kept or the time added said.
#[test]
fn followable_cartesian_files_are_accepted_and_the_slipping_ones_made_safe() {
    use nalgebra::{Rotation3, Translation3, Unit, Vector3};
    use slipguard::robot::{ChainData, joint_trajectory_through, limit_use, panda};
    use slipguard::spatial::Pose;
    use slipguard::trajectory::CartesianTrajectory;
    let dir = scenario_in("task1", "cartesian_family");
    let chain = panda::chain();
    let mut data = ChainData::new(&chain);
    let mut rng = slipguard_test_support::Rng::new(2027);
    let (mut done, mut slipping, mut fail) = (0, 0, vec![]);
    while done < 10 {
        let mut q0 = panda::Q_READY;
        q0[0] += rng.uniform(-1.0, 1.0);
        q0[3] += rng.uniform(-0.5, 0.6);
        q0[5] += rng.uniform(-0.3, 0.3);
        // Level: the ready pose's orientation turned about the vertical with the base.
        let ready = *chain
            .forward_kinematics(&mut data, &panda::Q_READY)
            .unwrap();
        let at = *chain.forward_kinematics(&mut data, &q0).unwrap();
        let p0 = Pose::from_parts(
            at.translation,
            Rotation3::from_axis_angle(&Vector3::z_axis(), q0[0] - panda::Q_READY[0])
                * ready.rotation,
        );
        let az = rng.uniform(0.0, std::f64::consts::TAU);
        let dir_xy = Vector3::new(az.cos(), az.sin(), rng.uniform(-0.2, 0.2)).normalize();
        let dist = rng.uniform(0.2, 0.4);
        let tilt_axis = Unit::new_normalize(Vector3::new(-az.sin(), az.cos(), 0.0));
        let tilt = rng.uniform(0.0, 9f64.to_radians());
        let yaw = if done % 2 == 0 {
            rng.uniform(-0.6, 0.6)
        } else {
            0.0
        };
        let duration = rng.uniform(0.35, 0.8);
        let n = (duration / 1e-3).round() as usize;
        let poses: Vec<Pose> = (0..n + 300)
            .map(|i| {
                let s = (i.saturating_sub(100) as f64 / n as f64).clamp(0.0, 1.0);
                let u = 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
                let r = Rotation3::from_axis_angle(&Vector3::z_axis(), u * yaw)
                    * Rotation3::from_axis_angle(&tilt_axis, u * tilt);
                Pose::from_parts(
                    Translation3::from(p0.translation.vector + dir_xy * (u * dist)),
                    r * p0.rotation,
                )
            })
            .collect();
        // The witness: a joint trajectory within the limits exists.
        let Ok(w) = joint_trajectory_through(&chain, &poses, 0.0, 1e-3, &q0) else {
            continue;
        };
        if limit_use(&chain, &w).is_none_or(|u| u.ratio > 1.0) {
            continue;
        }
        done += 1;
        let name = format!("cartesian_{done}");
        let input = tmp(&format!("{name}.csv"));
        let c = CartesianTrajectory::new(0.0, 1e-3, poses).unwrap();
        std::fs::write(&input, slipguard::io::cartesian_csv(&c)).unwrap();
        let before = analyzed(&dir, &input);
        let slips = !before.contains("slip        none predicted");
        slipping += usize::from(slips);
        let out = tmp(&format!("{name}_out.csv"));
        let o = optimize_input(&dir, &input, &out);
        let stdout = String::from_utf8_lossy(&o.stdout);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let label = format!(
            "{name} ({dist:.2} m in {duration:.2} s, tilt {:.1}°, yaw {yaw:.2} rad)",
            tilt.to_degrees()
        );
        println!(
            "{label}: {}; optimize exit {:?}: {}",
            if slips { "slips" } else { "safe" },
            o.status.code(),
            stdout
                .lines()
                .filter(|l| l.contains("duration") || l.contains("verdict") || l.contains("worst"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        if o.status.code() == Some(2) || !out.exists() {
            fail.push(format!("{label}: refused: {stderr}"));
            continue;
        }
        let after = analyzed(&dir, &out);
        if !after.contains("slip        none predicted") {
            fail.push(format!(
                "{label}: still slips after optimize:\n{after}\n{stdout}"
            ));
        }
        if slips && !stdout.contains("duration") {
            fail.push(format!("{label}: says nothing of its duration:\n{stdout}"));
        }
    }
    println!("{slipping} of 10 slip");
    // A mix, so that both verdicts are exercised: 6 of the 10 slip (4 reoriented with the
    // duration kept, 2 slowed down locally), docs/verification.md.
    assert_eq!(slipping, 6, "{slipping} of 10 slip");
    assert!(fail.is_empty(), "{fail:#?}");
}
