//! The hierarchy of adaptive subdivision: every base triangle roots a tree of 1-to-4 splits;
//! vertices have one identity across trees; triangles know their same-level edge
//! neighbours, so a vertex's fan at a level is walked without hashing. Splits obey the
//! existence rule (`docs/algorithm.md`, "The existence rule"), whose recursive closure lives
//! in `local_area.rs`.
//!
//! # Storage
//!
//! - [`Tri`]: a triangle at some level: its three corners (as *level vertices*), its
//!   same-level neighbour across each edge (with that neighbour's edge index), its first
//!   child (children are four consecutive triangles, canonical layout), parent, base
//!   triangle, level, and which edges lie on a boundary or a tagged crease of the input.
//! - [`LevelVertex`]: a vertex at one level: its position there and the link to the same
//!   vertex one level finer (created when first needed).
//! - [`Vertex`]: the identity of a vertex across levels: its level of creation, limit
//!   position and normal.
//!
//! Memory grows with the triangles made: four `Tri`s per split, and one `LevelVertex` per
//! vertex per level it takes part in.

use glam::DVec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;
use subtrace_mesh::{HalfEdgeId, HalfEdgeMesh};

use crate::creases::Creases;
use crate::scheme::Scheme;

/// The absent index (crate-private: the public accessors return `Option`).
pub(crate) const NONE: u32 = u32::MAX;

/// A triangle of the hierarchy, in 32 bytes: its parent and base triangle are kept once per
/// split, in [`Hierarchy`]'s families. (Not `align(32)`: the system allocator cannot grow
/// an over-aligned vector in place, and copying the hierarchy's triangles at each doubling
/// made the splits of a large render 15 % slower.)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tri {
    /// Corners as level-vertex ids, counter-clockwise.
    pub(crate) v: [u32; 3],
    /// Across edge `j` (from corner `j` to `j + 1`): `(neighbour << 2) | its edge index`,
    /// or [`NONE`] (boundary, or the neighbour does not exist at this level yet).
    pub(crate) nbr: [u32; 3],
    /// First of the four children, or [`NONE`] for a leaf.
    pub(crate) child: u32,
    /// Splits from the base triangle.
    pub(crate) level: u8,
    /// Bit `j`: edge `j` lies on a boundary edge of the input.
    pub(crate) boundary: u8,
    /// Bit `j`: edge `j` lies on a tagged crease edge of the input.
    pub(crate) crease: u8,
    /// Scratch mark for set membership during a pass: a leaf of `Q` from its gathering to
    /// its split, which clears it (always `false` between passes).
    pub(crate) marked: bool,
}

impl Tri {
    /// Whether the triangle has not been split.
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.child == NONE
    }

    /// Its corners as level-vertex ids, counter-clockwise.
    #[inline]
    pub fn corners(&self) -> [u32; 3] {
        self.v
    }

    /// The first of its four children (consecutive, canonical layout), if it is split.
    #[inline]
    pub fn first_child(&self) -> Option<u32> {
        (self.child != NONE).then_some(self.child)
    }

    /// Splits from the base triangle.
    #[inline]
    pub fn level(&self) -> u8 {
        self.level
    }

    /// The neighbour across edge `j` and its edge index there.
    #[inline]
    pub fn neighbour(&self, j: usize) -> Option<(u32, usize)> {
        let n = self.nbr[j];
        (n != NONE).then_some((n >> 2, (n & 3) as usize))
    }

    /// Whether edge `j` lies on a boundary edge of the input.
    #[inline]
    pub fn is_boundary(&self, j: usize) -> bool {
        self.boundary & (1 << j) != 0
    }

    /// Whether edge `j` is a crease (boundary or tagged).
    #[inline]
    pub fn is_crease(&self, j: usize) -> bool {
        (self.boundary | self.crease) & (1 << j) != 0
    }
}

/// A vertex at one level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelVertex {
    /// Its position at this level.
    pub(crate) pos: DVec3,
    /// Its identity ([`Vertex`] index).
    pub(crate) vertex: u32,
    /// The same vertex one level finer, or [`NONE`].
    pub(crate) up: u32,
}

impl LevelVertex {
    /// Its position at this level.
    pub fn position(&self) -> DVec3 {
        self.pos
    }

    /// Its identity across levels (an index of [`Hierarchy::vertex`]).
    pub fn vertex(&self) -> u32 {
        self.vertex
    }
}

