//! One render job, in four steps: load the scene's meshes, plan each object (plain,
//! uniform or adaptive subdivision, within the memory budget), subdivide and tessellate it,
//! and trace the frame, with the statistics of every phase. The CLI and xtask both run this.

use std::time::Instant;

use anyhow::{Context, anyhow};
use glam::{DMat3, DVec3};
use subtrace_mesh::{BuildOptions, HalfEdgeMesh};
use subtrace_render::{
    Camera, Change, DepthBounds, Film, OccludedView, Occluder, Projection, RenderMesh, TracedWorld,
    World,
};
use subtrace_subdiv::{
    AdaptiveRefiner, Creases, Enclosure, Scheme, StopReason, Tessellation, View, refine_uniform,
};

use crate::exit::CliError;
use crate::memory::{
    ADAPTIVE_RENDER_BYTES_PER_TRIANGLE, OCCLUSION_BYTES_PER_PIXEL, PROCESS_BYTES,
    UNIFORM_RENDER_BYTES_PER_TRIANGLE, adaptive_leaves_within, budget_origin, default_budget_bytes,
    size_text, uniform_render_estimate_bytes,
};
use crate::mesh_input::load_mesh;
use crate::progress::Progress;
use crate::scene::{Mode, ObjectConfig, ProjectionKind, Scene};
use crate::stats::{ObjectStats, PhaseTimes, RenderStats, VisibilityStats, peak_memory_bytes};

/// The camera of a scene.
///
/// # Errors
///
/// A bad-input error if the camera cannot be made.
pub fn camera_of(scene: &Scene) -> Result<Camera, CliError> {
    let c = &scene.config.camera;
    let o = &scene.config.output;
    let projection = match c.projection {
        ProjectionKind::Orthographic => Projection::Orthographic {
            height: *c.height.get_ref(),
        },
        ProjectionKind::Pinhole => Projection::Pinhole {
            fov_y_deg: *c.fov_deg.get_ref(),
        },
    };
    let (width, height) = o.size();
    let mut camera = Camera::new(
        DVec3::from(*c.eye.get_ref()),
        DVec3::from(c.target),
        DVec3::from(c.up),
        projection,
        width,
        height,
    )
    .map_err(|e| CliError::bad_input(anyhow!("{}: camera: {e}", scene.at(c.eye.span()))))?;
    camera.samples = *o.samples.get_ref() as u32;
    camera.seed = o.seed;
    camera.tolerance = *scene.config.subdivision.pixel_tolerance.get_ref();
    Ok(camera)
}

fn transform(o: &ObjectConfig) -> impl Fn(DVec3) -> DVec3 {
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
    /// The tessellations of the subdivided objects, if the run was asked to keep them (for
    /// `--save-tessellation`).
    pub tessellations: Vec<Tessellation>,
}

/// How one object becomes triangles.
#[derive(Clone, Debug, PartialEq)]
pub enum Plan {
    /// Its triangles as they are, flat shaded.
    Plain,
    /// Uniform subdivision to `levels`.
    Uniform {
        /// The scheme.
        scheme: Scheme,
        /// Levels.
        levels: u32,
    },
    /// Adaptive subdivision for the camera.
    Adaptive {
        /// The scheme.
        scheme: Scheme,
    },
}

impl Plan {
    /// The plan of object `o` of `scene`.
    pub fn of(scene: &Scene, o: &ObjectConfig) -> Self {
        let s = &scene.config.subdivision;
        let scheme = o.scheme.unwrap_or(s.scheme);
        match (o.subdivide, s.mode) {
            (false, _) => Plan::Plain,
            (true, Mode::Uniform) => Plan::Uniform {
                scheme,
                levels: *s.levels.get_ref(),
            },
            (true, Mode::Adaptive) => Plan::Adaptive { scheme },
        }
    }
}

