//! The error criterion of `P` (beyond the paper, the scenes' default; `docs/algorithm.md`,
//! "The error criterion"): a leaf is split while what the image would show of it is wrong by
//! more than a tolerance, not while it merely looks larger than a pixel. The bounds it reads,
//! each per leaf (the rules themselves are `shows_error` in `crate::predicate`):
//!
//! - **`G(t)`**, a bound on the distance, along the flat triangle's normal, between the
//!   leaf's limit patch and the flat triangle through its limit corners (what is
//!   tessellated), in world units (`geometric_bound`);
//! - **the normal cone** (`NormalCone`): the smooth corner normals and the flat one, their
//!   spread, and whether a set of directions (the lines of sight, or the directions to a
//!   light) may turn the leaf edge-on — a silhouette, or a light's terminator.

use glam::DVec3;

use crate::bounds::ring_detail;
use crate::fan::{FanEdge, FanVertex, Patch};
use crate::hierarchy::{Hierarchy, Tri};
use crate::neighbourhood::{EdgeValues, RingValues};
use crate::scheme::Scheme;
use crate::scheme::VertexNeighbourhood;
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
    /// `G(t)` allowed, in pixels at the nearest point of the leaf's volume, where the leaf
    /// faces the eye (not on a silhouette). Default 0.3.
    pub geometry_pixels: f64,
    /// The largest angle between two corner normals of a leaf larger than
    /// `shading_pixels` that a light may reach, in degrees. Default 3.
    pub normal_degrees: f64,
    /// Leaves up to this many pixels long are not held to `normal_degrees` (their
    /// interpolated normals err over too few pixels to show). Default 4.
    pub shading_pixels: f64,
    /// Lights whose terminators are refined. Default none.
    pub lights: Vec<LightSource>,
    /// Leaves straddling a terminator are split while larger than this many pixels.
    /// Default 1.
    pub terminator_pixels: f64,
    /// `G(t)` allowed where the leaf may turn edge-on to the eye (on a silhouette), in
    /// pixels. Default 0.07.
    pub silhouette_pixels: f64,
}

impl Default for ErrorCriterion {
    fn default() -> Self {
        Self {
            geometry_pixels: 0.3,
            normal_degrees: 3.0,
            shading_pixels: 4.0,
            lights: Vec::new(),
            terminator_pixels: 1.0,
            silhouette_pixels: 0.07,
        }
    }
}

/// Which predicate `P` splits by. The library's default is the paper's, exactly; the error
/// criterion needs the scene's lights to know its terminators, so the renderer's scenes,
/// which have them, default to it (`subdivision.criterion`).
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
/// Loop: a triangle's limit patch lies in the convex hull of its 1-ring (Loop's weights are
/// non-negative and every later point over the patch is made from that ring), so the patch
/// over `at` lies in the union of its four children's level-`k + 1` 1-ring hulls, and in the
/// union of its sixteen grandchildren's level-`k + 2` ones. The level-`k + 1` rings are the
/// vertex points of `at`'s corners and the edge points of every edge at a corner; the
/// level-`k + 2` rings are the vertex points of `at`'s six level-`k + 1` vertices and the
/// edge points of every level-`k + 1` edge at one of them, all made from the corner fans
/// (`two_levels_down`; smooth interior fans only). The leaf's patch is part of `at`'s, so
/// its distance to the leaf's flat plane is at most the smaller of the two rings' largest
/// distances. Butterfly: the largest distance of the six level-`k + 1` points of `at` plus
/// the volume's growth, twice its 1-ring's largest detail (`crate::bounds`).
///
/// `enough`: a bound at most this large is returned without making the second set (the
/// caller only compares it with a tolerance at least this large); 0 for the tightest.
pub(crate) fn geometric_bound(
    h: &Hierarchy,
    tri: &Tri,
    at: &Tri,
    patch: &mut Patch,
    scratch: &mut Vec<DVec3>,
    enough: f64,
) -> Option<f64> {
    let (p, n) = flat(h, tri);
    let n = n?;
    let dist = |q: DVec3| n.dot(q - p[0]).abs();
    let mut g: f64 = 0.0;
    match h.scheme {
        Scheme::Loop => {
            let mut corners = [DVec3::ZERO; 3];
            let mut rings = std::mem::take(&mut patch.rings);
            for (i, fan) in patch.fans.iter().enumerate() {
                let v = FanVertex { h, fan };
                corners[i] = stencil::vertex_point(Scheme::Loop, &v, scratch);
                g = g.max(dist(corners[i]));
                rings[i].clear();
                rings[i].extend(
                    (0..fan.ring.len()).map(|j| stencil::loop_edge_point(&FanEdge { h, fan, j })),
                );
                g = rings[i].iter().fold(g, |g, &q| g.max(dist(q)));
            }
            if g > enough
                && let Some(g2) = two_levels_down(h, at, patch, &corners, &rings, scratch, &dist)
            {
                g = g.min(g2);
            }
            patch.rings = rings;
            Some(g)
        }
        Scheme::Butterfly => {
            for (j, e) in patch.butterfly_edge_points(h, at).into_iter().enumerate() {
                g = g.max(dist(h.pos(at.v[j]))).max(dist(e));
            }
            Some(g + 2.0 * ring_detail(h, patch)?)
        }
    }
}

