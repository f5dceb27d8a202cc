//! The error criterion of `P` (beyond the paper, `docs/algorithm.md`, "The error
//! criterion"): a leaf is split while what the image would show of it is wrong by more than
//! a tolerance, not while it merely looks larger than a pixel. Three bounds, each per leaf:
//!
//! - **Geometry**: `G(t)`, a bound on the distance, along the flat triangle's normal, between
//!   the leaf's limit patch and the flat triangle through its limit corners (what is
//!   tessellated), in world units, compared with the size of a pixel at the nearest point of
//!   the leaf's volume. Counting the whole normal distance makes it hold at silhouettes,
//!   where the displacement along the normal is seen in full.
//! - **Shading**: the spread of the limit normals at the corners (interpolated normals move
//!   highlights when it is large), for leaves larger than a pixel.
//! - **Lights**: leaves larger than `terminator_pixels` whose corner normals straddle
//!   `n·l = 0` for a light, so shadow terminators do not show flat geometry.

use glam::DVec3;

use crate::bounds::ring_detail;
use crate::fan::{FanEdge, FanVertex, Patch, PatchEdge};
use crate::hierarchy::{Hierarchy, Tri};
use crate::scheme::Scheme;
use crate::stencil;

/// A light whose terminator the error criterion refines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightSource {
    /// Parallel light; `towards` points from the surface to the light.
    Directional {
        /// The unit direction towards the light.
        towards: DVec3,
    },
    /// A point light.
    Point {
        /// Its position.
        position: DVec3,
    },
}

impl LightSource {
    /// The unit direction from `p` towards the light (zero at the light itself).
    pub fn towards(&self, p: DVec3) -> DVec3 {
        match *self {
            LightSource::Directional { towards } => towards.normalize_or_zero(),
            LightSource::Point { position } => (position - p).normalize_or_zero(),
        }
    }
}

/// The tolerances of the error criterion.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorCriterion {
    /// `G(t)` allowed, in pixels at the nearest point of the leaf's volume. Default 1.
    pub geometry_pixels: f64,
    /// The largest angle between two corner normals of a leaf larger than a pixel, in
    /// degrees. Default 5.
    pub normal_degrees: f64,
    /// Lights whose terminators are refined. Default none.
    pub lights: Vec<LightSource>,
    /// Leaves straddling a terminator are split while larger than this many pixels.
    /// Default 1.
    pub terminator_pixels: f64,
}

impl Default for ErrorCriterion {
    fn default() -> Self {
        Self {
            geometry_pixels: 1.0,
            normal_degrees: 5.0,
            lights: Vec::new(),
            terminator_pixels: 1.0,
        }
    }
}

/// Which predicate `P` splits by.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Criterion {
    /// The paper's: split while `ε(t) > ε_d`, the leaf's angular size above the view's
    /// angular resolution.
    #[default]
    Paper,
    /// Split while the image would show an error above the tolerances.
    Error(ErrorCriterion),
}

/// The flat triangle of leaf `tri` as tessellated: its limit corners, with the unit normal
/// of their plane (`None` for a degenerate one).
fn flat(h: &Hierarchy, tri: &Tri) -> ([DVec3; 3], Option<DVec3>) {
    let p = tri.v.map(|lv| h.identity(lv).limit);
    (p, (p[1] - p[0]).cross(p[2] - p[0]).try_normalize())
}

