//! One render job: a scene's meshes loaded, built, subdivided for its camera (adaptive or
//! uniform), traced, with the statistics of every phase. The CLI and xtask both run this.

use std::time::Instant;

use anyhow::{Context, anyhow};
use glam::{DMat3, DVec3};
use serde::Serialize;
use subtrace_mesh::{BuildOptions, HalfEdgeMesh};
use subtrace_render::{
    Camera, Film, Light, Material, Projection, RenderMesh, Scene as TracedScene, World,
};
use subtrace_subdiv::{
    AdaptiveOptions, AdaptiveRefiner, Creases, IterationStats, Scheme, Tessellation, refine_uniform,
};

use crate::exit::CliError;
use crate::memory::{default_budget_bytes, uniform_render_estimate_bytes};
use crate::scene::Scene;

/// Seconds spent in each phase.
#[derive(Clone, Debug, Default, Serialize)]
pub struct PhaseTimes {
    /// Reading mesh files.
    pub load: f64,
    /// Building half-edge meshes.
    pub half_edge_build: f64,
    /// Refinement (adaptive passes, or uniform subdivision).
    pub refine: f64,
    /// Tessellation.
    pub tessellate: f64,
    /// Building the BVH.
    pub bvh: f64,
    /// Tracing.
    pub trace: f64,
    /// Writing images (filled by the caller).
    pub write: f64,
}

impl PhaseTimes {
    /// The phases' short names, in the order of [`PhaseTimes::seconds`].
    pub const NAMES: [&'static str; 7] = [
        "load",
        "build",
        "refine",
        "tessellate",
        "bvh",
        "trace",
        "write",
    ];

    /// Seconds per phase, in the order of [`PhaseTimes::NAMES`].
    pub fn seconds(&self) -> [f64; 7] {
        [
            self.load,
            self.half_edge_build,
            self.refine,
            self.tessellate,
            self.bvh,
            self.trace,
            self.write,
        ]
    }

    /// All phases.
    pub fn total(&self) -> f64 {
        self.seconds().iter().sum()
    }

    /// The phases that make the image from a built mesh: refine, tessellate, BVH, trace.
    pub fn render(&self) -> f64 {
        self.refine + self.tessellate + self.bvh + self.trace
    }
}

/// Per object.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectStats {
    /// The mesh file.
    pub mesh: String,
    /// Base triangles.
    pub base_triangles: usize,
    /// The refiner's passes (adaptive).
    pub iterations: Vec<IterationStats>,
    /// Why adaptive refinement stopped.
    pub stop: Option<String>,
    /// Output triangles.
    pub triangles: usize,
    /// Deepest level.
    pub deepest_level: u8,
    /// `4^k · n0` at that level.
    pub uniform_triangles_at_deepest: u128,
    /// Bytes of the hierarchy (adaptive).
    pub hierarchy_bytes: usize,
}

/// What `--stats` writes.
#[derive(Clone, Debug, Serialize)]
pub struct RenderStats {
    /// The scene file.
    pub scene: String,
    /// `adaptive` or `uniform`.
    pub mode: String,
    /// `loop` or `butterfly`.
    pub scheme: String,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// Per object.
    pub objects: Vec<ObjectStats>,
    /// Output triangles of all objects.
    pub triangles: usize,
    /// The deepest level of any object.
    pub deepest_level: u8,
    /// Pixels whose first sample hits a surface.
    pub covered_pixels: usize,
    /// Triangles per covered pixel.
    pub triangles_per_covered_pixel: f64,
    /// Seconds per phase.
    pub times: PhaseTimes,
    /// Peak resident memory of the process in bytes (Linux `VmHWM`), if known.
    pub peak_memory_bytes: Option<u64>,
}

