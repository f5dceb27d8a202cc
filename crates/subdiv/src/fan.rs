//! The hierarchy's side of [`crate::neighbourhood`]: a vertex's fan at one level walked
//! through the same-level links ([`Fan`]), the three corner fans of a triangle ([`Patch`]),
//! and the vertices and edges they hold as the neighbourhoods the stencils read.
//!
//! Everything here reads only the level-`k` fans of a triangle's corners, which the
//! existence rule guarantees for every triangle that is split (`docs/algorithm.md`, "The
//! existence rule", consequence 3).

use glam::DVec3;

use crate::hierarchy::{Hierarchy, NONE, Tri, next3, prev3};
use crate::neighbourhood::{EdgeNeighbours, EdgeRings, VertexNeighbours};
use crate::scheme::VertexNeighbourhood;
use crate::stencil::ButterflyMasks;

/// A vertex's fan at one level, walked counter-clockwise.
#[derive(Clone, Debug, Default)]
pub struct Fan {
    /// The centre (level-vertex id).
    pub center: u32,
    /// The ring neighbours (level-vertex ids), counter-clockwise; on the boundary from one
    /// boundary neighbour to the other.
    pub ring: Vec<u32>,
    /// Whether the edge from the centre to each ring neighbour is a crease.
    pub crease: Vec<bool>,
    /// The triangles `(centre, ring[j], ring[j + 1])` with the centre's corner in each.
    pub tris: Vec<(u32, u8)>,
    /// Whether the centre is on the boundary.
    pub boundary: bool,
}

impl Fan {
    /// Walks the fan of corner `corner` of triangle `t` at `t`'s level. Returns `false`
    /// if a triangle of the fan does not exist at this level (the fan then holds some of
    /// its triangles and no ring).
    pub fn gather(&mut self, h: &Hierarchy, t: u32, corner: usize) -> bool {
        self.center = h.tris[t as usize].v[corner];
        if self.sweep(h, t, corner) {
            return true;
        }
        self.ring.clear();
        self.crease.clear();
        // The sweep met an open edge: walk from the boundary (or find the fan incomplete)
        // without sweeping again.
        let Some(boundary) = h.walk_fan_from_either_end(t, corner, &mut self.tris) else {
            self.boundary = false;
            return false;
        };
        self.boundary = boundary;
        let tri = |ct: u32| &h.tris[ct as usize];
        self.ring.extend(
            self.tris
                .iter()
                .map(|&(ct, ci)| tri(ct).v[next3(usize::from(ci))]),
        );
        self.crease.extend(
            self.tris
                .iter()
                .map(|&(ct, ci)| tri(ct).is_crease(usize::from(ci))),
        );
        if boundary {
            // The open ring ends at the far end of the last triangle's incoming edge.
            let &(ct, ci) = self.tris.last().expect("a fan has a triangle");
            self.ring.push(tri(ct).v[prev3(usize::from(ci))]);
            self.crease.push(true);
        }
        true
    }

    /// The fan of an inside vertex in one counter-clockwise sweep (across each incoming
    /// edge, from the triangle after `t` round to it), each triangle's record read once for
    /// its link, its ring vertex and its crease bit: what [`Hierarchy::walk_fan`] and the
    /// ring's two passes over its triangles make, without reading them again (most fans).
    /// `false`, with the lists in any state, where it meets an open edge (the boundary, or
    /// a fan not complete at this level).
    fn sweep(&mut self, h: &Hierarchy, t: u32, corner: usize) -> bool {
        self.tris.clear();
        self.ring.clear();
        self.crease.clear();
        let start = h.tris[t as usize].nbr[prev3(corner)];
        let mut link = start;
        while link != NONE {
            let (ct, ci) = (link >> 2, (link & 3) as usize);
            let tri = &h.tris[ct as usize];
            self.tris.push((ct, ci as u8));
            self.ring.push(tri.v[next3(ci)]);
            self.crease.push(tri.is_crease(ci));
            link = tri.nbr[prev3(ci)];
            if link == start {
                self.boundary = false;
                return true;
            }
            if self.tris.len() > 1 << 16 {
                return false; // defensive: a broken link would loop forever
            }
        }
        false
    }

