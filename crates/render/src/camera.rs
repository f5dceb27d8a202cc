//! Cameras: pinhole and orthographic, their pixel samples, and their side of adaptive
//! refinement: the camera is a [`View`] whose rays are the frame's sample rays.

use glam::{DVec3, Vec3};
use subtrace_subdiv::bounds::BoundingVolume;
use subtrace_subdiv::view::{EXACT_TEST_MAX_PIXELS, Rect, pixel_span, restrict_rect};

use crate::occlusion::DepthBounds;
use subtrace_subdiv::{RaySet, View};

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// A pinhole with this vertical field of view, in degrees (0 < fov < 180).
    Pinhole {
        /// Vertical field of view in degrees.
        fov_y_deg: f64,
    },
    /// Parallel rays; the image spans this height in scene units.
    Orthographic {
        /// The height of the view in scene units.
        height: f64,
    },
}

/// Why a camera cannot be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// Zero width or height.
    #[error("the image must be at least 1×1 pixels, got {0}×{1}")]
    EmptyImage(u32, u32),
    /// A field of view outside `(0, 180)` degrees, or a non-positive orthographic height.
    #[error(
        "the field of view must be between 0 and 180 degrees (or the orthographic height positive), got {0}"
    )]
    BadFieldOfView(f64),
    /// The eye is at the target, or `up` is parallel to the view direction.
    #[error(
        "the eye must differ from the target and `up` must not be parallel to the view direction"
    )]
    BadFrame,
    /// Zero samples per pixel.
    #[error("samples per pixel must be at least 1")]
    NoSamples,
}

/// A camera with `n × n` stratified samples per pixel (one at the centre for `n = 1`).
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// The eye.
    pub eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The projection (read it with [`Camera::projection`]).
    projection: Projection,
    /// Half the view's height at unit distance (pinhole) or in scene units (orthographic),
    /// made once: every ray and projection reads it.
    half_height: f64,
    /// Samples per pixel along each axis (`n × n` per pixel).
    pub samples: u32,
    /// The seed of the sample jitter.
    pub seed: u64,
    /// `ε_d` = the angle of one pixel × `tolerance`.
    pub tolerance: f64,
    /// Distance from the eye to the target (orthographic `ε_d` is measured there).
    focus: f64,
}

impl Camera {
    /// A camera at `eye` looking at `target`, `up` roughly up.
    ///
    /// # Errors
    ///
    /// A [`CameraError`] for an empty image, a bad field of view or a degenerate frame.
    pub fn new(
        eye: DVec3,
        target: DVec3,
        up: DVec3,
        projection: Projection,
        width: u32,
        height: u32,
    ) -> Result<Self, CameraError> {
        if width == 0 || height == 0 {
            return Err(CameraError::EmptyImage(width, height));
        }
        match projection {
            Projection::Pinhole { fov_y_deg } if !(fov_y_deg > 0.0 && fov_y_deg < 180.0) => {
                return Err(CameraError::BadFieldOfView(fov_y_deg));
            }
            Projection::Orthographic { height } if !(height > 0.0 && height.is_finite()) => {
                return Err(CameraError::BadFieldOfView(height));
            }
            _ => {}
        }
        let to = target - eye;
        let forward = to.try_normalize().ok_or(CameraError::BadFrame)?;
        let right = forward
            .cross(up)
            .try_normalize()
            .ok_or(CameraError::BadFrame)?;
        let up = right.cross(forward);
        Ok(Self {
            eye,
            forward,
            right,
            up,
            width,
            height,
            projection,
            half_height: match projection {
                Projection::Pinhole { fov_y_deg } => (fov_y_deg.to_radians() / 2.0).tan(),
                Projection::Orthographic { height } => height / 2.0,
            },
            samples: 1,
            seed: 0,
            tolerance: 1.0,
            focus: to.length(),
        })
    }

    /// The projection.
    pub fn projection(&self) -> Projection {
        self.projection
    }