/// `G(t)` of leaf `tri`, in world units, from the corner fans `patch` holds of `at` (the
/// leaf itself or its nearest ancestor whose fans are complete). `None` when the bound
/// cannot be made here (a degenerate flat triangle, or butterfly fans missing): split.
///
/// Loop: the limit patch over `at` lies in the union of its four children's level-`k + 1`
/// 1-ring hulls (Loop's weights are non-negative), and those 1-rings consist of the vertex
/// points of `at`'s corners and the edge points of every edge at a corner, all made from the
/// corner fans. The leaf's patch is part of `at`'s, so its distance to the leaf's flat plane
/// is at most the largest distance of those points. Butterfly: the largest distance of the
/// six level-`k + 1` points of `at` plus the volume's growth, twice its 1-ring's largest
/// detail (`crate::bounds`).
pub(crate) fn geometric_bound(
    h: &Hierarchy,
    tri: &Tri,
    at: &Tri,
    patch: &mut Patch,
    scratch: &mut Vec<DVec3>,
) -> Option<f64> {
    let (p, n) = flat(h, tri);
    let n = n?;
    let dist = |q: DVec3| n.dot(q - p[0]).abs();
    let mut g: f64 = 0.0;
    match h.scheme {
        Scheme::Loop => {
            for fan in &patch.fans {
                let v = FanVertex { h, fan };
                g = g.max(dist(stencil::vertex_point(Scheme::Loop, &v, scratch)));
                for j in 0..fan.ring.len() {
                    g = g.max(dist(stencil::loop_edge_point(&FanEdge { h, fan, j })));
                }
            }
            Some(g)
        }
        Scheme::Butterfly => {
            let Patch {
                fans,
                masks,
                scratch: ring_fans,
            } = patch;
            for j in 0..3 {
                g = g.max(dist(h.pos(at.v[j])));
                let edge = PatchEdge::new(h, at, fans, j);
                g = g.max(dist(stencil::butterfly_edge_point(&edge, masks)));
            }
            Some(g + 2.0 * ring_detail(h, fans, masks, ring_fans)?)
        }
    }
}

/// The largest angle between two of the leaf's corner normals (Loop's limit normals; for
/// the butterfly, whose normals the tessellation makes, the normals of the four level-`k+1`
/// sub-triangles of `at`, whose fans `patch` holds: the leaf or an ancestor), in radians.
/// `None` when a normal is missing.
pub(crate) fn normal_spread(h: &Hierarchy, t: &Tri, at: &Tri, patch: &mut Patch) -> Option<f64> {
    let normals: Vec<DVec3> = match h.scheme {
        Scheme::Loop => {
            t.v.iter()
                .map(|&lv| h.identity(lv).normal.try_normalize())
                .collect::<Option<_>>()?
        }
        Scheme::Butterfly => {
            let Patch { fans, masks, .. } = patch;
            let c = at.v.map(|lv| h.pos(lv));
            let e: [DVec3; 3] = std::array::from_fn(|j| {
                stencil::butterfly_edge_point(&PatchEdge::new(h, at, fans, j), masks)
            });
            let [ab, bc, ca] = e;
            [[c[0], ab, ca], [ab, c[1], bc], [ca, bc, c[2]], [ab, bc, ca]]
                .iter()
                .map(|[a, b, d]| (*b - *a).cross(*d - *a).try_normalize())
                .collect::<Option<_>>()?
        }
    };
    let mut spread: f64 = 0.0;
    for i in 0..normals.len() {
        for j in i + 1..normals.len() {
            spread = spread.max(normals[i].angle_between(normals[j]));
        }
    }
    Some(spread)
}

/// Whether the leaf's corner normals straddle `n·l = 0` for `light` (Loop's limit normals;
/// the butterfly's sub-triangle normals are not tracked, so its leaves never straddle).
pub(crate) fn straddles_terminator(h: &Hierarchy, t: &Tri, light: &LightSource) -> bool {
    if h.scheme == Scheme::Butterfly {
        return false;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &lv in &t.v {
        let v = h.identity(lv);
        let d = v.normal.dot(light.towards(v.limit));
        lo = lo.min(d);
        hi = hi.max(d);
    }
    lo < 0.0 && hi > 0.0
}

/// The longest edge of the leaf's flat triangle, in world units.
pub(crate) fn longest_edge(h: &Hierarchy, t: &Tri) -> f64 {
    let (p, _) = flat(h, t);
    (0..3)
        .map(|j| (p[(j + 1) % 3] - p[j]).length())
        .fold(0.0, f64::max)
}
