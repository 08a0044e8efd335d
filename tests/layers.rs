//! The core's modules depend one way (docs/architecture.md): spatial → robot → grasp → dynamics →
//! predict → margin → guard → online, with io and scenario at the edge, which no layer
//! imports. Read from the sources, so a new upward `use` fails here.

use std::path::Path;

const ORDER: [&str; 8] = [
    "spatial", "robot", "grasp", "dynamics", "predict", "margin", "guard", "online",
];
const EDGE: [&str; 2] = ["io", "scenario"];

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn layers_import_only_downwards() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut wrong = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let top = rel
            .iter()
            .next()
            .unwrap()
            .to_str()
            .unwrap()
            .trim_end_matches(".rs");
        let Some(rank) = ORDER.iter().position(|m| *m == top) else {
            continue;
        };
        for (n, line) in std::fs::read_to_string(f).unwrap().lines().enumerate() {
            let code = line.trim_start();
            if code.starts_with("//") {
                continue; // doc links may point anywhere
            }
            for (i, _) in code.match_indices("crate::") {
                let dep: String = code[i + 7..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                let up = ORDER
                    .iter()
                    .position(|m| *m == dep)
                    .is_some_and(|d| d > rank);
                if up || EDGE.contains(&dep.as_str()) {
                    wrong.push(format!(
                        "{}:{}: {top} uses crate::{dep}",
                        rel.display(),
                        n + 1
                    ));
                }
            }
        }
    }
    assert!(files.len() > 30, "read only {} files", files.len());
    assert!(wrong.is_empty(), "upward imports:\n{}", wrong.join("\n"));
}
