//! `slipguard analyze`: read the grasp and trajectory, predict, report.

use crate::cli::CliError;
use slipguard::io::AnalysisReport;
use slipguard::io::InputError;
use slipguard::io::read_grasp;
use slipguard::io::read_gsfs;
use slipguard::io::{ReadOptions, read_trajectory, write_text};
use slipguard::margin::evaluate;
use slipguard::predict::Predictor;

use crate::cli::AnalyzeArgs;

/// Runs the analysis; bad input becomes an [`InputError`] (exit code 2).
pub fn run(args: &AnalyzeArgs) -> Result<(), CliError> {
    let grasp = read_grasp(&args.grasp)?;
    let chain = grasp.chain(&args.grasp)?;
    let opts = ReadOptions {
        enforce_limits: !args.allow_limit_violations,
        resample_dt: args.dt,
    };
    let loaded = read_trajectory(&args.trajectory, &chain, opts)?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let traj = &loaded.trajectory;
    let object = grasp.object();
    let mut predictor = Predictor::new(&chain, &object);
    let series = predictor
        .predict_trajectory(traj)
        .map_err(|e| InputError::file(&args.trajectory, e.to_string()))?;

    let (mut f_peak, mut f_t, mut n_peak, mut n_t) = (0.0f64, 0.0, 0.0f64, 0.0);
    for (t, p) in series.t.iter().zip(&series.samples) {
        let (f, n) = (p.wrench.linear.norm(), p.wrench.angular.norm());
        if f > f_peak {
            (f_peak, f_t) = (f, *t);
        }
        if n > n_peak {
            (n_peak, n_t) = (n, *t);
        }
    }
    let gsfs = match &args.gsfs {
        Some(p) => read_gsfs(p)?,
        None => crate::cli::gsfs::build(&grasp, &args.grasp)?.0,
    };
    let margins = evaluate(&gsfs, &series);
    let dt = traj.dt();
    let ts = |t: f64| crate::cli::text::secs(t, dt);
    let weight = grasp.mass * 9.81;
    println!("trajectory  {}", args.trajectory.display());
    println!(
        "samples     {} at dt = {} s, duration {} s",
        traj.len(),
        dt,
        ts(traj.duration())
    );
    println!("object      {} kg (weight {:.4} N)", grasp.mass, weight);
    println!(
        "peak force  {f_peak:.4} N ({:.2}× the weight) at t = {} s",
        f_peak / weight,
        ts(f_t)
    );
    println!("peak moment {n_peak:.6} N·m at t = {} s", ts(n_t));
    println!("GSFS        {} facets", gsfs.facets());
    println!(
        "min margin  {} (least safe sample; ≤ 0 inside)",
        crate::cli::text::margin(margins.worst_margin)
    );
    let top = if grasp.has_friction_range() {
        let (g, _) =
            slipguard::grasp::Gsfs::build(&grasp.contacts_top, &grasp.gsfs).map_err(|e| {
                InputError::file(
                    &args.grasp,
                    format!("the GSFS at the top of the friction ranges: {e}"),
                )
            })?;
        let m = evaluate(&g, &series).worst_margin;
        println!(
            "at μ top    {} (every μ and μ_r at the top of its range; the line above is at the bottom, what the guard keeps)",
            crate::cli::text::margin(m)
        );
        Some(m)
    } else {
        None
    };
    let needed = slipguard::margin::friction_needed(&grasp.contacts, &grasp.gsfs, &series);
    let of = if grasp.has_friction_range() {
        "the bottom of every contact's μ and μ_r range"
    } else {
        "every contact's μ and μ_r"
    };
    match needed {
        slipguard::grasp::Utilisation::Needs(k) => {
            println!("friction    needs {k:.4} × {of} (under the pyramids; ≤ 1: held)")
        }
        slipguard::grasp::Utilisation::Beyond => println!(
            "friction    needs more than {} × {of}",
            slipguard::grasp::KAPPA_MAX
        ),
    }
    match margins.first_violation {
        None => println!("slip        none predicted"),
        Some(t) => {
            println!(
                "slip        predicted first at t = {} s, {} interval(s):",
                ts(t),
                margins.violations.len()
            );
            for v in &margins.violations {
                println!(
                    "            {} s – {} s, worst margin {} at {} s",
                    ts(v.start),
                    ts(v.end),
                    crate::cli::text::margin(v.worst_margin),
                    ts(v.worst_t)
                );
            }
        }
    }

    let exact = if args.exact {
        let idx = slipguard::margin::samples_to_check(&margins, args.exact_samples);
        let checks = slipguard::margin::exact_checks(
            &grasp.contacts,
            &grasp.gsfs,
            &gsfs,
            &series,
            &margins,
            &idx,
        )
        .map_err(|e| InputError::file(&args.grasp, format!("exact-cone check: {e}")))?;
        print_exact(&checks, dt);
        Some(checks)
    } else {
        None
    };

    if let Some(fig) = &args.plot {
        let c = crate::cli::plot::Curve {
            series: &series,
            margins: &margins,
        };
        crate::cli::plot::plot(
            fig,
            &gsfs,
            None,
            &c,
            None,
            &format!("slipguard analyze: {}", args.trajectory.display()),
        )?;
        println!("figure      {}", fig.display());
    }
    if let Some(out) = &args.json {
        let mut report =
            AnalysisReport::from_prediction(&series, traj.dt(), loaded.warnings.clone())
                .with_margins(gsfs.facets(), &margins);
        report.exact = exact;
        report.friction_needed = Some(needed.factor().is_finite().then(|| needed.factor()));
        report.min_margin_top = top;
        write_text(out, &CliError::json(out, &report)?)?;
        println!("report      {}", out.display());
    }
    Ok(())
}

/// The `--exact` lines: what was checked, the samples that slip under either model, and how
/// much more friction the pyramid asks for than the exact cones.
fn print_exact(checks: &[slipguard::margin::ExactCheck], dt: f64) {
    let ts = |t: f64| crate::cli::text::secs(t, dt);
    let k = |x: f64| {
        if x.is_finite() {
            format!("{x:.3}")
        } else {
            format!("> {}", slipguard::grasp::KAPPA_MAX)
        }
    };
    let slips_p = checks.iter().filter(|c| c.kappa_pyramid > 1.0).count();
    let slips_e = checks.iter().filter(|c| c.kappa_exact > 1.0).count();
    println!(
        "exact cones {} samples checked (the least safe, each run's worst, others flagged or within {} of the boundary); friction needed κ (≤ 1: held), pyramid → exact:",
        checks.len(),
        slipguard::margin::NEAR_BOUNDARY
    );
    let mut shown: Vec<&slipguard::margin::ExactCheck> = checks.iter().collect();
    shown.sort_by(|a, b| b.margin.total_cmp(&a.margin));
    for c in shown.iter().take(5) {
        println!(
            "            t = {} s  margin {}  κ {} → {}",
            ts(c.t),
            crate::cli::text::margin(c.margin),
            k(c.kappa_pyramid),
            k(c.kappa_exact)
        );
    }
    let extra = checks
        .iter()
        .filter(|c| c.kappa_exact > 0.0 && c.kappa_pyramid.is_finite())
        .map(|c| c.kappa_pyramid / c.kappa_exact - 1.0)
        .fold(0.0f64, f64::max);
    println!(
        "            slip at {slips_p} of them under the pyramid, {slips_e} under the exact cones; the pyramid asks up to {:.1} % more friction",
        100.0 * extra
    );
}
