//! The bad-input corpus in `tests/data/bad/`: every file gives the error or the repairs its
//! README row documents, through the binary (exit codes, messages) and never a panic.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad")
}

/// `(file, kind, expected)` rows of the README table.
fn rows() -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(corpus().join("README.md")).expect("README");
    text.lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| file"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split(" | ").map(str::trim).collect();
            assert_eq!(cells.len(), 3, "row {l}");
            (
                cells[0].to_string(),
                cells[1].to_string(),
                cells[2].trim_matches('`').to_string(),
            )
        })
        .collect()
}

fn info(file: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_subtrace"))
        .arg("info")
        .arg("--json")
        .arg(file)
        .output()
        .expect("runs");
    (
        out.status.code().expect("exited, not killed"),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_corpus_file_is_documented_and_every_row_has_a_file() {
    let documented: Vec<String> = rows().into_iter().map(|r| r.0).collect();
    let mut present: Vec<String> = std::fs::read_dir(corpus())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n != "README.md")
        .collect();
    present.sort();
    let mut d = documented.clone();
    d.sort();
    assert_eq!(present, d);
    assert!(documented.len() >= 15);
}

#[test]
fn every_corpus_file_gives_its_documented_result() {
    for (file, kind, expected) in rows() {
        let (code, stdout, stderr) = info(&corpus().join(&file));
        assert!(!stderr.contains("panicked"), "{file} panicked: {stderr}");
        match kind.as_str() {
            "error" => {
                assert_eq!(code, 2, "{file}: exit code; stderr: {stderr}");
                assert!(
                    stderr.contains(&expected),
                    "{file}: expected '{expected}' in '{stderr}'"
                );
            }
            "repair" => {
                assert_eq!(code, 0, "{file}: {stderr}");
                let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
                let got: BTreeMap<String, u64> = json["repairs"]
                    .as_object()
                    .unwrap()
                    .iter()
                    .map(|(k, v)| (k.clone(), v.as_u64().unwrap()))
                    .collect();
                let want: BTreeMap<String, u64> = expected
                    .split(", ")
                    .map(|kv| {
                        let (k, v) = kv.split_once(" = ").expect("name = count");
                        (k.to_string(), v.parse().unwrap())
                    })
                    .collect();
                assert_eq!(got, want, "{file}");
            }
            other => panic!("{file}: unknown kind {other}"),
        }
    }
}
