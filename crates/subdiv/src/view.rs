//! What refinement needs of the camera: the eye, the angular resolution `ε_d`, and the
//! frame's rays as a set that answers "does any ray of this set hit this volume" and hands
//! a child the subset that hits its volume, so refinement costs about rays × depth, not
//! rays × triangles. The renderer implements [`View`]; [`PinholeView`] and [`AllRays`] are
//! simple ones for tests and tools.

use glam::DVec3;

use crate::bounds::BoundingVolume;

/// A set of rays of one frame.
pub trait RaySet: Clone + Send + Sync {
    /// The subset of these rays that hit `volume`, or `None` if none does. It may be a
    /// superset of the exact subset (it is only ever used to answer [`RaySet::restrict`]
    /// again), but `None` must mean that no ray hits.
    fn restrict(&self, volume: &BoundingVolume) -> Option<Self>;
}

/// The camera as refinement sees it.
pub trait View: Sync {
    /// The rays of this frame.
    type Rays: RaySet;
    /// The eye position.
    fn eye(&self) -> DVec3;
    /// `ε_d`: the angle one pixel subtends times the tolerance, in radians.
    fn angular_resolution(&self) -> f64;
    /// All rays of the frame.
    fn rays(&self) -> Self::Rays;
}

/// A ray set that hits everything (for uniform-like refinement and tests).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AllRays;

impl RaySet for AllRays {
    fn restrict(&self, _: &BoundingVolume) -> Option<Self> {
        Some(AllRays)
    }
}

/// A view with every ray and a fixed `ε_d` seen from `eye`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EverythingView {
    /// The eye.
    pub eye: DVec3,
    /// `ε_d` in radians (zero: refine to `max_level`).
    pub epsilon: f64,
}

impl View for EverythingView {
    type Rays = AllRays;
    fn eye(&self) -> DVec3 {
        self.eye
    }
    fn angular_resolution(&self) -> f64 {
        self.epsilon
    }
    fn rays(&self) -> AllRays {
        AllRays
    }
}

/// A pinhole camera with one ray through each pixel centre.
#[derive(Clone, Debug, PartialEq)]
pub struct PinholeView {
    /// The eye.
    pub eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    tan_half: f64,
    /// `ε_d` multiplier on the pixel angle.
    pub tolerance: f64,
}

impl PinholeView {
    /// A camera at `eye` looking at `target` with `up`, vertical field of view
    /// `fov_y_deg` degrees, `width × height` pixels, tolerance 1.
    ///
    /// # Panics
    ///
    /// If the image is empty, the field of view not in `(0, 180)`, or `up` parallel to the
    /// view direction.
    pub fn new(
        eye: DVec3,
        target: DVec3,
        up: DVec3,
        fov_y_deg: f64,
        width: u32,
        height: u32,
    ) -> Self {
        assert!(width > 0 && height > 0, "empty image");
        assert!(fov_y_deg > 0.0 && fov_y_deg < 180.0, "field of view");
        let forward = (target - eye).normalize();
        let right = forward
            .cross(up)
            .try_normalize()
            .expect("up is not parallel to the view");
        let up = right.cross(forward);
        Self {
            eye,
            forward,
            right,
            up,
            width,
            height,
            tan_half: (fov_y_deg.to_radians() / 2.0).tan(),
            tolerance: 1.0,
        }
    }

    /// The unit direction of the ray through pixel `(x, y)` (continuous pixel coordinates,
    /// `y` down).
    pub fn direction(&self, x: f64, y: f64) -> DVec3 {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let sx = (2.0 * x / w - 1.0) * self.tan_half * w / h;
        let sy = (1.0 - 2.0 * y / h) * self.tan_half;
        (self.forward + sx * self.right + sy * self.up).normalize()
    }

    /// The continuous pixel coordinates of `p`, if it is in front of the eye.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64)> {
        let d = p - self.eye;
        let z = d.dot(self.forward);
        if z <= 1e-12 * d.length().max(1e-300) {
            return None;
        }
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let sx = d.dot(self.right) / (z * self.tan_half * w / h);
        let sy = d.dot(self.up) / (z * self.tan_half);
        Some(((sx + 1.0) * w / 2.0, (1.0 - sy) * h / 2.0))
    }
}

/// A rectangle of pixels `[x0, x1) × [y0, y1)` of a [`PinholeView`]: the rays through
/// their centres.
#[derive(Clone, Copy, Debug)]
pub struct PixelRect<'a> {
    view: &'a PinholeView,
    /// The pixels.
    pub rect: Rect,
}

impl PixelRect<'_> {
    /// The number of rays.
    pub fn len(&self) -> usize {
        self.rect.len()
    }

    /// Whether the rectangle is empty.
    pub fn is_empty(&self) -> bool {
        self.rect.len() == 0
    }
}

/// Rectangles of at most this many pixels are tested ray by ray; larger ones are kept whole
/// (a conservative answer: the volume is large on screen, and its children are tested
/// exactly once they are small).
pub const EXACT_TEST_MAX_PIXELS: u32 = 256;

