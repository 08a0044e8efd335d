//! Grasp changes while the robot runs (`docs/protocol.md`, "Grasp changes"): a `Grasp`
//! message is checked and built off the cycle (`slipguard_rt::grasp`), swapped in between two
//! cycles, and the horizon judged against it — played here with the project's robot side and
//! the guard's cycle in one thread (`common::robot_loop`), judged from outside the guard: what
//! the robot commanded after the swap is re-analysed from scratch against a GSFS built from
//! the new grasp file, and for the cube on its plate played in rapier at the new μ. The same
//! through two processes is in `online_processes.rs`.

mod common;

use std::cell::Cell;
use std::path::Path;

use common::robot_loop::{self, Loop, Run, Setup};
use slipguard::grasp::Gsfs;
use slipguard::io::{GraspSpec, parse_grasp};
use slipguard::online::{GuardModel, OnlineOptions};
use slipguard::predict::Predictor;
use slipguard::scenario::{Task, scenario};
use slipguard_rt::grasp::{
    Built, Degeneracy, Field, GraspFault, build_swap, grasp_message, grasp_parts, lowered,
};
use slipguard_rt::messages::{FrictionEstimate, Grasp, MAX_CONTACTS, VERSION};

/// Task 1's grasp file with `mu = …` written in place of its 0.35.
fn task1_grasp(mu: &str) -> GraspSpec {
    let s = scenario(Task::Task1).unwrap();
    let text = s.grasp_toml.replace("\nmu = 0.35", &format!("\nmu = {mu}"));
    assert!(
        s.grasp_toml.contains("\nmu = 0.35"),
        "Task 1's grasp file gives mu = 0.35"
    );
    parse_grasp(&text, Path::new("task1.toml")).unwrap()
}

/// The model of Task 1's running guard (the chain and settings a grasp change keeps).
fn running_model() -> GuardModel {
    let (chain, object, gsfs, _) = robot_loop::task_parts(Task::Task1, false);
    GuardModel::new(chain, object, gsfs, OnlineOptions::default()).unwrap()
}

/// The message of `spec` as revision `revision`, built for Task 1's guard.
fn built(spec: &GraspSpec, revision: u64) -> Built {
    let msg = grasp_message(spec, revision).unwrap();
    Built::Swap {
        swap: Box::new(build_swap(&msg, &running_model(), &spec.gsfs).unwrap()),
        seq: 1,
        build_ns: 0,
        friction: false,
    }
}

/// Task 1 at μ 0.35, played with `change` swapped in at `at_ms` of the plan.
fn play_task1(change: Option<(u64, Built)>) -> Run {
    let (chain, object, gsfs, plan) = robot_loop::task_parts(Task::Task1, false);
    let setup = Setup {
        chain: &chain,
        object: &object,
        gsfs: &gsfs,
        plan: &plan,
    };
    let at = change.as_ref().map_or(0, |c| c.0 * 1_000_000);
    let cell = Cell::new(change.map(|c| c.1));
    let how = Loop {
        grasp_change: Some((at, &cell)),
        ..Loop::on_time()
    };
    robot_loop::play_with(&setup, &how, &mut |_, _| false)
}

/// The margins of what `run` commanded, re-analysed from scratch against `spec`'s own GSFS
/// (its contacts at the bottom of their ranges), from robot cycle `from` on.
fn margins_after(run: &Run, spec: &GraspSpec, from: usize) -> Vec<f64> {
    let (gsfs, _) = Gsfs::build(&spec.contacts, &spec.gsfs).unwrap();
    let chain = slipguard::robot::panda::chain();
    let series = Predictor::new(&chain, &spec.object())
        .predict_joint_trajectory(&run.executed)
        .unwrap();
    series
        .samples
        .iter()
        .skip(from)
        .map(|p| gsfs.margin(&p.wrench))
        .collect()
}

/// The object poses along what `run` commanded (Task 1's object).
fn object_poses(run: &Run) -> Vec<slipguard::spatial::Pose> {
    let chain = slipguard::robot::panda::chain();
    let object = task1_grasp("0.35").object();
    Predictor::new(&chain, &object)
        .predict_joint_trajectory(&run.executed)
        .unwrap()
        .samples
        .iter()
        .map(|p| p.state.pose)
        .collect()
}