/// Step 1: every object's mesh, read, built and placed in the world.
///
/// # Errors
///
/// A bad-input error naming the object's line in the scene, then the mesh's own message.
pub fn load(scene: &Scene, times: &mut PhaseTimes) -> Result<Vec<HalfEdgeMesh>, CliError> {
    let mut meshes = Vec::with_capacity(scene.config.objects.len());
    for (i, o) in scene.config.objects.iter().enumerate() {
        let path = scene.resolve(o.mesh.get_ref());
        let loaded = load_mesh(&path, &BuildOptions::default()).map_err(|e| CliError {
            error: e.error.context(format!(
                "{}: object {} (mesh = {:?})",
                scene.at(o.mesh.span()),
                i + 1,
                o.mesh.get_ref()
            )),
            ..e
        })?;
        times.load += loaded.read_seconds;
        let t = Instant::now();
        let mut mesh = loaded.mesh;
        let f = transform(o);
        mesh.set_positions(mesh.positions().iter().map(|&p| f(p)).collect());
        times.half_edge_build += loaded.build_seconds + t.elapsed().as_secs_f64();
        meshes.push(mesh);
    }
    Ok(meshes)
}

/// The memory a render may use, and what it has planned so far.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Budget {
    /// The budget in bytes (a quarter of the machine's memory).
    pub bytes: u64,
    /// Bytes planned: the film, the process itself ([`PROCESS_BYTES`]), the occlusion
    /// bounds where refinement culls, every uniform render, the adaptive ones made so far.
    pub planned: u64,
}

impl Budget {
    /// What is left, in bytes.
    pub fn left(&self) -> u64 {
        self.bytes.saturating_sub(self.planned)
    }
}

/// Step 2: the plans, checked against the memory budget before anything is subdivided:
/// the film, then every object's uniform render, count against one budget; adaptive objects
/// share what is left (see [`subdivide_scene`]).
///
/// # Errors
///
/// A bad-input error naming the output size or `subdivision.levels` when the film or the
/// uniform renders would not fit.
pub fn plan(scene: &Scene, meshes: &[HalfEdgeMesh]) -> Result<(Vec<Plan>, Budget), CliError> {
    let bytes = default_budget_bytes();
    let o = &scene.config.output;
    let (w, h) = o.size();
    let film = Film::bytes_for(w, h);
    if film.saturating_add(PROCESS_BYTES) > bytes {
        return Err(CliError::bad_input(anyhow!(
            "{}: a {w}×{h} image needs about {} of film ({} bytes per pixel); the budget is {} ({}), less {} MiB for the process itself",
            scene.at(o.width.span()),
            size_text(film),
            film / (u64::from(w) * u64::from(h)),
            size_text(bytes),
            budget_origin(),
            PROCESS_BYTES >> 20
        )));
    }
    let plans: Vec<Plan> = scene
        .config
        .objects
        .iter()
        .map(|o| Plan::of(scene, o))
        .collect();
    // The process and, where refinement culls, the occlusion bounds come with the film.
    let culls = scene.config.subdivision.cull_occluded(has_mirrors(scene))
        && plans.iter().any(|p| matches!(p, Plan::Adaptive { .. }));
    let pixels = u64::from(w) * u64::from(h);
    let mut planned = film
        + PROCESS_BYTES
        + if culls {
            pixels * OCCLUSION_BYTES_PER_PIXEL
        } else {
            0
        };
    for (plan, mesh) in plans.iter().zip(meshes) {
        if let Plan::Uniform { levels, .. } = *plan {
            planned =
                planned.saturating_add(uniform_render_estimate_bytes(mesh.num_faces(), levels));
            if planned > bytes {
                return Err(CliError::bad_input(anyhow!(
                    "{}: rendering {} triangles uniformly subdivided to level {levels} needs about {} with the film (about {UNIFORM_RENDER_BYTES_PER_TRIANGLE} bytes per output triangle); the budget is {} ({})",
                    scene.at(scene.config.subdivision.levels.span()),
                    mesh.num_faces(),
                    size_text(planned),
                    size_text(bytes),
                    budget_origin()
                )));
            }
        }
    }
    Ok((plans, Budget { bytes, planned }))
}

