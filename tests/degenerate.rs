//! Degenerate input and views: needle, zero-area and nearly coincident geometry, sizes from
//! 1e-20 to 1e20, a camera inside the mesh, a camera looking away from everything, a 1×1
//! image. No panic; a sensible image or a clear error.

use std::path::{Path, PathBuf};
use std::process::Command;

fn render(mesh: &Path, camera: &str, size: (u32, u32), extra: &str) -> (i32, String, PathBuf) {
    let dir = std::env::temp_dir().join(format!(
        "subtrace-degenerate-{}-{}",
        std::process::id(),
        mesh.file_stem().unwrap().to_string_lossy()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let n = std::fs::read_dir(&dir).unwrap().count();
    let scene = dir.join(format!("s{n}.toml"));
    let out = dir.join(format!("s{n}.png"));
    std::fs::write(
        &scene,
        format!(
            "{camera}\n[subdivision]\nmax_level = 6\n{extra}\n[[objects]]\nmesh = {:?}\n[[lights]]\ntype = \"directional\"\ndirection = [-1, -1, -1]\n[output]\nwidth = {}\nheight = {}\n",
            mesh, size.0, size.1
        ),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_subtrace"))
        .args([
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

const FRONT: &str = "[camera]\neye = [0.3, 0.4, 4.0]\ntarget = [0.3, 0.2, 0.3]";

#[test]
fn degenerate_meshes_render_without_panicking() {
    for name in ["needle", "zero_area", "coincident"] {
        for scheme in ["loop", "butterfly"] {
            let (code, err, out) = render(
                &data(&format!("tests/data/degenerate/{name}.obj")),
                FRONT,
                (48, 32),
                &format!("scheme = \"{scheme}\""),
            );
            assert!(!err.contains("panicked"), "{name} {scheme}: {err}");
            assert_eq!(code, 0, "{name} {scheme}: {err}");
            assert!(out.exists());
        }
    }
}

#[test]
fn sizes_from_1e_minus_20_to_1e20_render_in_view() {
    for (name, d) in [("tiny", 1e-20f64), ("huge", 1e20f64)] {
        let camera = format!(
            "[camera]\neye = [{:e}, {:e}, {:e}]\ntarget = [0.0, 0.0, 0.0]",
            2.0 * d,
            1.5 * d,
            4.0 * d
        );
        let (code, err, _) = render(
            &data(&format!("tests/data/degenerate/{name}.obj")),
            &camera,
            (48, 32),
            "",
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert_eq!(code, 0, "{name}: {err}");
        assert!(
            err.contains("triangles") && !err.contains(" 0.00 per covered pixel"),
            "{name}: the object is seen: {err}"
        );
    }
}

#[test]
fn cameras_inside_looking_away_and_one_pixel_images() {
    let bunny = data("data/meshes/bunny.obj");
    // Inside the bunny.
    let (code, err, _) = render(
        &bunny,
        "[camera]\neye = [0.0, 4.0, 0.0]\ntarget = [0.0, 4.0, 5.0]",
        (48, 32),
        "",
    );
    assert_eq!(code, 0, "inside: {err}");
    // Looking away from everything: nothing is refined, the image is background.
    let (code, err, _) = render(
        &bunny,
        "[camera]\neye = [0.0, 4.0, 40.0]\ntarget = [0.0, 4.0, 80.0]",
        (48, 32),
        "",
    );
    assert_eq!(code, 0, "away: {err}");
    assert!(err.contains(" 3674 triangles"), "nothing refined: {err}");
    // A single pixel.
    let (code, err, out) = render(
        &bunny,
        "[camera]\neye = [0.0, 4.0, 30.0]\ntarget = [0.0, 4.0, 0.0]",
        (1, 1),
        "",
    );
    assert_eq!(code, 0, "1x1: {err}");
    assert!(out.exists());
}
