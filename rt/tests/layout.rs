//! The payload layout is the same in Rust, in the C header (compiled with the system C
//! compiler) and in the Python ctypes module.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use slipguard_rt::messages::layouts;
use slipguard_test_support::compile_and_run;

type Layout = BTreeMap<String, (usize, BTreeMap<String, usize>)>;

fn rust() -> Layout {
    layouts()
        .iter()
        .map(|(n, size, fields)| {
            (
                n.to_string(),
                (
                    *size,
                    fields.iter().map(|(f, o)| (f.to_string(), *o)).collect(),
                ),
            )
        })
        .collect()
}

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
fn c_header_matches_the_rust_layout() {
    let dir = std::env::temp_dir().join(format!("slipguard-layout-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let include = Path::new(env!("CARGO_MANIFEST_DIR")).join("include");
    let mut prog = String::from("#include <stdio.h>\n#include \"slipguard.h\"\nint main(void) {\n");
    for (name, _, fields) in layouts() {
        let c = match name {
            "JointState" => "slipguard_joint_state",
            "Lookahead" => "slipguard_lookahead",
            "Corrected" => "slipguard_corrected",
            "Status" => "slipguard_status",
            "GraspContact" => "slipguard_grasp_contact",
            "Grasp" => "slipguard_grasp",
            _ => "slipguard_friction_estimate",
        };
        prog += &format!("  printf(\"{name} %zu\", sizeof({c}));\n");
        for (f, _) in fields {
            prog += &format!("  printf(\" {f}=%zu\", offsetof({c}, {f}));\n");
        }
        prog += "  printf(\"\\n\");\n";
    }
    prog += "  return 0;\n}\n";
    let src = dir.join("layout.c");
    std::fs::write(&src, prog).unwrap();
    let exe = dir.join("layout");
    let run = compile_and_run(&include, &src, &exe);
    assert_eq!(parse(&String::from_utf8_lossy(&run.stdout)), rust());
}

#[test]
fn python_ctypes_module_matches_the_rust_layout() {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/slipguard_msgs.py");
    let out = Command::new("python3").arg(&script).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(parse(&String::from_utf8_lossy(&out.stdout)), rust());
}

#[test]
fn the_c_example_builds_messages_rust_reads_byte_for_byte() {
    use slipguard_rt::messages::{JointState, Lookahead, VERSION};
    let dir = std::env::temp_dir().join(format!("slipguard-cex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exe = dir.join("robot_side");
    let run = compile_and_run(
        &root.join("include"),
        &root.join("examples/c/robot_side.c"),
        &exe,
    );
    let bytes = run.stdout;
    let (js_size, la_size) = (size_of::<JointState>(), size_of::<Lookahead>());
    assert_eq!(bytes.len(), js_size + la_size);
    // SAFETY: both types are plain integers and floats; the sizes were checked.
    let js: JointState = unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast()) };
    let la: Box<Lookahead> =
        Box::new(unsafe { std::ptr::read_unaligned(bytes[js_size..].as_ptr().cast()) });
    assert_eq!((js.version, js.seq, js.t_ns), (VERSION, 42, 1_000_000_000));
    assert_eq!(js.q, slipguard::robot::panda::Q_READY);
    assert_eq!((la.version, la.len, la.seq), (VERSION, 3, 7));
    assert_eq!((la.t0_ns, la.dt_ns), (1_001_000_000, 2_000_000));
    assert_eq!(la.q[2], slipguard::robot::panda::Q_READY);
    assert_eq!(la.dq[2][6], 1.0);
}