/// Task 1 guarded at μ 0.35 with no change, played once per test binary (the run every
/// change is compared with; it is deterministic).
fn unchanged_task1() -> &'static Run {
    static RUN: std::sync::OnceLock<Run> = std::sync::OnceLock::new();
    RUN.get_or_init(|| play_task1(None))
}

/// Plays Task 1 (planned and guarded at μ 0.35) with the grasp changed to `mu` at `at_ms`
/// of the plan, and the same run without the change; returns the worst margin at `mu` of
/// what the robot commanded from the change on, with and without it, and the rapier slide
/// of the cube from the change on at `mu` (m). Asserts what every change must keep: the
/// grasp in force is the new one, every commanded step within the robot's limits, the run
/// ends on the plan.
fn change_task1(mu: &str, at_ms: u64) -> (f64, f64, f32) {
    let low = task1_grasp(mu);
    let run = play_task1(Some((at_ms, built(&low, 7))));
    let at = run.grasp_changed_at.expect("the grasp was swapped in");
    assert_eq!(run.grasp_revision, 7);
    // The guard's cycle at the plan's t runs before the robot's tick there.
    assert!(
        (at_ms as usize..=at_ms as usize + 1).contains(&at),
        "swapped before robot cycle {at}"
    );
    let worst = |r: &Run| {
        margins_after(r, &low, at)
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let unchanged = unchanged_task1();
    let poses = object_poses(&run);
    let mu_f: f32 = mu.parse().unwrap();
    let slide = slipguard_test_support::plate_slide(&poses[at..], mu_f, 1e-3);
    let (w, w0) = (worst(&run), worst(unchanged));
    println!(
        "grasp change to μ {mu} at {at_ms} ms: worst margin at {mu} from then on {w:+.4} (without the change {w0:+.4}); \
         {} corrections, {:.1} ms added, ends {:.1e} rad off; rapier from the change on at {mu}: {:.2} mm",
        run.corrections,
        run.lag_ms,
        run.end_error,
        slide * 1e3
    );
    assert!(run.worst.iter().all(|&x| x <= 1.0), "{:?}", run.worst);
    assert!(
        run.end_error <= 1e-6,
        "ends {} rad off the plan",
        run.end_error
    );
    (w, w0, slide)
}

/// Issue 28's live run, and more: Task 1 planned and guarded at μ 0.35, the friction
/// lowered (a slip detector's report) to 0.25 at 0.4 s — the case — and to 0.25 and
/// 0.30 at other times; each change comes before the robot is committed to the first
/// correction, which the swap therefore makes afresh for the new μ. From the change on, what
/// the robot commands is clean at the new μ, re-analysed from scratch, and the cube stays on
/// its plate in rapier at the new μ; the same run without the change is not clean at the new
/// μ — the swap is what makes it so.
///
/// Every 50 ms from 0.1 to 0.45 s at both μ, so that the result is not the luck of one
/// change time (a swap that composed the new corrections on the old ones ranged from −0.003
/// to +0.208 over the milliseconds of 0.30–0.35 s).
#[test]
fn task1_changed_mid_motion_is_clean_at_the_new_mu_from_then_on() {
    let times = [100, 150, 200, 250, 300, 350, 400, 450];
    let cases = times
        .iter()
        .map(|&t| ("0.25", t))
        .chain(times.iter().map(|&t| ("0.30", t)));
    for (mu, at_ms) in cases {
        let (worst, unchanged, slide) = change_task1(mu, at_ms);
        assert!(
            unchanged > 0.0,
            "without the change the run is clean at {mu} ({unchanged:+.4}): this proves nothing"
        );
        assert!(worst <= 0.0, "{mu} at {at_ms} ms: {worst:+.4}");
        // rapier creeps ~0.6 mm under a sudden load (`tests/physics.rs`).
        assert!(
            slide < 1e-3,
            "{mu} at {at_ms} ms: the cube slides {slide} m"
        );
    }
}

/// Open: a change once the robot executes a correction (Task 1's first reach moves from
/// 0.48 s on) composes the new reach on the old hold: its release then takes 750 ms, the
/// second slip waits for it and is found too late for a reach or a slow-down — μ 0.30 at
/// 0.5 s: +0.208 against +0.014 without the change; μ 0.25 at 0.5 s: +0.112 against +0.057
/// (issue 26: do no harm for changes mid-motion). Run with `--ignored`.
#[test]
#[ignore = "open: a grasp change while the robot executes a correction can do worse than none (issue 26)"]
fn a_change_while_the_robot_executes_a_correction_is_never_worse_than_none() {
    for (mu, at_ms) in [("0.30", 500), ("0.25", 500)] {
        let (worst, unchanged, _) = change_task1(mu, at_ms);
        assert!(
            worst <= unchanged.max(0.0),
            "{mu} at {at_ms} ms: {worst:+.4}, worse than no change ({unchanged:+.4})"
        );
    }
}

/// A bad message: what is wrong, how it is made from a good one, and the refusal expected.
type Case<'a> = (&'a str, &'a dyn Fn(&mut Grasp), GraspFault);

/// A grasp message that is not a grasp is refused with a reason naming the field, and a guard
/// offered one keeps the grasp it has: the run is the run without any change.
#[test]
fn a_bad_grasp_message_is_refused_naming_the_field_and_the_old_grasp_stays() {
    let spec = task1_grasp("0.35");
    let good = grasp_message(&spec, 1).unwrap();
    assert!(grasp_parts(&good).is_ok());
    let running = running_model();
    let refused = |f: &dyn Fn(&mut Grasp)| {
        let mut m = good;
        f(&mut m);
        build_swap(&m, &running, &spec.gsfs)
            .map(|_| ())
            .unwrap_err()
    };
    let cases: [Case; 9] = [
        (
            "an old layout",
            &|m| m.version = 4,
            GraspFault::Version {
                found: 4,
                expected: VERSION,
            },
        ),
        (
            "no contacts",
            &|m| m.n_contacts = 0,
            GraspFault::ContactCount(0),
        ),
        (
            "a NaN position",
            &|m| m.contacts[2].position[1] = f64::NAN,
            GraspFault::NotFinite {
                field: Field::Position(2),
            },
        ),
        (
            "μ = 0",
            &|m| m.contacts[1].mu = [0.0, 0.35],
            GraspFault::Range {
                field: Field::Mu(1),
                lo: 0.0,
                hi: 0.35,
            },
        ),
        (
            "μ lo > hi",
            &|m| m.contacts[0].mu = [0.4, 0.3],
            GraspFault::Range {
                field: Field::Mu(0),
                lo: 0.4,
                hi: 0.3,
            },
        ),
        (
            "a negative mass",
            &|m| m.mass = -1.0,
            GraspFault::Body { field: Field::Mass },
        ),
        (
            "a normal of norm 2",
            &|m| m.contacts[3].normal = [0.0, 0.0, 2.0],
            GraspFault::NotUnit {
                field: Field::Normal(3),
                norm: 2.0,
            },
        ),
        (
            // Every contact at one point with point friction: no torque can be resisted,
            // the generators span no 6-D hull.
            "degenerate contacts",
            &|m| {
                for k in 0..m.n_contacts as usize {
                    m.contacts[k].position = [0.0, 0.0, -0.025];
                    m.contacts[k].torsion = [0.0, 0.0];
                }
            },
            GraspFault::Degenerate(Degeneracy::Flat(3)),
        ),
        (
            "resting and bounded contacts mixed",
            &|m| m.contacts[0].normal_force = 5.0,
            GraspFault::Degenerate(Degeneracy::Mixed),
        ),
    ];
    for (what, f, want) in cases {
        let got = refused(f);
        assert_eq!(got, want, "{what}: {got}");
        println!("{what}: refused, {got}");
    }
    // Offered mid-run, a refusal leaves the run exactly as without it.
    let mut bad = good;
    bad.contacts[1].mu = [f64::NAN, 0.35];
    let fault = grasp_parts(&bad).unwrap_err();
    let refusal = Built::Refused {
        revision: 1,
        seq: 1,
        fault,
        friction: false,
    };
    let run = play_task1(Some((400, refusal)));
    let plain = unchanged_task1();
    assert_eq!(run.grasp_revision, 0, "the grasp file's grasp stays");
    assert_eq!(
        run.executed.positions(),
        plain.executed.positions(),
        "a refused grasp changed the run"
    );
}

/// A grasp file's message carries what the file says: parsed back, its object and its
/// contacts (with their ranges) are the file's, bit for bit.
#[test]
fn a_grasp_files_message_is_the_file() {
    let spec = task1_grasp("[0.25, 0.35]");
    let msg = grasp_message(&spec, 3).unwrap();
    assert_eq!((msg.version, msg.revision), (VERSION, 3));
    assert_eq!(msg.n_contacts as usize, spec.contacts.len());
    let (object, contacts, scale) = grasp_parts(&msg).unwrap();
    assert_eq!(contacts, spec.contacts, "the bottoms of the ranges");
    for (c, top) in msg.contacts.iter().zip(&spec.contacts_top) {
        assert_eq!(c.mu[1], top.mu);
    }
    assert_eq!(scale, Some(spec.gsfs.torque_scale));
    let file = spec.object();
    assert_eq!(object.inertia, file.inertia);
    assert!((object.mount.translation.vector - file.mount.translation.vector).norm() < 1e-15);
    assert!((object.mount.rotation.matrix() - file.mount.rotation.matrix()).norm() < 1e-15);
}

/// A friction estimate for the grasp in force (revision `rev`) of μ̂ = `mu` ± `sigma` on
/// every one of `n` contacts.
fn estimate(rev: u64, n: u32, mu: f64, sigma: f64) -> FrictionEstimate {
    FrictionEstimate {
        version: VERSION,
        n_contacts: n,
        seq: 1,
        grasp_revision: rev,
        mu: [mu; MAX_CONTACTS],
        sigma: [sigma; MAX_CONTACTS],
    }
}

/// Friction learned online (`PREFIX/friction`): an estimate lowers each contact's range
/// bottom to μ̂ − 2σ where that is lower, never raises it, and is refused naming why when it
/// is about another grasp, has another contact count, or would leave a bottom ≤ 0. Played:
/// Task 1 guarded at μ 0.35, an estimate of 0.27 ± 0.01 at 0.4 s (a force-torque fit) lowers
/// it to [0.25, 0.35], and from then on what the robot commands is clean at 0.25 — the grasp
/// file's own grasp, lowered, as a Grasp message to 0.25 would.
#[test]
fn a_friction_estimate_lowers_the_grasp_in_force_and_the_run_is_clean_at_its_bottom() {
    let spec = task1_grasp("0.35");
    let file = grasp_message(&spec, 0).unwrap();
    let n = file.n_contacts;
    let low = lowered(&file, &estimate(0, n, 0.27, 0.01), 0)
        .unwrap()
        .expect("0.25 is below 0.35");
    for c in low.contacts.iter().take(n as usize) {
        assert!(
            (c.mu[0] - 0.25).abs() < 1e-15 && c.mu[1] == 0.35,
            "{:?}",
            c.mu
        );
    }
    // Never raised; nothing learned of a contact (NaN) leaves it.
    assert_eq!(lowered(&low, &estimate(0, n, 0.5, 0.0), 0), Ok(None));
    let mut partial = estimate(0, n, f64::NAN, 0.0);
    partial.mu[2] = 0.2;
    let p = lowered(&file, &partial, 0).unwrap().unwrap();
    assert_eq!(p.contacts[2].mu, [0.2, 0.35]);
    assert_eq!(p.contacts[1].mu, file.contacts[1].mu);
    // Refusals.
    assert_eq!(
        lowered(&file, &estimate(3, n, 0.27, 0.01), 0),
        Err(GraspFault::OtherGrasp {
            found: 3,
            in_force: 0
        })
    );
    assert_eq!(
        lowered(&file, &estimate(0, n - 1, 0.27, 0.01), 0),
        Err(GraspFault::ContactMismatch {
            found: n - 1,
            expected: n
        })
    );
    assert_eq!(
        lowered(&file, &estimate(0, n, 0.27, -0.01), 0),
        Err(GraspFault::Negative {
            field: Field::Sigma(0),
            value: -0.01
        })
    );
    assert_eq!(
        lowered(&file, &estimate(0, n, 0.27, f64::INFINITY), 0),
        Err(GraspFault::NotFinite {
            field: Field::Sigma(0)
        })
    );
    assert!(matches!(
        lowered(&file, &estimate(0, n, 0.1, 0.06), 0),
        Err(GraspFault::Range {
            field: Field::Mu(0),
            ..
        })
    ));
    // Played.
    let swap = build_swap(&low, &running_model(), &spec.gsfs).unwrap();
    let run = play_task1(Some((
        400,
        Built::Swap {
            swap: Box::new(swap),
            seq: 1,
            build_ns: 0,
            friction: true,
        },
    )));
    let at = run.grasp_changed_at.unwrap();
    let bottom = task1_grasp("[0.25, 0.35]");
    let worst = margins_after(&run, &bottom, at)
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max);
    println!(
        "friction estimate 0.27 ± 0.01 at 0.4 s: worst margin at 0.25 from then on {worst:+.4}"
    );
    assert!(worst <= 0.0, "{worst:+.4} at 0.25");
    assert!(run.worst.iter().all(|&x| x <= 1.0), "{:?}", run.worst);
    assert!(run.end_error <= 1e-6);
}

