//! Planners that change their plan while the robot moves, played by the project's robot side
//! against the guard's cycle in one thread (`common::robot_loop`), over the change's lead time
//! (how far ahead of the robot the changed samples begin: 400, 300, 200, 100, 50 ms) × three
//! workloads × four tasks:
//! - **bump**: a model-predictive planner's replan every 50 ms, a smooth 0.02 rad bump of
//!   0.4 s on one joint (the joints in turn, alternating sign), as `sim --replan-every 50`;
//! - **goal**: a new goal 0.35 s before arrival, reached in 0.3 s (three joints move by
//!   0.12, −0.08, 0.10 rad, halved until within 90 % of the limits), the plan then ending there;
//! - **teleop**: a teleoperation stream, a new short plan every 10 ms: the goal moves by up to
//!   ±6 mrad on a seeded random joint, reached in 0.15 s.
//!
//! Each run is judged from outside the guard, against the same robot and planner without the
//! guard (the robot executes its plan as the planner changes it): what each robot commanded
//! is re-analysed from scratch and, for Task 1's cube on its plate, played in rapier (μ 0.35). Asserted: every commanded
//! step within v·Δt, a·Δt, j·Δt (backward differences), the run ends on the last plan's last
//! pose at rest within 1e-6 rad, and the guarded run is never less safe than the unguarded one.
//! Printed: the table of `docs/online.md` ("Replanning").

mod common;

use common::robot_loop::{self, Loop, Run, Setup};
use slipguard::dynamics::GraspedObject;
use slipguard::grasp::Gsfs;
use slipguard::predict::Predictor;
use slipguard::robot::Chain;
use slipguard::scenario::Task;
use slipguard::trajectory::JointTrajectory;
use slipguard_rt::robot_side::RobotSide;
use slipguard_test_support::{Rng, plate_slide};

/// What a planner does while the robot moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Workload {
    Bump,
    Goal,
    Teleop,
}

const LEADS_MS: [u64; 5] = [400, 300, 200, 100, 50];

/// One task: its parts, whether the plate judge applies, and its name.
struct TaskCase {
    chain: Chain,
    object: GraspedObject,
    gsfs: Gsfs,
    plan: JointTrajectory,
    plate: bool,
}

fn task(name: &'static str) -> TaskCase {
    let (chain, object, gsfs, plan, plate) = match name {
        "Task 1" => {
            let (c, o, g, p) = robot_loop::task_parts(Task::Task1, false);
            (c, o, g, p, true)
        }
        "Task 2" => {
            let (c, o, g, p) = robot_loop::task_parts(Task::Task2, false);
            (c, o, g, p, false)
        }
        "FR3 Task 1" => {
            let (c, o, g, p) = robot_loop::task_parts(Task::Task1, true);
            (c, o, g, p, true)
        }
        _ => {
            let (toml, _, traj) = slipguard::scenario::ur5e_swing().unwrap();
            let path = slipguard_test_support::data_file("ur5e_cube.toml");
            let g = slipguard::io::parse_grasp(toml, &path).unwrap();
            let chain = g.chain(&path).unwrap();
            let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
            (chain, g.object(), gs, traj, true)
        }
    };
    TaskCase {
        chain,
        object,
        gsfs,
        plan,
        plate,
    }
}

