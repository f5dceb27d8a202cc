//! Occlusion bounds for visibility culling (`docs/algorithm.md`, "Visibility"): for each
//! pixel, a distance along its sample rays that the first surface of the final image cannot
//! lie beyond, found between refinement passes by tracing the meshes as they are then.
//!
//! The argument, for a ray whose first hit is on a closed mesh still being refined: every
//! later tessellation of the mesh lies in its current leaves' bounding volumes, and turns
//! into the current one by moving each point within them. A point outside all of them keeps
//! the parity of the crossings between it and the eye (itself outside them). The ray crosses
//! the current tessellation once before `p`, the first point past the hit outside every
//! volume of the mesh (and crosses nothing else before `p`), so every later tessellation
//! crosses it before `p` too: `p` bounds the first hit of the final image. A first hit on a
//! mesh that refinement will not change bounds it by its own distance. Rays whose first hit
//! is on an open mesh, near a triangle's edge, or followed by another crossing before `p`
//! get no bound.

use glam::{DVec3, Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::ploc::{PlocBuilder, PlocSearchDistance, SortPrecision};
use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;
use subtrace_subdiv::bounds::BoundingVolume;

use crate::bvh::Bvh;
use crate::camera::{Camera, Projection};

/// What refinement may still make of a mesh.
#[derive(Clone, Copy, Debug)]
pub enum Change<'a> {
    /// Nothing: its triangles are the final ones (a uniform or unsubdivided mesh, or an
    /// adaptive one whose refinement has ended).
    Final,
    /// A closed mesh still being refined: every later tessellation of it lies in the union
    /// of its current leaves' volumes ([`subtrace_subdiv::Enclosure`]).
    Within {
        /// The leaves' volumes.
        volumes: &'a [BoundingVolume],
        /// Per triangle, the index in `volumes` of its leaf's.
        volume_of: &'a [u32],
    },
    /// An open mesh still being refined: its hits bound nothing.
    Open,
}

/// One mesh as the occlusion bounds see it.
#[derive(Clone, Copy, Debug)]
pub struct Occluder<'a> {
    /// Its vertex positions now.
    pub positions: &'a [DVec3],
    /// Its triangles now.
    pub triangles: &'a [[u32; 3]],
    /// What refinement may still change.
    pub change: Change<'a>,
}

/// Per pixel, a distance along each of its sample rays (from the eye) that the first
/// surface of the final image does not lie beyond: infinite where nothing is proven.
/// Each pixel's bound is traced when it is first asked for, so refinement pays only for the
/// pixels whose rays it asks about.
#[derive(Debug)]
pub struct DepthBounds {
    camera: Camera,
    eye: DVec3,
    margin: f64,
    bvh: Bvh,
    /// Per triangle of `bvh`, its mesh.
    owner: Vec<u32>,
    /// Per mesh, its first triangle in `bvh`, and what refinement may still make of it.
    meshes: Vec<(u32, Later)>,
    /// Per pixel, its bound's bits once traced ([`UNTRACED`] before).
    pixels: Vec<AtomicU32>,
    /// Per pixel, the nearest first hit of its sample rays, once traced (a bound is never
    /// nearer, so a volume entered before it is seen).
    firsts: Vec<AtomicU32>,
}

/// A mesh as [`DepthBounds`] keeps it.
#[derive(Debug)]
enum Later {
    /// Its triangles are final.
    Final,
    /// Closed, with its leaves' volumes and, per triangle, its leaf's.
    Within(Box<VolumeTree>, Vec<u32>),
    /// Its hits bound nothing: open, or the eye inside one of its volumes.
    Unknown,
}

/// The bits of a pixel bound not traced yet (a NaN no bound is).
const UNTRACED: u32 = 0x7fc0_dead;

/// A hit this close to a triangle's edge (in barycentrics) proves nothing: the ray may
/// cross the neighbour there too.
const EDGE_GUARD: f32 = 1e-4;

/// Steps past volumes that hold the point, before the ray is given up.
const MAX_STEPS: usize = 32;

