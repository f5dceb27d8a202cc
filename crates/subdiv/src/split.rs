//! The split of one leaf, `F` applied to a single triangle whose corner fans are complete at
//! its level: the level-`k + 1` positions of its corners (if not made yet by a neighbour's
//! split) and of its edge points (shared with a split neighbour, or new, with their limit
//! position and normal), its four children in the canonical layout, and their links; those
//! points made from its neighbours alone where that suffices; and those points made ahead,
//! in parallel, for a chunk of leaves split in turn after.

use glam::DVec3;
use rayon::prelude::*;

use crate::fan::{Fan, FanVertex, Patch, PatchEdge};
use crate::hierarchy::{Hierarchy, LevelVertex, NONE, Sides, Tri, Vertex, map3};
use crate::limit::NextLevel;
use crate::recent_points::{Forget, RecentPoints};
use crate::scheme::Scheme;
use crate::stencil;

/// The hierarchy as it grows: the leaves made since the predicate last saw them, the leaf
/// count, and the triangle budget every split is checked against.
#[derive(Debug)]
pub(crate) struct Growth {
    /// The hierarchy.
    pub(crate) hierarchy: Hierarchy,
    /// The first triangle made since the last pass: every triangle from it on is one made
    /// since, in order (children are only ever added after the last triangle), for the
    /// predicate to evaluate next.
    pub(crate) fresh_from: u32,
    /// The number of leaves.
    pub(crate) leaves: usize,
    /// No split may take the leaves beyond this many.
    pub(crate) max_triangles: usize,
    /// The buffers of one split.
    pub(crate) splitter: Splitter,
    /// How many leaves of `Q` have their fans read and their points made ahead, in
    /// parallel, at a time ([`Growth::prepare`]) when the pool has more than one thread;
    /// 0: never, each leaf's in its split, one at a time.
    pub(crate) prepare_chunk: usize,
    /// Whether a leaf whose points its neighbours give ([`NextLevel::of_neighbours`]) is
    /// split without gathering its fans (the default; off, tests compare the two).
    pub(crate) by_neighbours: bool,
    /// How many leaves one at a time were split so ([`Growth::split_by_neighbours`]).
    pub(crate) split_by_neighbours: usize,
    /// Per triangle, its index in the chunk last prepared ([`Growth::prepare`]) if it was
    /// in it; any number otherwise.
    places: Vec<u32>,
}

/// The default [`Growth::prepare_chunk`]: large enough that a chunk keeps both threads busy
/// (256 left them idle for rayon's overhead), small enough that its points (about 0.5 kB a
/// leaf) take 2 MB.
pub(crate) const PREPARE_CHUNK: usize = 4096;

impl Growth {
    /// Every triangle of `hierarchy` is a fresh leaf.
    pub(crate) fn new(hierarchy: Hierarchy, max_triangles: usize) -> Self {
        let n = hierarchy.tris.len();
        Self {
            hierarchy,
            fresh_from: 0,
            leaves: n,
            max_triangles,
            splitter: Splitter::default(),
            prepare_chunk: PREPARE_CHUNK,
            by_neighbours: true,
            split_by_neighbours: 0,
            places: Vec::new(),
        }
    }

    /// Splits leaf `t`, whose fans `self.splitter.patch` holds. Returns `true` (and splits
    /// nothing) if the split would take the leaves beyond `max_triangles`.
    pub(crate) fn split_gathered(&mut self, t: u32) -> bool {
        if self.leaves + 3 > self.max_triangles {
            return true;
        }
        self.splitter.split(&mut self.hierarchy, t);
        self.grown(t)
    }