/// The planner of `w` with changes `lead_ms` ahead, for a plan of `n` samples starting at the
/// robot's time `t_plan` (ns) on a robot of `dof` joints.
fn planner(
    w: Workload,
    lead_ms: u64,
    t_plan: u64,
    n: usize,
    dof: usize,
) -> impl FnMut(u64, &mut RobotSide) -> bool {
    let lead = lead_ms * 1_000_000;
    let dt = robot_loop::DT_NS;
    let mut count = 0u64;
    let mut rng = Rng::new(26 + lead_ms);
    // The goal change: its changed samples start 0.35 s before the plan's last sample.
    let goal_from = t_plan + (n as u64).saturating_sub(350) * dt;
    move |t, robot| {
        if t < t_plan {
            return false;
        }
        let tick = (t - t_plan) / dt;
        let made = match w {
            Workload::Bump if tick.is_multiple_of(50) => {
                let bump = slipguard::perturb::Bump {
                    joint: (count as usize) % dof,
                    amplitude: if count.is_multiple_of(2) { 0.02 } else { -0.02 },
                    duration_s: 0.4,
                };
                robot.replan(t, lead, &bump).is_some()
            }
            Workload::Goal if t + lead == goal_from => {
                let s = |joint, amplitude| slipguard::perturb::Shift {
                    joint,
                    amplitude,
                    duration_s: 0.3,
                };
                robot
                    .retarget(t, lead, &[s(0, 0.12), s(1, -0.08), s(3, 0.10)])
                    .is_some()
            }
            Workload::Teleop if tick.is_multiple_of(10) => {
                let shift = slipguard::perturb::Shift {
                    joint: rng.below(dof as u64) as usize,
                    amplitude: rng.uniform(-0.006, 0.006),
                    duration_s: 0.15,
                };
                robot.retarget(t, lead, &[shift]).is_some()
            }
            _ => false,
        };
        count += u64::from(made);
        made
    }
}

/// The plate judge's slide for a trajectory of `c`'s robot (mm), when it applies.
fn slide_mm(c: &TaskCase, t: &JointTrajectory) -> Option<f64> {
    if !c.plate {
        return None;
    }
    let mut p = Predictor::new(&c.chain, &c.object);
    let poses: Vec<_> = p
        .predict_joint_trajectory(t)
        .unwrap()
        .samples
        .iter()
        .map(|s| s.state.pose)
        .collect();
    Some(plate_slide(&poses, 0.35, 1e-3) as f64 * 1e3)
}

/// For a diagnosis (`SLIPGUARD_MARGINS=1`): the margins of the guarded and the unguarded
/// executed runs every 10 ms, and where they differ.
fn print_margins(c: &TaskCase, run: &Run, unguarded: &Run) {
    let mut p = Predictor::new(&c.chain, &c.object);
    let mut m = |t: &JointTrajectory| {
        slipguard::margin::evaluate(&c.gsfs, &p.predict_joint_trajectory(t).unwrap()).margins
    };
    let g = m(&run.executed);
    let u = m(&unguarded.executed);
    for i in (0..g.len().max(u.len())).step_by(10) {
        let at = |v: &Vec<f64>| v.get(i).map_or(f64::NAN, |x| *x);
        println!("{i} ms: guarded {:+.3} unguarded {:+.3}", at(&g), at(&u));
    }
    println!("sources {:?}", run.sources);
}

/// One row: the unguarded and the guarded run of a task, workload and lead.
struct Row {
    w: Workload,
    lead_ms: u64,
    run: Run,
    unguarded: Run,
    slide_plan: Option<f64>,
    slide_guarded: Option<f64>,
}

fn rows(c: &TaskCase) -> Vec<Row> {
    let setup = Setup {
        chain: &c.chain,
        object: &c.object,
        gsfs: &c.gsfs,
        plan: &c.plan,
    };
    let n = c.plan.len();
    let dof = c.chain.dof();
    let mut out = Vec::new();
    for w in [Workload::Bump, Workload::Goal, Workload::Teleop] {
        for lead_ms in LEADS_MS {
            // For a diagnosis: `SLIPGUARD_ROW=Bump,200` plays only that workload and lead (with
            // `SLIPGUARD_TRACE`, see `common::robot_loop`).
            if std::env::var("SLIPGUARD_ROW").is_ok_and(|v| v != format!("{w:?},{lead_ms}")) {
                continue;
            }
            // The robot loop's plan starts 300 ticks after its clock's start.
            let t_plan = 10_000_000_000 + 300 * robot_loop::DT_NS;
            let mut p = planner(w, lead_ms, t_plan, n, dof);
            let run = robot_loop::play_with(&setup, &Loop::on_time(), &mut p);
            let mut p = planner(w, lead_ms, t_plan, n, dof);
            let unguarded = robot_loop::play_with(&setup, &Loop::unguarded(), &mut p);
            if std::env::var("SLIPGUARD_MARGINS").is_ok() {
                print_margins(c, &run, &unguarded);
            }
            let slide_plan = slide_mm(c, &unguarded.executed);
            let slide_guarded = slide_mm(c, &run.executed);
            out.push(Row {
                w,
                lead_ms,
                run,
                unguarded,
                slide_plan,
                slide_guarded,
            });
        }
    }
    out
}