impl DepthBounds {
    /// The bounds of `camera`'s sample rays against `occluders` (every object of the scene
    /// as it is now); `None` for an orthographic camera (its rays start on a plane, not at
    /// one eye the argument can place).
    pub fn new(camera: &Camera, occluders: &[Occluder]) -> Option<Self> {
        if !matches!(camera.projection(), Projection::Pinhole { .. }) {
            return None;
        }
        let eye = camera.eye;
        // One frame around the eye, in f32, for every mesh.
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        let mut owner = Vec::new();
        let mut firsts = Vec::new();
        let mut reach = 0f64;
        for (k, o) in occluders.iter().enumerate() {
            let base = positions.len() as u32;
            firsts.push(triangles.len() as u32);
            positions.extend(o.positions.iter().map(|p| {
                reach = reach.max((*p - eye).length());
                (*p - eye).as_vec3()
            }));
            triangles.extend(o.triangles.iter().map(|t| t.map(|v| v + base)));
            owner.extend(std::iter::repeat_n(k as u32, o.triangles.len()));
        }
        // f32 rounding of the positions (here and in the render's own frame) and of the
        // rays moves surfaces by far less than this.
        let margin = 1e-5 * reach.max(f64::MIN_POSITIVE);
        let bvh = Bvh::new_quick(&positions, &triangles);
        drop((positions, triangles));
        let meshes = occluders
            .iter()
            .zip(firsts)
            .map(|(o, first)| {
                let later = match o.change {
                    Change::Final => Later::Final,
                    Change::Open => Later::Unknown,
                    Change::Within { volumes, volume_of } => {
                        match VolumeTree::new(volumes, eye, margin) {
                            // The eye inside a volume: its parity could change.
                            Some(tree) if !tree.holds(eye) => {
                                Later::Within(Box::new(tree), volume_of.to_vec())
                            }
                            _ => Later::Unknown,
                        }
                    }
                };
                (first, later)
            })
            .collect();
        let n = camera.width as usize * camera.height as usize;
        Some(Self {
            camera: camera.clone(),
            eye,
            margin,
            bvh,
            owner,
            meshes,
            pixels: (0..n).map(|_| AtomicU32::new(UNTRACED)).collect(),
            firsts: (0..n).map(|_| AtomicU32::new(UNTRACED)).collect(),
        })
    }

    /// The bound of pixel `(x, y)`: no sample ray of it sees anything beyond this distance
    /// (traced now if it was not yet).
    pub fn pixel(&self, x: u32, y: u32) -> f64 {
        self.memo(&self.pixels, x, y, |d| self.bound_along(d), 0.0, f32::max)
    }

    /// The nearest first hit of pixel `(x, y)`'s sample rays on the meshes as they are:
    /// never beyond [`DepthBounds::pixel`], and cheaper (traced now if it was not yet).
    pub fn nearest_hit(&self, x: u32, y: u32) -> f64 {
        let hit = |d: DVec3| {
            let t = self
                .bvh
                .closest_hit(Vec3::ZERO, d.as_vec3(), 0.0, f32::INFINITY)
                .map_or(f32::INFINITY, |h| h.at.t);
            // Rounded down: the bound's own rounding only adds to it.
            ((f64::from(t) - self.margin) as f32).next_down().max(0.0)
        };
        self.memo(&self.firsts, x, y, hit, f32::INFINITY, f32::min)
    }

    /// Pixel `(x, y)`'s entry of `cells`, or else `per_ray` of each of its sample rays'
    /// unit directions folded from `start` by `fold`, kept there.
    fn memo(
        &self,
        cells: &[AtomicU32],
        x: u32,
        y: u32,
        per_ray: impl Fn(DVec3) -> f32,
        start: f32,
        fold: fn(f32, f32) -> f32,
    ) -> f64 {
        let at = &cells[(y * self.camera.width + x) as usize];
        let bits = at.load(Ordering::Relaxed);
        if bits != UNTRACED {
            return f64::from(f32::from_bits(bits));
        }
        let cam = &self.camera;
        let value = cam
            .sample_offsets(x, y)
            .map(|(dx, dy)| per_ray(cam.ray(f64::from(x) + dx, f64::from(y) + dy).1))
            .fold(start, fold);
        // Another thread tracing the same pixel stores the same value.
        at.store(value.to_bits(), Ordering::Relaxed);
        f64::from(value)
    }

