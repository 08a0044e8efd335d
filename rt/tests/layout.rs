//! The payload layout is the same in Rust, in the C header (compiled with the system C
//! compiler) and in the Python ctypes module.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use slipguard_rt::messages::layouts;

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
            _ => "slipguard_status",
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
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .arg("-std=c11")
        .arg("-Wall")
        .arg("-Werror")
        .arg("-I")
        .arg(&include)
        .arg(&src)
        .arg("-o")
        .arg(&exe)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = Command::new(&exe).output().unwrap();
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
