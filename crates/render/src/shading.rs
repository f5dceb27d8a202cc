//! Shading (pbrt's materials and lights at a hit): a Blinn-Phong lobe over a diffuse base
//! for every light, hard shadows through shadow rays with a robust offset, and bounded
//! mirror reflection.

use glam::Vec3;

use crate::traced::{SurfaceHit, TracedWorld};
use crate::world::{Light, Rgb};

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

impl TracedWorld {
    /// Whether anything blocks the segment from `hit`'s point towards `dir` over `dist`.
    fn occluded(&self, hit: &SurfaceHit, dir: Vec3, dist: f32) -> bool {
        let o = offset_point(hit.position, hit.geometric_normal);
        self.any_hit(o, dir, dist)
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
                    let world_r2 = f64::from(r2) * self.scale() * self.scale();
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
            // The highlight's `powf` only for a material that has one (0 · spec adds
            // nothing: the sum is the same to the bit).
            let spec = if mat.specular.iter().any(|&s| s != 0.0) {
                let half = (to_light + view).normalize_or_zero();
                n.dot(half).max(0.0).powf(mat.shininess) * (mat.shininess + 8.0)
                    / (8.0 * std::f32::consts::PI)
            } else {
                0.0
            };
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
