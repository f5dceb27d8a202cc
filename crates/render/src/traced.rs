//! The traced world (pbrt's aggregate): the world's meshes in one BVH, in a unit-size local
//! frame, and the closest-hit query that turns a BVH hit into a surface hit with
//! barycentrics, a geometric and a shading normal.

use glam::Vec3;

use crate::bvh::Bvh;
use crate::camera::Camera;
use crate::world::World;

/// A frame whose rays number fewer than this many per triangle is traced through a tree
/// built in 70–85 % of the time (PLOC's shortest search, no reinsertion). Bunny
/// 1920×1080, paper criterion (13 M triangles), one sample (0.3 rays a triangle): the BVH
/// phase 7.1 -> 5.2 s on one thread and 4.1–4.4 -> 3.4–3.7 s on two, the trace the same
/// within noise (1.20–1.31 s and 1.21–1.22 s); nine samples (2.9 rays a triangle): the
/// build 0.5–0.9 s quicker and the trace up to 0.4 s slower, the totals alike. So from two
/// rays a triangle on, the frame's tree.
const QUICK_BELOW_RAYS_PER_TRIANGLE: u64 = 2;

/// About how many rays a frame of `camera` traces through `world`: a ray per sample, and
/// one shadow ray per sample and light, at every bounce when a material reflects.
fn frame_rays(world: &World, camera: &Camera) -> u64 {
    let samples = u64::from(camera.width)
        * u64::from(camera.height)
        * u64::from(camera.samples.max(1)).pow(2);
    let bounces = if world.materials.iter().any(|m| m.mirror > 0.0) {
        1 + u64::from(world.max_depth)
    } else {
        1
    };
    samples * (1 + world.lights.len() as u64) * bounces
}

/// Whether a frame of `camera` traces too few rays through `world` to pay for the frame's
/// tree ([`QUICK_BELOW_RAYS_PER_TRIANGLE`]).
fn wants_quick_tree(world: &World, camera: &Camera) -> bool {
    let triangles: u64 = world.meshes.iter().map(|m| m.triangles.len() as u64).sum();
    frame_rays(world, camera) < QUICK_BELOW_RAYS_PER_TRIANGLE * triangles
}

/// A world with its BVH: what rays are traced against.
///
/// Tracing happens in a *local frame*: the world moved to the centre of its bounding box
/// and scaled to unit size, so that f32 intersection keeps its precision for scenes from
/// 1e-20 to 1e20 units. Camera rays come in, and depths go out, in world units.
#[derive(Debug)]
pub struct TracedWorld {
    /// The world.
    pub world: World,
    pub(crate) bvh: Bvh,
    /// The BVH index of each mesh's first triangle (the meshes' triangles are numbered one
    /// mesh after the other).
    firsts: Vec<u32>,
    /// Every mesh's positions in the local frame.
    local: Vec<Vec<Vec3>>,
    /// The local frame: `local = (world − centre) / scale`.
    centre: glam::DVec3,
    scale: f64,
    /// Whether the BVH is the quick tree ([`TracedWorld::for_frame`]).
    quick: bool,
}

/// A ray's closest surface hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// The mesh.
    pub mesh: u32,
    /// The triangle within the mesh.
    pub triangle: u32,
    /// Ray parameter.
    pub t: f32,
    /// Barycentrics `(w0, w1, w2)` of the hit point.
    pub bary: [f32; 3],
    /// The hit point.
    pub position: Vec3,
    /// The unit geometric normal, facing the ray's origin.
    pub geometric_normal: Vec3,
    /// The unit shading normal (interpolated vertex normals), facing the ray's origin.
    pub normal: Vec3,
}

impl TracedWorld {
    /// Builds the BVH over every mesh of `world` for many rays (the tree traces fastest).
    pub fn new(world: World) -> Self {
        Self::built(world, false)
    }

