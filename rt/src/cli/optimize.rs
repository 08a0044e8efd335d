//! `slipguard optimize`: the offline guard on a trajectory file.

use crate::cli::CliError;
use std::path::{Path, PathBuf};

use slipguard::guard::{GuardOptions, GuardResult, Strategy, first_limit_violation, optimize};
use slipguard::io::AnalysisReport;
use slipguard::io::InputError;
use slipguard::io::read_grasp;
use slipguard::io::{
    ReadOptions, SourceRows, joint_csv, mixed_joint_csv, read_trajectory, write_text,
};
use slipguard::robot::{Chain, panda};
use slipguard::robot::{FollowError, FollowOptions, RESOLUTIONS, follow_poses};
use slipguard::trajectory::{CartesianTrajectory, JointTrajectory, Trajectory};

/// Arguments of `slipguard optimize`.
#[derive(clap::Args, Debug)]
pub struct OptimizeArgs {
    /// Grasp file (TOML, docs/formats.md).
    #[arg(long)]
    pub grasp: PathBuf,
    /// Joint or Cartesian trajectory CSV.
    #[arg(long)]
    pub trajectory: PathBuf,
    /// Where to write the corrected trajectory (same kind of file as the input).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Write the machine-readable report (JSON) here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw before and after: velocities, wrenches with safe bands, margin (.png or .svg).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Required margin inside the GSFS (default 0.01).
    #[arg(long)]
    pub safety: Option<f64>,
    /// Weight of the rotation angle in the reorientation cost (per rad, default 0.1).
    #[arg(long)]
    pub k1: Option<f64>,
    /// Largest reorientation at a sample (degrees, default 90).
    #[arg(long)]
    pub max_angle_deg: Option<f64>,
    /// Fraction of the joint velocity, acceleration and jerk limits re-timing may use
    /// (default 0.9).
    #[arg(long)]
    pub limit_factor: Option<f64>,
    /// Corrections tried per violation before they are undone and it is slowed down
    /// locally instead (default 8).
    #[arg(long)]
    pub max_iterations: Option<usize>,
    /// What to do at a violation: `reorient-then-slow` (reorient where the motion leaves
    /// headroom, slow down locally where not; the default), `reorient-only` (the paper:
    /// the duration is kept or the whole trajectory is slowed as a fallback, exit 1), or
    /// `slow-only` (local slow-downs, no reorientation).
    #[arg(long, value_enum, default_value_t = StrategyArg::ReorientThenSlow)]
    pub strategy: StrategyArg,
    /// Step (s) a joint file with irregular time stamps is resampled to (default: its
    /// smallest step); the result is written on that grid.
    #[arg(long)]
    pub dt: Option<f64>,
}

/// `--strategy` (see [`slipguard::guard::Strategy`]).
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum StrategyArg {
    /// Reorient where possible, slow down locally where not.
    ReorientThenSlow,
    /// Reorientation only (the paper's loop), uniform slow-down as the fallback.
    ReorientOnly,
    /// Local slow-downs only.
    SlowOnly,
}

impl StrategyArg {
    fn strategy(self) -> Strategy {
        match self {
            Self::ReorientThenSlow => Strategy::ReorientThenSlow,
            Self::ReorientOnly => Strategy::ReorientOnly,
            Self::SlowOnly => Strategy::SlowOnly,
        }
    }
}

fn options(a: &OptimizeArgs) -> Result<GuardOptions, InputError> {
    let mut o = GuardOptions::default();
    if let Some(s) = a.safety {
        if !(s.is_finite() && s >= 0.0) {
            return Err(InputError::argument(
                "--safety",
                format!("expected a margin ≥ 0, found {s}"),
            ));
        }
        o.reorient.safety = s;
    }
    if let Some(k) = a.k1 {
        if !(k.is_finite() && k >= 0.0) {
            return Err(InputError::argument(
                "--k1",
                format!("expected a weight ≥ 0, found {k}"),
            ));
        }
        o.reorient.k1 = k;
    }
    if let Some(d) = a.max_angle_deg {
        if !(d.is_finite() && d > 0.0 && d <= 180.0) {
            return Err(InputError::argument(
                "--max-angle-deg",
                format!("expected (0, 180] degrees, found {d}"),
            ));
        }
        o.reorient.max_angle = d.to_radians();
    }
    if let Some(f) = a.limit_factor {
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(InputError::argument(
                "--limit-factor",
                format!("expected (0, 1], found {f}"),
            ));
        }
        o.retime.limit_factor = f;
    }
    if let Some(n) = a.max_iterations {
        o.max_iterations = n.max(1);
    }
    o.strategy = a.strategy.strategy();
    Ok(o)
}

