//! The robot library's statistics structs are the same in Rust, in the C header (compiled
//! with the system C compiler) and in the Python ctypes module (`rt/python/client.py`):
//! every field at the same offset, in the same order.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use slipguard_robot::{SlipguardFollowStats, SlipguardRobotStats};
use slipguard_test_support::compile_and_run;

type Layout = BTreeMap<String, (usize, Vec<(String, usize)>)>;

macro_rules! layout {
    ($t:ty, $c:literal, [$($f:ident),* $(,)?]) => {
        (
            $c.to_string(),
            (
                size_of::<$t>(),
                vec![$((stringify!($f).to_string(), std::mem::offset_of!($t, $f))),*],
            ),
        )
    };
}

fn rust() -> Layout {
    [
        layout!(
            SlipguardRobotStats,
            "slipguard_robot_stats",
            [
                samples,
                from_guard,
                from_plan,
                blended,
                modified,
                corrected_taken,
                corrected_refused,
                blends,
                guard_lost,
                lag_ns,
                late_ticks,
                lost_ticks,
                unsent_ticks,
            ]
        ),
        layout!(
            SlipguardFollowStats,
            "slipguard_follow_stats",
            [
                ticks,
                blends,
                blend_ticks,
                guard_lost,
                rebased_blends,
                blend_failures,
                late_ticks,
                lost_ticks,
                longest_tick_ns,
                repeated_ticks,
                unsent_ticks,
            ]
        ),
    ]
    .into_iter()
    .collect()
}

/// `name size f=offset ...` lines, fields in their printed order.
fn parse(text: &str) -> Layout {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let mut it = l.split_whitespace();
            let name = it.next().unwrap().to_string();
            let size = it.next().unwrap().parse().unwrap();
            let fields = it.map(|kv| {
                let (k, v) = kv.split_once('=').unwrap();
                (k.to_string(), v.parse().unwrap())
            });
            (name, (size, fields.collect()))
        })
        .collect()
}

#[test]
fn the_c_header_declares_the_stats_as_rust_lays_them_out() {
    let dir = std::env::temp_dir().join(format!("slipguard-stats-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let include = Path::new(env!("CARGO_MANIFEST_DIR")).join("../include");
    let mut prog = String::from(
        "#include <stddef.h>\n#include <stdio.h>\n#include \"slipguard.h\"\nint main(void) {\n",
    );
    for (c, (_, fields)) in rust() {
        prog += &format!("  printf(\"{c} %zu\", sizeof({c}));\n");
        for (f, _) in fields {
            prog += &format!("  printf(\" {f}=%zu\", offsetof({c}, {f}));\n");
        }
        prog += "  printf(\"\\n\");\n";
    }
    prog += "  return 0;\n}\n";
    let src = dir.join("stats.c");
    std::fs::write(&src, prog).unwrap();
    let run = compile_and_run(&include, &src, &dir.join("stats"));
    assert_eq!(parse(&String::from_utf8_lossy(&run.stdout)), rust());
}

#[test]
fn the_python_client_declares_the_stats_in_the_same_order() {
    let python = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python");
    let script = "import sys; sys.path.insert(0, sys.argv[1]); import ctypes, client\n\
                  for c, t in (('slipguard_robot_stats', client.RobotStats), \
                  ('slipguard_follow_stats', client.FollowStats)):\n    \
                  print(c, ctypes.sizeof(t), ' '.join(f'{f}={getattr(t, f).offset}' \
                  for f, _ in t._fields_))\n";
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(&python)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(parse(&String::from_utf8_lossy(&out.stdout)), rust());
}
