//! `subtrace render` end to end: every shipped scene renders at a small resolution, bad
//! scenes exit with 2 and a message naming the file and line, outputs are safe.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn subtrace(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_subtrace"))
        .args(args)
        .output()
        .expect("runs")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("subtrace-render-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn png_size(p: &Path) -> (u32, u32) {
    let b = std::fs::read(p).unwrap();
    assert_eq!(&b[1..4], b"PNG", "{}", p.display());
    (
        u32::from_be_bytes(b[16..20].try_into().unwrap()),
        u32::from_be_bytes(b[20..24].try_into().unwrap()),
    )
}

#[test]
fn every_shipped_scene_renders_at_a_small_size() {
    let dir = scratch("shipped");
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(root().join("data/scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 9, "{scenes:?}");
    for scene in scenes {
        let name = scene.file_stem().unwrap().to_string_lossy().into_owned();
        let out = dir.join(format!("{name}.png"));
        let stats = dir.join(format!("{name}.json"));
        let o = subtrace(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--set",
            "output.width=64",
            "--set",
            "output.height=48",
            "--stats",
            stats.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{name}: {err}");
        assert_eq!(png_size(&out), (64, 48), "{name}");
        let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
        assert!(s["triangles"].as_u64().unwrap() > 0, "{name}");
        assert!(
            s["covered_pixels"].as_u64().unwrap() > 0,
            "{name}: something is in view"
        );
        for phase in [
            "load",
            "half_edge_build",
            "refine",
            "tessellate",
            "bvh",
            "trace",
            "write",
        ] {
            assert!(s["times"][phase].is_number(), "{name}: {phase}");
        }
        assert!(
            err.contains("triangles") && err.contains("per covered pixel"),
            "{name}: summary line"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_scenes_exit_with_2_and_name_the_file_and_line() {
    let dir = scratch("bad");
    let out = dir.join("x.png");
    for (file, want) in [
        (
            "unknown_key.toml",
            "unknown_key.toml:4:1: unknown field `zoom`",
        ),
        ("wrong_type.toml", "wrong_type.toml:3:10: invalid type"),
        ("missing_mesh.toml", "missing_mesh.toml:6: object 1"),
        (
            "zero_size.toml",
            "zero_size.toml:9: output.width must be at least 1 pixel",
        ),
        (
            "negative_size.toml",
            "negative_size.toml:10: output.height must be at least 1 pixel, got -4",
        ),
        (
            "fov_180.toml",
            "fov_180.toml:4: camera.fov_deg must be between 0 and 180",
        ),
        (
            "zero_samples.toml",
            "zero_samples.toml:9: output.samples must be between 1 and 64",
        ),
        ("broken_toml.toml", "broken_toml.toml:3:18:"),
    ] {
        let scene = root().join("tests/data/bad_scenes").join(file);
        let o = subtrace(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(want), "{file}: expected '{want}' in {err}");
        assert!(!err.contains("panicked"), "{file}");
    }
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn exr_layers_tessellation_and_safety() {
    let dir = scratch("outputs");
    let scene = root().join("data/scenes/cube-blob.toml");
    let exr = dir.join("blob.exr");
    let tess = dir.join("blob.ply");
    let o = subtrace(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        exr.to_str().unwrap(),
        "--set",
        "output.width=40",
        "--set",
        "output.height=20",
        "--layer",
        "normal",
        "--save-tessellation",
        tess.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        &std::fs::read(&exr).unwrap()[..4],
        &[0x76, 0x2f, 0x31, 0x01]
    );
    assert_eq!(png_size(&dir.join("blob.normal.png")), (40, 20));
    assert_eq!(
        png_size(&dir.join("blob.level.png")),
        (40, 20),
        "the scene's own layers too"
    );
    let soup = subtrace_mesh::io::read_mesh(&tess).unwrap();
    assert!(soup.triangles.len() > 12);
    // Never onto an input.
    let o = subtrace(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        root().join("data/meshes/cube.obj").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let copy = dir.join("scene.png");
    let o = subtrace(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        copy.to_str().unwrap(),
        "--layer",
        "sparkle",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown layer 'sparkle'"));
    let o = subtrace(&["render", "--help"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("scene-format.md"));
    std::fs::remove_dir_all(&dir).ok();
}