/// Loop: the largest `dist` over the level-`k + 2` 1-rings of `at`'s sixteen grandchildren
/// (see [`geometric_bound`]), from `at`'s corner fans, the level-`k + 1` vertex points of
/// its corners (`corners`) and the edge points of every edge at corner `i` in ring order
/// (`rings[i]`). `None` unless every fan is interior and smooth (no crease edge), where
/// every level-`k + 1` vertex but the corners has valence 6.
fn two_levels_down(
    h: &Hierarchy,
    at: &Tri,
    patch: &Patch,
    corners: &[DVec3; 3],
    rings: &[Vec<DVec3>; 3],
    scratch: &mut Vec<DVec3>,
    dist: &impl Fn(DVec3) -> f64,
) -> Option<f64> {
    let fans = &patch.fans;
    if fans
        .iter()
        .any(|f| f.boundary || f.crease.iter().any(|&c| c))
    {
        return None;
    }
    let sharp = h.sharp_boundary_corners;
    let mut g: f64 = 0.0;
    // A level-`k + 1` vertex with its ring: its level-`k + 2` vertex point and the edge
    // points of the edges to its ring.
    let mut around = |centre: DVec3, ring: &[DVec3], description, g: &mut f64| {
        let v = RingValues {
            centre,
            ring,
            description,
        };
        *g = g.max(dist(stencil::vertex_point(Scheme::Loop, &v, scratch)));
        let n = ring.len();
        for q in 0..n {
            let e = EdgeValues {
                crease: false,
                ends: (centre, ring[q]),
                opposite: Some((ring[(q + 1) % n], ring[(q + n - 1) % n])),
            };
            *g = g.max(dist(stencil::loop_edge_point(&e)));
        }
    };
    for i in 0..3 {
        around(corners[i], &rings[i], fans[i].neighbourhood(sharp), &mut g);
    }
    for j in 0..3 {
        // Edge a → b of `at`, c its third corner, d the vertex across it.
        let (k, l) = ((j + 1) % 3, (j + 2) % 3);
        let (a, b, c) = (at.v[j], at.v[k], at.v[l]);
        let (fa, fb) = (&fans[j], &fans[k]);
        let na = fa.ring.len();
        let ja = fa.position_of(b)?;
        let d = if fa.ring[(ja + 1) % na] == c {
            fa.ring[(ja + na - 1) % na]
        } else {
            fa.ring[(ja + 1) % na]
        };
        let edge_at = |f: usize, lv: u32| Some(rings[f][fans[f].position_of(lv)?]);
        let m_ab = rings[j][ja];
        // m_ab's level-`k + 1` ring in cyclic order: b', m_bc, m_ca, a', m_ad, m_bd.
        let ring = [
            corners[k],
            edge_at(k, c)?,
            edge_at(j, c)?,
            corners[j],
            edge_at(j, d)?,
            edge_at(k, d)?,
        ];
        debug_assert_eq!(fb.position_of(a).map(|q| rings[k][q]), Some(m_ab));
        let description = VertexNeighbourhood::classify(6, false, &[], sharp);
        around(m_ab, &ring, description, &mut g);
    }
    Some(g)
}