/// Step 3: one object's triangles by its plan, with its statistics. An adaptive object
/// refines within what is left of `budget` (and within `subdivision.max_triangles`), and
/// counts its triangles against it.
#[allow(clippy::too_many_arguments)]
fn subdivide(
    scene: &Scene,
    index: usize,
    mesh: &HalfEdgeMesh,
    plan: &Plan,
    camera: &Camera,
    budget: &mut Budget,
    times: &mut PhaseTimes,
    progress: &Progress,
) -> (Tessellation, ObjectStats) {
    let o = &scene.config.objects[index];
    let name = o.mesh.get_ref().display().to_string();
    let creases = creases_of(scene, mesh);
    let count = scene.config.objects.len();
    let what = format!("object {}/{count} ({name})", index + 1);
    let t0 = Instant::now();
    let (tess, stats) = match *plan {
        Plan::Plain => {
            let tess = Tessellation {
                positions: mesh.positions().to_vec(),
                triangles: mesh.triangles().collect(),
                levels: vec![0; mesh.num_faces()],
                base: (0..mesh.num_faces() as u32).collect(),
                ..Tessellation::default()
            };
            let n = tess.triangles.len();
            let stats = ObjectStats {
                mesh: name,
                base_triangles: n,
                iterations: Vec::new(),
                stop: None,
                triangles: n,
                deepest_level: 0,
                uniform_triangles_at_deepest: n as u128,
                hierarchy_bytes: 0,
                predicate_seconds: 0.0,
                split_seconds: 0.0,
            };
            return (tess, stats);
        }
        Plan::Uniform { scheme, levels } => {
            let phase = progress.phase(format!("refine {what}: uniform to level {levels}"));
            let s = refine_uniform(mesh, scheme, levels as usize, &creases);
            times.refine += t0.elapsed().as_secs_f64();
            phase.set_message(format!("tessellate {what}"));
            let t1 = Instant::now();
            let tess = s.tessellation();
            times.tessellate += t1.elapsed().as_secs_f64();
            let n = tess.triangles.len();
            let stats = ObjectStats {
                mesh: name,
                base_triangles: mesh.num_faces(),
                iterations: Vec::new(),
                stop: None,
                triangles: n,
                deepest_level: levels as u8,
                uniform_triangles_at_deepest: n as u128,
                hierarchy_bytes: 0,
                predicate_seconds: 0.0,
                split_seconds: 0.0,
            };
            (tess, stats)
        }
        Plan::Adaptive { scheme } => {
            let mut refining = start_adaptive(scene, index, mesh, scheme, &creases, budget);
            refining.refine(&camera, usize::MAX, progress);
            times.refine += t0.elapsed().as_secs_f64();
            refining.finish(scene, budget, times, progress)
        }
    };
    (tess, stats)
}

/// Passes each adaptive object runs before the frame is traced for visibility culling.
const PASSES_BEFORE_VISIBILITY: usize = 3;

/// Whether the scene's adaptive objects cull what lies behind the first surface
/// (`subdivision.cull_occluded`), for a pinhole camera.
fn culls_occluded(scene: &Scene, camera: &Camera) -> bool {
    scene.config.subdivision.cull_occluded(has_mirrors(scene))
        && matches!(camera.projection(), Projection::Pinhole { .. })
}

/// Whether some object of the scene has a mirror material.
fn has_mirrors(scene: &Scene) -> bool {
    scene.config.objects.iter().any(|o| o.material.mirror > 0.0)
}

/// The creases of an object's mesh, as the scene asks.
fn creases_of(scene: &Scene, mesh: &HalfEdgeMesh) -> Creases {
    match &scene.config.subdivision.crease_angle_deg {
        Some(a) => Creases::by_dihedral_angle(mesh, *a.get_ref()),
        None => Creases::none(),
    }
}

/// The occlusion bounds of the frame's rays against every object as it is: the finished
/// ones as final, the ones still refining with their leaves' volumes (closed meshes).
fn depth_bounds(
    camera: &Camera,
    done: &[Option<(Tessellation, ObjectStats)>],
    refining: &[Refining],
) -> Option<DepthBounds> {
    // Per object still refining: its leaves now and, unless refinement has ended (then
    // its triangles are final), whether their volumes hold what it can become (closed;
    // only then are the volumes made).
    let current: Vec<(Enclosure, Option<bool>)> = refining
        .iter()
        .map(|r| {
            let change = (!r.refiner.has_ended()).then_some(r.closed);
            let enclosure = if change == Some(true) {
                r.refiner.enclosure()
            } else {
                Enclosure {
                    tessellation: r.refiner.tessellate(),
                    ..Enclosure::default()
                }
            };
            (enclosure, change)
        })
        .collect();
    let mut occluders: Vec<Occluder> = done
        .iter()
        .flatten()
        .map(|(t, _)| Occluder {
            positions: &t.positions,
            triangles: &t.triangles,
            change: Change::Final,
        })
        .collect();
    occluders.extend(current.iter().map(|(e, closed)| Occluder {
        positions: &e.tessellation.positions,
        triangles: &e.tessellation.triangles,
        change: match closed {
            None => Change::Final,
            Some(false) => Change::Open,
            Some(true) => Change::Within {
                volumes: &e.volumes,
                volume_of: &e.volume_of,
            },
        },
    }));
    DepthBounds::new(camera, &occluders)
}