const _: () = assert!(size_of::<Tri>() == 32);

/// What the four children of one split share: their parent and the base triangle they
/// descend from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Family {
    /// The split triangle.
    pub(crate) parent: u32,
    /// Its base triangle.
    pub(crate) base: u32,
}

/// A vertex's identity across levels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vertex {
    /// The level it was created at (0 for input vertices).
    pub(crate) level: u8,
    /// Its position on the limit surface (Loop), or its position (butterfly).
    pub(crate) limit: DVec3,
    /// Its unit normal (Loop: the limit normal; butterfly: filled by the tessellation).
    pub(crate) normal: DVec3,
}

impl Vertex {
    /// The level it was created at (0 for input vertices).
    pub fn level(&self) -> u8 {
        self.level
    }

    /// Its position on the limit surface (Loop), or its position (butterfly).
    pub fn limit(&self) -> DVec3 {
        self.limit
    }

    /// Its unit limit normal (Loop); zero for the butterfly, whose normals the tessellation
    /// makes.
    pub fn normal(&self) -> DVec3 {
        self.normal
    }
}

/// The vertex identities, a list per field: the tessellation takes the limit positions
/// and normals as they are ([`crate::AdaptiveRefiner::into_tessellation`]), and a
/// record of them all would be 56 bytes, its level padded to 8.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Vertices {
    /// Per identity, the level it was created at.
    pub(crate) level: Vec<u8>,
    /// Per identity, its limit position ([`Vertex::limit`]).
    pub(crate) limit: Vec<DVec3>,
    /// Per identity, its normal ([`Vertex::normal`]).
    pub(crate) normal: Vec<DVec3>,
}

impl Vertices {
    /// The number of identities.
    pub(crate) fn len(&self) -> usize {
        self.level.len()
    }

    /// Identity `v`, if it exists.
    pub(crate) fn get(&self, v: usize) -> Option<Vertex> {
        Some(Vertex {
            level: *self.level.get(v)?,
            limit: self.limit[v],
            normal: self.normal[v],
        })
    }

    /// Appends `v`.
    pub(crate) fn push(&mut self, v: Vertex) {
        self.level.push(v.level);
        self.limit.push(v.limit);
        self.normal.push(v.normal);
    }

    /// Appends the identities `vs` yields, in one pass over it.
    pub(crate) fn par_extend(&mut self, vs: impl IndexedParallelIterator<Item = Vertex>) {
        let mut lists = (
            (
                std::mem::take(&mut self.level),
                std::mem::take(&mut self.limit),
            ),
            std::mem::take(&mut self.normal),
        );
        lists.par_extend(vs.map(|v| ((v.level, v.limit), v.normal)));
        ((self.level, self.limit), self.normal) = lists;
    }

    /// Bytes held by the lists.
    fn bytes(&self) -> usize {
        self.level.capacity()
            + (self.limit.capacity() + self.normal.capacity()) * size_of::<DVec3>()
    }
}

/// Why [`Hierarchy::validate`] failed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum HierarchyError {
    /// A neighbour link does not point back, or the two triangles do not share that edge.
    #[error("triangle {tri} edge {edge}: neighbour link is not symmetric or the edge differs")]
    BadNeighbour {
        /// The triangle.
        tri: u32,
        /// Its edge.
        edge: usize,
    },
    /// A split triangle's children are not its canonical 1-to-4 split.
    #[error("triangle {tri}: its children are not its 1-to-4 split")]
    BadChildren {
        /// The triangle.
        tri: u32,
    },
    /// A split triangle does not have all its vertex neighbours at its level (the existence
    /// rule), or a leaf's edge neighbour differs from it by more than one level.
    #[error("triangle {tri}: the existence rule is broken ({why})")]
    ExistenceRule {
        /// The triangle.
        tri: u32,
        /// What is missing.
        why: &'static str,
    },
    /// [`Hierarchy::deepest_level`] is not the level of the deepest triangle.
    #[error("the deepest level is kept as {kept}, but the deepest triangle is at {found}")]
    DeepestLevel {
        /// The level kept.
        kept: u8,
        /// The deepest triangle's level.
        found: u8,
    },
    /// A triangle still carries the scratch mark of a pass.
    #[error("triangle {tri}: marked between passes")]
    Marked {
        /// The triangle.
        tri: u32,
    },
}