    /// Splits leaf `t` with the points its neighbours give ([`NextLevel::of_neighbours`]),
    /// without its fans: `None` where they do not give them (the caller gathers the fans),
    /// else whether `max_triangles` stopped it (as [`Growth::split_gathered`]).
    pub(crate) fn split_by_neighbours(&mut self, t: u32) -> Option<bool> {
        let h = &self.hierarchy;
        if !self.by_neighbours || h.scheme != Scheme::Loop {
            return None;
        }
        let tri = h.tris[t as usize];
        let shared = map3([0, 1, 2], |j| h.shared_midpoint(t, j));
        let points = NextLevel::of_neighbours(
            h,
            t,
            &tri,
            map3(shared, |m| m.is_none()),
            map3(shared, |m| m.map(|m| h.pos(m))),
            &mut Forget,
            &mut self.splitter.fan,
            &mut self.splitter.scratch,
        )?;
        if self.leaves + 3 > self.max_triangles {
            return Some(true);
        }
        self.splitter
            .split_with(&mut self.hierarchy, t, shared, &points);
        self.split_by_neighbours += 1;
        Some(self.grown(t))
    }

    /// The points of the splits of `chunk`'s leaves, made in parallel from the hierarchy as
    /// it is now, for [`Growth::split_run`] in `chunk`'s order: `None` for a triangle that
    /// is no leaf or whose fans are incomplete (its closure must split others first). A
    /// leaf's fans, once complete, are what they will be when its turn comes (splits only
    /// add finer triangles), so the points are those its serial split would make. The
    /// limits are made for the edges whose neighbour is unsplit and is not a leaf of
    /// `chunk` before it (that one's split will make the shared edge point).
    pub(crate) fn prepare(&mut self, chunk: &[u32], out: &mut Vec<Option<NextLevel>>) {
        // Each of the chunk's leaves at its index in a table by triangle, kept from chunk to
        // chunk; any number (stale, or for no leaf) elsewhere, which the chunk itself
        // refutes (a leaf appears in `Q` once).
        let n = self.hierarchy.tris.len();
        if self.places.len() < n {
            self.places.resize(n, 0);
        }
        for (i, &u) in chunk.iter().enumerate() {
            self.places[u as usize] = i as u32;
        }
        let this = &*self;
        let h = &this.hierarchy;
        // Where `n` lies in the chunk, if it does.
        let place = |n: u32| {
            let p = this.places.get(n as usize).map(|&p| p as usize)?;
            (chunk.get(p) == Some(&n)).then_some(p)
        };
        chunk
            .par_iter()
            .enumerate()
            .map_init(Splitter::recalling, |s, (i, &u)| {
                let tri = &h.tris[u as usize];
                if !tri.is_leaf() {
                    return None;
                }
                // An edge point is made here unless a neighbour split before (`shared`) or
                // earlier in the chunk makes it.
                let shared = map3([0, 1, 2], |j| h.shared_midpoint(u, j));
                let need = map3([0, 1, 2], |j| {
                    shared[j].is_none()
                        && tri
                            .neighbour(j)
                            .is_none_or(|(n, _)| place(n).is_none_or(|p| p > i))
                });
                let made = map3(shared, |m| m.map(|m| h.pos(m)));
                if this.by_neighbours
                    && h.scheme == Scheme::Loop
                    && let Some(recent) = s.recent.as_deref_mut()
                    && let Some(points) = NextLevel::of_neighbours(
                        h,
                        u,
                        tri,
                        need,
                        made,
                        recent,
                        &mut s.fan,
                        &mut s.scratch,
                    )
                {
                    return Some(points);
                }
                if !s.patch.gather(h, u) {
                    return None;
                }
                Some(s.points(h, tri, need, made))
            })
            .collect_into_vec(out);
    }

    /// The heap bytes of the hierarchy and of the table of places ([`Growth::prepare`]).
    pub(crate) fn bytes(&self) -> usize {
        self.hierarchy.bytes() + self.places.capacity() * size_of::<u32>()
    }

    /// The triangles made since the last call (or since the hierarchy was made), which the
    /// predicate has not seen.
    pub(crate) fn take_fresh(&mut self) -> std::ops::Range<u32> {
        let end = self.hierarchy.tris.len() as u32;
        let fresh = self.fresh_from..end;
        self.fresh_from = end;
        fresh
    }