    /// Builds the BVH over every mesh of `world` for a frame of `camera`: with fewer than
    /// two of the frame's rays a triangle (its samples, and one shadow ray each per light,
    /// times the mirror bounces when a material reflects), the tree is built in 70–85 %
    /// of the time and traces as fast within the noise; otherwise as [`TracedWorld::new`].
    pub fn for_frame(world: World, camera: &Camera) -> Self {
        let quick = wants_quick_tree(&world, camera);
        Self::built(world, quick)
    }

    fn built(world: World, quick: bool) -> Self {
        let all = || {
            world
                .meshes
                .iter()
                .flat_map(|m| m.positions.iter().map(|p| p.as_dvec3()))
        };
        let (lo, hi) = all().fold(
            (glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY),
            |(lo, hi), p| (lo.min(p), hi.max(p)),
        );
        let (centre, scale) = if lo.cmple(hi).all() {
            let extent = (hi - lo).max_element();
            (
                (lo + hi) / 2.0,
                if extent > 0.0 && extent.is_finite() {
                    extent
                } else {
                    1.0
                },
            )
        } else {
            (glam::DVec3::ZERO, 1.0)
        };
        let local: Vec<Vec<Vec3>> = world
            .meshes
            .iter()
            .map(|m| {
                m.positions
                    .iter()
                    .map(|p| ((p.as_dvec3() - centre) / scale).as_vec3())
                    .collect()
            })
            .collect();
        let mut firsts = Vec::with_capacity(world.meshes.len());
        let mut count = 0u32;
        for mesh in &world.meshes {
            firsts.push(count);
            count += mesh.triangles.len() as u32;
        }
        let build = if quick { Bvh::new_quick } else { Bvh::new };
        let bvh = if let [mesh] = world.meshes.as_slice() {
            // One mesh: its own arrays, without a copy.
            build(&local[0], &mesh.triangles)
        } else {
            let mut positions = Vec::new();
            let mut triangles = Vec::with_capacity(count as usize);
            for (m, mesh) in world.meshes.iter().enumerate() {
                let base = positions.len() as u32;
                positions.extend_from_slice(&local[m]);
                triangles.extend(mesh.triangles.iter().map(|t| t.map(|k| k + base)));
            }
            build(&positions, &triangles)
        };
        Self {
            world,
            bvh,
            firsts,
            local,
            centre,
            scale,
            quick,
        }
    }

    /// The mesh and the triangle within it of BVH triangle `t`.
    fn owner(&self, t: u32) -> (u32, u32) {
        let m = self.firsts.partition_point(|&f| f <= t) - 1;
        (m as u32, t - self.firsts[m])
    }

    /// Whether the BVH was built as the quick tree, for a frame of few rays a triangle
    /// ([`TracedWorld::for_frame`]).
    pub fn quick_tree(&self) -> bool {
        self.quick
    }

    /// A world point in the local frame.
    pub fn to_local(&self, p: glam::DVec3) -> Vec3 {
        ((p - self.centre) / self.scale).as_vec3()
    }

    /// The closest hit of `origin + t·dir`, `t` in `(t_min, t_max)`, all in the local frame.
    pub fn intersect(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        let hit = self.bvh.closest_hit(origin, dir, t_min, t_max)?;
        let (m, i) = self.owner(hit.triangle);
        let mesh = &self.world.meshes[m as usize];
        let tri = mesh.triangles[i as usize];
        let [a, b, c] = tri.map(|k| self.local[m as usize][k as usize]);
        let (u, v) = (hit.at.u, hit.at.v);
        let bary = [1.0 - u - v, u, v];
        let mut ng = (b - a).cross(c - a).normalize_or_zero();
        if ng.dot(dir) > 0.0 {
            ng = -ng;
        }
        let mut n = if mesh.normals.is_empty() {
            ng
        } else {
            let corners = mesh.normal_indices.get(i as usize).unwrap_or(&tri);
            let [na, nb, nc] = corners.map(|k| mesh.normals[k as usize]);
            (bary[0] * na + bary[1] * nb + bary[2] * nc).normalize_or(ng)
        };
        if n.dot(ng) < 0.0 {
            n = -n; // two-sided shading
        }
        Some(SurfaceHit {
            mesh: m,
            triangle: i,
            t: hit.at.t,
            bary,
            position: bary[0] * a + bary[1] * b + bary[2] * c,
            geometric_normal: ng,
            normal: n,
        })
    }