/// A rectangle of pixels `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// One past the right column.
    pub x1: u32,
    /// One past the bottom row.
    pub y1: u32,
}

impl Rect {
    /// The whole image of `width × height` pixels.
    pub fn full(width: u32, height: u32) -> Self {
        Self {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// The number of pixels.
    pub fn len(&self) -> usize {
        self.x1.saturating_sub(self.x0) as usize * self.y1.saturating_sub(self.y0) as usize
    }

    /// Whether it holds no pixel.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The part of `rect` whose rays can hit `volume`, for a camera looking along `forward`
/// from `eye` that projects points to continuous pixel coordinates with `project`. With
/// `centres`, a pixel's rays pass through its centre (`i + 0.5`); otherwise anywhere in
/// `[i, i + 1)`. `None` if no ray hits: the volume is behind the camera plane, projects
/// outside, or (for small rectangles) `hits(x, y)` is false for every pixel.
pub fn restrict_rect(
    rect: Rect,
    volume: &BoundingVolume,
    eye: DVec3,
    forward: DVec3,
    centres: bool,
    project: impl Fn(DVec3) -> Option<(f64, f64)>,
    hits: impl Fn(u32, u32) -> bool,
) -> Option<Rect> {
    let corners = volume.corners();
    let depth = |c: &DVec3| (*c - eye).dot(forward);
    if corners.iter().all(|c| depth(c) <= 0.0) {
        return None; // every ray leaves the eye forwards
    }
    let mut r = rect;
    if corners.iter().all(|c| depth(c) > 0.0) {
        let (mut lx, mut ly, mut hx, mut hy) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for c in &corners {
            let Some((x, y)) = project(*c) else {
                return Some(rect); // at the eye plane: keep the whole rectangle
            };
            (lx, ly, hx, hy) = (lx.min(x), ly.min(y), hx.max(x), hy.max(y));
        }
        let shift = if centres { 0.5 } else { 0.0 };
        let clamp = |t: f64, lo: u32, hi: u32| t.clamp(f64::from(lo), f64::from(hi)) as u32;
        let first = |t: f64| {
            if centres {
                (t - shift).ceil()
            } else {
                t.floor()
            }
        };
        r.x0 = clamp(first(lx), rect.x0, rect.x1);
        r.x1 = clamp((hx - shift).floor() + 1.0, rect.x0, rect.x1);
        r.y0 = clamp(first(ly), rect.y0, rect.y1);
        r.y1 = clamp((hy - shift).floor() + 1.0, rect.y0, rect.y1);
        if r.x0 >= r.x1 || r.y0 >= r.y1 {
            return None;
        }
    }
    if r.len() > EXACT_TEST_MAX_PIXELS as usize {
        return Some(r);
    }
    (r.y0..r.y1)
        .any(|y| (r.x0..r.x1).any(|x| hits(x, y)))
        .then_some(r)
}

impl RaySet for PixelRect<'_> {
    fn restrict(&self, volume: &BoundingVolume) -> Option<Self> {
        let v = self.view;
        let rect = restrict_rect(
            self.rect,
            volume,
            v.eye,
            v.forward,
            true,
            |p| v.project(p),
            |x, y| {
                let d = v.direction(f64::from(x) + 0.5, f64::from(y) + 0.5);
                volume.ray_interval(v.eye, d, f64::INFINITY).is_some()
            },
        )?;
        Some(PixelRect { view: v, rect })
    }
}

/// [`PinholeView`] as a [`View`] (borrowed, so its ray sets can refer to it).
impl<'a> View for &'a PinholeView {
    type Rays = PixelRect<'a>;
    fn eye(&self) -> DVec3 {
        self.eye
    }
    fn angular_resolution(&self) -> f64 {
        2.0 * self.tan_half.atan() / f64::from(self.height) * self.tolerance
    }
    fn rays(&self) -> PixelRect<'a> {
        PixelRect {
            view: self,
            rect: Rect::full(self.width, self.height),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_round_trips_and_rects_find_their_boxes() {
        let v = PinholeView::new(
            DVec3::new(0.0, 0.0, 5.0),
            DVec3::ZERO,
            DVec3::Y,
            40.0,
            64,
            48,
        );
        for (x, y) in [(0.5, 0.5), (32.0, 24.0), (63.5, 10.25)] {
            let p = v.eye + 3.0 * v.direction(x, y);
            let (px, py) = v.project(p).unwrap();
            assert!((px - x).abs() < 1e-9 && (py - y).abs() < 1e-9);
        }
        let view = &v;
        let all = view.rays();
        let small = BoundingVolume::of_points([DVec3::splat(-0.05), DVec3::splat(0.05)]).unwrap();
        let r = all.restrict(&small).expect("the centre box is seen");
        assert!(r.len() < 16 && r.rect.x0 <= 32 && r.rect.x1 >= 32, "{r:?}");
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
        assert_eq!(all.restrict(&around).unwrap().len(), 64 * 48);
        assert!((view.angular_resolution() - 40f64.to_radians() / 48.0).abs() < 1e-15);
    }
}