    /// The neighbourhood description for the masks.
    pub fn neighbourhood(&self, sharp_boundary_corners: bool) -> VertexNeighbourhood {
        let mut creases = [0usize; 3];
        let mut count = 0;
        for (j, _) in self.crease.iter().enumerate().filter(|(_, c)| **c) {
            if count < 3 {
                creases[count] = j;
            }
            count += 1;
        }
        // Three or more crease edges make a corner whatever their positions.
        VertexNeighbourhood::classify(
            self.ring.len(),
            self.boundary,
            &creases[..count.min(3)],
            sharp_boundary_corners,
        )
    }

    /// The ring position of level vertex `lv`.
    pub fn position_of(&self, lv: u32) -> Option<usize> {
        self.ring.iter().position(|&r| r == lv)
    }

    /// The number of crease edges at the centre.
    fn crease_count(&self) -> usize {
        self.crease.iter().filter(|&&c| c).count()
    }

    /// The ring positions of the crease edges at the centre, where they part its faces into
    /// two or more sides (`stencil::sector_count`); `None` for one side.
    pub(crate) fn sides(&self) -> Option<Vec<usize>> {
        if self.crease_count() < 2 {
            return None;
        }
        let creases: Vec<usize> = (0..self.crease.len()).filter(|&j| self.crease[j]).collect();
        (crate::stencil::sector_count(self.boundary, &creases) >= 2).then_some(creases)
    }
}

/// The three corner fans of one triangle at its level, and the butterfly masks made so
/// far: the per-thread scratch of everything that reads a triangle's neighbourhood.
#[derive(Clone, Debug, Default)]
pub struct Patch {
    /// The fans of corners 0, 1, 2.
    pub fans: [Fan; 3],
    /// Butterfly edge masks by kind of edge.
    pub masks: ButterflyMasks,
    /// Fans of other triangles (the butterfly volume reads its 1-ring's edges).
    pub scratch: FanCache,
    /// What the butterfly's rules made of these fans (cleared by [`Patch::gather`]).
    pub(crate) memo: PatchMemo,
    /// Scratch: level-`k + 1` points around each corner (`crate::image_error`).
    pub(crate) rings: [Vec<DVec3>; 3],
}

/// Values the butterfly's volume, `G` and normal cone all read, made once per gather.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PatchMemo {
    /// The largest detail over the 1-ring's edges (`crate::bounds::ring_detail`); the inner
    /// `None` when a fan of the 1-ring is missing.
    pub(crate) detail: Option<Option<f64>>,
    /// The level-`k + 1` edge points of the triangle's three edges.
    pub(crate) edge_points: Option<[DVec3; 3]>,
}

impl Patch {
    /// Walks the three fans of `t`. `false` if one is incomplete.
    pub fn gather(&mut self, h: &Hierarchy, t: u32) -> bool {
        self.memo = PatchMemo::default();
        (0..3).all(|c| self.fans[c].gather(h, t, c))
    }

    /// The butterfly edge points of `tri`'s edges, `tri` being the triangle whose fans this
    /// patch holds (made once per gather).
    pub(crate) fn butterfly_edge_points(&mut self, h: &Hierarchy, tri: &Tri) -> [DVec3; 3] {
        if let Some(e) = self.memo.edge_points {
            return e;
        }
        let (fans, masks) = (&self.fans, &mut self.masks);
        let e = std::array::from_fn(|j| {
            crate::stencil::butterfly_edge_point(&PatchEdge::new(h, tri, fans, j), masks)
        });
        self.memo.edge_points = Some(e);
        e
    }
}

/// Fans gathered once per centre, for reading a 1-ring's edges (each vertex of the ring is
/// the end of several of them).
#[derive(Clone, Debug, Default)]
pub struct FanCache {
    fans: Vec<Fan>,
    centres: Vec<u32>,
    /// Edges already read (level-vertex pairs, smaller first).
    pub(crate) seen: Vec<(u32, u32)>,
}

impl FanCache {
    /// Forgets every fan (keeping the buffers).
    pub fn clear(&mut self) {
        self.centres.clear();
        self.seen.clear();
    }

    /// The index of the fan of corner `corner` of `t`, gathering it unless its centre's is
    /// held; `None` if it is incomplete at `t`'s level.
    pub fn gather(&mut self, h: &Hierarchy, t: u32, corner: usize) -> Option<usize> {
        let centre = h.tris[t as usize].v[corner];
        if let Some(i) = self.centres.iter().position(|&c| c == centre) {
            return Some(i);
        }
        let i = self.centres.len();
        if self.fans.len() == i {
            self.fans.push(Fan::default());
        }
        if !self.fans[i].gather(h, t, corner) {
            return None;
        }
        self.centres.push(centre);
        Some(i)
    }

