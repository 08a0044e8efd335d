//! The offline guard's stages: one LM reorientation, one re-timing window, and the whole
//! optimize of each paper task.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use slipguard::grasp::Gsfs;
use slipguard::guard::{GuardOptions, optimize};
use slipguard::guard::{ReorientOptions, reorient};
use slipguard::guard::{RetimeOptions, Retimer, Window};
use slipguard::io::parse_grasp;
use slipguard::predict::Predictor;
use slipguard::robot::panda;
use slipguard::robot::{IkOptions, IkSolver};
use slipguard::scenario::{Task, scenario};

fn bench(c: &mut Criterion) {
    let chain = panda::chain();
    let s = scenario(Task::Task1).unwrap();
    let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let object = g.object();
    let mut p = Predictor::new(&chain, &object);
    let t = &s.trajectory;
    let k = 1003;
    let (a, b) = (t.sample(k - 1).unwrap(), t.sample(k).unwrap());
    let (pa, pb) = (
        p.predict(a.q, a.dq, a.ddq).unwrap(),
        p.predict(b.q, b.dq, b.ddq).unwrap(),
    );
    let prev_to_cur = pa.state.pose.rotation.inverse() * pb.state.pose.rotation;
    let opts = ReorientOptions::default();
    c.bench_function("reorient_lm_task1_slip_sample", |bch| {
        bch.iter(|| black_box(reorient(&gs, black_box(&pb.wrench), &prev_to_cur, &opts)))
    });

    let r = reorient(&gs, &pb.wrench, &prev_to_cur, &opts);
    let mut target = pb.state.pose;
    target.rotation *= r.rotation;
    let target = target * g.mount.inverse();
    let mut ik = IkSolver::new(&chain, IkOptions::default());
    let mut q_new = [0.0; 7];
    c.bench_function("ik_reoriented_pose_task1", |bch| {
        bch.iter(|| black_box(ik.solve(&chain, &target, b.q, b.q, &mut q_new).ok()))
    });

    let mut retimer = Retimer::new(chain.limits(), t.dt(), RetimeOptions::default()).unwrap();
    let (q0, dq0, ddq0) = (
        t.positions().to_vec(),
        t.velocities().to_vec(),
        t.accelerations().to_vec(),
    );
    let (mut q, mut dq, mut ddq) = (q0.clone(), dq0.clone(), ddq0.clone());
    let window = Window {
        start: 500,
        slip: k,
        end: 1450,
    };
    c.bench_function("retime_window_0.95s_task1", |bch| {
        bch.iter(|| {
            q.copy_from_slice(&q0);
            dq.copy_from_slice(&dq0);
            ddq.copy_from_slice(&ddq0);
            black_box(
                retimer
                    .retime(&mut q, &mut dq, &mut ddq, window, &q_new)
                    .is_ok(),
            )
        })
    });

    let mut group = c.benchmark_group("optimize_whole");
    group.sample_size(10);
    for task in [Task::Task1, Task::Task2] {
        let s = scenario(task).unwrap();
        let g = parse_grasp(s.grasp_toml, std::path::Path::new("g.toml")).unwrap();
        let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
        let obj = g.object();
        let name = format!("{task:?}").to_lowercase();
        group.bench_function(name, |bch| {
            bch.iter(|| {
                black_box(
                    optimize(&chain, &obj, &gs, &s.trajectory, &GuardOptions::default())
                        .unwrap()
                        .iterations,
                )
            })
        });
    }
    group.finish();

    // The long workload of issue 10: 600 s at 1 kHz (600 001 samples) of random fast moves
    // with the Task 1 cube, ~180 predicted slips.
    let long = slipguard::scenario::pick_and_place(600.0, 1).unwrap();
    let g = parse_grasp(long.grasp_toml, std::path::Path::new("g.toml")).unwrap();
    let (gs, _) = Gsfs::build(&g.contacts, &g.gsfs).unwrap();
    let obj = g.object();
    let mut group = c.benchmark_group("optimize_long");
    group.sample_size(10);
    group.bench_function("pick_and_place_600s", |bch| {
        bch.iter(|| {
            black_box(
                optimize(
                    &chain,
                    &obj,
                    &gs,
                    &long.trajectory,
                    &GuardOptions::default(),
                )
                .unwrap()
                .iterations,
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