fn mm(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.1}"))
}

/// Plays every row of a task, prints its table and asserts what holds for every row: the
/// planner changed the plan, every commanded step within the limits, the run ends on the
/// last plan's last pose at rest, and it is never less safe than unguarded. Returns the
/// rows that were not clean though the change came at least 200 ms ahead.
fn campaign(name: &'static str) -> Vec<String> {
    let c = task(name);
    let rows = rows(&c);
    let mut open = Vec::new();
    println!(
        "| task | workload | lead (ms) | replans | unguarded: margin, slide (mm) | guarded: margin, slide (mm) | added (ms): slowed + past the end | end error (rad) |"
    );
    for r in &rows {
        let run = &r.run;
        println!(
            "| {name} | {:?} | {} | {} | {:+.3}, {} | {:+.3}, {} | {:.0}: {:.0} + {:.0} | {:.1e} |",
            r.w,
            r.lead_ms,
            run.replans,
            r.unguarded.worst_margin,
            mm(r.slide_plan),
            run.worst_margin,
            mm(r.slide_guarded),
            run.lag_ms + run.overtime_ms,
            run.lag_ms,
            run.overtime_ms,
            run.end_error
        );
        let what = format!("{name} {:?} {} ms", r.w, r.lead_ms);
        assert!(run.replans > 0, "{what}: the planner changed nothing");
        assert!(
            run.worst.iter().all(|f| *f <= 1.0 + 1e-9),
            "{what}: a commanded step beyond the limits: {:?} of v·Δt, a·Δt, j·Δt",
            run.worst
        );
        assert!(
            run.end_error <= 1e-6 && run.end_speed <= 1e-6,
            "{what}: ends {:.2e} rad from the last plan's last pose at {:.2e} rad/s",
            run.end_error,
            run.end_speed
        );
        assert!(
            r.unguarded.replans > 0,
            "{what}: the planner changed nothing unguarded"
        );
        assert!(
            run.worst_margin <= r.unguarded.worst_margin + 1e-9,
            "{what}: less safe than unguarded ({:+.4} against {:+.4})",
            run.worst_margin,
            r.unguarded.worst_margin
        );
        if r.lead_ms >= 200 && run.worst_margin > 0.0 {
            open.push(format!(
                "{what}: not clean at a lead of {} ms ({:+.4})",
                r.lead_ms, run.worst_margin
            ));
        }
    }
    println!("{name}: {} open: {open:#?}", open.len());
    open
}

#[test]
fn task1_replanned_stays_within_the_limits_and_ends_on_the_last_plan() {
    campaign("Task 1");
}

#[test]
fn task2_replanned_stays_within_the_limits_and_ends_on_the_last_plan() {
    campaign("Task 2");
}

#[test]
fn fr3_task1_replanned_stays_within_the_limits_and_ends_on_the_last_plan() {
    campaign("FR3 Task 1");
}

#[test]
fn ur5e_swing_replanned_stays_within_the_limits_and_ends_on_the_last_plan() {
    campaign("UR5e swing");
}

/// Open (issue 26): every guarded row clean when the change comes 200 ms ahead or more; 13
/// of the 36 are not (`docs/online.md`, "Replanning"). Run with `--ignored`.
#[test]
#[ignore = "open: 9 of the 36 replanned rows with a lead of 200 ms or more not clean (issue 26)"]
fn every_replanned_row_is_clean_from_200_ms_ahead() {
    let open: Vec<String> = ["Task 1", "Task 2", "FR3 Task 1", "UR5e swing"]
        .into_iter()
        .flat_map(campaign)
        .collect();
    assert!(open.is_empty(), "{} open: {open:#?}", open.len());
}