    /// Screen coordinates in `[-1, 1]` (x scaled by the aspect) of continuous pixel `(x, y)`.
    fn screen(&self, x: f64, y: f64) -> (f64, f64) {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        ((2.0 * x / w - 1.0) * w / h, 1.0 - 2.0 * y / h)
    }

    /// The ray through continuous pixel coordinates `(x, y)` (`y` down): origin and unit
    /// direction.
    pub fn ray(&self, x: f64, y: f64) -> (DVec3, DVec3) {
        let (sx, sy) = self.screen(x, y);
        let s = self.half_height;
        match self.projection {
            Projection::Pinhole { .. } => (
                self.eye,
                (self.forward + s * sx * self.right + s * sy * self.up).normalize(),
            ),
            Projection::Orthographic { .. } => (
                self.eye + s * sx * self.right + s * sy * self.up,
                self.forward,
            ),
        }
    }

    /// The ray through each pixel's centre, row by row from the top, in `f32` as the ray
    /// search takes them (one sample per pixel: what `cargo xtask peer` and the rays bench
    /// trace).
    pub fn pixel_centre_rays(&self) -> Vec<(Vec3, Vec3)> {
        (0..self.height)
            .flat_map(|y| (0..self.width).map(move |x| (x, y)))
            .map(|(x, y)| {
                let (o, d) = self.ray(f64::from(x) + 0.5, f64::from(y) + 0.5);
                (o.as_vec3(), d.as_vec3())
            })
            .collect()
    }

    /// The continuous pixel coordinates of `p`, if it is in front of the camera.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64)> {
        let d = p - self.eye;
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        // Screen coordinates `d·right / (z s)` and `d·up / (z s)` (no `z` when orthographic)
        // in `[-1, 1]` over the height, to pixels: one division, not four (the predicate
        // projects eight corners of every volume it restricts rays to).
        let s = match self.projection {
            Projection::Pinhole { .. } => z * self.half_height,
            Projection::Orthographic { .. } => self.half_height,
        };
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let k = 0.5 * h / s;
        Some((
            d.dot(self.right) * k + 0.5 * w,
            0.5 * h - d.dot(self.up) * k,
        ))
    }

    /// The offsets in `[0, 1)²` of pixel `(px, py)`'s samples: its centre for one sample,
    /// otherwise one jittered point per stratum of an `n × n` grid, from a hash of the pixel
    /// and the seed (so the image does not depend on the order or the thread count).
    pub fn sample_offsets(&self, px: u32, py: u32) -> impl Iterator<Item = (f64, f64)> + '_ {
        let n = self.samples.max(1);
        (0..n * n).map(move |k| {
            if n == 1 {
                return (0.5, 0.5);
            }
            let (i, j) = (k % n, k / n);
            let h = hash(self.seed ^ (u64::from(px) << 40) ^ (u64::from(py) << 20) ^ u64::from(k));
            let (jx, jy) = (
                (h >> 11) as f64 / (1u64 << 53) as f64,
                (hash(h) >> 11) as f64 / (1u64 << 53) as f64,
            );
            (
                (f64::from(i) + jx) / f64::from(n),
                (f64::from(j) + jy) / f64::from(n),
            )
        })
    }
}

fn hash(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The widest triangle, in pixels across either axis of the screen, that
/// [`RaySet::passes_through`] looks at. The bunny at 1080p (paper criterion): at 3 pixels,
/// 604 k of the 900 k leaves its fifth pass asked were passed through, and 509 k of those
/// had their subsets made anyway for their children; at 2 pixels, 158 k and 64 k.
const PASS_THROUGH_MAX_SPAN: f64 = 2.0;

/// The sample rays of a rectangle of pixels `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug)]
pub struct SampleRect<'a> {
    camera: &'a Camera,
    /// The pixels.
    pub rect: Rect,
    /// The occlusion bounds of the frame's rays, if known.
    depth: Option<&'a DepthBounds>,
}