impl RenderStats {
    /// The one-line summary printed after every render.
    pub fn summary(&self) -> String {
        let t = &self.times;
        format!(
            "{}: {} {} {}×{}: {} triangles (deepest level {}), {:.2} per covered pixel; load {:.2} s, build {:.2} s, refine {:.2} s, tessellate {:.2} s, bvh {:.2} s, trace {:.2} s, write {:.2} s; peak {:.0} MB",
            self.scene,
            self.mode,
            self.scheme,
            self.width,
            self.height,
            self.triangles,
            self.deepest_level,
            self.triangles_per_covered_pixel,
            t.load,
            t.half_edge_build,
            t.refine,
            t.tessellate,
            t.bvh,
            t.trace,
            t.write,
            self.peak_memory_bytes.unwrap_or(0) as f64 / 1e6
        )
    }
}

/// The peak resident set of this process, from `/proc/self/status`.
pub fn peak_memory_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace()
        .nth(1)?
        .parse::<u64>()
        .ok()
        .map(|kb| kb * 1024)
}

/// Resets the peak resident set ([`peak_memory_bytes`]) to the current one, so that the
/// next job's peak is its own when several run in one process (Linux: writing `5` to
/// `/proc/self/clear_refs`). Returns whether the kernel accepted it.
pub fn reset_peak_memory() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The camera of a scene.
///
/// # Errors
///
/// A bad-input error if the camera cannot be made.
pub fn camera_of(scene: &Scene) -> Result<Camera, CliError> {
    let c = &scene.config.camera;
    let o = &scene.config.output;
    let projection = match c.projection.as_str() {
        "orthographic" => Projection::Orthographic { height: c.height },
        _ => Projection::Pinhole {
            fov_y_deg: c.fov_deg,
        },
    };
    let mut camera = Camera::new(
        DVec3::from(c.eye),
        DVec3::from(c.target),
        DVec3::from(c.up),
        projection,
        o.width as u32,
        o.height as u32,
    )
    .map_err(|e| CliError::bad_input(anyhow!("{}: camera: {e}", scene.locate("eye", 0))))?;
    camera.samples = o.samples as u32;
    camera.seed = o.seed;
    camera.tolerance = scene.config.subdivision.pixel_tolerance;
    Ok(camera)
}

fn transform(o: &crate::scene::ObjectConfig) -> impl Fn(DVec3) -> DVec3 {
    let [rx, ry, rz] = o.rotate_deg.map(f64::to_radians);
    let m = DMat3::from_rotation_z(rz)
        * DMat3::from_rotation_y(ry)
        * DMat3::from_rotation_x(rx)
        * DMat3::from_diagonal(DVec3::from(o.scale));
    let t = DVec3::from(o.translate);
    move |p| m * p + t
}

/// The result of a job.
#[derive(Debug)]
pub struct Rendered {
    /// The image and its layers.
    pub film: Film,
    /// The statistics (write time still zero).
    pub stats: RenderStats,
    /// The tessellations of the subdivided objects (for `--save-tessellation`).
    pub tessellations: Vec<Tessellation>,
}

