//! The numbers behind the README's comparison of slow-down strategies (issue 10), and the
//! data for the TOPP-RA benchmark (`benches/toppra_compare.py`, which runs this first).
//!
//! `cargo run --release --example slowdown_compare -- DIR [CASE ...]` — cases `task1`,
//! `task2`, `task2-20deg` (Task 2 with reorientation limited to 20°), `fast-start1` …
//! `fast-start6`. For each case it runs every strategy of the offline guard (reorientation
//! only with the paper's uniform fallback, uniform slow-down alone, local slow-down alone,
//! reorientation then local slow-down) 11 times and writes `DIR/CASE.json` with, per
//! strategy, the added duration (s), the median solve time (s), the worst margin of the
//! result and whether it is inside the joint limits; and the path constraint TOPP-RA needs:
//! at every 5th sample (the path parameter is the original time, so `q' = q̇`, `q'' = q̈`)
//! the joints and the wrench on the object split as `w = A·s̈ + B·ṡ² + C` (in B, N·m and N;
//! exact, the wrench being affine in q̈ and quadratic in q̇), the GSFS rows acting on the
//! scaled wrench, and the joint limits.

use std::path::PathBuf;
use std::time::Instant;

use serde_json::json;
use slipguard::grasp::{Gsfs, GsfsKind};
use slipguard::guard::{GuardOptions, Strategy, optimize, uniform_slowdown};
use slipguard::io::parse_grasp;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::scenario::{Scenario, Task, fast_start, scenario};

const RUNS: usize = 11;
const GRID_EVERY: usize = 2;

fn case(name: &str) -> Option<(Scenario, GuardOptions)> {
    let mut opts = GuardOptions::default();
    let s = match name {
        "task1" => scenario(Task::Task1).ok()?,
        "task2" => scenario(Task::Task2).ok()?,
        "task2-20deg" => {
            opts.reorient.max_angle = 20f64.to_radians();
            scenario(Task::Task2).ok()?
        }
        _ => {
            let k: usize = name.strip_prefix("fast-start")?.parse().ok()?;
            fast_start(k.checked_sub(1)?).ok()?
        }
    };
    Some((s, opts))
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(dir) = args.first().map(PathBuf::from) else {
        eprintln!("usage: slowdown_compare DIR [CASE ...]");
        std::process::exit(2);
    };
    std::fs::create_dir_all(&dir).expect("output folder");
    let chain = panda::chain();
    for name in &args[1..] {
        let Some((s, opts)) = case(name) else {
            eprintln!("unknown case {name}");
            std::process::exit(2);
        };
        let g = parse_grasp(s.grasp_toml, std::path::Path::new("grasp.toml")).expect("grasp");
        let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).expect("gsfs");
        let obj = g.object();
        let t = &s.trajectory;
        let safety = opts.reorient.safety;
        let mut results = serde_json::Map::new();
        for (label, strategy) in [
            ("reorient-only", Some(Strategy::ReorientOnly)),
            ("uniform", None),
            ("slow-only", Some(Strategy::SlowOnly)),
            ("reorient-then-slow", Some(Strategy::ReorientThenSlow)),
        ] {
            let mut times = Vec::new();
            let mut row = json!(null);
            for _ in 0..RUNS {
                let start = Instant::now();
                row = match strategy {
                    Some(st) => {
                        let o = GuardOptions {
                            strategy: st,
                            ..opts
                        };
                        let r = optimize(&chain, &obj, &gs, t, &o).expect("optimize");
                        let safe = r.unresolved.is_empty() || r.slowdown.is_some();
                        json!({
                            "added": r.duration_after - r.duration_before,
                            "worst_margin": r.margins.worst_margin,
                            "limits_ok": r.limits_ok,
                            "safe": safe && r.margins.worst_margin <= -safety,
                            "corrections": r.corrections.len(),
                            "slowdowns": r.slowdowns.len(),
                            "uniform_factor": r.slowdown,
                        })
                    }
                    None => {
                        let mut p = Predictor::new(&chain, &obj);
                        match uniform_slowdown(&mut p, &gs, t, safety).expect("predict") {
                            Some((f, slowed)) => json!({
                                "added": slowed.duration() - t.duration(),
                                "limits_ok": slipguard::guard::within_limits(&chain, &slowed),
                                "safe": true,
                                "uniform_factor": f,
                            }),
                            None => json!({"safe": false}),
                        }
                    }
                };
                times.push(start.elapsed().as_secs_f64());
            }
            if let Some(o) = row.as_object_mut() {
                o.insert("solve_s".into(), median(times).into());
            }
            results.insert(label.into(), row);
        }
        // The path constraint for TOPP-RA.
        let mut p = Predictor::new(&chain, &obj);
        let zero = [0.0; 7];
        let w = |p: &mut Predictor, q: &[f64], dq: &[f64], ddq: &[f64]| {
            let f = p.predict(q, dq, ddq).expect("prediction").wrench;
            [
                f.angular.x,
                f.angular.y,
                f.angular.z,
                f.linear.x,
                f.linear.y,
                f.linear.z,
            ]
        };
        let (mut ss, mut qs, mut a, mut b, mut c) = (vec![], vec![], vec![], vec![], vec![]);
        for i in (0..t.len()).step_by(GRID_EVERY) {
            let x = t.sample(i).expect("sample");
            let c0 = w(&mut p, x.q, &zero, &zero);
            let a0 = w(&mut p, x.q, &zero, x.dq);
            let b0 = w(&mut p, x.q, x.dq, x.ddq);
            ss.push(x.t);
            qs.push(x.q.to_vec());
            a.push((0..6).map(|k| a0[k] - c0[k]).collect::<Vec<_>>());
            b.push((0..6).map(|k| b0[k] - c0[k]).collect::<Vec<_>>());
            c.push(c0.to_vec());
        }
        let rows: Vec<Vec<f64>> = gs.rows().map(|(r, _)| r.to_vec()).collect();
        let rhs: Vec<f64> = gs.rows().map(|(_, b)| b).collect();
        let l = chain.limits();
        let out = json!({
            "case": name,
            "dt": t.dt(),
            "duration": t.duration(),
            "results": results,
            "path": {"s": ss, "q": qs, "A": a, "B": b, "C": c},
            "gsfs": {
                "cone": gs.kind() == GsfsKind::Cone,
                "torque_scale": gs.torque_scale(),
                "rows": rows,
                "b": rhs,
                "equalities": gs.equalities().0.len(),
            },
            "safety": safety,
            "limits": {"dq": l.dq_max, "ddq": l.ddq_max, "dddq": l.dddq_max},
            "grasp_toml": s.grasp_toml,
        });
        let file = dir.join(format!("{name}.json"));
        std::fs::write(&file, serde_json::to_string(&out).expect("json")).expect("write");
        println!("{}", file.display());
    }
}
