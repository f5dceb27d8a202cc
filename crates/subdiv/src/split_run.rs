//! The splits of a run of leaves whose points were made ahead ([`Growth::prepare`]), all at
//! once: one serial pass in the run's order gives out the triangle and vertex ids and makes
//! the links to triangles split before the run, so the hierarchy is the one the splits made
//! one at a time make; then the children, the new level vertices and the new vertex
//! identities are written in parallel, each record by the split that owns it.
//!
//! Why a run's splits are independent: each leaf of the run had complete fans when its
//! points were made, so every triangle its split reads exists, and no split of the run
//! makes a triangle or vertex another split of the run reads (they are all one level finer
//! than the leaf that makes them, and a leaf whose fans needed one would have had
//! incomplete fans). What two splits share, an edge point or a corner's finer vertex, is
//! made by the first of them in the run's order, as the serial splits make it.

use rayon::prelude::*;

use crate::hierarchy::{LevelVertex, NONE, Tri, Vertex, Vertices, map3, next3};
use crate::limit::NextLevel;
use crate::split::{Growth, Splitter};

/// Splits of a run made per parallel task (small runs are written on the calling thread).
const MIN_PER_TASK: usize = 256;

/// One split of a run, as the serial pass planned it.
#[derive(Clone, Copy, Debug)]
struct Plan<'p> {
    /// The leaf as it was before the run.
    tri: Tri,
    /// Its points ([`Growth::prepare`]).
    points: &'p NextLevel,
    /// The level vertices one level finer of its corners.
    up: [u32; 3],
    /// Its edges' midpoints (level vertices).
    mid: [u32; 3],
    /// The first child of the leaf across each edge, once split (before the run or in it),
    /// and that leaf's edge index; `NONE` where it is not split in or before the run.
    across: [(u32, u8); 3],
}

/// What one new level vertex or vertex identity of a run is: corner `i` (0–2) or edge
/// point `3 + j` of split `plan`, with its vertex identity.
#[derive(Clone, Copy, Debug)]
struct Made {
    plan: u32,
    what: u8,
    vertex: u32,
}

impl Growth {
    /// Splits the leaves of `run` in its order, leaf `run[i].0` with the points `run[i].1`
    /// (from [`Growth::prepare`], made while its fans were complete), as
    /// [`Splitter::split_with`] one at a time would. Returns `true` if `max_triangles` stopped
    /// it (the leaves before the one that would pass it are split).
    pub(crate) fn split_run(&mut self, run: &[(u32, &NextLevel)]) -> bool {
        if run.is_empty() {
            // Nothing to ask the pool for (one thread splits every leaf as it comes).
            return false;
        }
        let room = self.max_triangles.saturating_sub(self.leaves) / 3;
        let n = run.len().min(room);
        // The plan is serial: meanwhile another thread maps the pages the new vertex
        // identities will fill, faults the parallel writes below would take on the
        // critical path (they scale poorly over threads: `docs/algorithm.md`, "How much,
        // measured").
        let mut vertices = std::mem::take(&mut self.hierarchy.vertices);
        let vertex0 = vertices.len() as u32;
        let ((plans, lvs, verts), ()) = rayon::join(
            || self.plan_run(&run[..n], vertex0),
            || touch_ahead(&mut vertices, 3 * n),
        );
        self.hierarchy.vertices = vertices;
        let h = &mut self.hierarchy;
        let first = h.tris.len() as u32;
        let tasks = MIN_PER_TASK;
        h.tris.par_extend(
            (0..4 * plans.len())
                .into_par_iter()
                .with_min_len(4 * tasks)
                .map(|k| child(&plans, first, k)),
        );
        h.level_vertices
            .par_extend(lvs.par_iter().with_min_len(tasks).map(|m| {
                let p = &plans[m.plan as usize];
                let pos = match m.what {
                    i @ 0..3 => p.points.corners[usize::from(i)],
                    e => p.points.edges[usize::from(e - 3)],
                };
                LevelVertex {
                    pos,
                    vertex: m.vertex,
                    up: NONE,
                }
            }));
        h.vertices
            .par_extend(verts.par_iter().with_min_len(tasks).map(|m| {
                let p = &plans[m.plan as usize];
                let (limit, normal) =
                    p.points.limits[usize::from(m.what - 3)].expect("planned: the limit is made");
                Vertex {
                    level: p.tri.level + 1,
                    limit,
                    normal,
                }
            }));
        self.leaves += 3 * plans.len();
        n < run.len()
    }