impl RaySet for SampleRect<'_> {
    fn restrict(&self, volume: &BoundingVolume) -> Option<Self> {
        let cam = self.camera;
        // Samples lie anywhere in their pixel, so not only centres.
        let rect = restrict_rect(
            self.rect,
            volume,
            false,
            |p| cam.project(p),
            |x, y| {
                cam.sample_offsets(x, y).any(|(dx, dy)| {
                    let (o, d) = cam.ray(f64::from(x) + dx, f64::from(y) + dy);
                    volume.ray_interval(o, d, f64::INFINITY).is_some()
                })
            },
        )?;
        Some(SampleRect {
            camera: cam,
            rect,
            depth: self.depth,
        })
    }

    fn passes_through(&self, corners: [DVec3; 3]) -> bool {
        let cam = self.camera;
        let mut p = [(0.0, 0.0); 3];
        for (q, &c) in p.iter_mut().zip(&corners) {
            match cam.project(c) {
                Some(x) => *q = x,
                None => return false,
            }
        }
        let [a, b, c] = p;
        let (lx, hx) = (a.0.min(b.0).min(c.0), a.0.max(b.0).max(c.0));
        let (ly, hy) = (a.1.min(b.1).min(c.1), a.1.max(b.1).max(c.1));
        // Only small triangles are worth it: a larger one's children are tested too, and
        // they need its subset, which is then made anyway. (Written so that NaN says no.)
        if !(hx - lx <= PASS_THROUGH_MAX_SPAN && hy - ly <= PASS_THROUGH_MAX_SPAN) {
            return false;
        }
        // The pixels of this set whose samples can lie in the triangle's box: with one
        // sample a pixel, those whose centres do (often none: most such triangles are about
        // a pixel wide).
        let (r, centres) = (self.rect, cam.samples <= 1);
        let (Some((x0, x1)), Some((y0, y1))) = (
            pixel_span(lx, hx, r.x0, r.x1, centres),
            pixel_span(ly, hy, r.y0, r.y1, centres),
        ) else {
            return false;
        };
        // Each edge's side of a sample `(x, y)` as `u x + v y + w`, positive inside (the sign
        // of twice the signed area makes it so for either winding). A sample must be
        // `CLEAR` pixels inside each edge, far above the rounding of a projection or a ray
        // (about 1e-12 pixels at these scales), so that its ray meets the triangle's inside,
        // and so every volume that holds the triangle: `(u x + v y + w)² > CLEAR² (u² + v²)`.
        const CLEAR: f64 = 1e-6;
        let area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
        // Degenerate (or NaN) on screen: say no.
        if area.abs().partial_cmp(&1e-12) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let sign = area.signum();
        let edge = |p: (f64, f64), q: (f64, f64)| {
            let (u, v) = (sign * (p.1 - q.1), sign * (q.0 - p.0));
            (u, v, -(u * p.0 + v * p.1), CLEAR * CLEAR * (u * u + v * v))
        };
        let edges = [edge(a, b), edge(b, c), edge(c, a)];
        let inside = |x: f64, y: f64| {
            edges.iter().all(|&(u, v, w, clear2)| {
                let e = u * x + v * y + w;
                e > 0.0 && e * e > clear2
            })
        };
        (y0..y1).any(|y| {
            (x0..x1).any(|x| {
                cam.sample_offsets(x, y)
                    .any(|(dx, dy)| inside(f64::from(x) + dx, f64::from(y) + dy))
            })
        })
    }

    fn occluded(&self, volume: &BoundingVolume) -> bool {
        let Some(depth) = self.depth else {
            return false;
        };
        // Large rectangles are kept whole by `restrict`: their leaves' children are asked.
        let r = self.rect;
        if r.len() > EXACT_TEST_MAX_PIXELS as usize {
            return false;
        }
        // Where each pixel's sample rays first enter the volume, once.
        let cam = self.camera;
        let mut entries = [(0u32, 0u32, 0f64); EXACT_TEST_MAX_PIXELS as usize];
        let mut n = 0;
        for (x, y) in (r.y0..r.y1).flat_map(|y| (r.x0..r.x1).map(move |x| (x, y))) {
            let enter = cam
                .sample_offsets(x, y)
                .filter_map(|(dx, dy)| {
                    let (o, d) = cam.ray(f64::from(x) + dx, f64::from(y) + dy);
                    volume
                        .ray_interval(o, d, f64::INFINITY)
                        .map(|(enter, _)| enter)
                })
                .reduce(f64::min);
            if let Some(e) = enter {
                entries[n] = (x, y, e);
                n += 1;
            }
        }
        let entries = &entries[..n];
        // Seen if entered before a pixel's nearest first hit now (the cheap test), or else
        // before its bound.
        !(entries
            .iter()
            .any(|&(x, y, e)| e <= depth.nearest_hit(x, y))
            || entries.iter().any(|&(x, y, e)| e <= depth.pixel(x, y)))
    }
}