    /// The bound of the ray from the eye along the unit `d`.
    fn bound_along(&self, d: DVec3) -> f32 {
        let (eye, margin) = (self.eye, self.margin);
        let dir = d.as_vec3();
        let Some(hit) = self.bvh.closest_hit(Vec3::ZERO, dir, 0.0, f32::INFINITY) else {
            return f32::INFINITY;
        };
        let (first, later) = &self.meshes[self.owner[hit.triangle as usize] as usize];
        let t1 = f64::from(hit.at.t);
        let p = match later {
            Later::Final => t1,
            Later::Unknown => return f32::INFINITY,
            Later::Within(tree, volume_of) => {
                let (u, v) = (hit.at.u, hit.at.v);
                if u.min(v).min(1.0 - u - v) < EDGE_GUARD {
                    return f32::INFINITY;
                }
                // Out of the hit leaf's own volume first, then past any that hold the point
                // there.
                let own = volume_of[(hit.triangle - first) as usize];
                let Some((_, out)) = tree.volumes[own as usize].ray_interval(eye, d, f64::INFINITY)
                else {
                    return f32::INFINITY;
                };
                let Some(p) = tree.exit(d, out.max(t1), margin) else {
                    return f32::INFINITY;
                };
                // Nothing else crossed before `p`.
                let end = ((p + margin) as f32).next_up();
                if self
                    .bvh
                    .closest_hit(Vec3::ZERO, dir, hit.at.t, end)
                    .is_some()
                {
                    return f32::INFINITY;
                }
                p
            }
        };
        ((p + margin) as f32).next_up()
    }

    /// The number of pixels traced so far, and of those with a finite bound.
    pub fn traced_pixels(&self) -> (usize, usize) {
        self.pixels
            .iter()
            .map(|p| p.load(Ordering::Relaxed))
            .filter(|&b| b != UNTRACED)
            .fold((0, 0), |(n, f), b| {
                (n + 1, f + usize::from(f32::from_bits(b).is_finite()))
            })
    }
}

/// One mesh's leaf volumes, grown by the margin, in obvhs's binary tree of their boxes (in
/// the frame around the eye) for point queries.
struct VolumeTree {
    volumes: Vec<BoundingVolume>,
    tree: Bvh2,
    eye: DVec3,
}

impl std::fmt::Debug for VolumeTree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VolumeTree")
            .field("volumes", &self.volumes.len())
            .finish_non_exhaustive()
    }
}

impl VolumeTree {
    fn new(volumes: &[BoundingVolume], eye: DVec3, margin: f64) -> Option<Self> {
        if volumes.is_empty() {
            return None;
        }
        let volumes: Vec<BoundingVolume> = volumes.iter().map(|v| v.grown(margin)).collect();
        let boxes: Vec<Aabb> = volumes
            .par_iter()
            .map(|v| {
                // Rounded outwards by the f32 conversion's own error.
                let lo = (v.min - eye).as_vec3();
                let hi = (v.max - eye).as_vec3();
                let pad = Vec3::splat(1e-6) * lo.abs().max(hi.abs()) + Vec3::splat(1e-30);
                Aabb::new(Vec3A::from(lo - pad), Vec3A::from(hi + pad))
            })
            .collect();
        let tree = PlocBuilder::new().build(
            PlocSearchDistance::Minimum,
            &boxes,
            (0..boxes.len() as u32).collect(),
            SortPrecision::U64,
            0,
        );
        Some(Self { volumes, tree, eye })
    }

    /// The volumes that hold the world point `q`, by index.
    fn holding(&self, q: DVec3, mut f: impl FnMut(&BoundingVolume)) {
        let local = Vec3A::from((q - self.eye).as_vec3());
        self.tree.point_traverse(local, |bvh, node| {
            let n = &bvh.nodes[node as usize];
            for i in n.first_index..n.first_index + n.prim_count {
                let v = &self.volumes[bvh.primitive_indices[i as usize] as usize];
                if v.contains(q, 0.0) {
                    f(v);
                }
            }
            true
        });
    }

    /// Whether some volume holds `q`.
    fn holds(&self, q: DVec3) -> bool {
        let mut any = false;
        self.holding(q, |_| any = true);
        any
    }

    /// The first distance past `t` along `eye + s·dir` at which no volume holds the point,
    /// stepping past the volumes that hold it; `None` after [`MAX_STEPS`] steps.
    fn exit(&self, dir: DVec3, t: f64, margin: f64) -> Option<f64> {
        let (eye, mut s) = (self.eye, t);
        for _ in 0..MAX_STEPS {
            let q = eye + s * dir;
            let (mut held, mut next) = (false, s);
            self.holding(q, |v| {
                held = true;
                if let Some((_, out)) = v.ray_interval(eye, dir, f64::INFINITY) {
                    next = next.max(out);
                }
            });
            if !held {
                return Some(s);
            }
            // Past the farthest exit, by a little more than rounding.
            s = next + margin * 1e-3 + next.abs() * 1e-12;
        }
        None
    }
}
