//! `subtrace subdivide` and `subtrace info` end to end: outputs, counts, safety, exit codes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn subtrace(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_subtrace"))
        .args(args)
        .output()
        .expect("runs")
}

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/meshes")
        .join(name)
        .display()
        .to_string()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("subtrace-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn subdivides_to_obj_and_ply_with_the_right_counts() {
    let dir = scratch("counts");
    for (scheme, ext) in [("loop", "obj"), ("butterfly", "ply")] {
        let out = dir.join(format!("cube.{ext}"));
        let o = subtrace(&[
            "subdivide",
            &data("cube.obj"),
            out.to_str().unwrap(),
            "--scheme",
            scheme,
            "--levels",
            "3",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let soup = subtrace_mesh::io::read_mesh(&out).unwrap();
        assert_eq!(soup.triangles.len(), 12 * 64);
        // A closed genus-0 triangle mesh has V = 2 + F/2.
        assert_eq!(soup.positions.len(), 2 + 12 * 64 / 2);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn limit_positions_lie_on_the_limit_and_levels_zero_is_allowed() {
    let dir = scratch("limit");
    let out = dir.join("ico.obj");
    let o = subtrace(&[
        "subdivide",
        &data("icosahedron.obj"),
        out.to_str().unwrap(),
        "--levels",
        "0",
        "--limit",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let soup = subtrace_mesh::io::read_mesh(&out).unwrap();
    // Every vertex of the regular icosahedron goes to the same radius, 0.7078 of the original.
    for p in &soup.positions {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        assert!((r - soup.positions[0].iter().map(|c| c * c).sum::<f64>().sqrt()).abs() < 1e-12);
        assert!(r < 0.71 && r > 0.70, "{r}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn refuses_to_overwrite_the_input_or_an_existing_file_without_force() {
    let dir = scratch("safety");
    let input = dir.join("in.obj");
    std::fs::copy(data("tetrahedron.obj"), &input).unwrap();
    let o = subtrace(&[
        "subdivide",
        input.to_str().unwrap(),
        input.to_str().unwrap(),
        "--force",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to write over the input file"));
    assert_eq!(
        std::fs::read_to_string(&input).unwrap(),
        std::fs::read_to_string(data("tetrahedron.obj")).unwrap()
    );
    let out = dir.join("out.obj");
    std::fs::write(&out, "keep me").unwrap();
    let o = subtrace(&["subdivide", input.to_str().unwrap(), out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("pass --force"));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    let o = subtrace(&[
        "subdivide",
        input.to_str().unwrap(),
        out.to_str().unwrap(),
        "-f",
    ]);
    assert!(o.status.success());
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("subtrace subdivide")
    );
    // No temporary file left beside it.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_usage_exits_with_2_and_says_why() {
    let dir = scratch("usage");
    let out = dir.join("o.obj");
    for (args, want) in [
        (
            vec![
                "subdivide",
                &data("cube.obj"),
                out.to_str().unwrap(),
                "--scheme",
                "catmull",
            ][..]
                .to_vec(),
            "invalid value 'catmull'",
        ),
        (
            vec!["subdivide", &data("cube.obj"), "/tmp/x.stl"],
            "unknown output format",
        ),
        (
            vec![
                "subdivide",
                &data("cube.obj"),
                out.to_str().unwrap(),
                "--levels",
                "30",
            ],
            "the budget is",
        ),
        (
            vec![
                "subdivide",
                &data("cube.obj"),
                out.to_str().unwrap(),
                "--crease-angle",
                "200",
            ],
            "--crease-angle",
        ),
        (
            vec!["subdivide", "/nonexistent/m.obj", out.to_str().unwrap()],
            "/nonexistent/m.obj: cannot read the file",
        ),
        (vec!["info"], "MESH"),
        (vec!["frobnicate"], "unrecognized subcommand"),
    ] {
        let o = subtrace(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert!(!out.exists());
    let help = subtrace(&["subdivide", "--help"]);
    assert!(help.status.success());
    assert!(String::from_utf8_lossy(&help.stdout).contains("canonical"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn info_reports_the_bunny_as_one_closed_genus_zero_surface() {
    let o = subtrace(&["info", "--json", &data("bunny.obj")]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["vertices"], 1839);
    assert_eq!(v["faces"], 3674);
    assert_eq!(v["closed"], true);
    assert_eq!(v["components"][0]["genus"], 0);
    let text = subtrace(&["info", &data("grid4x4.obj")]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("boundary loops  1") && text.contains("valences        2:2 3:2 4:12 6:9"),
        "{text}"
    );
}
