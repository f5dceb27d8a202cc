//! The integrator (pbrt's `Integrator`): a frame traced in parallel bands of rows (rayon),
//! straight into the film, with an image that does not depend on the thread count, every pixel's samples averaged for the
//! beauty layer and the other layers from its first sample, and progress reported to a
//! [`Progress`] the caller supplies (the library draws nothing).

use rayon::prelude::*;

use crate::camera::Camera;
use crate::film::{Film, PixelValues};
use crate::traced::{SurfaceHit, TracedWorld};

/// Where the integrator reports how far a frame is. Called from worker threads.
pub trait Progress: Sync {
    /// A frame of `total` work units (bands of rows) begins.
    fn start(&self, total: u64);
    /// `n` more units are done.
    fn advance(&self, n: u64);
    /// The frame is done.
    fn finish(&self);
}

/// Progress that goes nowhere.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
}

impl TracedWorld {
    /// Renders a frame: every pixel's samples, averaged for the beauty layer; the other
    /// layers from each pixel's first sample.
    pub fn render(&self, camera: &Camera) -> Film {
        self.render_with(camera, &NoProgress)
    }

    /// As [`TracedWorld::render`], reporting the bands of rows done to `progress` (from
    /// the worker threads, in no particular order). Each band is traced into the film in
    /// place, so a frame holds nothing beside its film.
    pub fn render_with(&self, camera: &Camera, progress: &dyn Progress) -> Film {
        const BAND: usize = 8;
        let (w, h) = (camera.width as usize, camera.height as usize);
        let mut film = Film::new(camera.width, camera.height);
        progress.start(h.div_ceil(BAND) as u64);
        film.pixels
            .par_chunks_mut(w * BAND)
            .enumerate()
            .for_each(|(band, pixels)| {
                for (i, p) in pixels.iter_mut().enumerate() {
                    let (x, y) = (i % w, band * BAND + i / w);
                    *p = self.pixel(camera, x as u32, y as u32);
                }
                progress.advance(1);
            });
        progress.finish();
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
                        v.depth = (f64::from(hit.t) * self.scale()) as f32;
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
