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
//!   light) may turn the leaf edge-on — a silhouette, or a light's terminator;
//! - **the shading error** (`midpoint_normal_error`, Loop): how far the normal the leaf
//!   shows is from the limit normal at its edge points, compared where one pixel sees both,
//!   and how much such an error shows under the lights (`shading_sensitivity`).

use glam::DVec3;

use crate::bounds::ring_detail;
use crate::fan::{Fan, FanEdge, FanVertex, Patch};
use crate::hierarchy::{Hierarchy, NONE, Tri, map3};
use crate::limit::NextLevel;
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
    /// `shading_pixels` that a light may reach, in degrees, where `shading_degrees` cannot
    /// be checked (the butterfly, and leaves whose own fans are incomplete). Default 3.
    pub normal_degrees: f64,
    /// Leaves up to this many pixels long are not held to `normal_degrees` (their
    /// interpolated normals err over too few pixels to show). Default 4.
    pub shading_pixels: f64,
    /// The largest angle between the normal a lit Loop leaf shows and the limit normal, at
    /// its edge points, on a surface lit at 60° (more where the shading is less sensitive,
    /// less where it is more: `docs/algorithm.md`, "The error criterion"), in degrees.
    /// Default 0.25.
    pub shading_degrees: f64,
    /// Lights whose terminators are refined. Default none.
    pub lights: Vec<LightSource>,
    /// Leaves straddling a terminator are split while larger than this many pixels.
    /// Default 2.
    pub terminator_pixels: f64,
    /// `G(t)` allowed where the leaf may turn edge-on to the eye (on a silhouette), in
    /// pixels. Default 0.02.
    pub silhouette_pixels: f64,
}

impl Default for ErrorCriterion {
    fn default() -> Self {
        Self {
            geometry_pixels: 0.3,
            normal_degrees: 3.0,
            shading_pixels: 4.0,
            shading_degrees: 0.25,
            lights: Vec::new(),
            terminator_pixels: 2.0,
            silhouette_pixels: 0.02,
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
    let p = map3(tri.v, |lv| h.limit_of(lv));
    (p, (p[1] - p[0]).cross(p[2] - p[0]).try_normalize())
}

/// `G(t)` of leaf `t`, in world units, from the corner fans `patch` holds of `at` (the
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
/// distances; below an ancestor, only the grandchildren's rings of the child that holds the
/// leaf are needed ([`Part`]). Butterfly: the largest distance of the six level-`k + 1` points of `at` plus
/// the volume's growth, twice its 1-ring's largest detail (`crate::bounds`).
///
/// `enough`: a bound at most this large is returned without making the second set (the
/// caller only compares it with a tolerance at least this large); 0 for the tightest.
pub(crate) fn geometric_bound(
    h: &Hierarchy,
    t: u32,
    at: u32,
    patch: &mut Patch,
    scratch: &mut Vec<DVec3>,
    enough: f64,
) -> Option<f64> {
    geometric_bound_over(h, t, at, Part::of(h, t, at), patch, scratch, enough)
}

/// [`geometric_bound`] over `part` of `at`.
fn geometric_bound_over(
    h: &Hierarchy,
    t: u32,
    at: u32,
    part: Part,
    patch: &mut Patch,
    scratch: &mut Vec<DVec3>,
    enough: f64,
) -> Option<f64> {
    let at_id = at;
    let (tri, at) = (&h.tris[t as usize], &h.tris[at as usize]);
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
                let side = own_side(fan, at_id);
                g = rings[i]
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| side.is_none_or(|(a, b)| within(j, a, b)))
                    .fold(g, |g, (_, &q)| g.max(dist(q)));
            }
            if g > enough
                && let Some(g2) =
                    two_levels_down(h, at, part, patch, &corners, &rings, scratch, &dist)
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

/// Where the crease edges at `fan`'s centre part its faces into two or more sides, the ring
/// positions `(a, b)` of the crease edges that bound the side triangle `t` lies on (from `a`
/// counter-clockwise to `b`); `None` for one side. Under the crease rules a side's limit
/// surface is made from its own points and the crease's alone (a crease point from crease
/// points, every other point from the faces round it, all on its side), so `t`'s patch lies
/// in the hull of its 1-ring's points on its side.
fn own_side(fan: &Fan, t: u32) -> Option<(usize, usize)> {
    let creases = fan.sides()?;
    let face = fan.tris.iter().position(|&(u, _)| u == t)?;
    let s = stencil::sector_of_face(&creases, face);
    Some((creases[s], creases[(s + 1) % creases.len()]))
}

/// Whether ring position `j` lies from `a` counter-clockwise to `b`, both included.
fn within(j: usize, a: usize, b: usize) -> bool {
    if a <= b {
        a <= j && j <= b
    } else {
        j >= a || j <= b
    }
}

/// The level-`k + 1` vertices of `at` (level `k`) whose level-`k + 2` rings hold the patch
/// of a leaf below it: all six for `at` itself; for a leaf inside child `c` of `at`, `c`'s
/// three corners, since `c`'s patch lies in the union of its four children's 1-ring hulls
/// and those rings are made of the level-`k + 2` points around `c`'s corners.
#[derive(Clone, Copy, Debug)]
struct Part {
    /// The vertex points of `at`'s corners, by corner.
    corners: [bool; 3],
    /// The edge points of `at`'s edges, by edge (`j` from corner `j` to `j + 1`).
    edges: [bool; 3],
}

impl Part {
    /// All of `at`.
    const WHOLE: Self = Self {
        corners: [true; 3],
        edges: [true; 3],
    };