/// The sides of a vertex whose crease edges part its faces into two or more sectors.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sides {
    /// Per base triangle round the vertex (or beside the base edge it lies on), the side it
    /// is on: every triangle at the vertex descends from one of them.
    pub(crate) of_base: Vec<(u32, u8)>,
    /// Loop: each side's unit limit normal. Empty for the butterfly, whose tessellation
    /// averages each side's faces instead.
    pub(crate) normals: Vec<DVec3>,
}

impl Sides {
    /// Loop: the unit limit normal of each side; empty for the butterfly.
    pub fn normals(&self) -> &[DVec3] {
        &self.normals
    }

    /// The side base triangle `base` lies on, if it is one of the vertex's.
    pub fn side_of(&self, base: u32) -> Option<u8> {
        self.of_base
            .iter()
            .find(|&&(b, _)| b == base)
            .map(|&(_, s)| s)
    }
}

/// The hierarchy of one mesh under one scheme.
#[derive(Clone, Debug)]
pub struct Hierarchy {
    /// The scheme.
    pub(crate) scheme: Scheme,
    /// Whether boundary vertices of valence 2 are corners.
    pub(crate) sharp_boundary_corners: bool,
    /// All triangles; the base triangles first, in input face order, then each split's
    /// four children side by side.
    pub(crate) tris: Vec<Tri>,
    /// The number of base triangles.
    pub(crate) base_tris: u32,
    /// Each split's family: children `base_tris + 4 f .. base_tris + 4 f + 4` have
    /// `families[f]`.
    pub(crate) families: Vec<Family>,
    /// All level vertices; the base vertices first, in input order.
    pub(crate) level_vertices: Vec<LevelVertex>,
    /// All vertex identities; the input vertices first.
    pub(crate) vertices: Vertices,
    /// The vertices whose crease edges part their faces into two or more sides (crease
    /// vertices and corners), by vertex identity.
    pub(crate) sides: FxHashMap<u32, Sides>,
    /// The deepest level of a triangle (so of a leaf: a triangle's children are deeper),
    /// kept by [`Hierarchy::adopt`].
    deepest: u8,
}

/// `f` of each of a triangle's three (corners, edges): `[T; 3]::map` and
/// `std::array::from_fn` without their generic machinery, which did not inline where the
/// refinement calls them per leaf (the predicate's angle test over the bunny's fresh leaves
/// at 1080p, paper criterion, one thread, five alternating pairs: medians 0.50 s with `map`,
/// 0.37 s so).
#[inline]
pub(crate) fn map3<T: Copy, U>(a: [T; 3], mut f: impl FnMut(T) -> U) -> [U; 3] {
    [f(a[0]), f(a[1]), f(a[2])]
}

/// The edge (or corner) after `j`, counter-clockwise.
#[inline]
pub(crate) fn next3(j: usize) -> usize {
    if j == 2 { 0 } else { j + 1 }
}

/// The edge (or corner) before `j`, counter-clockwise.
#[inline]
pub(crate) fn prev3(j: usize) -> usize {
    if j == 0 { 2 } else { j - 1 }
}

impl Hierarchy {
    /// The level-0 hierarchy of `mesh`: one base triangle per face, linked across edges;
    /// limits and normals are not yet computed (see `AdaptiveRefiner::new`).
    pub fn new(mesh: &HalfEdgeMesh, scheme: Scheme, creases: &Creases) -> Self {
        let level_vertices = mesh
            .positions()
            .iter()
            .enumerate()
            .map(|(i, &pos)| LevelVertex {
                pos,
                vertex: i as u32,
                up: NONE,
            })
            .collect();
        let n = mesh.num_vertices();
        let vertices = Vertices {
            level: vec![0; n],
            limit: vec![DVec3::ZERO; n],
            normal: vec![DVec3::ZERO; n],
        };
        let tris = mesh
            .faces()
            .map(|f| {
                let hs = mesh.face_half_edges(f);
                let mut t = Tri {
                    v: mesh.face_vertices(f).map(|v| v.0),
                    nbr: [NONE; 3],
                    child: NONE,
                    level: 0,
                    boundary: 0,
                    crease: 0,
                    marked: false,
                };
                for (j, &h) in hs.iter().enumerate() {
                    match mesh.twin(h) {
                        Some(tw) => t.nbr[j] = (mesh.face(tw).0 << 2) | (tw.0 % 3),
                        None => t.boundary |= 1 << j,
                    }
                    if creases.is_tagged(mesh.edge(HalfEdgeId(h.0))) {
                        t.crease |= 1 << j;
                    }
                }
                t
            })
            .collect::<Vec<_>>();
        Self {
            scheme,
            sharp_boundary_corners: creases.sharp_boundary_corners(),
            base_tris: tris.len() as u32,
            families: Vec::new(),
            tris,
            level_vertices,
            vertices,
            sides: FxHashMap::default(),
            deepest: 0,
        }
    }