    /// Counts the children of `t`, just split, as leaves.
    fn grown(&mut self, t: u32) -> bool {
        debug_assert_eq!(
            self.hierarchy.tris[t as usize].child as usize + 4,
            self.hierarchy.tris.len(),
            "children are added after the last triangle"
        );
        self.leaves += 3;
        false
    }
}

/// Reusable buffers for splitting: the leaf's corner fans (filled by the caller through
/// [`Patch::gather`]) and the stencils' scratch.
#[derive(Debug, Default)]
pub(crate) struct Splitter {
    /// The corner fans of the leaf to split, and the butterfly masks made so far.
    pub(crate) patch: Patch,
    /// One corner's fan, for [`NextLevel::of_neighbours`].
    fan: Fan,
    scratch: Vec<DVec3>,
    /// Where [`Splitter::points`] recalls and keeps the Loop points it makes, if anywhere
    /// (the points made ahead: the serial splits read those made before from the
    /// hierarchy).
    recent: Option<Box<RecentPoints>>,
}

impl Splitter {
    /// A splitter for points made ahead: they are made from the hierarchy before the
    /// chunk's splits, so those a leaf before it in the task made are recalled from its
    /// recent points instead (a task's leaves come in the chunk's order).
    fn recalling() -> Self {
        Self {
            recent: Some(Box::default()),
            ..Self::default()
        }
    }

    /// The 1-to-4 split of leaf `t`, whose complete fans `self.patch` holds.
    pub(crate) fn split(&mut self, h: &mut Hierarchy, t: u32) {
        let tri = h.tris[t as usize];
        debug_assert!(
            self.patch.fans[0].center == tri.v[0] && self.patch.fans[2].center == tri.v[2]
        );
        let shared: [Option<u32>; 3] = map3([0, 1, 2], |j| h.shared_midpoint(t, j));
        let points = self.points(
            h,
            &tri,
            map3(shared, |m| m.is_none()),
            map3(shared, |m| m.map(|m| h.pos(m))),
        );
        self.split_with(h, t, shared, &points);
    }

    /// The level-`k + 1` points of leaf `tri`'s split, from its fans in `self.patch` alone
    /// (so they can be made before the split, in parallel with others): the vertex points
    /// of its corners, the edge points of its edges, and the limits (and crease sides) of
    /// the edge points in `need`. The butterfly's edge points are made for `need` only,
    /// each its own limit with a zero normal (its normals come from the tessellation). The
    /// Loop edge points in `made` (split neighbours') are read, not made again.
    pub(crate) fn points(
        &mut self,
        h: &Hierarchy,
        tri: &Tri,
        need: [bool; 3],
        made: [Option<DVec3>; 3],
    ) -> NextLevel {
        match h.scheme {
            Scheme::Loop => {
                let (fans, scratch) = (&self.patch.fans, &mut self.scratch);
                match self.recent.as_deref_mut() {
                    Some(r) => NextLevel::of_recalling(h, tri, fans, need, made, r, scratch),
                    None => NextLevel::of(h, tri, fans, need, made, scratch),
                }
            }
            Scheme::Butterfly => {
                let mut out = NextLevel::default();
                for (i, fan) in self.patch.fans.iter().enumerate() {
                    let n = FanVertex { h, fan };
                    out.corners[i] = stencil::vertex_point(h.scheme, &n, &mut self.scratch);
                }
                let Patch { fans, masks, .. } = &mut self.patch;
                for j in (0..3).filter(|&j| need[j]) {
                    let pos =
                        stencil::edge_point(h.scheme, &PatchEdge::new(h, tri, fans, j), masks);
                    out.edges[j] = pos;
                    out.limits[j] = Some((pos, DVec3::ZERO));
                }
                out
            }
        }
    }