/// The joint trajectory the robot follows for a Cartesian one: of the solutions IK finds
/// from the ready pose and [`FollowOptions::extra_seeds`] seeds spread over the joint ranges (each with up to [`RESOLUTIONS`] ways of
/// spending the redundancy), the one that uses the least of the robot's limits
/// ([`follow_poses`]). Bad input (exit 2) when no start reaches every pose (the line of the
/// furthest one's first miss), or when every joint trajectory found passes a limit (the
/// best one's worst use of a limit, its joint, line and time).
fn joints_of(
    chain: &Chain,
    c: &CartesianTrajectory,
    path: &Path,
) -> Result<JointTrajectory, InputError> {
    let seed = if chain.dof() == panda::DOF {
        panda::Q_READY.to_vec()
    } else {
        vec![0.0; chain.dof()]
    };
    let opts = FollowOptions::default();
    match follow_poses(chain, c.poses(), c.t0(), c.dt(), &seed, &opts) {
        Ok(f) => Ok(f.trajectory),
        Err(FollowError::Unreachable {
            sample,
            error,
            tried,
        }) => Err(InputError::at(
            path,
            sample + 2,
            format!("flange pose not reachable from any of {tried} IK starts: {error}"),
        )),
        Err(FollowError::Input(e)) => Err(InputError::at(path, 2, format!("IK: {e}"))),
        Err(FollowError::Infeasible {
            best,
            tried,
            carried,
            dropped,
        }) => {
            let t = c.t0() + best.sample as f64 * c.dt();
            Err(InputError::field(
                path,
                Some(best.sample + 2),
                format!("{}{}", best.kind.quantity(), best.joint + 1),
                format!(
                    "no joint trajectory through these poses stays within the limits of {}: of {tried} IK starts (the ready pose and {} seeds over the joint ranges, up to {RESOLUTIONS} ways of spending the redundancy each) {carried} reach every pose and {dropped} were dropped on the way as worse than one of them, and the best of them uses {:.3} of a limit, {}{} = {:.4} {} against {} at t = {} s; the input is infeasible for this robot (slip was not analysed, nothing written)",
                    chain.name(),
                    opts.extra_seeds,
                    best.ratio,
                    best.kind.quantity(),
                    best.joint + 1,
                    best.value,
                    best.kind.unit(),
                    if best.kind.quantity() == "q" {
                        format!("the bound {}", best.limit)
                    } else {
                        format!("±{}", best.limit)
                    },
                    crate::cli::text::secs(t, c.dt())
                ),
            ))
        }
    }
}

/// The file text of the result, of the same kind as the input. For a resampled joint CSV
/// (`source`: its text and rows, when they carry q, q̇ and q̈) the input's own rows are kept
/// where the guard changed nothing ([`mixed_joint_csv`]).
fn output_text(
    chain: &Chain,
    r: &GuardResult,
    cartesian: bool,
    source: Option<(&str, &SourceRows)>,
) -> String {
    if let (false, Some((text, rows))) = (cartesian, source) {
        let mut changed: Vec<(f64, f64)> = r
            .corrections
            .iter()
            .map(|c| (c.window_start, c.window_end))
            .collect();
        changed.extend(r.slowdowns.iter().map(|s| (s.start, s.end)));
        let shifts: Vec<(f64, f64)> = r.slowdowns.iter().map(|s| (s.end, s.added)).collect();
        return mixed_joint_csv(&r.trajectory, &changed, &shifts, text, rows);
    }
    if !cartesian {
        return joint_csv(&r.trajectory, true);
    }
    let mut data = slipguard::robot::ChainData::new(chain);
    let poses = r
        .trajectory
        .samples()
        .filter_map(|s| chain.forward_kinematics(&mut data, s.q).ok().copied())
        .collect();
    match CartesianTrajectory::new(r.trajectory.t0(), r.trajectory.dt(), poses) {
        Ok(c) => slipguard::io::cartesian_csv(&c),
        Err(_) => joint_csv(&r.trajectory, true),
    }
}

/// The input's feasibility for the robot, before any slip is considered: the first joint
/// limit (position, velocity, acceleration, jerk) its joint trajectory breaks is bad input
/// (exit 2), naming the joint, the limit and the time — no correction can make a
/// trajectory the robot cannot follow safe. For a Cartesian file the joint trajectory is
/// the one IK found through its poses (and the line is the pose's).
fn check_feasible(
    chain: &Chain,
    joint: &JointTrajectory,
    path: &Path,
    cartesian: bool,
) -> Result<(), InputError> {
    let Some((i, v)) = first_limit_violation(chain, joint) else {
        return Ok(());
    };
    let t = joint.t0() + i as f64 * joint.dt();
    let through = if cartesian {
        "the joint trajectory through these poses"
    } else {
        "the trajectory"
    };
    let msg = format!(
        "{through} breaks a joint limit of {} at t = {} s: {v}; the input is infeasible for this robot (slip was not analysed, nothing written)",
        chain.name(),
        crate::cli::text::secs(t, joint.dt())
    );
    let field = format!("{}{}", v.kind.quantity(), v.joint + 1);
    Err(if cartesian {
        InputError::field(path, Some(i + 2), field, msg)
    } else {
        InputError::field(path, None, field, msg)
    })
}