/// The grasp thread never blocks on the cycle: with two refusals built and neither taken (the
/// cycle stopped polling), dropping the service still stops and joins its thread.
#[test]
fn a_grasp_thread_whose_results_are_not_taken_stops_when_dropped() {
    use slipguard_rt::grasp::GraspService;
    let spec = task1_grasp("0.35");
    let prefix = format!("sg-grasp-drop-{}", std::process::id());
    let svc = GraspService::spawn(
        &prefix,
        std::sync::Arc::new(running_model()),
        spec.gsfs,
        None,
    )
    .unwrap();
    let node = slipguard_rt::ipc::node("sg-grasp-drop-sender").unwrap();
    let publisher = slipguard_rt::ipc::publisher::<Grasp>(&node, &prefix, "grasp").unwrap();
    for rev in [1, 2] {
        let mut m = grasp_message(&spec, rev).unwrap();
        m.mass = f64::NAN;
        slipguard_rt::ipc::publish_copy(&publisher, &m).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(30));
    }
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        drop(svc);
        let _ = tx.send(());
    });
    assert!(
        rx.recv_timeout(std::time::Duration::from_secs(5)).is_ok(),
        "dropping the service did not stop its thread"
    );
}

/// A grasp change keeps the robot and the guard's settings: a model for another chain or
/// with other settings is refused by the guard, which keeps its grasp.
#[test]
fn a_swap_to_another_robot_or_other_settings_is_refused_and_the_grasp_stays() {
    use slipguard::online::{GraspSwap, OnlineGuard, SwapError};
    let (chain, object, gsfs, _) = robot_loop::task_parts(Task::Task1, false);
    let mut guard = OnlineGuard::new(
        chain,
        object.clone(),
        gsfs.clone(),
        OnlineOptions::default(),
    )
    .unwrap();
    let fr3 = GuardModel::new(
        slipguard::robot::fr3::chain(),
        object.clone(),
        gsfs.clone(),
        OnlineOptions::default(),
    )
    .unwrap();
    let mut swap = GraspSwap::new(std::sync::Arc::new(fr3), 1);
    assert_eq!(guard.swap_grasp(&mut swap), Err(SwapError::OtherChain));
    let other = GuardModel::new(
        slipguard::robot::panda::chain(),
        object,
        gsfs,
        OnlineOptions {
            commit_ns: 5_000_000,
            ..OnlineOptions::default()
        },
    )
    .unwrap();
    let mut swap = GraspSwap::new(std::sync::Arc::new(other), 2);
    assert_eq!(guard.swap_grasp(&mut swap), Err(SwapError::OtherOptions));
    assert_eq!(guard.grasp_revision(), 0);
    // A swap that is taken hands the old model back.
    let running = guard.model().clone();
    let mut swap = GraspSwap::new(std::sync::Arc::new(running_model()), 3);
    let r = guard.swap_grasp(&mut swap).unwrap();
    assert_eq!((guard.grasp_revision(), swap.revision()), (3, 0));
    assert!(std::sync::Arc::ptr_eq(swap.model(), &running));
    assert_eq!(r.repredicted, 0, "an empty horizon");
}
