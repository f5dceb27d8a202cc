//! What refinement needs of the camera: the eye, the angular resolution `ε_d`, and the
//! frame's rays as a set that answers "does any ray of this set hit this volume" and hands
//! a child the subset that hits its volume, so refinement costs about rays × depth, not
//! rays × triangles (and, where it can tell, "does a ray of this set pass through this
//! triangle", which spares the paper's `P` a volume). The renderer's cameras implement
//! [`View`] (with [`restrict_rect`] and [`pixel_span`] for their pixel rectangles);
//! [`EverythingView`] and [`AllRays`] are simple ones for tests and tools.

use glam::DVec3;

use crate::bounds::BoundingVolume;

/// A set of rays of one frame.
pub trait RaySet: Clone + Send + Sync {
    /// The subset of these rays that hit `volume`, or `None` if none does. It may be a
    /// superset of the exact subset (it is only ever used to answer [`RaySet::restrict`]
    /// again), but `None` must mean that no ray hits.
    fn restrict(&self, volume: &BoundingVolume) -> Option<Self>;

    /// Whether every ray of this set that hits `volume` meets it only beyond a distance
    /// the first surface of the final image along that ray cannot lie beyond, so nothing in
    /// `volume` can be seen by these rays (`docs/algorithm.md`, "Visibility"). A set that
    /// knows no such distances answers `false`, the default; `true` must be a proof.
    fn occluded(&self, volume: &BoundingVolume) -> bool {
        let _ = volume;
        false
    }

    /// Whether some ray of this set passes through the inside of the triangle `corners`,
    /// clear of its edges: then [`RaySet::restrict`] of every convex volume that holds the
    /// triangle is `Some`, and the paper's `P` can answer without the volume
    /// (`docs/algorithm.md`, "The selection predicate P"). `true` must be a proof of that;
    /// a set that cannot tell answers `false`, the default.
    fn passes_through(&self, corners: [DVec3; 3]) -> bool {
        let _ = corners;
        false
    }
}

/// The camera as refinement sees it.
pub trait View: Sync {
    /// The rays of this frame.
    type Rays: RaySet;
    /// The eye position.
    fn eye(&self) -> DVec3;
    /// `ε_d`: the angle one pixel subtends times the tolerance, in radians.
    fn angular_resolution(&self) -> f64;
    /// The size in world units of one pixel at the point of `volume` nearest the eye (for
    /// the error criterion). Default: that distance times `ε_d`, zero for a volume around
    /// the eye.
    fn pixel_size(&self, volume: &BoundingVolume) -> f64 {
        volume.distance_to(self.eye()) * self.angular_resolution()
    }
    /// The unit direction of the frame's rays through the point `p` (from the eye by
    /// default; an orthographic view's is its axis).
    fn sight(&self, p: DVec3) -> DVec3 {
        (p - self.eye()).normalize_or_zero()
    }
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

/// The pixels `first..last` of `from..to`, along one axis of the image, whose rays can pass
/// through the interval `[lo, hi]` of continuous pixel coordinates: with `centres`, those
/// whose centres (`i + 0.5`) lie in it; otherwise every pixel `[i, i + 1)` that meets it.
/// `None` if there is none.
pub fn pixel_span(lo: f64, hi: f64, from: u32, to: u32, centres: bool) -> Option<(u32, u32)> {
    let (first, last) = if centres {
        ((lo - 0.5).ceil(), (hi - 0.5).floor() + 1.0)
    } else {
        (lo.floor(), hi.floor() + 1.0)
    };
    let (first, last) = (first.max(f64::from(from)), last.min(f64::from(to)));
    (first < last).then_some((first as u32, last as u32))
}

/// The part of `rect` whose rays can hit `volume`, for a camera that projects points to
/// continuous pixel coordinates with `project`, `None` for a point on or behind the plane
/// through the eye across its view direction (where its rays start). With `centres`, a
/// pixel's rays pass through its centre (`i + 0.5`); otherwise anywhere in `[i, i + 1)`.
/// `None` if no ray hits: the volume is behind the camera plane, projects outside, or (for
/// small rectangles) `hits(x, y)` is false for every pixel.
pub fn restrict_rect(
    rect: Rect,
    volume: &BoundingVolume,
    centres: bool,
    project: impl Fn(DVec3) -> Option<(f64, f64)>,
    hits: impl Fn(u32, u32) -> bool,
) -> Option<Rect> {
    // Each corner projected once. Where the box crosses the camera plane, the whole
    // rectangle is kept.
    let (mut lx, mut ly, mut hx, mut hy) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    let mut behind = 0;
    for c in volume.corners() {
        match project(c) {
            Some((x, y)) => (lx, ly, hx, hy) = (lx.min(x), ly.min(y), hx.max(x), hy.max(y)),
            None => behind += 1,
        }
    }
    let r = match behind {
        8 => return None, // every ray leaves the eye forwards
        0 => {
            let (x0, x1) = pixel_span(lx, hx, rect.x0, rect.x1, centres)?;
            let (y0, y1) = pixel_span(ly, hy, rect.y0, rect.y1, centres)?;
            Rect { x0, y0, x1, y1 }
        }
        _ => rect,
    };
    if r.len() > EXACT_TEST_MAX_PIXELS as usize {
        return Some(r);
    }
    if r.is_empty() {
        return None;
    }
    // The centre pixel first: where some ray hits a small volume, the centre's usually does
    // (bunny 1080p, paper criterion: 6.5 pixels tested a call in row order, 2.0 so; 97 % of
    // the calls hit). Which pixels are tested first does not change the answer.
    let (cx, cy) = (r.x0 + (r.x1 - r.x0) / 2, r.y0 + (r.y1 - r.y0) / 2);
    let hit = hits(cx, cy)
        || (r.y0..r.y1).any(|y| (r.x0..r.x1).any(|x| (x, y) != (cx, cy) && hits(x, y)));
    hit.then_some(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pixel_span_holds_the_pixels_whose_rays_can_cross_the_interval() {
        // Centres 1.5, 2.5 and 3.5 lie in [1.4, 3.6]; pixels 1 to 3 meet it.
        assert_eq!(pixel_span(1.4, 3.6, 0, 10, true), Some((1, 4)));
        assert_eq!(pixel_span(1.4, 3.6, 0, 10, false), Some((1, 4)));
        // No centre in [1.6, 2.4], though pixels 1 and 2 meet it.
        assert_eq!(pixel_span(1.6, 2.4, 0, 10, true), None);
        assert_eq!(pixel_span(1.6, 2.4, 0, 10, false), Some((1, 3)));
        // A centre on an end counts.
        assert_eq!(pixel_span(2.5, 2.5, 0, 10, true), Some((2, 3)));
        // Clipped to `from..to`, and empty outside it.
        assert_eq!(pixel_span(-3.0, 20.0, 2, 8, false), Some((2, 8)));
        assert_eq!(pixel_span(8.2, 9.0, 2, 8, false), None);
        assert_eq!(pixel_span(-5.0, 1.9, 2, 8, true), None);
    }
}