    /// The scheme.
    pub fn scheme(&self) -> Scheme {
        self.scheme
    }

    /// The number of triangles, leaves and split ones, of every level.
    pub fn num_tris(&self) -> usize {
        self.tris.len()
    }

    /// Triangle `t`, if it exists.
    pub fn tri(&self, t: u32) -> Option<&Tri> {
        self.tris.get(t as usize)
    }

    /// Every triangle with its id, the base triangles first.
    pub fn tris(&self) -> impl Iterator<Item = (u32, &Tri)> {
        self.tris.iter().enumerate().map(|(t, tri)| (t as u32, tri))
    }

    /// The leaves with their ids.
    pub fn leaves(&self) -> impl Iterator<Item = (u32, &Tri)> {
        self.tris().filter(|(_, tri)| tri.is_leaf())
    }

    /// Level vertex `lv`, if it exists.
    pub fn level_vertex(&self, lv: u32) -> Option<&LevelVertex> {
        self.level_vertices.get(lv as usize)
    }

    /// The number of level vertices.
    pub fn num_level_vertices(&self) -> usize {
        self.level_vertices.len()
    }

    /// The position of level vertex `lv` at its level, if it exists.
    pub fn position(&self, lv: u32) -> Option<DVec3> {
        self.level_vertices.get(lv as usize).map(|l| l.pos)
    }

    /// Vertex identity `v`, if it exists.
    pub fn vertex(&self, v: u32) -> Option<Vertex> {
        self.vertices.get(v as usize)
    }

    /// The number of vertex identities.
    pub fn num_vertices(&self) -> usize {
        self.vertices.len()
    }

    /// The sides of vertex identity `v`, where its crease edges part its faces into two or
    /// more (crease vertices and corners); `None` where it has one.
    pub fn sides(&self, v: u32) -> Option<&Sides> {
        self.sides.get(&v)
    }

    /// Whether some vertex has more than one side (see [`Hierarchy::sides`]).
    pub fn has_sides(&self) -> bool {
        !self.sides.is_empty()
    }

    /// The limit position of level vertex `lv`'s identity (crate-internal: `lv` must
    /// exist).
    #[inline]
    pub(crate) fn limit_of(&self, lv: u32) -> DVec3 {
        self.vertices.limit[self.level_vertices[lv as usize].vertex as usize]
    }

    /// The normal of level vertex `lv`'s identity (crate-internal: `lv` must exist).
    #[inline]
    pub(crate) fn normal_of(&self, lv: u32) -> DVec3 {
        self.vertices.normal[self.level_vertices[lv as usize].vertex as usize]
    }

    /// The deepest level of a leaf (0 before any split), kept as triangles are split
    /// rather than read from every record.
    pub fn deepest_level(&self) -> u8 {
        self.deepest
    }

    /// Bytes held by the hierarchy's arrays.
    pub fn bytes(&self) -> usize {
        self.tris.capacity() * size_of::<Tri>()
            + self.families.capacity() * size_of::<Family>()
            + self.level_vertices.capacity() * size_of::<LevelVertex>()
            + self.vertices.bytes()
            + self
                .sides
                .values()
                .map(|s| {
                    s.of_base.capacity() * size_of::<(u32, u8)>()
                        + s.normals.capacity() * size_of::<DVec3>()
                        + 64
                })
                .sum::<usize>()
    }

    /// The number of base triangles.
    pub fn base_count(&self) -> usize {
        self.base_tris as usize
    }

    /// The parent of triangle `t`, or `None` for a base triangle.
    ///
    /// # Panics
    ///
    /// If `t` is not a triangle of the hierarchy.
    #[inline]
    pub fn parent(&self, t: u32) -> Option<u32> {
        self.family(t).map(|f| f.parent)
    }