/// "1 correction", "3 corrections", "2 stretches".
fn count(n: usize, what: &str) -> String {
    match (n, what.ends_with("ch")) {
        (1, _) => format!("1 {what}"),
        (_, true) => format!("{n} {what}es"),
        _ => format!("{n} {what}s"),
    }
}

/// Runs `slipguard optimize`; `Ok(true)` when resolved, `Ok(false)` when not (exit 1).
/// Verdicts, in order: unreadable or infeasible input (joint limits) is an error (exit 2);
/// an input that is already safe is written back unchanged (exit 0); else the corrected
/// trajectory (exit 0), or the slowed-down fallback or nothing (exit 1).
pub fn run(args: &OptimizeArgs) -> Result<bool, CliError> {
    let opts = options(args)?;
    let grasp = read_grasp(&args.grasp)?;
    let chain = grasp.chain(&args.grasp)?;
    let loaded = read_trajectory(
        &args.trajectory,
        &chain,
        ReadOptions {
            resample_dt: args.dt,
            ..ReadOptions::default()
        },
    )?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let (joint, cartesian) = match &loaded.trajectory {
        Trajectory::Joint(j) => (j.clone(), false),
        Trajectory::Cartesian(c) => (joints_of(&chain, c, &args.trajectory)?, true),
    };
    check_feasible(&chain, &joint, &args.trajectory, cartesian)?;
    let (gsfs, _) = crate::cli::gsfs::build(&grasp, &args.grasp)?;
    let r = optimize(&chain, &grasp.object(), &gsfs, &joint, &opts)
        .map_err(|e| InputError::file(&args.trajectory, e.to_string()))?;
    let resolved = r.unresolved.is_empty();
    let dt = joint.dt();
    let ts = |t: f64| crate::cli::text::secs(t, dt);
    let mg = crate::cli::text::margin;
    // Nothing to correct: the input is the answer, byte for byte.
    let already_safe = resolved
        && r.limits_ok
        && r.corrections.is_empty()
        && r.slowdowns.is_empty()
        && r.slowdown.is_none()
        && r.duration_after == r.duration_before;

    println!(
        "trajectory  {} ({} samples, {} s)",
        args.trajectory.display(),
        joint.len(),
        ts(r.duration_before)
    );
    match r.margins_before.first_violation {
        Some(t) => println!(
            "before      slip predicted first at t = {} s, min margin {}",
            ts(t),
            mg(r.margins_before.worst_margin)
        ),
        None => println!(
            "before      no slip predicted, min margin {}",
            mg(r.margins_before.worst_margin)
        ),
    }
    for c in &r.corrections {
        println!(
            "correction  t = {} s: reoriented {:.2}°, margin {} → {}, re-timed {} s – {} s",
            ts(c.t),
            c.angle_deg,
            mg(c.margin_before),
            mg(c.margin_after),
            ts(c.window_start),
            ts(c.window_end)
        );
    }
    for s in &r.slowdowns {
        println!(
            "slow-down   t = {} s (margin {}): {} s – {} s slowed up to ×{:.2} (ramps {} s in, {} s out), duration +{} s; {}",
            ts(s.t),
            mg(s.margin_before),
            ts(s.start),
            ts(s.end),
            s.factor,
            ts(s.ramp_in),
            ts(s.ramp_out),
            ts(s.added),
            s.why
        );
    }
    println!("iterations  {}", r.iterations);
    println!(
        "after       min margin {} (target ≤ −{}), joint limits {}",
        mg(r.margins.worst_margin),
        opts.reorient.safety,
        if r.limits_ok { "respected" } else { "VIOLATED" }
    );
    println!(
        "duration    {} s → {} s",
        ts(r.duration_before),
        ts(r.duration_after)
    );
    for u in &r.unresolved {
        println!(
            "unresolved  t = {} s (margin {}): {}",
            ts(u.t),
            mg(u.margin),
            u.reason
        );
    }
    let mut written = None;
    if already_safe {
        std::fs::copy(&args.trajectory, &args.output).map_err(|e| {
            InputError::file(
                &args.output,
                format!("could not write the unchanged input there: {e}"),
            )
        })?;
        println!(
            "verdict     already safe (every margin ≤ −{}): nothing to correct; the input is written back unchanged",
            opts.reorient.safety
        );
        written = Some(args.output.clone());
    } else if resolved && r.limits_ok {
        // An irregularly timed input keeps its own rows where nothing changed.
        let text;
        let source = match &loaded.source {
            Some(rows) if rows.full_state && !cartesian => {
                text = std::fs::read_to_string(&args.trajectory).map_err(|e| {
                    InputError::file(&args.trajectory, format!("cannot read it again: {e}"))
                })?;
                println!(
                    "time stamps the input's own rows are kept where nothing changed; the {} changed stretches are on the {} s grid",
                    r.corrections.len() + r.slowdowns.len(),
                    crate::cli::text::secs(dt, dt)
                );
                Some((text.as_str(), rows))
            }
            Some(_) => {
                println!(
                    "time stamps the result is on the {} s grid throughout (the input's rows give no velocities and accelerations to keep beside it)",
                    crate::cli::text::secs(dt, dt)
                );
                None
            }
            None => None,
        };
        write_text(&args.output, &output_text(&chain, &r, cartesian, source))?;
        let added: f64 = r.slowdowns.iter().map(|s| s.added).sum();
        let reoriented = count(r.corrections.len(), "correction");
        let slowed = count(r.slowdowns.len(), "stretch");
        let added = ts(added);
        match (r.corrections.is_empty(), r.slowdowns.is_empty()) {
            (false, true) => {
                println!("verdict     safe: {reoriented} by reorientation, duration kept")
            }
            (true, false) => {
                println!("verdict     safe: {slowed} by local slow-down (+{added} s in all)")
            }
            _ => println!(
                "verdict     safe: {reoriented} by reorientation (duration kept), {slowed} by local slow-down (+{added} s in all)"
            ),
        }
        written = Some(args.output.clone());
    } else if let Some(f) = r.slowdown {
        let slowed = args.output.with_extension("slowed.csv");
        write_text(&slowed, &output_text(&chain, &r, cartesian, None))?;
        println!(
            "fallback    slowed down ×{f:.2} (duration +{} s) makes every sample safe: {}",
            ts(r.duration_after - r.duration_before),
            slowed.display()
        );
        println!(
            "            {} was not written: orientation alone could not keep the duration",
            args.output.display()
        );
    } else {
        println!(
            "fallback    slowing down (up to ×4) does not make it safe either; nothing written"
        );
    }
    if let Some(w) = &written {
        println!("written     {}", w.display());
    }
    if let Some(fig) = &args.plot {
        let object = grasp.object();
        let mut p = slipguard::predict::Predictor::new(&chain, &object);
        let before_series = p
            .predict_joint_trajectory(&joint)
            .map_err(|e| InputError::file(&args.trajectory, e.to_string()))?;
        let after_series = p
            .predict_joint_trajectory(&r.trajectory)
            .map_err(|e| InputError::file(&args.trajectory, e.to_string()))?;
        let b = crate::cli::plot::Curve {
            series: &before_series,
            margins: &r.margins_before,
        };
        let a = crate::cli::plot::Curve {
            series: &after_series,
            margins: &r.margins,
        };
        crate::cli::plot::plot(
            fig,
            &gsfs,
            Some(opts.reorient.safety),
            &b,
            Some(&a),
            &format!("slipguard optimize: {}", args.trajectory.display()),
        )?;
        println!("figure      {}", fig.display());
    }
    if let Some(j) = &args.json {
        let object = grasp.object();
        let mut p = slipguard::predict::Predictor::new(&chain, &object);
        let predicted = p
            .predict_joint_trajectory(&r.trajectory)
            .map_err(|e| InputError::file(&args.trajectory, e.to_string()))?;
        let json = |source| CliError::Json {
            path: j.clone(),
            source,
        };
        let mut report = serde_json::to_value(
            AnalysisReport::from_prediction(&predicted, r.trajectory.dt(), loaded.warnings.clone())
                .with_margins(gsfs.facets(), &r.margins),
        )
        .map_err(json)?;
        if let Some(o) = report.as_object_mut() {
            o.insert(
                "corrections".into(),
                serde_json::to_value(&r.corrections).map_err(json)?,
            );
            o.insert(
                "slowdowns".into(),
                serde_json::to_value(&r.slowdowns).map_err(json)?,
            );
            o.insert("iterations".into(), r.iterations.into());
            o.insert("duration_before".into(), r.duration_before.into());
            o.insert("duration_after".into(), r.duration_after.into());
            o.insert("limits_ok".into(), r.limits_ok.into());
            o.insert(
                "unresolved".into(),
                serde_json::to_value(&r.unresolved).map_err(json)?,
            );
            o.insert("slowdown".into(), r.slowdown.into());
        }
        write_text(j, &CliError::json(j, &report)?)?;
    }
    Ok(resolved && r.limits_ok)
}