/// Runs a scene.
///
/// # Errors
///
/// Bad input (meshes, camera, a uniform level over the memory budget) or failures.
pub fn run(scene: &Scene) -> Result<Rendered, CliError> {
    let cfg = &scene.config;
    let camera = camera_of(scene)?;
    let scheme_of = |name: &str| {
        if name == "butterfly" {
            Scheme::Butterfly
        } else {
            Scheme::Loop
        }
    };
    let mut times = PhaseTimes::default();
    let mut world = World {
        ambient: cfg.environment.ambient,
        background: cfg.environment.background,
        max_depth: cfg.environment.max_depth,
        materials: Vec::new(),
        ..World::default()
    };
    for l in &cfg.lights {
        world.lights.push(match l.kind.as_str() {
            "point" => Light::Point {
                position: DVec3::from(l.position.expect("validated")),
                color: l.color,
                intensity: l.intensity,
            },
            _ => Light::Directional {
                direction: DVec3::from(l.direction.expect("validated")),
                color: l.color,
                intensity: l.intensity,
            },
        });
    }
    let mut objects = Vec::new();
    let mut tessellations = Vec::new();
    let mut planned = 0u64;
    for (i, o) in cfg.objects.iter().enumerate() {
        let path = scene.resolve(&o.mesh);
        let context = |e: anyhow::Error| {
            CliError::bad_input(e.context(format!(
                "{}: object {} (mesh = {:?})",
                scene.locate("mesh", i),
                i + 1,
                o.mesh
            )))
        };
        let t0 = Instant::now();
        let soup = subtrace_mesh::io::read_mesh(&path).map_err(|e| context(e.into()))?;
        times.load += t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let (mut mesh, _report): (HalfEdgeMesh, _) = soup
            .build(&BuildOptions::default())
            .map_err(|e| context(anyhow!("{}: {e}", path.display())))?;
        let f = transform(o);
        mesh.set_positions(mesh.positions().iter().map(|&p| f(p)).collect());
        times.half_edge_build += t1.elapsed().as_secs_f64();
        let m = &o.material;
        world.materials.push(Material {
            diffuse: m.diffuse,
            specular: m.specular,
            shininess: m.shininess,
            mirror: m.mirror.clamp(0.0, 1.0),
        });
        let material = world.materials.len() - 1;
        if !o.subdivide {
            let tris: Vec<[u32; 3]> = mesh.triangles().collect();
            world
                .meshes
                .push(RenderMesh::plain(mesh.positions(), &tris, material));
            objects.push(ObjectStats {
                mesh: o.mesh.display().to_string(),
                base_triangles: tris.len(),
                iterations: Vec::new(),
                stop: None,
                triangles: tris.len(),
                deepest_level: 0,
                uniform_triangles_at_deepest: tris.len() as u128,
                hierarchy_bytes: 0,
            });
            continue;
        }
        let scheme = scheme_of(o.scheme.as_deref().unwrap_or(&cfg.subdivision.scheme));
        let creases = match cfg.subdivision.crease_angle_deg {
            Some(a) => Creases::by_dihedral_angle(&mesh, a),
            None => Creases::none(),
        };
        let t2 = Instant::now();
        let (tess, stats) = if cfg.subdivision.mode == "uniform" {
            let levels = cfg.subdivision.levels;
            // Every object's uniform render counts against one budget.
            planned =
                planned.saturating_add(uniform_render_estimate_bytes(mesh.num_faces(), levels));
            let budget = default_budget_bytes();
            if planned > budget {
                return Err(CliError::bad_input(anyhow!(
                    "{}: rendering {} triangles uniformly subdivided to level {levels} needs about {:.1} GiB; the budget is {:.1} GiB (a quarter of this machine's memory)",
                    scene.locate("levels", 0),
                    mesh.num_faces(),
                    planned as f64 / f64::from(1u32 << 30),
                    budget as f64 / f64::from(1u32 << 30)
                )));
            }
            let s = refine_uniform(&mesh, scheme, levels as usize, &creases);
            times.refine += t2.elapsed().as_secs_f64();
            let t3 = Instant::now();
            let fine = &s.finest().mesh;
            let tess = Tessellation {
                positions: s.limit_positions(),
                normals: s.normals(),
                triangles: fine.triangles().collect(),
                levels: vec![levels as u8; fine.num_faces()],
                base: (0..fine.num_faces() as u32)
                    .map(|f| f >> (2 * levels))
                    .collect(),
            };
            times.tessellate += t3.elapsed().as_secs_f64();
            let n = tess.triangles.len();
            (
                tess,
                ObjectStats {
                    mesh: o.mesh.display().to_string(),
                    base_triangles: mesh.num_faces(),
                    iterations: Vec::new(),
                    stop: None,
                    triangles: n,
                    deepest_level: levels as u8,
                    uniform_triangles_at_deepest: n as u128,
                    hierarchy_bytes: 0,
                },
            )
        } else {
            let options = AdaptiveOptions {
                max_level: cfg.subdivision.max_level,
                max_triangles: cfg.subdivision.max_triangles,
                cull_back_facing: cfg.subdivision.cull_back_facing,
            };
            let mut r = AdaptiveRefiner::new(&mesh, scheme, &creases, options);
            let st = r.refine(&&camera);
            times.refine += t2.elapsed().as_secs_f64();
            let t3 = Instant::now();
            let tess = r.tessellate();
            times.tessellate += t3.elapsed().as_secs_f64();
            if st.stop != subtrace_subdiv::StopReason::Converged {
                eprintln!(
                    "warning: {}: object {}: refinement stopped by {:?} (see subdivision.max_level / max_triangles)",
                    scene.path.display(),
                    i + 1,
                    st.stop
                );
            }
            let n = tess.triangles.len();
            (
                tess,
                ObjectStats {
                    mesh: o.mesh.display().to_string(),
                    base_triangles: st.base_triangles,
                    uniform_triangles_at_deepest: st.uniform_triangles_at_deepest(),
                    iterations: st.iterations,
                    stop: Some(format!("{:?}", st.stop)),
                    triangles: n,
                    deepest_level: st.deepest_level,
                    hierarchy_bytes: st.bytes,
                },
            )
        };
        world
            .meshes
            .push(RenderMesh::from_tessellation(&tess, material));
        tessellations.push(tess);
        objects.push(stats);
    }
    let t4 = Instant::now();
    let traced = TracedScene::new(world);
    times.bvh = t4.elapsed().as_secs_f64();
    let t5 = Instant::now();
    let film = traced.render(&camera);
    times.trace = t5.elapsed().as_secs_f64();
    let covered = film.pixels.iter().filter(|p| p.mesh.is_some()).count();
    let triangles: usize = objects.iter().map(|o| o.triangles).sum();
    let stats = RenderStats {
        scene: scene.path.display().to_string(),
        mode: cfg.subdivision.mode.clone(),
        scheme: cfg.subdivision.scheme.clone(),
        width: camera.width,
        height: camera.height,
        deepest_level: objects.iter().map(|o| o.deepest_level).max().unwrap_or(0),
        objects,
        triangles,
        covered_pixels: covered,
        triangles_per_covered_pixel: if covered > 0 {
            triangles as f64 / covered as f64
        } else {
            0.0
        },
        times,
        peak_memory_bytes: peak_memory_bytes(),
    };
    Ok(Rendered {
        film,
        stats,
        tessellations,
    })
}

