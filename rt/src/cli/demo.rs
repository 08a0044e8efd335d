//! `slipguard demo [task1|task2]`: the guard end to end on a built-in scenario.
//!
//! By default the online guard: the sidecar and a simulated robot run as two processes on a
//! private service prefix; the robot plays the paper's task, the sidecar corrects it through
//! shared memory, and the trajectory the robot actually executed is analysed again from
//! scratch. `--offline` runs the offline guard (`optimize`) on the same task instead.

use slipguard::grasp::Gsfs;
use slipguard::guard::{GuardOptions, optimize};
use slipguard::io::InputError;

use super::CliError;
use slipguard::io::parse_grasp;
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Task, scenario};

/// Runs the offline demo; `Ok(true)` when the corrected trajectory is clean.
pub fn run_offline(task: &str) -> Result<bool, CliError> {
    let fail = |e: &dyn std::fmt::Display| CliError::Demo(e.to_string());
    let t = Task::parse(task).ok_or_else(|| {
        InputError::argument("task", format!("expected task1 or task2, found `{task}`"))
    })?;
    let s = scenario(t).map_err(|e| fail(&e))?;
    let grasp = parse_grasp(s.grasp_toml, std::path::Path::new("built-in grasp"))?;
    let start = std::time::Instant::now();
    let (gsfs, stats) = Gsfs::build(&grasp.contacts, &grasp.gsfs).map_err(|e| fail(&e))?;
    let chain = panda::chain();
    let r = optimize(
        &chain,
        &grasp.object(),
        &gsfs,
        &s.trajectory,
        &GuardOptions::default(),
    )
    .map_err(|e| fail(&e))?;
    let elapsed = start.elapsed();
    // Independent re-check: predict the written result afresh.
    let object = grasp.object();
    let mut p = Predictor::new(&chain, &object);
    let again = p
        .predict_joint_trajectory(&r.trajectory)
        .map_err(|e| fail(&e))?;
    let m = evaluate(&gsfs, &again);
    let clean = m.first_violation.is_none() && r.unresolved.is_empty() && r.limits_ok;

    println!("slipguard demo {task} --offline — the offline guard on the paper's {task}");
    println!();
    println!(
        "  grasp            {} contacts, GSFS {:?} with {} facets ({:.1} ms)",
        grasp.contacts.len(),
        gsfs.kind(),
        stats.facets,
        stats.build_time.as_secs_f64() * 1e3
    );
    println!(
        "  trajectory       {} samples at {} s, {} s",
        s.trajectory.len(),
        s.trajectory.dt(),
        s.trajectory.duration()
    );
    match r.margins_before.violations.first() {
        Some(v) => {
            let k = (v.worst_t / s.trajectory.dt()).round() as usize;
            let w = r.margins_before.margins.get(k).copied().unwrap_or(f64::NAN);
            println!(
                "  slip predicted   {:.3}–{:.3} s, worst at {:.3} s (margin {:.4})",
                v.start, v.end, v.worst_t, w
            );
        }
        None => println!("  slip predicted   none"),
    }
    for c in &r.corrections {
        println!(
            "  corrected        t = {:.3} s: reoriented {:.1}°, re-timed {:.3}–{:.3} s",
            c.t, c.angle_deg, c.window_start, c.window_end
        );
    }
    println!("  iterations       {}", r.iterations);
    println!(
        "  duration         {} s → {} s",
        r.duration_before, r.duration_after
    );
    println!(
        "  joint limits     {}",
        if r.limits_ok { "respected" } else { "VIOLATED" }
    );
    println!(
        "  re-analysed      min margin {:.4}, {}",
        m.worst_margin,
        if m.first_violation.is_none() {
            "no slip"
        } else {
            "SLIP"
        }
    );
    println!("  time             {:.1} ms", elapsed.as_secs_f64() * 1e3);
    println!();
    println!(
        "  result           {}",
        if clean {
            "clean: the object does not slip, duration kept"
        } else {
            "NOT clean"
        }
    );
    Ok(clean)
}