/// An adaptive object being refined, possibly in two parts: passes with the camera alone,
/// then passes whose rays know how far they can see (visibility culling).
struct Refining {
    index: usize,
    name: String,
    what: String,
    refiner: AdaptiveRefiner,
    /// Whether the memory budget, rather than `subdivision.max_triangles`, caps the leaves.
    by_budget: bool,
    /// `subdivision.max_triangles`.
    max_triangles: usize,
    closed: bool,
    passes: usize,
}

/// Makes the refiner of adaptive object `index` within what is left of `budget`.
fn start_adaptive(
    scene: &Scene,
    index: usize,
    mesh: &HalfEdgeMesh,
    scheme: Scheme,
    creases: &Creases,
    budget: &Budget,
) -> Refining {
    let o = &scene.config.objects[index];
    let name = o.mesh.get_ref().display().to_string();
    let count = scene.config.objects.len();
    let what = format!("object {}/{count} ({name})", index + 1);
    let options =
        scene
            .config
            .subdivision
            .adaptive_options(scheme, &scene.lights(), has_mirrors(scene));
    let mut r = Refining {
        index,
        name,
        what,
        max_triangles: options.max_triangles,
        refiner: AdaptiveRefiner::new(mesh, scheme, creases, options),
        by_budget: false,
        closed: mesh.is_closed(),
        passes: 0,
    };
    r.limit_to(budget);
    r
}

impl Refining {
    /// Limits the leaves to what is left of `budget` (and to `subdivision.max_triangles`).
    fn limit_to(&mut self, budget: &Budget) {
        let affordable = adaptive_leaves_within(budget.left());
        self.by_budget = affordable < self.max_triangles;
        self.refiner
            .set_max_triangles(self.max_triangles.min(affordable));
    }

    /// Runs at most `passes` passes for `view`.
    fn refine<V: View>(&mut self, view: &V, passes: usize, progress: &Progress) {
        let phase = progress.phase(format!("refine {}", self.what));
        let (what, pass) = (&self.what, &mut self.passes);
        self.refiner.refine_passes(view, passes, |_, leaves| {
            *pass += 1;
            phase.set_message(format!("refine {what}: {pass} passes, {leaves} leaves"));
        });
    }

    /// Tessellates the leaves, counts them against `budget` and warns if a budget stopped
    /// refinement.
    fn finish(
        self,
        scene: &Scene,
        budget: &mut Budget,
        times: &mut PhaseTimes,
        progress: &Progress,
    ) -> (Tessellation, ObjectStats) {
        let st = self.refiner.stats();
        let phase = progress.phase(format!("tessellate {}: {} leaves", self.what, st.leaves));
        let t1 = Instant::now();
        let tess = self.refiner.into_tessellation();
        times.tessellate += t1.elapsed().as_secs_f64();
        drop(phase);
        budget.planned = budget.planned.saturating_add(
            (tess.triangles.len() as u64).saturating_mul(ADAPTIVE_RENDER_BYTES_PER_TRIANGLE),
        );
        match st.stop {
            StopReason::Converged => {}
            StopReason::MaxTriangles if self.by_budget => eprintln!(
                "warning: {}: object {}: refinement stopped at {} leaves by the memory budget ({}, {}; at about {ADAPTIVE_RENDER_BYTES_PER_TRIANGLE} bytes per triangle); the image is coarser than subdivision.criterion asks",
                scene.path.display(),
                self.index + 1,
                st.leaves,
                size_text(budget.bytes),
                budget_origin()
            ),
            stop => eprintln!(
                "warning: {}: object {}: refinement stopped by {stop:?} (see subdivision.max_level / max_triangles)",
                scene.path.display(),
                self.index + 1,
            ),
        }
        let stats = ObjectStats {
            mesh: self.name,
            base_triangles: st.base_triangles,
            uniform_triangles_at_deepest: st.uniform_triangles_at_deepest(),
            triangles: tess.triangles.len(),
            deepest_level: st.deepest_level,
            hierarchy_bytes: st.bytes,
            predicate_seconds: st.time_predicate.as_secs_f64(),
            split_seconds: st.time_split.as_secs_f64(),
            stop: Some(format!("{:?}", st.stop)),
            iterations: st.iterations,
        };
        (tess, stats)
    }
}