    /// The serial pass over `run`: its ids (children after the last triangle, new level
    /// vertices and identities after the last, in the run's order), each leaf's first child
    /// and family, the finer vertices of its corners, the links of the triangles split
    /// before the run to its children, and the crease sides of its new edge points. Returns
    /// the plans and what each new level vertex and identity is.
    fn plan_run<'p>(
        &mut self,
        run: &[(u32, &'p NextLevel)],
        vertex0: u32,
    ) -> (Vec<Plan<'p>>, Vec<Made>, Vec<Made>) {
        let h = &mut self.hierarchy;
        let first = h.tris.len() as u32;
        let lv0 = h.level_vertices.len() as u32;
        let mut plans: Vec<Plan<'p>> = Vec::with_capacity(run.len());
        let mut lvs = Vec::with_capacity(3 * run.len());
        let mut verts = Vec::with_capacity(2 * run.len());
        let mut vertex = vertex0;
        h.families.reserve(run.len());
        for (i, &(t, points)) in run.iter().enumerate() {
            let tri = h.tris[t as usize];
            debug_assert!(tri.is_leaf(), "a run splits leaves");
            let plan = i as u32;
            let children = first + 4 * plan;
            let up = map3([0, 1, 2], |c: usize| {
                let lv = tri.v[c] as usize;
                assert!(
                    lv < lv0 as usize,
                    "a leaf of a run names a vertex of the run"
                );
                let u = h.level_vertices[lv].up;
                if u != NONE {
                    return u;
                }
                let id = lv0 + lvs.len() as u32;
                lvs.push(Made {
                    plan,
                    what: c as u8,
                    vertex: h.level_vertices[lv].vertex,
                });
                h.level_vertices[lv].up = id;
                id
            });
            let mut mid = [NONE; 3];
            let mut across = [(NONE, 0u8); 3];
            for j in 0..3 {
                if let Some((nb, jn)) = tri.neighbour(j) {
                    let nc = h.tris[nb as usize].child;
                    if nc != NONE {
                        across[j] = (nc, jn as u8);
                        if nc >= first {
                            // Split earlier in the run: its plan has the midpoint, and learns
                            // of our children.
                            let other = &mut plans[((nc - first) / 4) as usize];
                            mid[j] = other.mid[jn];
                            other.across[jn] = (children, j as u8);
                        } else {
                            // Split before the run: link its children on this edge to ours.
                            mid[j] = h.tris[(nc + 3) as usize].v[jn];
                            let (ours, theirs) = halves(children, j, nc, jn);
                            for (o, th) in ours.into_iter().zip(theirs) {
                                h.tris[th as usize].nbr[jn] = (o << 2) | j as u32;
                            }
                        }
                        continue;
                    }
                }
                assert!(
                    points.limits[j].is_some(),
                    "points made ahead lack the limit of a new edge point"
                );
                if let Some(sides) = Splitter::edge_sides(h, t, &tri, j, points) {
                    h.sides.insert(vertex, sides);
                }
                let made = Made {
                    plan,
                    what: 3 + j as u8,
                    vertex,
                };
                vertex += 1;
                mid[j] = lv0 + lvs.len() as u32;
                lvs.push(made);
                verts.push(made);
            }
            h.adopt(t, children);
            plans.push(Plan {
                tri,
                points,
                up,
                mid,
                across,
            });
        }
        (plans, lvs, verts)
    }
}

/// Writes `extra` records past the end of `list` and drops them again, so that the pages the
/// next records will fill are mapped already.
fn touch_ahead(list: &mut Vertices, extra: usize) {
    fn touch<T: Clone + Default>(list: &mut Vec<T>, extra: usize) {
        let len = list.len();
        list.resize(len + extra, T::default());
        list.truncate(len);
    }
    touch(&mut list.level, extra);
    touch(&mut list.limit, extra);
    touch(&mut list.normal, extra);
}

/// Our children on edge `j` (first child `c`) and theirs on the same edge (edge `jn` of the
/// neighbour with first child `nc`), in linked pairs: our first half is their second.
fn halves(c: u32, j: usize, nc: u32, jn: usize) -> ([u32; 2], [u32; 2]) {
    (
        [c + j as u32, c + next3(j) as u32],
        [nc + next3(jn) as u32, nc + jn as u32],
    )
}

/// Per child of a split, per edge: the sibling (`NONE` on the parent's edges) and its edge.
const INNER: [[(u32, usize); 3]; 4] = [
    [(NONE, 0), (3, 2), (NONE, 0)],
    [(NONE, 0), (NONE, 0), (3, 0)],
    [(3, 1), (NONE, 0), (NONE, 0)],
    [(1, 2), (2, 0), (0, 1)],
];

/// Child `k % 4` of plan `k / 4` of a run whose first child is `first`: its corners in the
/// canonical layout, its level, its boundary and crease bits, and its links (to its
/// siblings, and to the children of the leaf across each edge of its parent, if split).
fn child(plans: &[Plan<'_>], first: u32, k: usize) -> Tri {
    let p = &plans[k / 4];
    let i = k % 4;
    let c = first + 4 * (k / 4) as u32;
    let [a, b, d] = p.up;
    let [ab, bc, ca] = p.mid;
    let v = [[a, ab, ca], [ab, b, bc], [ca, bc, d], [ab, bc, ca]][i];
    let link = |t: u32, e: usize| (t << 2) | e as u32;
    let mut nbr = [NONE; 3];
    // Interior edges: c3's edge 0 with c1's edge 2, 1 with c2's 0, 2 with c0's 1.
    for (e, (sibling, se)) in INNER[i].into_iter().enumerate() {
        if sibling != NONE {
            nbr[e] = link(c + sibling, se);
        }
    }
    // Child i < 3 lies on its parent's edges i and i + 2 (mod 3), on the same edge indices.
    let mut outer = 0u8;
    if i < 3 {
        for j in [i, (i + 2) % 3] {
            outer |= 1 << j;
            let (nc, jn) = p.across[j];
            if nc != NONE {
                let (ours, theirs) = halves(c, j, nc, usize::from(jn));
                let half = usize::from(ours[1] == c + i as u32);
                nbr[j] = link(theirs[half], usize::from(jn));
            }
        }
    }
    Tri {
        v,
        nbr,
        child: NONE,
        level: p.tri.level + 1,
        boundary: p.tri.boundary & outer,
        crease: p.tri.crease & outer,
        marked: false,
    }
}