/// Writes the film: `path` gets the beauty image (PNG) or every layer (EXR); each extra
/// PNG layer goes beside it as `STEM.LAYER.png`. Returns the files written.
///
/// # Errors
///
/// A failure writing.
pub fn write_outputs(
    film: &Film,
    path: &std::path::Path,
    layers: &[subtrace_render::Layer],
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let mut written = Vec::new();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    crate::output::write_atomically(path, |tmp| match ext.as_deref() {
        Some("exr") => film.write_exr(tmp).map_err(|e| anyhow!(e)),
        _ => film
            .write_png(tmp, subtrace_render::Layer::Beauty)
            .map_err(|e| anyhow!(e)),
    })
    .with_context(|| format!("{}: cannot write the image", path.display()))?;
    written.push(path.to_path_buf());
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    for &layer in layers {
        if layer == subtrace_render::Layer::Beauty && ext.as_deref() != Some("exr") {
            continue;
        }
        let p = path.with_file_name(format!("{stem}.{}.png", layer.name()));
        crate::output::write_atomically(&p, |tmp| {
            film.write_png(tmp, layer).map_err(|e| anyhow!(e))
        })?;
        written.push(p);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_sums_count_each_phase_once() {
        let t = PhaseTimes {
            load: 1.0,
            half_edge_build: 2.0,
            refine: 4.0,
            tessellate: 8.0,
            bvh: 16.0,
            trace: 32.0,
            write: 64.0,
        };
        assert_eq!(t.seconds(), [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0]);
        assert_eq!(t.total(), 127.0);
        assert_eq!(t.render(), 60.0);
        assert_eq!(PhaseTimes::NAMES[1], "build");
    }
}