    /// The part of `at` that holds leaf `t` (`t` itself or a descendant of `at`).
    fn of(h: &Hierarchy, t: u32, at: u32) -> Self {
        // The child of `at` on the way down to `t`.
        let mut c = t;
        while c != at {
            let parent = h.parent(c).expect("`at` is an ancestor of `t`");
            if parent == at {
                // The canonical layout (`crate::split`): children 0–2 at corners 0–2, with
                // the edges at that corner; child 3 in the middle, on all three edge points.
                let i = (c - h.tris[at as usize].child) as usize;
                return Self {
                    corners: std::array::from_fn(|k| k == i),
                    edges: std::array::from_fn(|j| i == 3 || j == i || j == (i + 2) % 3),
                };
            }
            if parent == NONE {
                break;
            }
            c = parent;
        }
        Self::WHOLE
    }
}

/// Loop: the largest `dist` over the level-`k + 2` 1-rings of `at`'s sixteen grandchildren,
/// or of the four in `part` of it (see [`geometric_bound`] and [`Part`]), from `at`'s corner
/// fans, the level-`k + 1` vertex points of
/// its corners (`corners`) and the edge points of every edge at corner `i` in ring order
/// (`rings[i]`). `None` unless every fan is interior and smooth (no crease edge), where
/// every level-`k + 1` vertex but the corners has valence 6.
#[allow(clippy::too_many_arguments)]
fn two_levels_down(
    h: &Hierarchy,
    at: &Tri,
    part: Part,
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
    for i in (0..3).filter(|&i| part.corners[i]) {
        around(corners[i], &rings[i], fans[i].neighbourhood(sharp), &mut g);
    }
    for j in (0..3).filter(|&j| part.edges[j]) {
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

/// Loop: the largest angle between the normal the renderer shows (the leaf's corner normals
/// interpolated) and the limit normal, at the limit points of the leaf's three edge points,
/// each compared where the line of sight through it meets the flat triangle (so what is
/// compared is what one pixel shows). `patch` must hold the leaf's own fans. `None` for the
/// butterfly or a degenerate triangle.
pub(crate) fn midpoint_normal_error(
    h: &Hierarchy,
    tri: &Tri,
    patch: &mut Patch,
    sight: impl Fn(DVec3) -> DVec3,
    scratch: &mut Vec<DVec3>,
) -> Option<f64> {
    if h.scheme != Scheme::Loop {
        return None;
    }
    let (p, n) = flat(h, tri);
    let nf = n?;
    let normals = map3(tri.v, |lv| h.normal_of(lv));
    let area2 = (p[1] - p[0]).cross(p[2] - p[0]).dot(nf);
    if area2 <= 0.0 {
        return None;
    }
    let mut worst: f64 = 0.0;
    let next = NextLevel::of(h, tri, &patch.fans, [true; 3], [None; 3], scratch);
    for (pe, ne) in next.limits.into_iter().flatten() {
        let d = sight(pe);
        let dn = nf.dot(d);
        // Where the line of sight through the limit point meets the flat plane (edge-on, the
        // limit point itself: the silhouette's tolerance governs there).
        let q = if dn.abs() > 1e-3 {
            pe + d * (nf.dot(p[0] - pe) / dn)
        } else {
            pe
        };
        let b = |u: DVec3, v: DVec3| (v - u).cross(q - u).dot(nf) / area2;
        let bary = [b(p[1], p[2]), b(p[2], p[0]), b(p[0], p[1])];
        let shown =
            (normals[0] * bary[0] + normals[1] * bary[1] + normals[2] * bary[2]).try_normalize()?;
        let ne = ne.try_normalize()?;
        worst = worst.max(shown.cross(ne).length().atan2(shown.dot(ne)));
    }
    Some(worst)
}

/// How strongly an error of a leaf's normals shows in the image, relative to a surface lit
/// at 60° by one light: at each corner, the largest sine of the angle to a light (the rate
/// at which `n·l` turns with the normal) times the estimated brightness (`Σ max(n·l, 0)`
/// plus an ambient 0.05) to the power −0.583 (about the slope of the sRGB encoding, which
/// stretches dark values); the worst corner, at least 0.25, plus the corners' spread for
/// the normals between them. An estimate for diffuse shading, chosen by measurement
/// (`docs/algorithm.md`, "The error criterion"); the materials' strengths are not known here.
pub(crate) fn shading_sensitivity(cone: &NormalCone, lights: &[LightSource]) -> f64 {
    const AMBIENT: f64 = 0.05;
    let reference = 60f64.to_radians().sin() * (0.5 + AMBIENT).powf(-0.583);
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        let n = cone.normal(i);
        let (mut rate, mut bright) = (0.0f64, AMBIENT);
        for l in lights {
            let d = l.towards(cone.corners[i]);
            let c = n.dot(d);
            rate = rate.max((1.0 - c * c).max(0.0).sqrt());
            bright += c.max(0.0);
        }
        worst = worst.max(rate * bright.powf(-0.583));
    }
    // The normals between the corners may sit nearer the terminator.
    (worst / reference).max(0.25) + cone.spread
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
                    *n = h.normal_of(lv).try_normalize()?;
                }
                3
            }
            Scheme::Butterfly => {
                let c = map3(at.v, |lv| h.pos(lv));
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

    /// Normal `i`.
    pub(crate) fn normal(&self, i: usize) -> DVec3 {
        self.normals[i]
    }

    /// A quarter of the spread, for the normals between the corners.
    fn margin(&self) -> f64 {
        (self.spread * 0.25).sin()
    }

    /// The directions from each corner towards `light`.
    pub(crate) fn towards(&self, light: &LightSource) -> [DVec3; 3] {
        self.corners.map(|p| light.towards(p))
    }

    /// Whether every normal of the cone, widened by its margin, points along `dirs` (one
    /// direction per corner): with the lines of sight, the leaf faces wholly away from the eye.
    pub(crate) fn turned_away(&self, dirs: [DVec3; 3]) -> bool {
        let margin = self.margin();
        self.normals[..self.len]
            .iter()
            .all(|n| dirs.iter().all(|d| n.dot(*d) > margin))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adaptive::randomly_split_refiner;
    use subtrace_fixtures as fx;

    #[test]
    fn a_leaf_bounded_from_its_parents_ring_is_bounded_over_its_own_part_of_it() {
        // Random splits leave children whose own fans are incomplete; their `G` comes from
        // the parent's fans, over the grandchildren's rings around the child's own corners
        // (its safety against deep subdivision is `tests/bounds.rs`). It is never looser
        // than the bound over the whole parent, and mostly tighter.
        let r = randomly_split_refiner(&fx::perturbed(fx::icosphere(2), 5, 0.1), 60, 3);
        let h = r.hierarchy();
        let (mut patch, mut scratch) = (Patch::default(), Vec::new());
        let (mut compared, mut tighter) = (0, 0);
        for (t, _) in h.leaves() {
            let Some(p) = h.parent(t) else { continue };
            if patch.gather(h, t) || !patch.gather(h, p) {
                continue;
            }
            let own = geometric_bound(h, t, p, &mut patch, &mut scratch, 0.0).unwrap();
            let whole =
                geometric_bound_over(h, t, p, Part::WHOLE, &mut patch, &mut scratch, 0.0).unwrap();
            assert!(
                own <= whole,
                "leaf {t}: {own:e} over its part, {whole:e} over all"
            );
            compared += 1;
            tighter += usize::from(own < 0.8 * whole);
        }
        assert!(
            compared > 50 && 2 * tighter > compared,
            "{tighter} of {compared} tighter by a fifth"
        );
    }
}