    /// The base triangle `t` descends from (`t` itself for a base triangle).
    ///
    /// # Panics
    ///
    /// If `t` is not a triangle of the hierarchy.
    #[inline]
    pub fn base(&self, t: u32) -> u32 {
        self.family(t).map_or(t, |f| f.base)
    }

    /// The family of child `t`, `None` for a base triangle. (An id past the last triangle
    /// is past the last family too: the index panics.)
    #[inline]
    fn family(&self, t: u32) -> Option<&Family> {
        let k = t.checked_sub(self.base_tris)?;
        Some(&self.families[(k / 4) as usize])
    }

    /// Appends the four children of leaf `t`, corner by corner of the canonical split, and
    /// makes them `t`'s children (their links are still to be made).
    pub(crate) fn push_children(&mut self, t: u32, children: [Tri; 4]) {
        self.adopt(t, self.tris.len() as u32);
        self.tris.extend(children);
    }

    /// Makes the four triangles from `first` on, the next family (appended then or later),
    /// leaf `t`'s children.
    pub(crate) fn adopt(&mut self, t: u32, first: u32) {
        debug_assert!(
            first - self.base_tris == 4 * self.families.len() as u32,
            "families of four, in order"
        );
        self.families.push(Family {
            parent: t,
            base: self.base(t),
        });
        let tri = &mut self.tris[t as usize];
        tri.child = first;
        self.deepest = self.deepest.max(tri.level + 1);
        // A leaf of `Q` is unmarked by its split (`local_area.rs`).
        tri.marked = false;
    }

    /// The position of level vertex `lv` (crate-internal: `lv` must exist).
    #[inline]
    pub(crate) fn pos(&self, lv: u32) -> DVec3 {
        self.level_vertices[lv as usize].pos
    }

    /// Walks the fan of corner `corner` of triangle `t` at `t`'s level counter-clockwise,
    /// listing in `out` each of its triangles with the centre's corner in it, in order: on
    /// the boundary from the boundary, inside from the triangle after `t`. Returns whether
    /// the centre is on the boundary, or `None` if a triangle of the fan does not exist at
    /// this level (`out` then holds some of them). `fan::Fan::gather` builds the ring from
    /// it.
    pub(crate) fn walk_fan(&self, t: u32, corner: usize, out: &mut Vec<(u32, u8)>) -> Option<bool> {
        out.clear();
        let link = |ct: u32, e: usize| self.tris[ct as usize].nbr[e];
        // Most fans are inside: one sweep counter-clockwise (across the incoming edge), from
        // the triangle after `t` round to it, reads each triangle once.
        let after = link(t, prev3(corner));
        if after != NONE {
            let start = (after >> 2, after & 3);
            let (mut ct, mut ci) = start;
            loop {
                out.push((ct, ci as u8));
                let next = link(ct, prev3(ci as usize));
                if next == NONE {
                    break; // on the boundary, or incomplete: the general walk below
                }
                if (next >> 2, next & 3) == start {
                    return Some(false);
                }
                if out.len() > 1 << 16 {
                    return None; // defensive: a broken link would loop forever
                }
                (ct, ci) = (next >> 2, next & 3);
            }
        }
        self.walk_fan_from_either_end(t, corner, out)
    }

    /// [`Hierarchy::walk_fan`] for any fan (the way it walks those its single sweep cannot
    /// finish): rotate clockwise to the boundary, or all the way round, then sweep.
    pub(crate) fn walk_fan_from_either_end(
        &self,
        t: u32,
        corner: usize,
        out: &mut Vec<(u32, u8)>,
    ) -> Option<bool> {
        out.clear();
        let mut boundary = false;
        // Rotate clockwise (across the outgoing edge) to the boundary, or all the way round.
        let (mut ct, mut ci) = (t, corner);
        let mut steps = 0usize;
        loop {
            let tri = &self.tris[ct as usize];
            match tri.neighbour(ci) {
                Some((n, j)) => {
                    let (nt, ni) = (n, next3(j));
                    if (nt, ni) == (t, corner) {
                        break; // interior: any start will do
                    }
                    ct = nt;
                    ci = ni;
                    steps += 1;
                    if steps > 1 << 16 {
                        return None; // defensive: a broken link would loop forever
                    }
                }
                None if tri.is_boundary(ci) => {
                    boundary = true;
                    break;
                }
                None => return None,
            }
        }
        // Sweep counter-clockwise (across the incoming edge).
        let (st, si) = (ct, ci);
        loop {
            let tri = &self.tris[ct as usize];
            out.push((ct, ci as u8));
            let incoming = prev3(ci);
            match tri.neighbour(incoming) {
                Some((n, j)) => {
                    if (n, j) == (st, si) {
                        return Some(boundary); // closed the loop
                    }
                    ct = n;
                    ci = j;
                    if out.len() > 1 << 16 {
                        return None; // defensive: a broken link would loop forever
                    }
                }
                // Consistent flags: a fan that ends on a boundary edge started on one.
                None if tri.is_boundary(incoming) && boundary => return Some(true),
                None => return None,
            }
        }
    }