    /// The 1-to-4 split of leaf `t` with its level-`k + 1` points `points` (made by
    /// [`Splitter::points`], perhaps before other splits), which must have the limits of
    /// every edge point it makes: those of the edges whose neighbour is not split. `shared`
    /// holds each edge's midpoint where the neighbour is split
    /// ([`Hierarchy::shared_midpoint`], as the caller read it).
    pub(crate) fn split_with(
        &mut self,
        h: &mut Hierarchy,
        t: u32,
        shared: [Option<u32>; 3],
        points: &NextLevel,
    ) {
        let tri = h.tris[t as usize];
        debug_assert!(tri.is_leaf());
        debug_assert!(
            (0..3).all(|j| shared[j] == h.shared_midpoint(t, j)),
            "the midpoints split neighbours made"
        );
        debug_assert!(
            (0..3).all(|j| shared[j].is_some() || points.limits[j].is_some()),
            "points made ahead lack the limit of a new edge point"
        );
        let up = map3([0, 1, 2], |i| Self::corner(h, &tri, i, points));
        let mid = map3([0, 1, 2], |j| match shared[j] {
            Some(m) => m,
            None => Self::edge(h, t, &tri, j, points),
        });
        let child = |v: [u32; 3]| Tri {
            v,
            nbr: [NONE; 3],
            child: NONE,
            level: tri.level + 1,
            boundary: 0,
            crease: 0,
            marked: false,
        };
        let [a, b, c] = up;
        let [ab, bc, ca] = mid;
        h.push_children(
            t,
            [
                child([a, ab, ca]),
                child([ab, b, bc]),
                child([ca, bc, c]),
                child([ab, bc, ca]),
            ],
        );
        h.link_children(t);
    }

    /// The level vertex one level finer of corner `i` of `tri`: its vertex point (from
    /// `points`), made now unless a neighbour's split made it.
    fn corner(h: &mut Hierarchy, tri: &Tri, i: usize, points: &NextLevel) -> u32 {
        let lv = tri.v[i];
        if let Some(u) = h.up(lv) {
            return u;
        }
        let vertex = h.level_vertices[lv as usize].vertex;
        let id = h.level_vertices.len() as u32;
        h.level_vertices.push(LevelVertex {
            pos: points.corners[i],
            vertex,
            up: NONE,
        });
        h.level_vertices[lv as usize].up = id;
        id
    }

    /// The sides of the new edge point of edge `j` of leaf `t` (`tri`): on a tagged crease
    /// inside the mesh it has a side in each base triangle beside it, with (Loop) its
    /// sides' normals from `points`; `None` elsewhere.
    pub(crate) fn edge_sides(
        h: &Hierarchy,
        t: u32,
        tri: &Tri,
        j: usize,
        points: &NextLevel,
    ) -> Option<Sides> {
        if tri.crease & (1 << j) == 0 || tri.is_boundary(j) {
            return None;
        }
        let (n, _) = tri.neighbour(j)?;
        // Loop's sides' normals; the butterfly's tessellation averages each side's faces.
        let normals = points.sides[j].map_or_else(Vec::new, Vec::from);
        let of_base = vec![(h.base(t), 0), (h.base(n), 1)];
        Some(Sides { of_base, normals })
    }

    /// The new edge point of edge `j` of leaf `tri` (no split neighbour made it), with its
    /// limit position and normal from `points` (and, for Loop, its sides' normals on a
    /// tagged crease).
    fn edge(h: &mut Hierarchy, t: u32, tri: &Tri, j: usize, points: &NextLevel) -> u32 {
        let vertex = h.vertices.len() as u32;
        let pos = points.edges[j];
        let (limit, normal) = points.limits[j].expect("the limits of every new edge point");
        if let Some(sides) = Self::edge_sides(h, t, tri, j, points) {
            h.sides.insert(vertex, sides);
        }
        h.vertices.push(Vertex {
            level: tri.level + 1,
            limit,
            normal,
        });
        let id = h.level_vertices.len() as u32;
        h.level_vertices.push(LevelVertex {
            pos,
            vertex,
            up: NONE,
        });
        id
    }
}
