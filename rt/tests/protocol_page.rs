//! `docs/protocol.md` is the robot protocol a third party implements: its payload tables
//! (every field's name and byte offset, every payload's size, the layout version) must be the
//! Rust layout's, so that the page cannot drift from the code (`rt/tests/layout.rs` holds the C
//! header and the Python module to the same layout).

use slipguard_rt::messages::{VERSION, layouts};

/// One payload section of the page: its name, its size from the heading, and its fields with
/// their offsets.
type PageTable = (String, usize, Vec<(String, usize)>);

/// The page's payload sections.
fn page_tables(text: &str) -> Vec<PageTable> {
    let mut out: Vec<PageTable> = vec![];
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("### ") {
            // "### Name (12 345 bytes)"
            let (name, rest) = h.split_once(" (").expect("a payload heading with its size");
            let size: String = rest.chars().filter(char::is_ascii_digit).collect();
            out.push((name.to_string(), size.parse().unwrap(), vec![]));
        } else if let Some(last) = out.last_mut()
            && line.starts_with('|')
        {
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            // | field | type | offset | meaning |
            if let (Some(f), Some(off)) = (cells.get(1), cells.get(3))
                && let Ok(o) = off.parse::<usize>()
            {
                last.2.push((f.to_string(), o));
            }
        } else if line.starts_with("## ") && !out.is_empty() {
            // Past the payloads.
            break;
        }
    }
    out
}

#[test]
fn the_protocol_pages_payload_tables_are_the_rust_layout() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
    let text = std::fs::read_to_string(path).unwrap();
    assert!(
        text.starts_with(&format!("# The robot protocol (layout version {VERSION})")),
        "docs/protocol.md names another layout version than {VERSION}"
    );
    let page = page_tables(&text);
    let code = layouts();
    assert_eq!(
        page.iter().map(|p| p.0.as_str()).collect::<Vec<_>>(),
        code.iter().map(|c| c.0).collect::<Vec<_>>(),
        "the page's payloads"
    );
    for ((name, size, fields), (cname, csize, cfields)) in page.iter().zip(code.iter()) {
        assert_eq!(
            size, csize,
            "{name}: size on the page vs in rt/src/messages.rs"
        );
        let want: Vec<(String, usize)> = cfields.iter().map(|(f, o)| (f.to_string(), *o)).collect();
        assert_eq!(fields, &want, "{cname}: fields and offsets on the page");
    }
}

/// The reference robot (`rt/python/reference_robot.py`, a robot written from the page alone)
/// declares its own ctypes structs, layout version, state names and service buffers: they
/// must be the page's, read from the page's tables.
#[test]
fn the_reference_robot_declares_what_the_page_says() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/python");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
    let text = std::fs::read_to_string(path).unwrap();
    // Importing it needs no iceoryx2 (imported in main).
    let script = "import json, ctypes, reference_robot as r\n\
        print(json.dumps({'version': r.VERSION, 'states': r.STATES,\n\
          'payloads': [[c.__name__, ctypes.sizeof(c), [[f, getattr(c, f).offset] for f, _ in c._fields_]]\n\
                       for c in (r.JointState, r.Lookahead, r.Corrected, r.Status)]}))";
    let out = std::process::Command::new("python3")
        .current_dir(dir)
        .args(["-c", script])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python3 reference_robot: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["version"], VERSION, "reference_robot.VERSION");
    let page = page_tables(&text);
    let robot: Vec<PageTable> = v["payloads"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let fields = p[2]
                .as_array()
                .unwrap()
                .iter()
                .map(|f| {
                    (
                        f[0].as_str().unwrap().to_string(),
                        f[1].as_u64().unwrap() as usize,
                    )
                })
                .collect();
            (
                p[0].as_str().unwrap().to_string(),
                p[1].as_u64().unwrap() as usize,
                fields,
            )
        })
        .collect();
    // The reference robot sends no grasps: its four payloads are the page's first four.
    let robot_payloads: Vec<PageTable> = page.iter().take(robot.len()).cloned().collect();
    assert_eq!(robot.len(), 4, "reference_robot.py declares four payloads");
    assert_eq!(
        robot, robot_payloads,
        "reference_robot.py's structs vs docs/protocol.md's tables"
    );
    // The Status table's state row: "0 OK, 1 CORRECTED, ...".
    let row = text
        .lines()
        .find(|l| l.starts_with("| state | u32 | 4 |"))
        .expect("the Status table's state row");
    let names: Vec<&str> = row
        .split('|')
        .nth(4)
        .unwrap()
        .split(',')
        .map(|s| s.trim().split_once(' ').unwrap().1)
        .collect();
    assert_eq!(
        v["states"],
        serde_json::json!(names),
        "reference_robot.STATES"
    );
}