/// The world of a scene: its environment and lights, and one mesh per object; and the
/// subdivided objects' tessellations if `keep` (for `--save-tessellation`). Otherwise the
/// world takes their lists instead of copying them.
fn world_of(
    scene: &Scene,
    tessellations: Vec<Tessellation>,
    plans: &[Plan],
    keep: bool,
) -> (World, Vec<Tessellation>) {
    let cfg = &scene.config;
    // Plain objects are not subdivided: only subdivided tessellations are kept.
    let mut kept = Vec::new();
    let meshes = tessellations
        .into_iter()
        .zip(plans)
        .enumerate()
        .map(|(i, (t, plan))| match plan {
            Plan::Plain => RenderMesh::plain(&t.positions, &t.triangles, i),
            _ if keep => {
                let mesh = RenderMesh::from_tessellation(&t, i);
                kept.push(t);
                mesh
            }
            _ => RenderMesh::from_owned_tessellation(t, i),
        })
        .collect();
    let world = World {
        ambient: cfg.environment.ambient,
        background: cfg.environment.background,
        max_depth: cfg.environment.max_depth,
        materials: cfg.objects.iter().map(|o| o.material.material()).collect(),
        lights: scene.lights(),
        meshes,
    };
    (world, kept)
}

/// Step 4: the BVH over the world and the traced frame; and whether the BVH is the quick
/// tree (`TracedWorld::for_frame`).
pub fn trace(
    world: World,
    camera: &Camera,
    times: &mut PhaseTimes,
    progress: &Progress,
) -> (Film, bool) {
    let triangles: usize = world.meshes.iter().map(|m| m.triangles.len()).sum();
    let phase = progress.phase(format!("bvh over {triangles} triangles"));
    let t0 = Instant::now();
    let traced = TracedWorld::for_frame(world, camera);
    times.bvh = t0.elapsed().as_secs_f64();
    drop(phase);
    let t1 = Instant::now();
    let film = traced.render_with(camera, &progress.tiles());
    times.trace = t1.elapsed().as_secs_f64();
    (film, traced.quick_tree())
}

/// A scene's objects as triangles (steps 1 to 3), with what they cost.
#[derive(Debug)]
pub struct Subdivided {
    /// The scene's camera.
    pub camera: Camera,
    /// Each object's plan.
    pub plans: Vec<Plan>,
    /// Each object's triangles, in world coordinates.
    pub tessellations: Vec<Tessellation>,
    /// Each object's figures.
    pub objects: Vec<ObjectStats>,
    /// The memory budget and what the objects took of it.
    pub budget: Budget,
    /// Seconds so far.
    pub times: PhaseTimes,
    /// What visibility culling did, if the scene culls occluded leaves.
    pub visibility: Option<VisibilityStats>,
}