    /// The local frame's scale: one local unit is this many world units.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Whether anything blocks the segment from `origin` along `dir` over `(0, dist)`, in
    /// the local frame.
    pub fn any_hit(&self, origin: Vec3, dir: Vec3, dist: f32) -> bool {
        self.bvh.any_hit(origin, dir, 0.0, dist)
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::camera::Projection;
    use crate::world::{Light, Material, RenderMesh};

    /// A world of `n` triangles in a row, lit by `lights` suns, its one material a mirror
    /// or not.
    fn world(n: u32, lights: usize, mirror: bool) -> World {
        let positions: Vec<DVec3> = (0..n)
            .flat_map(|k| {
                let x = f64::from(k);
                [
                    DVec3::new(x, 0.0, 0.0),
                    DVec3::new(x + 0.9, 0.0, 0.0),
                    DVec3::new(x, 0.9, 0.0),
                ]
            })
            .collect();
        let triangles: Vec<[u32; 3]> = (0..n).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
        World {
            meshes: vec![RenderMesh::plain(&positions, &triangles, 0)],
            materials: vec![Material {
                mirror: if mirror { 0.5 } else { 0.0 },
                ..Material::default()
            }],
            lights: vec![
                Light::Directional {
                    direction: -DVec3::Z,
                    color: [1.0; 3],
                    intensity: 1.0,
                };
                lights
            ],
            ..World::default()
        }
    }

    #[test]
    fn a_frame_of_few_rays_a_triangle_gets_the_quick_tree() {
        let mut camera = Camera::new(
            DVec3::new(0.0, 0.0, 5.0),
            DVec3::ZERO,
            DVec3::Y,
            Projection::Pinhole { fov_y_deg: 40.0 },
            64,
            48,
        )
        .unwrap();
        // 3072 pixels; two samples a side make four rays a pixel, and a light doubles them.
        camera.samples = 2;
        assert_eq!(frame_rays(&world(1, 1, false), &camera), 3072 * 4 * 2);
        // A mirror: every bounce again (two at most by default, so three rounds).
        assert_eq!(frame_rays(&world(1, 1, true), &camera), 3072 * 4 * 2 * 3);
        // Two rays a triangle is where the frame's tree begins.
        let at = (3072 * 4 * 2 / 2) as u32;
        assert!(!wants_quick_tree(&world(at, 1, false), &camera));
        assert!(wants_quick_tree(&world(at + 1, 1, false), &camera));
        assert!(!wants_quick_tree(&world(at + 1, 1, true), &camera));
        assert!(TracedWorld::for_frame(world(at + 1, 1, false), &camera).quick_tree());
        assert!(!TracedWorld::for_frame(world(at, 1, false), &camera).quick_tree());
        // Either tree gives the same hits.
        let w = world(300, 1, false);
        let (quick, frame) = (
            TracedWorld::built(w.clone(), true),
            TracedWorld::built(w, false),
        );
        for k in 0..300 {
            let o = frame.to_local(DVec3::new(f64::from(k) + 0.2, 0.2, 1.0));
            let hit = |t: &TracedWorld| {
                t.intersect(o, -Vec3::Z, 0.0, f32::INFINITY)
                    .map(|h| (h.triangle, h.t))
            };
            assert_eq!(hit(&quick), hit(&frame));
            assert_eq!(hit(&frame).map(|h| h.0), Some(k), "ray {k}");
        }
    }
}