    /// Fan `i`.
    pub fn fan(&self, i: usize) -> &Fan {
        &self.fans[i]
    }
}

/// A fan's centre and ring, with positions.
#[derive(Clone, Copy, Debug)]
pub struct FanVertex<'a> {
    /// The hierarchy.
    pub h: &'a Hierarchy,
    /// The fan.
    pub fan: &'a Fan,
}

impl VertexNeighbours<DVec3> for FanVertex<'_> {
    fn description(&self) -> VertexNeighbourhood {
        self.fan.neighbourhood(self.h.sharp_boundary_corners)
    }
    fn is_smooth_interior(&self) -> bool {
        !self.fan.boundary && self.fan.crease_count() < 2
    }
    fn dart(&self) -> Option<usize> {
        let mut creases = self.fan.crease.iter().enumerate().filter(|(_, c)| **c);
        match (self.fan.boundary, creases.next(), creases.next()) {
            (false, Some((j, _)), None) => Some(j),
            _ => None,
        }
    }
    fn centre(&self) -> DVec3 {
        self.h.pos(self.fan.center)
    }
    fn ring(&self) -> impl Iterator<Item = DVec3> {
        self.fan.ring.iter().map(|&lv| self.h.pos(lv))
    }
    fn ring_fixed(&self) -> impl Iterator<Item = DVec3> {
        let ring = &self.fan.ring;
        let (n, start) = (ring.len(), fixed_start(ring));
        (start..start + n).map(move |k| self.h.pos(ring[if k < n { k } else { k - n }]))
    }
}

/// The ring position after `j` in a ring of `n` (`j < n`), round to 0: `(j + 1) % n`
/// without the division (the stencils' reads made two for each edge point).
#[inline]
pub(crate) fn ring_next(j: usize, n: usize) -> usize {
    if j + 1 == n { 0 } else { j + 1 }
}

/// The ring position before `j` in a ring of `n` (`j < n`), round to `n − 1`:
/// `(j + n − 1) % n` without the division.
#[inline]
pub(crate) fn ring_prev(j: usize, n: usize) -> usize {
    if j == 0 { n - 1 } else { j - 1 }
}

/// Where a closed ring's fixed order starts: at its smallest rotation, read as a sequence of
/// level-vertex ids (the position of the smallest id, unless that id appears more than
/// once). A fan walked from any of its triangles lists a rotation of the same cycle, so
/// every walk starts this order at the same vertex. (Only interior fans are asked: the
/// smooth rule's; a boundary fan's ring always starts at the same end.)
fn fixed_start(ring: &[u32]) -> usize {
    let n = ring.len();
    let mut best = 0;
    for s in 1..n {
        if ring[s] < ring[best]
            || (ring[s] == ring[best]
                && (1..n)
                    .map(|k| (ring[(s + k) % n], ring[(best + k) % n]))
                    .find(|(a, b)| a != b)
                    .is_some_and(|(a, b)| a < b))
        {
            best = s;
        }
    }
    best
}

/// The edge from a fan's centre to its ring neighbour `j`, as Loop's edge rule reads it
/// (the other end's fan is not needed: `c` and `d` are the ring neighbours beside `j`).
#[derive(Clone, Copy, Debug)]
pub struct FanEdge<'a> {
    /// The hierarchy.
    pub h: &'a Hierarchy,
    /// The fan of `a`.
    pub fan: &'a Fan,
    /// The ring position of `b`.
    pub j: usize,
}

impl EdgeNeighbours<DVec3> for FanEdge<'_> {
    fn is_crease(&self) -> bool {
        self.fan.crease[self.j]
    }
    fn ends(&self) -> (DVec3, DVec3) {
        (
            self.h.pos(self.fan.center),
            self.h.pos(self.fan.ring[self.j]),
        )
    }
    fn opposite(&self) -> Option<(DVec3, DVec3)> {
        let n = self.fan.ring.len();
        let open = self.fan.boundary && (self.j == 0 || self.j == n - 1);
        (!open).then(|| {
            (
                self.h.pos(self.fan.ring[ring_next(self.j, n)]),
                self.h.pos(self.fan.ring[ring_prev(self.j, n)]),
            )
        })
    }
}

