//! Rendered images against what geometry predicts: coverage of a sphere, the area of a
//! shadow, a stored reference image; and output formats, determinism.

mod common;

use glam::DVec3;
use subtrace_render::film::PixelValues;
use subtrace_render::{Camera, Film, Layer, Light, Projection, RenderMesh, TracedWorld, World};

#[test]
fn a_sphere_at_a_known_distance_covers_the_predicted_pixels() {
    // A fine icosphere (radius 1, chord error ~1e-4) at distance 5, on the optical axis.
    let s = subtrace_fixtures::icosphere(5);
    let p: Vec<DVec3> = s.positions.iter().map(|&q| DVec3::from_array(q)).collect();
    let world = World {
        meshes: vec![RenderMesh::plain(&p, &s.triangles, 0)],
        ..World::default()
    };
    let scene = TracedWorld::new(world);
    let (d, fov, size) = (5.0f64, 40.0f64, 400u32);
    let camera = Camera::new(
        DVec3::new(0.0, 0.0, d),
        DVec3::ZERO,
        DVec3::Y,
        Projection::Pinhole { fov_y_deg: fov },
        size,
        size,
    )
    .unwrap();
    let film = scene.render(&camera);
    let covered = film.pixels.iter().filter(|p| p.mesh.is_some()).count() as f64;
    // The silhouette is a circle of angular radius asin(r/d).
    let radius_px =
        f64::from(size) / 2.0 * (1.0f64 / d).asin().tan() / (fov.to_radians() / 2.0).tan();
    let predicted = std::f64::consts::PI * radius_px * radius_px;
    eprintln!("sphere: {covered} pixels covered, {predicted:.1} predicted");
    assert!(
        (covered / predicted - 1.0).abs() < 0.005,
        "{covered} pixels, predicted {predicted:.0}"
    );
}

#[test]
fn a_cube_over_a_plane_casts_a_shadow_of_the_expected_area() {
    // Light travelling along (1, -1, 0): the cube [-1,1] x [1,3] x [-1,1] shadows x in [0, 4],
    // z in [-1, 1] of the floor; seen from straight above, x in [1, 4] of it is not hidden
    // by the cube: 3 × 2 = 6 square units.
    let world = World {
        meshes: vec![common::floor(6.0, 0.0, 0), common::cube(2.0, 0)],
        lights: vec![Light::Directional {
            direction: DVec3::new(1.0, -1.0, 0.0),
            color: [1.0; 3],
            intensity: 3.0,
        }],
        ambient: [0.05; 3],
        ..World::default()
    };
    let scene = TracedWorld::new(world);
    let (view, px) = (12.0, 240u32);
    let camera = Camera::new(
        DVec3::new(0.0, 10.0, 0.0),
        DVec3::ZERO,
        DVec3::Z,
        Projection::Orthographic { height: view },
        px,
        px,
    )
    .unwrap();
    let film = scene.render(&camera);
    let lit = |p: &PixelValues| p.beauty[0] > 0.2;
    let shadowed = film
        .pixels
        .iter()
        .filter(|p| p.mesh == Some(0) && !lit(p))
        .count() as f64;
    let pixel_area = (view / f64::from(px)).powi(2);
    let area = shadowed * pixel_area;
    eprintln!("shadow: {shadowed} pixels = {area:.4} square units (6 expected)");
    assert!((area - 6.0).abs() < 0.06 * 6.0 / 2.0, "shadow area {area}");
    // The rest of the floor is lit.
    assert!(
        film.pixels
            .iter()
            .filter(|p| p.mesh == Some(0) && lit(p))
            .count()
            > 10_000
    );
}

fn load_png(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let img = image::open(path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (make it with `cargo run -p subtrace-render --example render_reference`)",
                path.display()
            )
        })
        .to_rgb8();
    (img.width(), img.height(), img.into_raw())
}

#[test]
fn the_blob_scene_matches_its_reference_image() {
    // Tolerance: the mean channel difference below 0.5/255 and no more than 0.5 % of the
    // channels off by more than 2/255 (rounding at shading-normal and shadow edges).
    let (world, camera) = common::blob_scene(96, 72);
    let film = TracedWorld::new(world).render(&camera);
    let got = film.rgb8(Layer::Beauty);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/blob.ref.png");
    let (w, h, want) = load_png(&path);
    assert_eq!((w, h), (96, 72));
    let diffs: Vec<i32> = got
        .iter()
        .zip(&want)
        .map(|(&a, &b)| (i32::from(a) - i32::from(b)).abs())
        .collect();
    let mean = diffs.iter().sum::<i32>() as f64 / diffs.len() as f64;
    let off = diffs.iter().filter(|&&d| d > 2).count() as f64 / diffs.len() as f64;
    eprintln!(
        "reference: mean difference {mean}, {:.3}% of channels off by more than 2",
        100.0 * off
    );
    assert!(
        mean < 0.5 && off <= 0.005,
        "mean {mean}, {:.2}% off",
        100.0 * off
    );
}

#[test]
fn images_do_not_depend_on_the_thread_count_and_write_as_png_and_exr() {
    let (world, mut camera) = common::blob_scene(48, 36);
    camera.samples = 2;
    let scene = TracedWorld::new(world);
    let render = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| scene.render(&camera))
    };
    let (a, b): (Film, Film) = (render(1), render(2));
    assert_eq!(a, b);
    let dir = std::env::temp_dir().join(format!("subtrace-film-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for layer in Layer::ALL {
        let path = dir.join(format!("{}.png", layer.name()));
        a.write_png(&path, layer).unwrap();
        let (w, h, rgb) = load_png(&path);
        assert_eq!((w, h), (48, 36));
        assert_eq!(rgb, a.rgb8(layer), "{layer:?} round trip");
    }
    let exr = dir.join("all.exr");
    a.write_exr(&exr).unwrap();
    let bytes = std::fs::read(&exr).unwrap();
    assert_eq!(&bytes[..4], &[0x76, 0x2f, 0x31, 0x01], "EXR magic");
    let text = String::from_utf8_lossy(&bytes[..2000]);
    assert!(text.contains("normal.X") && text.contains("level") && text.contains("depth"));
    // The level layer shows the blob's levels, coarser lighter.
    assert!(a.max_level() >= 2);
    std::fs::remove_dir_all(&dir).ok();
}
