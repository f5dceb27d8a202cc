//! `subtrace render` end to end: every shipped scene renders at a small resolution, bad
//! scenes exit with 2 and a message naming the file and line, outputs are safe.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use subtrace::memory::{ADAPTIVE_RENDER_BYTES_PER_TRIANGLE, PROCESS_BYTES};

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

/// Renders the shipped bunny scene with `sets` (`--set` values) into `dir` as `{name}.png`
/// with `{name}.json` stats; returns the image's path and the stats.
fn render_bunny(dir: &Path, name: &str, sets: &[String]) -> (PathBuf, serde_json::Value) {
    let scene = root().join("data/scenes/bunny.toml");
    let (png, stats) = (
        dir.join(format!("{name}.png")),
        dir.join(format!("{name}.json")),
    );
    let mut args = vec!["render", scene.to_str().unwrap()];
    for set in sets {
        args.extend(["--set", set]);
    }
    args.extend([
        "-o",
        png.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    let o = subtrace(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    (png, s)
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

/// `(file, arguments, expected)` rows of `tests/data/bad_scenes/README.md`.
fn bad_scene_rows() -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(root().join("tests/data/bad_scenes/README.md")).unwrap();
    text.lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| file"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            assert_eq!(cells.len(), 3, "row {l}");
            let expected = cells[2].strip_prefix('`').and_then(|c| c.strip_suffix('`'));
            (
                cells[0].to_string(),
                cells[1].to_string(),
                expected.expect("expected text in backquotes").to_string(),
            )
        })
        .collect()
}

#[test]
fn every_bad_scene_is_documented_and_every_row_has_a_file() {
    let mut documented: Vec<String> = bad_scene_rows().into_iter().map(|r| r.0).collect();
    documented.sort();
    documented.dedup();
    let mut present: Vec<String> = std::fs::read_dir(root().join("tests/data/bad_scenes"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    present.sort();
    assert_eq!(present, documented);
    assert!(documented.len() >= 25);
}

#[test]
fn bad_scenes_exit_with_2_and_give_their_documented_message() {
    let dir = scratch("bad");
    let out = dir.join("x.png");
    for (file, args, want) in bad_scene_rows() {
        let scene = root().join("tests/data/bad_scenes").join(&file);
        let scene_s = scene.to_str().unwrap();
        let dir_s = dir.to_str().unwrap();
        let extra: Vec<String> = args
            .split_whitespace()
            .map(|a| a.replace("SCENE", scene_s).replace("OUT", dir_s))
            .collect();
        let mut argv = vec!["render".to_string(), scene_s.to_string()];
        if !extra.iter().any(|a| a == "-o") {
            argv.extend(["-o".to_string(), out.to_str().unwrap().to_string()]);
        }
        argv.extend(extra);
        let argv: Vec<&str> = argv.iter().map(String::as_str).collect();
        let o = subtrace(&argv);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file} {args}: {err}");
        assert!(
            err.contains(&want),
            "{file} {args}: expected '{want}' in {err}"
        );
        assert!(!err.contains("panicked"), "{file} {args}");
        assert!(!out.exists(), "{file} {args}: no image on an error");
    }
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

#[test]
fn adaptive_refinement_stops_within_the_memory_budget_and_says_so() {
    let dir = scratch("budget");
    let out = dir.join("blob.png");
    let stats = dir.join("blob.json");
    let scene = root().join("data/scenes/cube-blob.toml");
    let run = |budget_mib: &str| {
        Command::new(env!("CARGO_BIN_EXE_subtrace"))
            .env("SUBTRACE_MEMORY_BUDGET_MIB", budget_mib)
            .args([
                "render",
                scene.to_str().unwrap(),
                "--set",
                "output.width=320",
                "--set",
                "output.height=240",
                "-o",
                out.to_str().unwrap(),
                "--stats",
                stats.to_str().unwrap(),
            ])
            .output()
            .expect("runs")
    };
    let read = || -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap()
    };
    // Unbounded (4 GiB): converges, no warning.
    let o = run("4096");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && !err.contains("memory budget"),
        "{err}"
    );
    let free = read()["triangles"].as_u64().unwrap();
    // 40 MiB: the film takes 4 MiB and the process 16 MiB; 320 bytes per triangle leaves
    // room for about 50 k.
    let o = run("40");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("by the memory budget (40 MiB"), "{err}");
    assert!(err.contains("set by SUBTRACE_MEMORY_BUDGET_MIB"), "{err}");
    let s = read();
    let triangles = s["triangles"].as_u64().unwrap();
    assert_eq!(s["memory_budget_bytes"].as_u64(), Some(40 << 20));
    assert!(
        triangles < free
            && triangles * ADAPTIVE_RENDER_BYTES_PER_TRIANGLE + 320 * 240 * 55 + PROCESS_BYTES
                <= 40 << 20,
        "{triangles} triangles within 40 MiB (unbounded: {free})"
    );
    assert!(out.exists(), "the image is still written");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn adaptive_renders_stopped_by_the_budget_peak_within_it() {
    // What the process really holds, not only what it plans: the butterfly knot with the
    // error criterion (culling, so the occlusion bounds too) and the bunny with the
    // paper's, each at 640×480 under a budget that stops its refinement. The knot under 80
    // MiB peaked at 85 MB before the process's own 16 MiB and the occlusion bounds were
    // planned; now 65 MB (and the bunny 146 MB of 315).
    let dir = scratch("peak");
    for (scene, mib, sets) in [
        ("knot", "80", &[][..]),
        ("bunny", "300", &["subdivision.criterion=paper"][..]),
    ] {
        let stats = dir.join(format!("{scene}.json"));
        let mut args = vec![
            "render".to_string(),
            root()
                .join(format!("data/scenes/{scene}.toml"))
                .to_string_lossy()
                .into_owned(),
            "-o".to_string(),
            dir.join(format!("{scene}.png"))
                .to_string_lossy()
                .into_owned(),
            "--stats".to_string(),
            stats.to_string_lossy().into_owned(),
        ];
        for set in ["output.width=640", "output.height=480"].iter().chain(sets) {
            args.extend(["--set".to_string(), (*set).to_string()]);
        }
        let o = Command::new(env!("CARGO_BIN_EXE_subtrace"))
            .env("SUBTRACE_MEMORY_BUDGET_MIB", mib)
            .args(&args)
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{scene}: {err}");
        assert!(err.contains("by the memory budget"), "{scene}: {err}");
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        let (peak, budget) = (
            s["peak_memory_bytes"].as_u64().unwrap(),
            s["memory_budget_bytes"].as_u64().unwrap(),
        );
        assert!(
            peak <= budget,
            "{scene}: peak {peak} bytes over the budget of {budget}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn culling_what_lies_behind_the_first_surface_changes_no_pixel() {
    // The bunny hides parts of itself behind its own front (its far ear and legs); with
    // visibility culling on (the default) and off, the images are the same to the byte and
    // the culled render has fewer triangles (measured at 960×540: 150 k against 164 k).
    let dir = scratch("occluded");
    let render = |cull: bool| {
        let sets = [
            "output.width=960".to_string(),
            "output.height=540".to_string(),
            format!("subdivision.cull_occluded={cull}"),
        ];
        let (png, s) = render_bunny(&dir, &cull.to_string(), &sets);
        (std::fs::read(&png).unwrap(), s)
    };
    let (culled, with) = render(true);
    let (full, without) = render(false);
    assert!(culled == full, "the images differ");
    assert_eq!(with["visibility"]["traced"], true, "{}", with["visibility"]);
    assert!(without["visibility"].is_null());
    // The refine time's two parts, within it.
    let part = |s: &serde_json::Value, k: &str| s["objects"][0][k].as_f64().unwrap();
    let (p, q) = (
        part(&with, "predicate_seconds"),
        part(&with, "split_seconds"),
    );
    let refine = with["times"]["refine"].as_f64().unwrap();
    assert!(
        p > 0.0 && q > 0.0 && p + q <= refine,
        "{p} + {q} of {refine}"
    );
    let triangles = |s: &serde_json::Value| s["triangles"].as_u64().unwrap();
    assert!(
        triangles(&with) * 20 < triangles(&without) * 19,
        "{} against {}",
        triangles(&with),
        triangles(&without)
    );
}

#[test]
fn a_frame_of_few_rays_a_triangle_is_traced_through_the_quick_tree() {
    // The bunny subdivided once (14 696 triangles) under its one light: a frame traces a
    // ray per pixel and a shadow ray each, so 80×60 (9 600 rays) is below two rays a
    // triangle and 160×120 (38 400) above.
    let dir = scratch("bvh-tree");
    let tree = |w: u32, h: u32| {
        let sets = [
            "subdivision.mode=\"uniform\"".to_string(),
            "subdivision.levels=1".to_string(),
            format!("output.width={w}"),
            format!("output.height={h}"),
        ];
        let (_, s) = render_bunny(&dir, &w.to_string(), &sets);
        assert_eq!(s["triangles"].as_u64(), Some(14_696));
        s["bvh_tree"].as_str().unwrap().to_string()
    };
    assert_eq!(tree(80, 60), "quick");
    assert_eq!(tree(160, 120), "frame");
    std::fs::remove_dir_all(&dir).ok();
}
