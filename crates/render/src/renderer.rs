//! Tracing a frame: primary rays per pixel sample, smooth shading with a Blinn-Phong lobe,
//! hard shadows through shadow rays with a robust offset, bounded mirror reflection, in
//! parallel tiles (rayon) with an image that does not depend on the thread count, and a
//! progress bar on stderr when it is a terminal.

use std::io::IsTerminal;

use glam::Vec3;
use rayon::prelude::*;

use crate::bvh::Bvh;
use crate::camera::Camera;
use crate::film::{Film, PixelValues};
use crate::world::{Light, Rgb, World};

/// A world with its BVH.
///
/// Tracing happens in a *local frame*: the world moved to the centre of its bounding box
/// and scaled to unit size, so that f32 intersection keeps its precision for scenes from
/// 1e-20 to 1e20 units. Camera rays come in, and depths go out, in world units.
#[derive(Debug)]
pub struct Scene {
    /// The world.
    pub world: World,
    bvh: Bvh,
    /// For every triangle of the BVH: (mesh, triangle within the mesh).
    owner: Vec<(u32, u32)>,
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

/// Moves `p` off the surface along `n` by a few ULPs (Wächter and Binder, Ray Tracing Gems
/// ch. 6), so a ray leaving it does not hit the surface it starts on.
pub fn offset_point(p: Vec3, n: Vec3) -> Vec3 {
    const ORIGIN: f32 = 1.0 / 32.0;
    const FLOAT_SCALE: f32 = 1.0 / 65536.0;
    const INT_SCALE: f32 = 256.0;
    let off = |p: f32, n: f32| {
        if p.abs() < ORIGIN {
            return p + FLOAT_SCALE * n;
        }
        let i = (INT_SCALE * n) as i32;
        let bits = p.to_bits() as i32;
        f32::from_bits((if p < 0.0 { bits - i } else { bits + i }) as u32)
    };
    Vec3::new(off(p.x, n.x), off(p.y, n.y), off(p.z, n.z))
}

impl Scene {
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
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        let mut owner = Vec::new();
        for (m, mesh) in world.meshes.iter().enumerate() {
            let base = positions.len() as u32;
            positions.extend_from_slice(&local[m]);
            for (i, t) in mesh.triangles.iter().enumerate() {
                triangles.push(t.map(|k| k + base));
                owner.push((m as u32, i as u32));
            }
        }
        let bvh = Bvh::new(&positions, &triangles);
        Self {
            world,
            bvh,
            owner,
            local,
            centre,
            scale,
        }
    }

    /// A world point in the local frame.
    fn to_local(&self, p: glam::DVec3) -> Vec3 {
        ((p - self.centre) / self.scale).as_vec3()
    }