/// Steps 1 to 3: loads, plans and subdivides every object of `scene`.
///
/// # Errors
///
/// As [`run`], but for tracing.
pub fn subdivide_scene(scene: &Scene, progress: &Progress) -> Result<Subdivided, CliError> {
    let camera = camera_of(scene)?;
    let mut times = PhaseTimes::default();
    let meshes = load(scene, &mut times)?;
    let (plans, mut budget) = plan(scene, &meshes)?;
    let mut done: Vec<Option<(Tessellation, ObjectStats)>> = Vec::with_capacity(meshes.len());
    let mut refining = Vec::new();
    let culls = culls_occluded(scene, &camera);
    for (i, (mesh, plan)) in meshes.iter().zip(&plans).enumerate() {
        match *plan {
            Plan::Adaptive { scheme } if culls => {
                // Its first passes now; the rest once every object's first passes can
                // say how far the frame's rays see.
                let t0 = Instant::now();
                let creases = creases_of(scene, mesh);
                let mut r = start_adaptive(scene, i, mesh, scheme, &creases, &budget);
                r.refine(&&camera, PASSES_BEFORE_VISIBILITY, progress);
                times.refine += t0.elapsed().as_secs_f64();
                refining.push(r);
                done.push(None);
            }
            _ => done.push(Some(subdivide(
                scene,
                i,
                mesh,
                plan,
                &camera,
                &mut budget,
                &mut times,
                progress,
            ))),
        }
    }
    let mut visibility = None;
    if !refining.is_empty() {
        let t0 = Instant::now();
        let leaves: usize = refining
            .iter()
            .filter(|r| !r.refiner.has_ended())
            .map(|r| r.refiner.leaf_count())
            .sum();
        let rays =
            camera.width as usize * camera.height as usize * (camera.samples as usize).pow(2);
        let traced = leaves <= rays / 5;
        let depth = if traced {
            let _phase = progress.phase("visibility: tracing the frame against the first passes");
            depth_bounds(&camera, &done, &refining)
        } else {
            None
        };
        let seconds = t0.elapsed().as_secs_f64();
        times.refine += seconds;
        for mut r in refining {
            let t0 = Instant::now();
            // What the objects finished before this one left of the budget.
            r.limit_to(&budget);
            match &depth {
                Some(depth) => {
                    let view = OccludedView {
                        camera: &camera,
                        depth,
                    };
                    r.refine(&view, usize::MAX, progress);
                }
                None => {
                    r.refine(&&camera, usize::MAX, progress);
                }
            }
            times.refine += t0.elapsed().as_secs_f64();
            let i = r.index;
            done[i] = Some(r.finish(scene, &mut budget, &mut times, progress));
        }
        let (pixels_bounded, pixels_finite) =
            depth.as_ref().map_or((0, 0), DepthBounds::traced_pixels);
        visibility = Some(VisibilityStats {
            after_passes: PASSES_BEFORE_VISIBILITY,
            leaves,
            traced: depth.is_some(),
            pixels_bounded,
            pixels_finite,
            seconds,
        });
    }
    let (tessellations, objects): (Vec<Tessellation>, Vec<ObjectStats>) = done
        .into_iter()
        .map(|d| d.expect("every object subdivided"))
        .unzip();
    Ok(Subdivided {
        camera,
        plans,
        tessellations,
        objects,
        budget,
        times,
        visibility,
    })
}

/// Runs a scene, with phase progress on a terminal. The subdivided objects' tessellations
/// are returned only if `keep_tessellations` (for `--save-tessellation`); otherwise they
/// are dropped before the BVH is built, which lowers the render's peak memory.
///
/// # Errors
///
/// Bad input (meshes, camera, a uniform level over the memory budget) or failures.
pub fn run(scene: &Scene, keep_tessellations: bool) -> Result<Rendered, CliError> {
    run_with(scene, &Progress::on_terminal(), keep_tessellations)
}

/// Runs a scene, showing its phases on `progress`.
///
/// # Errors
///
/// As [`run`].
pub fn run_with(
    scene: &Scene,
    progress: &Progress,
    keep_tessellations: bool,
) -> Result<Rendered, CliError> {
    let cfg = &scene.config;
    let Subdivided {
        camera,
        plans,
        tessellations,
        objects,
        budget,
        mut times,
        visibility,
    } = subdivide_scene(scene, progress)?;
    // The tessellations are kept only if asked for: the world holds its own f32 copy of
    // every position.
    let (world, tessellations) = world_of(scene, tessellations, &plans, keep_tessellations);
    let (film, quick_tree) = trace(world, &camera, &mut times, progress);
    let covered = film.pixels.iter().filter(|p| p.mesh.is_some()).count();
    let triangles: usize = objects.iter().map(|o| o.triangles).sum();
    let stats = RenderStats {
        scene: scene.path.display().to_string(),
        mode: cfg.subdivision.mode.name().to_string(),
        scheme: cfg.subdivision.scheme.name().to_string(),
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
        bvh_tree: if quick_tree { "quick" } else { "frame" }.to_string(),
        visibility,
        peak_memory_bytes: peak_memory_bytes(),
        memory_budget_bytes: budget.bytes,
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
        Some("exr") => Ok(film.write_exr(tmp)?),
        _ => Ok(film.write_png(tmp, subtrace_render::Layer::Beauty)?),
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
        crate::output::write_atomically(&p, |tmp| Ok(film.write_png(tmp, layer)?))?;
        written.push(p);
    }
    Ok(written)
}