    /// The level vertex of `lv` one level finer, if created.
    #[inline]
    pub fn up(&self, lv: u32) -> Option<u32> {
        let u = self.level_vertices.get(lv as usize)?.up;
        (u != NONE).then_some(u)
    }

    /// Links `t`'s new children with the children of its split neighbours and with each
    /// other, and sets their boundary and crease bits. Children must already be pushed.
    pub(crate) fn link_children(&mut self, t: u32) {
        let parent = self.tris[t as usize];
        let c = parent.child;
        let link = |tris: &mut Vec<Tri>, a: u32, ea: usize, b: u32, eb: usize| {
            tris[a as usize].nbr[ea] = (b << 2) | eb as u32;
            tris[b as usize].nbr[eb] = (a << 2) | ea as u32;
        };
        // Interior edges: c3's edge 0 with c1's edge 2, 1 with c2's 0, 2 with c0's 1.
        link(&mut self.tris, c + 3, 0, c + 1, 2);
        link(&mut self.tris, c + 3, 1, c + 2, 0);
        link(&mut self.tris, c + 3, 2, c, 1);
        for j in 0..3 {
            let (first, second) = (c + j as u32, c + next3(j) as u32);
            for child in [first, second] {
                let tri = &mut self.tris[child as usize];
                tri.boundary |= parent.boundary & (1 << j);
                tri.crease |= parent.crease & (1 << j);
            }
            if let Some((n, jn)) = parent.neighbour(j) {
                let nc = self.tris[n as usize].child;
                if nc != NONE {
                    // Our first half is the neighbour's second half, and vice versa.
                    link(&mut self.tris, first, j, nc + next3(jn) as u32, jn);
                    link(&mut self.tris, second, j, nc + jn as u32, jn);
                }
            }
        }
    }

    /// Whether the neighbour across edge `j` of `t` is split (a midpoint hangs there):
    /// [`Hierarchy::shared_midpoint`] without reading it.
    pub(crate) fn has_shared_midpoint(&self, t: u32, j: usize) -> bool {
        self.tris[t as usize]
            .neighbour(j)
            .is_some_and(|(n, _)| !self.tris[n as usize].is_leaf())
    }

    /// The midpoint level vertex of edge `j` of `t` if the neighbour across it is split.
    pub(crate) fn shared_midpoint(&self, t: u32, j: usize) -> Option<u32> {
        let (n, jn) = self.tris[t as usize].neighbour(j)?;
        let nc = self.tris[n as usize].child;
        (nc != NONE).then(|| self.tris[(nc + 3) as usize].v[jn])
    }

    /// The canonical index of `t` in uniform subdivision of its level: `4 f + i` for child
    /// `i` of the triangle with index `f` one level coarser.
    pub fn canonical_index(&self, t: u32) -> u64 {
        let Some(p) = self.parent(t) else {
            return u64::from(t);
        };
        4 * self.canonical_index(p) + u64::from(t - self.tris[p as usize].child)
    }