/// The normals a leaf shows: Loop's limit normals at its corners (for the butterfly, whose
/// normals the tessellation makes, the normals of the four level-`k+1` sub-triangles of
/// `at`, whose fans the patch holds), with the normal of its flat triangle, which decides
/// the shading's geometric tests.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NormalCone {
    /// The leaf's limit corners (its flat triangle).
    pub(crate) corners: [DVec3; 3],
    normals: [DVec3; 5],
    len: usize,
    /// The largest angle between two of the smooth normals (not the flat one), in radians.
    pub(crate) spread: f64,
}

impl NormalCone {
    /// The cone of leaf `t`; `None` when a normal is missing or degenerate.
    pub(crate) fn of(h: &Hierarchy, t: &Tri, at: &Tri, patch: &mut Patch) -> Option<Self> {
        let mut normals = [DVec3::ZERO; 5];
        let smooth = match h.scheme {
            Scheme::Loop => {
                for (n, &lv) in normals.iter_mut().zip(&t.v) {
                    *n = h.identity(lv).normal.try_normalize()?;
                }
                3
            }
            Scheme::Butterfly => {
                let c = at.v.map(|lv| h.pos(lv));
                let [ab, bc, ca] = patch.butterfly_edge_points(h, at);
                let subs = [[c[0], ab, ca], [ab, c[1], bc], [ca, bc, c[2]], [ab, bc, ca]];
                for (n, [a, b, d]) in normals.iter_mut().zip(subs) {
                    *n = (b - a).cross(d - a).try_normalize()?;
                }
                4
            }
        };
        // The widest pair has the smallest cosine (one `acos`).
        let mut cos_widest: f64 = 1.0;
        for i in 0..smooth {
            for j in i + 1..smooth {
                cos_widest = cos_widest.min(normals[i].dot(normals[j]));
            }
        }
        let spread = cos_widest.clamp(-1.0, 1.0).acos();
        let (corners, flat) = flat(h, t);
        normals[smooth] = flat?;
        Some(Self {
            corners,
            normals,
            len: smooth + 1,
            spread,
        })
    }

    /// Whether some normal may face `dirs` (one direction per corner): `n·d` above minus
    /// the margin of [`NormalCone::edge_on`] for some normal and direction.
    pub(crate) fn faces(&self, dirs: [DVec3; 3]) -> bool {
        let margin = self.margin();
        self.normals[..self.len]
            .iter()
            .any(|n| dirs.iter().any(|d| n.dot(*d) > -margin))
    }

    /// A quarter of the spread, for the normals between the corners.
    fn margin(&self) -> f64 {
        (self.spread * 0.25).sin()
    }

    /// The directions from each corner towards `light`.
    pub(crate) fn towards(&self, light: &LightSource) -> [DVec3; 3] {
        self.corners.map(|p| light.towards(p))
    }

    /// Whether the leaf may lie on the terminator of one of `lights`: turn edge-on to it.
    pub(crate) fn on_terminator(&self, lights: &[LightSource]) -> bool {
        lights.iter().any(|l| self.edge_on(self.towards(l)))
    }

    /// The longest edge of the leaf's flat triangle, in world units.
    pub(crate) fn longest_edge(&self) -> f64 {
        let p = self.corners;
        (0..3)
            .map(|j| (p[(j + 1) % 3] - p[j]).length())
            .fold(0.0, f64::max)
    }

    /// Whether the leaf may turn edge-on to `dirs` (one direction per corner, e.g. the
    /// lines of sight or the directions to a light): `n·d` takes both signs over the
    /// normals and directions, widened by a quarter of the spread for the normals between
    /// the corners.
    pub(crate) fn edge_on(&self, dirs: [DVec3; 3]) -> bool {
        let margin = self.margin();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for n in &self.normals[..self.len] {
            for d in &dirs {
                let x = n.dot(*d);
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        lo < margin && hi > -margin
    }
}