    /// The closest hit of `origin + t·dir`, `t` in `(t_min, t_max)`, all in the local frame.
    pub fn intersect(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<SurfaceHit> {
        let hit = self.bvh.closest_hit(origin, dir, t_min, t_max)?;
        let (m, i) = self.owner[hit.triangle as usize];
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
            let [na, nb, nc] = tri.map(|k| mesh.normals[k as usize]);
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

    /// Whether anything blocks the segment from `hit`'s point towards `dir` over `dist`.
    fn occluded(&self, hit: &SurfaceHit, dir: Vec3, dist: f32) -> bool {
        let o = offset_point(hit.position, hit.geometric_normal);
        self.bvh.any_hit(o, dir, 0.0, dist)
    }

    /// The colour seen along a ray (linear RGB).
    pub fn radiance(&self, origin: Vec3, dir: Vec3, depth: u32) -> Rgb {
        let Some(hit) = self.intersect(origin, dir, 0.0, f32::INFINITY) else {
            return self.world.background;
        };
        self.shade(&hit, dir, depth)
    }

    /// Shades a hit seen along `dir`.
    pub fn shade(&self, hit: &SurfaceHit, dir: Vec3, depth: u32) -> Rgb {
        let w = &self.world;
        let mat = &w.materials[w.meshes[hit.mesh as usize]
            .material
            .min(w.materials.len() - 1)];
        let n = hit.normal;
        let view = -dir;
        let mut out: Rgb = std::array::from_fn(|k| mat.diffuse[k] * w.ambient[k]);
        for light in &w.lights {
            let (to_light, dist, irradiance) = match light {
                Light::Directional {
                    direction,
                    color,
                    intensity,
                } => {
                    let l = (-direction.as_vec3()).normalize_or_zero();
                    (l, f32::INFINITY, color.map(|c| c * intensity))
                }
                Light::Point {
                    position,
                    color,
                    intensity,
                } => {
                    let d = self.to_local(*position) - hit.position;
                    let r2 = d.length_squared().max(1e-12);
                    // The fall-off is with the squared distance in world units.
                    let world_r2 = f64::from(r2) * self.scale * self.scale;
                    (
                        d / r2.sqrt(),
                        r2.sqrt(),
                        color.map(|c| (f64::from(c * intensity) / world_r2) as f32),
                    )
                }
            };
            let cos = n.dot(to_light);
            if cos <= 0.0
                || hit.geometric_normal.dot(to_light) <= 0.0
                || self.occluded(hit, to_light, dist)
            {
                continue;
            }
            let half = (to_light + view).normalize_or_zero();
            let spec = n.dot(half).max(0.0).powf(mat.shininess) * (mat.shininess + 8.0)
                / (8.0 * std::f32::consts::PI);
            out = std::array::from_fn(|k| {
                out[k]
                    + irradiance[k]
                        * cos
                        * (mat.diffuse[k] / std::f32::consts::PI + mat.specular[k] * spec)
            });
        }
        if mat.mirror > 0.0 && depth < w.max_depth {
            let r = dir - 2.0 * dir.dot(n) * n;
            let o = offset_point(hit.position, hit.geometric_normal);
            let c = self.radiance(o, r, depth + 1);
            out = std::array::from_fn(|k| (1.0 - mat.mirror) * out[k] + mat.mirror * c[k]);
        }
        out
    }

    /// Renders a frame: every pixel's samples, averaged for the beauty layer; the other
    /// layers from each pixel's first sample.
    pub fn render(&self, camera: &Camera) -> Film {
        const TILE: u32 = 32;
        let (w, h) = (camera.width, camera.height);
        let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
            .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx, ty)))
            .collect();
        let bar = if std::io::stderr().is_terminal() {
            indicatif::ProgressBar::new(tiles.len() as u64)
        } else {
            indicatif::ProgressBar::hidden()
        };
        let done: Vec<Vec<(u32, u32, PixelValues)>> = tiles
            .par_iter()
            .map(|&(tx, ty)| {
                let mut out = Vec::with_capacity((TILE * TILE) as usize);
                for y in ty * TILE..((ty + 1) * TILE).min(h) {
                    for x in tx * TILE..((tx + 1) * TILE).min(w) {
                        out.push((x, y, self.pixel(camera, x, y)));
                    }
                }
                bar.inc(1);
                out
            })
            .collect();
        bar.finish_and_clear();
        let mut film = Film::new(w, h);
        for tile in done {
            for (x, y, v) in tile {
                film.set(x, y, v);
            }
        }
        film
    }

    /// The values of one pixel.
    pub fn pixel(&self, camera: &Camera, x: u32, y: u32) -> PixelValues {
        let mut v = PixelValues {
            beauty: [0.0; 3],
            ..PixelValues::background(self.world.background)
        };
        let mut count = 0.0f32;
        for (k, (dx, dy)) in camera.sample_offsets(x, y).enumerate() {
            let (o, d) = camera.ray(f64::from(x) + dx, f64::from(y) + dy);
            let (o, d) = (self.to_local(o), d.as_vec3());
            let color = match self.intersect(o, d, 0.0, f32::INFINITY) {
                None => self.world.background,
                Some(hit) => {
                    if k == 0 {
                        let mesh = &self.world.meshes[hit.mesh as usize];
                        v.depth = (f64::from(hit.t) * self.scale) as f32;
                        v.normal = hit.normal.to_array();
                        v.level =
                            Some(mesh.levels.get(hit.triangle as usize).copied().unwrap_or(0));
                        v.base = Some(
                            mesh.base
                                .get(hit.triangle as usize)
                                .copied()
                                .unwrap_or(hit.triangle),
                        );
                        v.mesh = Some(hit.mesh);
                        v.edge_distance =
                            self.edge_distance(camera, &hit, f64::from(x) + dx, f64::from(y) + dy);
                    }
                    self.shade(&hit, d, 0)
                }
            };
            v.beauty = std::array::from_fn(|c| v.beauty[c] + color[c]);
            count += 1.0;
        }
        v.beauty = v.beauty.map(|c| c / count);
        v
    }

    /// The distance in pixels from image point `(px, py)` to the nearest edge of the hit
    /// triangle's projection (for the wireframe overlay).
    fn edge_distance(&self, camera: &Camera, hit: &SurfaceHit, px: f64, py: f64) -> f32 {
        let mesh = &self.world.meshes[hit.mesh as usize];
        let tri = mesh.triangles[hit.triangle as usize];
        let Some(q): Option<Vec<(f64, f64)>> = tri
            .iter()
            .map(|&k| camera.project(mesh.positions[k as usize].as_dvec3()))
            .collect()
        else {
            return f32::INFINITY;
        };
        let mut best = f64::INFINITY;
        for i in 0..3 {
            let (a, b) = (q[i], q[(i + 1) % 3]);
            let (ex, ey) = (b.0 - a.0, b.1 - a.1);
            let len2 = ex * ex + ey * ey;
            let s = if len2 > 0.0 {
                (((px - a.0) * ex + (py - a.1) * ey) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (dx, dy) = (px - (a.0 + s * ex), py - (a.1 + s * ey));
            best = best.min((dx * dx + dy * dy).sqrt());
        }
        best as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_leave_the_surface_by_a_few_ulps() {
        let p = Vec3::new(100.0, -3.0, 0.001);
        let n = Vec3::new(0.0, 1.0, 0.0);
        let q = offset_point(p, n);
        assert!(q.y > p.y && q.x == p.x && (q.y - p.y) < 1e-3);
        assert!(offset_point(Vec3::ZERO, n).y > 0.0);
    }
}