/// Edge `j` of a triangle whose corner fans `patch` holds, with both ends' rings.
#[derive(Clone, Copy, Debug)]
pub struct PatchEdge<'a> {
    h: &'a Hierarchy,
    tri: &'a Tri,
    /// The fans of the edge's ends.
    fa: &'a Fan,
    fb: &'a Fan,
    /// The edge, from corner `j` to corner `j + 1`.
    j: usize,
    /// The ring position of `b` in `a`'s fan and of `a` in `b`'s.
    ja: usize,
    jb: usize,
}

impl<'a> PatchEdge<'a> {
    /// Edge `j` of `tri`, whose corner fans are `fans`.
    ///
    /// # Panics
    ///
    /// If the fans are not those of the triangle's corners (a bug).
    pub fn new(h: &'a Hierarchy, tri: &'a Tri, fans: &'a [Fan; 3], j: usize) -> Self {
        Self::between(h, tri, j, &fans[j], &fans[(j + 1) % 3])
    }

    /// Edge `j` of `tri`, with `fa` and `fb` the fans of its ends (corners `j`, `j + 1`).
    ///
    /// # Panics
    ///
    /// If the fans are not those of the edge's ends (a bug).
    pub fn between(h: &'a Hierarchy, tri: &'a Tri, j: usize, fa: &'a Fan, fb: &'a Fan) -> Self {
        let (a, b) = (tri.v[j], tri.v[(j + 1) % 3]);
        Self {
            h,
            tri,
            fa,
            fb,
            j,
            ja: fa.position_of(b).expect("b is in a's ring"),
            jb: fb.position_of(a).expect("a is in b's ring"),
        }
    }
}

impl PatchEdge<'_> {
    fn fan_a(&self) -> &Fan {
        self.fa
    }
    fn fan_b(&self) -> &Fan {
        self.fb
    }
    fn rotated(&self, fan: &Fan, start: usize) -> impl Iterator<Item = DVec3> {
        fan.ring[start..]
            .iter()
            .chain(&fan.ring[..start])
            .map(|&lv| self.h.pos(lv))
    }
}

impl EdgeNeighbours<DVec3> for PatchEdge<'_> {
    fn is_crease(&self) -> bool {
        self.tri.is_crease(self.j)
    }
    fn ends(&self) -> (DVec3, DVec3) {
        (
            self.h.pos(self.tri.v[self.j]),
            self.h.pos(self.tri.v[(self.j + 1) % 3]),
        )
    }
    fn opposite(&self) -> Option<(DVec3, DVec3)> {
        if self.tri.is_boundary(self.j) {
            return None;
        }
        let ja = self.ja;
        let fa = self.fan_a();
        let n = fa.ring.len();
        Some((
            self.h.pos(fa.ring[ring_next(ja, n)]),
            self.h.pos(fa.ring[ring_prev(ja, n)]),
        ))
    }
}

