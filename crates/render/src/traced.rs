//! The traced world (pbrt's aggregate): the world's meshes in one BVH, in a unit-size local
//! frame, and the closest-hit query that turns a BVH hit into a surface hit with
//! barycentrics, a geometric and a shading normal.

use glam::Vec3;

use crate::bvh::Bvh;
use crate::world::World;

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
    /// Builds the BVH over every mesh of `world`.
    pub fn new(world: World) -> Self {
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
        let bvh = if let [mesh] = world.meshes.as_slice() {
            // One mesh: its own arrays, without a copy.
            Bvh::new(&local[0], &mesh.triangles)
        } else {
            let mut positions = Vec::new();
            let mut triangles = Vec::with_capacity(count as usize);
            for (m, mesh) in world.meshes.iter().enumerate() {
                let base = positions.len() as u32;
                positions.extend_from_slice(&local[m]);
                triangles.extend(mesh.triangles.iter().map(|t| t.map(|k| k + base)));
            }
            Bvh::new(&positions, &triangles)
        };
        Self {
            world,
            bvh,
            firsts,
            local,
            centre,
            scale,
        }
    }

    /// The mesh and the triangle within it of BVH triangle `t`.
    fn owner(&self, t: u32) -> (u32, u32) {
        let m = self.firsts.partition_point(|&f| f <= t) - 1;
        (m as u32, t - self.firsts[m])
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