    /// Checks the hierarchy's invariants: symmetric neighbour links over the same edge,
    /// canonical children, the existence rule for every split triangle (every triangle
    /// sharing a vertex with it exists at its level), edge-adjacent leaves at most one
    /// level apart, no triangle left marked by a pass, and the deepest level kept right.
    ///
    /// # Errors
    ///
    /// The first broken invariant.
    pub fn validate(&self) -> Result<(), HierarchyError> {
        let found = self.tris.iter().map(|t| t.level).max().unwrap_or(0);
        if found != self.deepest {
            return Err(HierarchyError::DeepestLevel {
                kept: self.deepest,
                found,
            });
        }
        let mut fan = Vec::new();
        for (i, t) in self.tris.iter().enumerate() {
            let ti = i as u32;
            if t.marked {
                return Err(HierarchyError::Marked { tri: ti });
            }
            for j in 0..3 {
                if let Some((n, jn)) = t.neighbour(j) {
                    let nt = &self.tris[n as usize];
                    let back = nt.neighbour(jn) == Some((ti, j));
                    let same_edge = nt.v[jn] == t.v[next3(j)] && nt.v[next3(jn)] == t.v[j];
                    if !back || !same_edge || nt.level != t.level {
                        return Err(HierarchyError::BadNeighbour { tri: ti, edge: j });
                    }
                }
            }
            if !t.is_leaf() {
                let c = t.child as usize;
                let kids = &self.tris[c..c + 4];
                let m = kids[3].v;
                let ups: Option<Vec<u32>> = t.v.iter().map(|&lv| self.up(lv)).collect();
                let Some(u) = ups else {
                    return Err(HierarchyError::BadChildren { tri: ti });
                };
                let want = [[u[0], m[0], m[2]], [m[0], u[1], m[1]], [m[2], m[1], u[2]]];
                let family_ok = t.child >= self.base_tris
                    && (t.child - self.base_tris).is_multiple_of(4)
                    && self.family(t.child)
                        == Some(&Family {
                            parent: ti,
                            base: self.base(ti),
                        });
                let parents_ok = family_ok && kids.iter().all(|k| k.level == t.level + 1);
                if (0..3).any(|k| kids[k].v != want[k]) || !parents_ok {
                    return Err(HierarchyError::BadChildren { tri: ti });
                }
                for corner in 0..3 {
                    if self.walk_fan(ti, corner, &mut fan).is_none() {
                        return Err(HierarchyError::ExistenceRule {
                            tri: ti,
                            why: "a vertex neighbour is missing at its level",
                        });
                    }
                }
            } else {
                // A leaf's missing edge neighbour must be covered by a leaf one level coarser.
                for j in 0..3 {
                    if t.nbr[j] == NONE && !t.is_boundary(j) {
                        let covered =
                            self.parent(ti)
                                .zip(self.parent_edge(ti, j))
                                .is_some_and(|(p, pj)| {
                                    self.tris[p as usize]
                                        .neighbour(pj)
                                        .is_some_and(|(q, _)| self.tris[q as usize].is_leaf())
                                });
                        if !covered {
                            return Err(HierarchyError::ExistenceRule {
                                tri: ti,
                                why: "an edge neighbour is more than one level coarser",
                            });
                        }
                    } else if self.leaf_edge_touches_grandchildren(ti, j) {
                        return Err(HierarchyError::ExistenceRule {
                            tri: ti,
                            why: "an edge neighbour is more than one level finer",
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// For child `t`'s edge `j`, the parent edge it lies on (`None` for the interior edges).
    fn parent_edge(&self, t: u32, j: usize) -> Option<usize> {
        let p = self.parent(t)?;
        let index = (t - self.tris[p as usize].child) as usize;
        // In the canonical layout, child `i` (i < 3) has its edges `i` and `i + 2 (mod 3)` on the parent's edges `i` and
        // `i + 2 (mod 3)`; child 3 has none.
        (index < 3 && (j == index || j == prev3(index))).then_some(j)
    }

    /// Whether the neighbour across leaf `t`'s edge `j` has split children along that edge.
    fn leaf_edge_touches_grandchildren(&self, t: u32, j: usize) -> bool {
        let Some((n, jn)) = self.tris[t as usize].neighbour(j) else {
            return false;
        };
        let nc = self.tris[n as usize].child;
        if nc == NONE {
            return false; // a leaf neighbour: same level
        }
        [nc + jn as u32, nc + next3(jn) as u32]
            .iter()
            .any(|&k| !self.tris[k as usize].is_leaf())
    }
}

#[cfg(test)]
mod tests {
    use subtrace_fixtures as fx;

    use super::*;
    use crate::adaptive::randomly_split_refiner;

    #[test]
    fn the_single_sweep_walks_a_fan_as_the_walk_from_either_end_does() {
        // Every corner of every triangle of hierarchies of mixed levels, closed and open
        // (complete, incomplete and boundary fans): the same triangles in the same order,
        // and the same answer.
        let soups = [
            fx::perturbed(fx::icosphere(1), 7, 0.1),
            fx::perturbed(fx::grid(5, 4), 2, 0.1),
            fx::torus(7, 5),
        ];
        let (mut fast, mut slow) = (Vec::new(), Vec::new());
        let mut kinds = [0usize; 3];
        for (i, soup) in soups.iter().enumerate() {
            for seed in 0..3 {
                let r = randomly_split_refiner(soup, 60, seed + 10 * i as u64);
                let h = r.hierarchy();
                for t in 0..h.num_tris() as u32 {
                    for c in 0..3 {
                        let a = h.walk_fan(t, c, &mut fast);
                        let b = h.walk_fan_from_either_end(t, c, &mut slow);
                        assert_eq!(a, b, "triangle {t} corner {c}");
                        if a.is_some() {
                            assert_eq!(fast, slow, "triangle {t} corner {c}");
                        }
                        kinds[match a {
                            None => 0,
                            Some(false) => 1,
                            Some(true) => 2,
                        }] += 1;
                    }
                }
            }
        }
        assert!(
            kinds.iter().all(|&k| k > 50),
            "incomplete, inside, boundary: {kinds:?}"
        );
    }

    /// A hierarchy of a perturbed icosphere after 80 random splits (with their closures).
    fn randomly_split() -> Hierarchy {
        let soup = fx::perturbed(fx::icosphere(1), 7, 0.1);
        randomly_split_refiner(&soup, 80, 11).hierarchy().clone()
    }

    #[test]
    fn children_know_their_parent_and_base_triangle_through_their_family() {
        let h = randomly_split();
        h.validate().unwrap();
        assert!(
            h.num_tris() > 4 * h.base_count(),
            "{} triangles",
            h.num_tris()
        );
        for (t, tri) in h.tris() {
            if t < h.base_tris {
                assert_eq!((h.parent(t), h.base(t), tri.level), (None, t, 0));
            }
            if let Some(c) = tri.first_child() {
                for k in c..c + 4 {
                    assert_eq!(h.parent(k), Some(t));
                    assert_eq!(h.base(k), h.base(t));
                    assert_eq!(h.tris[k as usize].level, tri.level + 1);
                }
            }
        }
        assert_eq!(h.families.len() * 4 + h.base_count(), h.num_tris());
    }

    #[test]
    fn a_wrong_family_or_link_fails_validation() {
        let h = randomly_split();
        let (t, _) = h
            .tris()
            .find(|(_, tri)| tri.level == 1 && !tri.is_leaf())
            .unwrap();
        let c = h.tris[t as usize].child;
        let family = ((c - h.base_tris) / 4) as usize;

        let mut wrong_parent = h.clone();
        wrong_parent.families[family].parent = t + 1;
        assert_eq!(
            wrong_parent.validate(),
            Err(HierarchyError::BadChildren { tri: t })
        );

        let mut wrong_base = h.clone();
        wrong_base.families[family].base ^= 1;
        assert_eq!(
            wrong_base.validate(),
            Err(HierarchyError::BadChildren { tri: t })
        );

        // The middle child's edges are all inside the parent, each linked to a sibling.
        let mut one_sided = h.clone();
        one_sided.tris[c as usize + 3].nbr[0] = NONE;
        assert!(matches!(
            one_sided.validate(),
            Err(HierarchyError::BadNeighbour { .. })
        ));

        // A pass's scratch mark left behind (a leaf of Q that was not split).
        assert_eq!(h.validate(), Ok(()));
        let mut marked = h.clone();
        marked.tris[c as usize + 1].marked = true;
        assert_eq!(
            marked.validate(),
            Err(HierarchyError::Marked { tri: c + 1 })
        );

        // The deepest level, kept as triangles are split, is the deepest triangle's.
        let found = h.tris.iter().map(|t| t.level).max().unwrap();
        assert!(found >= 2, "a hierarchy of several levels");
        assert_eq!(h.deepest_level(), found);
        let mut shallow = h.clone();
        shallow.deepest -= 1;
        assert_eq!(
            shallow.validate(),
            Err(HierarchyError::DeepestLevel {
                kept: found - 1,
                found
            })
        );
    }
}