impl EdgeRings<DVec3> for PatchEdge<'_> {
    fn end_descriptions(&self) -> (VertexNeighbourhood, VertexNeighbourhood) {
        let sharp = self.h.sharp_boundary_corners;
        (
            self.fan_a().neighbourhood(sharp),
            self.fan_b().neighbourhood(sharp),
        )
    }
    fn a_ring(&self) -> impl Iterator<Item = DVec3> {
        self.rotated(self.fan_a(), self.ja)
    }
    fn b_ring(&self) -> impl Iterator<Item = DVec3> {
        self.rotated(self.fan_b(), self.jb)
    }
    fn outer(&self) -> (Option<DVec3>, Option<DVec3>) {
        let (a, b) = (self.tri.v[self.j], self.tri.v[(self.j + 1) % 3]);
        let (da, db) = self.end_descriptions();
        (
            da.kind
                .other_crease_neighbour(&self.fan_a().ring, b)
                .map(|lv| self.h.pos(lv)),
            db.kind
                .other_crease_neighbour(&self.fan_b().ring, a)
                .map(|lv| self.h.pos(lv)),
        )
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use subtrace_fixtures as fx;

    use super::*;
    use crate::adaptive::randomly_split_refiner_with;
    use crate::hierarchy::map3;
    use crate::scheme::{Scheme, VertexKind};
    use crate::stencil;
    use crate::{AdaptiveRefiner, Creases};

    /// Smooth, open and creased meshes, each with the dihedral angle above which its edges
    /// are creases.
    fn mixed_soups() -> Vec<(fx::Soup, f64)> {
        vec![
            (fx::perturbed(fx::icosphere(1), 7, 0.1), 180.0),
            (fx::perturbed(fx::grid(5, 4), 2, 0.1), 180.0),
            (fx::perturbed(fx::cube(), 3, 0.02), 40.0),
        ]
    }

    /// Hierarchies of mixed levels: three of 60 random splits (with their closures) of each
    /// of `soups`.
    fn mixed_hierarchies(soups: &[(fx::Soup, f64)]) -> impl Iterator<Item = AdaptiveRefiner> {
        soups.iter().enumerate().flat_map(|(i, (soup, angle))| {
            (0..3).map(move |seed| {
                let creases = |m: &_| Creases::by_dihedral_angle(m, *angle);
                randomly_split_refiner_with(soup, creases, 60, seed + 10 * i as u64)
            })
        })
    }

    #[test]
    fn the_loop_volume_is_the_box_and_slab_of_its_listed_control_points() {
        // `patch_volume` bounds the corners and the fans' rings in one pass, with no list:
        // the same volume, to the bit, as the box and slab of the list, on every triangle
        // with complete fans of hierarchies of mixed levels.
        use crate::bounds::{BoundingVolume, patch_volume};
        let mut patch = Patch::default();
        let mut volumes = 0usize;
        for r in mixed_hierarchies(&mixed_soups()) {
            let h = r.hierarchy();
            for t in 0..h.num_tris() as u32 {
                if !patch.gather(h, t) {
                    continue;
                }
                let tri = h.tris[t as usize];
                let mut points: Vec<DVec3> = tri.v.iter().map(|&lv| h.pos(lv)).collect();
                for f in &patch.fans {
                    points.extend(f.ring.iter().map(|&lv| h.pos(lv)));
                }
                let [a, b, c] = [points[0], points[1], points[2]];
                let n = (b - a).cross(c - a).normalize();
                let want = BoundingVolume::of_points(points.iter().copied())
                    .unwrap()
                    .with_slab(n, points.iter().copied());
                assert_eq!(
                    patch_volume(h, &tri, &mut patch),
                    Some(want),
                    "triangle {t}"
                );
                volumes += 1;
            }
        }
        assert!(volumes > 1000, "{volumes} volumes");
    }

    #[test]
    fn a_volume_from_recalled_rings_is_the_one_from_the_fans() {
        // Every triangle of hierarchies of mixed levels, in id order with one table of
        // recent rings, as a task of the predicate evaluates them: where its fans are
        // complete, the volume from rings recalled (a sibling's, a neighbour's) or walked is
        // `patch_volume`'s from its gathered fans, to the bit; where one is not, none.
        use crate::bounds::{loop_volume_recalling, patch_volume};
        use crate::recent_rings::RecentRings;
        let (mut patch, mut fan) = (Patch::default(), Fan::default());
        let (mut volumes, mut incomplete, mut recalled) = (0usize, 0usize, 0usize);
        for r in mixed_hierarchies(&mixed_soups()) {
            let h = r.hierarchy();
            assert_eq!(h.scheme, Scheme::Loop);
            let mut rings = RecentRings::default();
            for t in 0..h.num_tris() as u32 {
                let tri = h.tris[t as usize];
                recalled += tri.v.iter().filter(|&&c| rings.ring(c).is_some()).count();
                let got = loop_volume_recalling(h, t, &mut fan, &mut rings);
                if patch.gather(h, t) {
                    assert_eq!(got, patch_volume(h, &tri, &mut patch), "triangle {t}");
                    volumes += 1;
                } else {
                    assert_eq!(got, None, "triangle {t} has an incomplete fan");
                    incomplete += 1;
                }
            }
        }
        assert!(
            volumes > 1000 && incomplete > 100,
            "{volumes} volumes, {incomplete} none"
        );
        assert!(recalled > 1000, "{recalled} rings recalled");
    }

    #[test]
    fn a_vertex_point_is_the_same_to_the_bit_from_every_fan_of_its_vertex() {
        // Every complete fan of every corner of hierarchies of mixed levels (smooth, open,
        // and with tagged creases), walked from each triangle around it: one vertex point.
        let mut fan = Fan::default();
        let mut scratch = Vec::new();
        let (mut walks, mut starts_differ) = (0usize, 0usize);
        let mut kinds = [0usize; 3];
        for r in mixed_hierarchies(&mixed_soups()) {
            let h = r.hierarchy();
            let mut first: HashMap<u32, (DVec3, u32)> = HashMap::new();
            for t in 0..h.num_tris() as u32 {
                for c in 0..3 {
                    if !fan.gather(h, t, c) {
                        continue;
                    }
                    let p = stencil::vertex_point(
                        Scheme::Loop,
                        &FanVertex { h, fan: &fan },
                        &mut scratch,
                    );
                    let lead = fan.ring[0];
                    let (want, lead0) = *first.entry(fan.center).or_insert((p, lead));
                    assert_eq!(
                        p.to_array().map(f64::to_bits),
                        want.to_array().map(f64::to_bits),
                        "level vertex {} from triangle {t}",
                        fan.center
                    );
                    walks += 1;
                    starts_differ += usize::from(lead != lead0);
                    let d = fan.neighbourhood(h.sharp_boundary_corners);
                    kinds[match (d.boundary, d.kind) {
                        (true, _) => 1,
                        (false, VertexKind::Crease { .. }) => 2,
                        _ => 0,
                    }] += 1;
                }
            }
        }
        assert!(
            starts_differ > 1000,
            "{starts_differ} of {walks} walks start elsewhere"
        );
        assert!(
            kinds.iter().all(|&k| k > 100),
            "smooth, boundary, interior crease: {kinds:?}"
        );
    }

    #[test]
    fn a_fan_swept_once_is_the_fan_walked_and_then_read_for_its_ring() {
        // Every corner of every triangle of hierarchies of mixed levels, smooth, open and
        // creased (inside, boundary and incomplete fans): the one-sweep gather against the
        // walk and the ring and crease bits read from its triangles after.
        // The bipyramid's apexes have valence 18.
        let mut soups = mixed_soups();
        soups.push((fx::perturbed(fx::bipyramid(18), 5, 0.05), 180.0));
        let mut fan = Fan::default();
        let mut walk = Vec::new();
        let mut large = 0usize;
        let mut kinds = [0usize; 4];
        for r in mixed_hierarchies(&soups) {
            let h = r.hierarchy();
            for t in 0..h.num_tris() as u32 {
                for c in 0..3 {
                    let complete = fan.gather(h, t, c);
                    let walked = h.walk_fan(t, c, &mut walk);
                    assert_eq!(complete, walked.is_some(), "triangle {t} corner {c}");
                    let Some(boundary) = walked else {
                        kinds[0] += 1;
                        continue;
                    };
                    let tri = |ct: u32| &h.tris[ct as usize];
                    let mut ring: Vec<u32> = walk
                        .iter()
                        .map(|&(ct, ci)| tri(ct).v[next3(usize::from(ci))])
                        .collect();
                    let mut crease: Vec<bool> = walk
                        .iter()
                        .map(|&(ct, ci)| tri(ct).is_crease(usize::from(ci)))
                        .collect();
                    if boundary {
                        let &(ct, ci) = walk.last().unwrap();
                        ring.push(tri(ct).v[prev3(usize::from(ci))]);
                        crease.push(true);
                    }
                    assert_eq!(fan.center, tri(t).v[c]);
                    assert_eq!(fan.tris, walk, "triangle {t} corner {c}");
                    assert_eq!(fan.ring, ring, "triangle {t} corner {c}");
                    assert_eq!(fan.crease, crease, "triangle {t} corner {c}");
                    assert_eq!(fan.boundary, boundary, "triangle {t} corner {c}");
                    large += usize::from(walk.len() > 12);
                    kinds[match (boundary, crease.iter().any(|&b| b)) {
                        (true, _) => 2,
                        (false, true) => 3,
                        (false, false) => 1,
                    }] += 1;
                }
            }
        }
        assert!(
            kinds.iter().all(|&k| k > 100),
            "incomplete, smooth inside, boundary or creased inside: {kinds:?}"
        );
        assert!(large > 10, "{large} fans of valence above 12");
    }

    #[test]
    fn points_from_the_neighbours_are_those_from_the_fans() {
        // Every triangle with complete fans of hierarchies of mixed levels, smooth, open and
        // creased, with the edge points its split would read from split neighbours and
        // with none: where `NextLevel::of_neighbours` gives the points (its corners' finer
        // vertices existing, or their vertex points recalled), they are those
        // `NextLevel::of` makes from the fans, to the bit; with an edge on a boundary or
        // crease, it gives none. Corners whose finer vertices are missing have their vertex
        // points made from their own fans.
        use crate::limit::NextLevel;
        use crate::recent_points::{Forget, Recall, RecentPoints};
        let mut patch = Patch::default();
        let mut scratch = Vec::new();
        let (mut by_up, mut by_fans, mut by_recall) = (0usize, 0usize, 0usize);
        let (mut refused, mut incomplete) = (0usize, 0usize);
        for r in mixed_hierarchies(&mixed_soups()) {
            let h = r.hierarchy();
            for t in 0..h.num_tris() as u32 {
                let tri = h.tris[t as usize];
                if !patch.gather(h, t) {
                    // A fan is incomplete: the closure must come first.
                    let mut fan = Fan::default();
                    let got = NextLevel::of_neighbours(
                        h,
                        t,
                        &tri,
                        [true; 3],
                        [None; 3],
                        &mut Forget,
                        &mut fan,
                        &mut scratch,
                    );
                    assert!(got.is_none(), "triangle {t} has an incomplete fan");
                    incomplete += 1;
                    continue;
                }
                let shared = map3([0, 1, 2], |j| h.shared_midpoint(t, j));
                let read = (
                    map3(shared, |m| m.is_none()),
                    map3(shared, |m| m.map(|m| h.pos(m))),
                );
                for (need, made) in [read, ([true; 3], [None; 3])] {
                    let want = NextLevel::of(h, &tri, &patch.fans, need, made, &mut scratch);
                    let same = |got: &NextLevel| {
                        (got.corners, got.edges, got.limits, got.sides)
                            == (want.corners, want.edges, want.limits, want.sides)
                    };
                    let of_neighbours = |recall: bool, scratch: &mut Vec<DVec3>| {
                        let mut fan = Fan::default();
                        if !recall {
                            return NextLevel::of_neighbours(
                                h,
                                t,
                                &tri,
                                need,
                                made,
                                &mut Forget,
                                &mut fan,
                                scratch,
                            );
                        }
                        let mut r = RecentPoints::default();
                        for (&lv, &p) in tri.v.iter().zip(&want.corners) {
                            r.keep_corner(lv, p);
                        }
                        NextLevel::of_neighbours(h, t, &tri, need, made, &mut r, &mut fan, scratch)
                    };
                    // The corners' vertex points read where their finer vertices exist, made
                    // from their own fans where not; or all recalled.
                    let made_here = of_neighbours(false, &mut scratch);
                    let recalled = of_neighbours(true, &mut scratch);
                    if tri.boundary | tri.crease != 0 {
                        assert!(made_here.is_none() && recalled.is_none(), "triangle {t}");
                        refused += 1;
                        continue;
                    }
                    let all_up = tri.v.iter().all(|&lv| h.up(lv).is_some());
                    if let Some(got) = made_here {
                        assert!(same(&got), "triangle {t}, need {need:?}");
                        by_up += usize::from(all_up);
                        by_fans += usize::from(!all_up);
                    }
                    if let Some(got) = recalled {
                        assert!(same(&got), "triangle {t}, need {need:?}, recalled");
                        by_recall += 1;
                    }
                }
            }
        }
        assert!(
            by_up > 100 && by_fans > 1000 && by_recall > 1000 && refused > 100 && incomplete > 100,
            "{by_up} by finer vertices, {by_fans} with corners' fans, {by_recall} recalled, \
             {refused} refused, {incomplete} incomplete"
        );
    }

    #[test]
    fn the_fixed_start_is_the_smallest_rotation() {
        assert_eq!(fixed_start(&[5, 3, 9, 4]), 1);
        assert_eq!(fixed_start(&[2, 7, 2, 5]), 2);
        assert_eq!(fixed_start(&[7, 7, 7]), 0);
        assert_eq!(fixed_start(&[4]), 0);
        assert_eq!(fixed_start(&[]), 0);
        // Every rotation of a ring, duplicates and all, starts at the same vertex.
        let ring = [9u32, 3, 8, 3, 1, 3, 8, 3, 1, 6];
        let n = ring.len();
        let want: Vec<u32> = (0..n).map(|k| ring[(fixed_start(&ring) + k) % n]).collect();
        for s in 0..n {
            let rot: Vec<u32> = (0..n).map(|k| ring[(s + k) % n]).collect();
            let got: Vec<u32> = (0..n).map(|k| rot[(fixed_start(&rot) + k) % n]).collect();
            assert_eq!(got, want, "rotation {s}");
        }
    }
}