impl Camera {
    /// The angle one pixel subtends (pinhole), or for an orthographic camera one pixel's
    /// height seen from the eye at the target's distance.
    fn pixel_angle(&self) -> f64 {
        match self.projection {
            Projection::Pinhole { .. } => 2.0 * self.half_height.atan() / f64::from(self.height),
            Projection::Orthographic { height } => {
                height / f64::from(self.height) / self.focus.max(1e-300)
            }
        }
    }
}

impl<'a> View for &'a Camera {
    type Rays = SampleRect<'a>;
    fn eye(&self) -> DVec3 {
        self.eye
    }
    fn angular_resolution(&self) -> f64 {
        self.pixel_angle() * self.tolerance
    }
    fn pixel_size(&self, volume: &BoundingVolume) -> f64 {
        match self.projection {
            // The nearest point is where a pixel is smallest (rays diverge from the eye).
            Projection::Pinhole { .. } => volume.distance_to(self.eye) * self.pixel_angle(),
            Projection::Orthographic { height } => height / f64::from(self.height),
        }
    }
    fn sight(&self, p: DVec3) -> DVec3 {
        match self.projection {
            Projection::Pinhole { .. } => (p - self.eye).normalize_or_zero(),
            Projection::Orthographic { .. } => self.forward,
        }
    }
    fn rays(&self) -> SampleRect<'a> {
        SampleRect {
            camera: self,
            rect: Rect::full(self.width, self.height),
            depth: None,
        }
    }
}

/// The camera as a [`View`] whose rays know how far they can see ([`DepthBounds`]):
/// refinement then culls what lies behind the first surface ([`RaySet::occluded`]).
#[derive(Clone, Copy, Debug)]
pub struct OccludedView<'a> {
    /// The camera.
    pub camera: &'a Camera,
    /// Its rays' bounds, traced for this camera.
    pub depth: &'a DepthBounds,
}

impl<'a> View for OccludedView<'a> {
    type Rays = SampleRect<'a>;
    fn eye(&self) -> DVec3 {
        self.camera.eye
    }
    fn angular_resolution(&self) -> f64 {
        View::angular_resolution(&self.camera)
    }
    fn pixel_size(&self, volume: &BoundingVolume) -> f64 {
        View::pixel_size(&self.camera, volume)
    }
    fn sight(&self, p: DVec3) -> DVec3 {
        View::sight(&self.camera, p)
    }
    fn rays(&self) -> SampleRect<'a> {
        SampleRect {
            depth: Some(self.depth),
            ..View::rays(&self.camera)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use subtrace_subdiv::View;

    #[test]
    fn pixel_centre_rays_go_row_by_row_through_the_centres() {
        let c = Camera::new(
            DVec3::new(1.0, 2.0, 8.0),
            DVec3::ZERO,
            DVec3::Y,
            Projection::Pinhole { fov_y_deg: 45.0 },
            7,
            5,
        )
        .unwrap();
        let rays = c.pixel_centre_rays();
        assert_eq!(rays.len(), 35);
        for (i, &(o, d)) in rays.iter().enumerate() {
            let (x, y) = ((i % 7) as f64 + 0.5, (i / 7) as f64 + 0.5);
            let (eo, ed) = c.ray(x, y);
            assert_eq!((o, d), (eo.as_vec3(), ed.as_vec3()), "pixel {i}");
        }
    }

    #[test]
    fn projection_round_trips_for_both_cameras() {
        for projection in [
            Projection::Pinhole { fov_y_deg: 45.0 },
            Projection::Orthographic { height: 3.0 },
        ] {
            let c = Camera::new(
                DVec3::new(1.0, 2.0, 8.0),
                DVec3::ZERO,
                DVec3::Y,
                projection,
                80,
                60,
            )
            .unwrap();
            for (x, y) in [(0.5, 0.5), (40.0, 30.0), (79.25, 3.75)] {
                let (o, d) = c.ray(x, y);
                let (px, py) = c.project(o + 5.0 * d).unwrap();
                assert!(
                    (px - x).abs() < 1e-9 && (py - y).abs() < 1e-9,
                    "{projection:?}"
                );
            }
            // The centre ray goes to the target.
            let (o, d) = c.ray(40.0, 30.0);
            assert!((o + d * (DVec3::ZERO - o).dot(d) - DVec3::ZERO).length() < 1e-9);
        }
    }

    fn camera(samples: u32) -> Camera {
        camera_with(samples, Projection::Pinhole { fov_y_deg: 40.0 })
    }

    fn camera_with(samples: u32, projection: Projection) -> Camera {
        let mut c = Camera::new(
            DVec3::new(0.0, 0.0, 5.0),
            DVec3::ZERO,
            DVec3::Y,
            projection,
            64,
            48,
        )
        .unwrap();
        c.samples = samples;
        c
    }

    #[test]
    fn ray_sets_find_the_pixels_of_boxes_in_view_and_none_behind_or_aside() {
        let c = camera(1);
        let all = (&c).rays();
        let small = BoundingVolume::of_points([DVec3::splat(-0.05), DVec3::splat(0.05)]).unwrap();
        let r = all.restrict(&small).expect("the centre box is seen");
        assert!(
            r.rect.len() < 16 && r.rect.x0 <= 32 && r.rect.x1 >= 32,
            "{r:?}"
        );
        let behind =
            BoundingVolume::of_points([DVec3::new(0.0, 0.0, 6.0), DVec3::new(0.1, 0.1, 6.1)])
                .unwrap();
        assert!(all.restrict(&behind).is_none());
        let off =
            BoundingVolume::of_points([DVec3::new(10.0, 0.0, 0.0), DVec3::new(10.1, 0.1, 0.1)])
                .unwrap();
        assert!(all.restrict(&off).is_none());
        // A box around the eye is hit by every ray.
        let around =
            BoundingVolume::of_points([DVec3::new(-1.0, -1.0, 4.0), DVec3::new(1.0, 1.0, 6.0)])
                .unwrap();
        assert_eq!(all.restrict(&around).unwrap().rect.len(), 64 * 48);
        assert!(((&c).angular_resolution() - 40f64.to_radians() / 48.0).abs() < 1e-15);
    }

    #[test]
    fn restricted_ray_sets_keep_every_sample_ray_that_hits_the_volume() {
        // Random boxes with slabs, near and far, small and large, against a brute-force scan
        // of every pixel's sample rays: no hitting ray is dropped, and "none" is exact.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut unit = || {
            state = hash(state);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut hit_sets, mut empty_sets) = (0, 0);
        let projections = [
            Projection::Pinhole { fov_y_deg: 40.0 },
            Projection::Orthographic { height: 3.0 },
        ];
        for (samples, projection) in [
            (1, projections[0]),
            (2, projections[0]),
            (1, projections[1]),
        ] {
            let c = camera_with(samples, projection);
            for _ in 0..200 {
                let centre = DVec3::new(4.0 * unit() - 2.0, 3.0 * unit() - 1.5, 6.0 * unit() - 4.0);
                let size = 0.01 + unit().powi(3) * 2.0;
                let p: Vec<DVec3> = (0..4)
                    .map(|_| centre + size * DVec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5))
                    .collect();
                let n = DVec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5).normalize();
                let vol = BoundingVolume::of_points(p.iter().copied())
                    .unwrap()
                    .with_slab(n, p.iter().copied());
                let got = (&c).rays().restrict(&vol);
                for y in 0..c.height {
                    for x in 0..c.width {
                        let hits = c.sample_offsets(x, y).any(|(dx, dy)| {
                            let (o, d) = c.ray(f64::from(x) + dx, f64::from(y) + dy);
                            vol.ray_interval(o, d, f64::INFINITY).is_some()
                        });
                        if hits {
                            let r = got.expect("a hitting ray, so a set").rect;
                            assert!(
                                (r.x0..r.x1).contains(&x) && (r.y0..r.y1).contains(&y),
                                "pixel ({x}, {y}) hits {vol:?} but lies outside {r:?}"
                            );
                        }
                    }
                }
                if got.is_some() {
                    hit_sets += 1;
                } else {
                    empty_sets += 1;
                }
            }
        }
        assert!(
            hit_sets > 50 && empty_sets > 50,
            "{hit_sets} hit, {empty_sets} empty"
        );
    }

    /// Whether the ray `o + t d` meets the triangle `[a, b, c]` at `t > 0` with every
    /// barycentric coordinate above `margin` (Möller–Trumbore in f64).
    fn meets_inside(o: DVec3, d: DVec3, [a, b, c]: [DVec3; 3], margin: f64) -> bool {
        let (e1, e2) = (b - a, c - a);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-300 {
            return false;
        }
        let s = o - a;
        let u = s.dot(p) / det;
        let q = s.cross(e1);
        let v = d.dot(q) / det;
        let t = e2.dot(q) / det;
        t > 0.0 && u > margin && v > margin && 1.0 - u - v > margin
    }

    #[test]
    fn a_set_whose_ray_passes_through_a_triangle_finds_rays_for_every_volume_holding_it() {
        // Random triangles about a pixel wide, near and far, inside and across the edge of
        // the view and of a random part of it, on both projections and with 1 and 4 samples
        // a pixel. Where `passes_through` says yes, a sample ray of the set meets the
        // triangle's inside (brute force over the set's pixels), and `restrict` finds rays
        // for the tightest volumes that hold it: the triangle's box, and that box cut by the
        // triangle's own plane (a slab of zero width), with and without more points.
        let mut rng = subtrace_fixtures::Rng::new(0x6a09_e667_f3bc_c908);
        let mut unit = || rng.unit();
        let projections = [
            Projection::Pinhole { fov_y_deg: 40.0 },
            Projection::Orthographic { height: 3.0 },
        ];
        let (mut yes, mut no_but_hit, mut no) = (0, 0, 0);
        for (samples, projection) in [
            (1, projections[0]),
            (2, projections[0]),
            (1, projections[1]),
        ] {
            let c = camera_with(samples, projection);
            let full = (&c).rays();
            for k in 0..3000 {
                let set = if k % 3 == 0 {
                    let (x0, y0) = ((unit() * 60.0) as u32, (unit() * 44.0) as u32);
                    let (x1, y1) = (
                        x0 + 1 + (unit() * 8.0) as u32,
                        y0 + 1 + (unit() * 8.0) as u32,
                    );
                    SampleRect {
                        rect: Rect { x0, y0, x1, y1 },
                        ..full
                    }
                } else {
                    full
                };
                // A point on the ray through a random spot of (or just beside) the set.
                let r = set.rect;
                let (sx, sy) = (
                    f64::from(r.x0) - 1.0 + unit() * f64::from(r.x1 - r.x0 + 2),
                    f64::from(r.y0) - 1.0 + unit() * f64::from(r.y1 - r.y0 + 2),
                );
                let (o, d) = c.ray(sx, sy);
                let depth = 1.0 + 7.0 * unit();
                let centre = o + depth * d;
                // About a pixel at that depth, a third of them wider than the test looks at.
                let pixel = match projection {
                    Projection::Pinhole { .. } => depth * c.pixel_angle(),
                    Projection::Orthographic { height } => height / f64::from(c.height),
                };
                let size = pixel * (0.3 + 2.5 * unit());
                let tri: [DVec3; 3] = std::array::from_fn(|_| {
                    centre + size * DVec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5)
                });
                let hit = (r.y0..r.y1).any(|y| {
                    (r.x0..r.x1).any(|x| {
                        c.sample_offsets(x, y).any(|(dx, dy)| {
                            let (o, d) = c.ray(f64::from(x) + dx, f64::from(y) + dy);
                            meets_inside(o, d, tri, 1e-9)
                        })
                    })
                });
                if !set.passes_through(tri) {
                    if hit {
                        no_but_hit += 1;
                    } else {
                        no += 1;
                    }
                    continue;
                }
                yes += 1;
                assert!(hit, "no ray of {r:?} meets {tri:?}, yet it passes through");
                let bx = BoundingVolume::of_points(tri).unwrap();
                let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
                let more = tri[0] + 3.0 * size * DVec3::new(unit(), unit(), unit());
                let volumes = [
                    bx,
                    bx.with_slab(n, tri),
                    BoundingVolume::of_points([tri[0], tri[1], tri[2], more])
                        .unwrap()
                        .with_slab(n, [tri[0], tri[1], tri[2], more]),
                ];
                for v in volumes {
                    assert!(
                        set.restrict(&v).is_some(),
                        "a ray of {r:?} passes through {tri:?}, but none hits {v:?}"
                    );
                }
            }
        }
        assert!(
            yes > 1000 && no > 1000 && no_but_hit > 100,
            "{yes} pass, {no} miss, {no_but_hit} hit but not told"
        );
        // Larger triangles are not looked at.
        let c = camera_with(1, projections[0]);
        let wide = [
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            DVec3::Y,
        ];
        assert!(!(&c).rays().passes_through(wide));
    }

    #[test]
    fn bad_cameras_are_errors() {
        let p = Projection::Pinhole { fov_y_deg: 45.0 };
        assert_eq!(
            Camera::new(DVec3::Z, DVec3::ZERO, DVec3::Y, p, 0, 10),
            Err(CameraError::EmptyImage(0, 10))
        );
        assert!(
            Camera::new(
                DVec3::Z,
                DVec3::ZERO,
                DVec3::Y,
                Projection::Pinhole { fov_y_deg: 180.0 },
                1,
                1
            )
            .is_err()
        );
        assert!(Camera::new(DVec3::Z, DVec3::ZERO, DVec3::Z, p, 1, 1).is_err());
        assert!(Camera::new(DVec3::Z, DVec3::Z, DVec3::Y, p, 1, 1).is_err());
    }

    #[test]
    fn stratified_samples_cover_each_stratum_once_and_repeat_by_seed() {
        let mut c = Camera::new(
            DVec3::Z,
            DVec3::ZERO,
            DVec3::Y,
            Projection::Pinhole { fov_y_deg: 45.0 },
            4,
            4,
        )
        .unwrap();
        assert_eq!(c.sample_offsets(1, 1).collect::<Vec<_>>(), vec![(0.5, 0.5)]);
        c.samples = 3;
        let s: Vec<(f64, f64)> = c.sample_offsets(2, 3).collect();
        assert_eq!(s.len(), 9);
        for (k, (x, y)) in s.iter().enumerate() {
            assert_eq!(((x * 3.0) as usize, (y * 3.0) as usize), (k % 3, k / 3));
        }
        assert_eq!(s, c.sample_offsets(2, 3).collect::<Vec<_>>());
        assert_ne!(s, c.sample_offsets(3, 2).collect::<Vec<_>>());
    }
}
