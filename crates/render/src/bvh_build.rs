//! The BVH's build: obvhs's binary tree (PLOC with its "medium" search, then reinsertion),
//! collapsed into [`WideNode`]s over [`TriangleBlock`]s. The collapse opens, in each node,
//! the child with the largest surface area until the node is full; a subtree of at most
//! [`LANES`] triangles becomes one block. Large lists are built in [`WIDTH`] groups, cut
//! by median splits, under one root: each group's tree is collapsed while the next one's
//! is built, so PLOC's buffers (about 200 bytes a triangle) hold one group at a time.

use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::ploc::{PlocBuilder, PlocSearchDistance, SortPrecision};
use rayon::prelude::*;

use crate::bvh_node::{EMPTY, LEAF, WIDTH, WideNode};
use crate::triangle_block::{LANES, TriangleBlock};

/// The collapsed tree.
#[derive(Debug, Default)]
pub(crate) struct WideTree {
    /// Inner nodes: depth first, parents before children, within each group; a grouped
    /// build's root last.
    pub(crate) nodes: Vec<WideNode>,
    /// Leaves.
    pub(crate) blocks: Vec<TriangleBlock>,
    /// The root: a node index, or `LEAF | block`.
    pub(crate) root: u32,
    /// Inner nodes on the longest path from the root to a leaf.
    pub(crate) depth: usize,
}

/// The share of nodes reinsertion reconsiders per batch. obvhs's "medium" preset uses
/// 0.05; on the bunny at level 5, 0.02 builds in 1.68 s instead of 2.1 s and traces as
/// fast (5.63–5.66 against 5.44–5.69 Mrays/s, two runs each); 0 builds in 1.46 s and
/// traces about 3 % slower.
const REINSERTION: f32 = 0.02;

/// Lists of at least this many triangles are built in groups.
const GROUPED_FROM: usize = 1 << 18;

/// How much a build spends on the tree's quality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Quality {
    /// PLOC's "medium" search, then reinsertion: for a frame's rays.
    Frame,
    /// PLOC's shortest search, no reinsertion: for a tree few rays cross (about half the
    /// build time).
    Quick,
}

/// Builds the tree of `triangles` over `positions`; `triangles` must not be empty.
pub(crate) fn build(positions: &[Vec3], triangles: &[[u32; 3]], quality: Quality) -> WideTree {
    build_grouped_from(positions, triangles, GROUPED_FROM, quality)
}

/// [`build`], in groups if there are at least `grouped_from` triangles.
pub(crate) fn build_grouped_from(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    grouped_from: usize,
    quality: Quality,
) -> WideTree {
    let mut tree = WideTree {
        nodes: Vec::with_capacity(triangles.len() / (2 * WIDTH)),
        blocks: Vec::with_capacity(triangles.len().div_ceil(LANES) * 4 / 3),
        root: 0,
        depth: 0,
    };
    let bounds = |i: u32| {
        let [a, b, c] = triangles[i as usize].map(|k| Vec3A::from(positions[k as usize]));
        Aabb::new(a.min(b).min(c), a.max(b).max(c))
    };
    let mut ploc = PlocBuilder::new();
    if triangles.len() < grouped_from.max(WIDTH) {
        let all: Vec<u32> = (0..triangles.len() as u32).collect();
        let mut bvh2 = Bvh2::default();
        binary_tree(&mut ploc, &mut bvh2, &all, &bounds, quality);
        tree.root = Collapse::new(&bvh2, &all, positions, triangles, &mut tree).run(1);
    } else {
        // A pipeline: each group's binary tree is collapsed (one thread) while the next
        // one's is built (PLOC, on the others); one builder serves every group.
        let groups = median_groups(triangles.len(), &bounds);
        let mut top = WideNode::default();
        let mut built: Option<(usize, Bvh2)> = None;
        for next in 0..=groups.len() {
            let (made, collapsed) = rayon::join(
                || {
                    groups.get(next).map(|part| {
                        let mut bvh2 = Bvh2::default();
                        binary_tree(&mut ploc, &mut bvh2, part, &bounds, quality);
                        (next, bvh2)
                    })
                },
                || {
                    built.take().map(|(lane, bvh2)| {
                        let mut sub = WideTree::default();
                        let root =
                            Collapse::new(&bvh2, &groups[lane], positions, triangles, &mut sub)
                                .run(2);
                        let b = bvh2.nodes[0].aabb();
                        (lane, sub, root, Vec3::from(b.min), Vec3::from(b.max))
                    })
                },
            );
            if let Some((lane, sub, root, lo, hi)) = collapsed {
                let child = tree.append(sub, root);
                top.set(lane, child, lo, hi);
            }
            built = made;
        }
        tree.root = tree.nodes.len() as u32;
        tree.nodes.push(top);
        tree.depth = tree.depth.max(1);
    }
    tree.order_children();
    tree
}

impl WideTree {
    /// Fills every node's children order ([`WideNode::order_children`]), once the tree is
    /// complete.
    fn order_children(&mut self) {
        self.nodes.par_iter_mut().for_each(WideNode::order_children);
    }

    /// Moves `sub`'s nodes and blocks to the end of this tree's; returns the reference
    /// `root` (of `sub`) becomes.
    fn append(&mut self, sub: WideTree, root: u32) -> u32 {
        let (nodes, blocks) = (self.nodes.len() as u32, self.blocks.len() as u32);
        let moved = |r: u32| match r {
            EMPTY => EMPTY,
            r if r & LEAF != 0 => LEAF | ((r & !LEAF) + blocks),
            r => r + nodes,
        };
        self.nodes.extend(sub.nodes.into_iter().map(|mut n| {
            n.child = n.child.map(moved);
            n
        }));
        self.blocks.extend(sub.blocks);
        self.depth = self.depth.max(sub.depth);
        moved(root)
    }
}

/// Makes `bvh2` obvhs's binary tree over the triangles `ids` (its primitive `k` is
/// `ids[k]`), with `ploc`'s buffers. Only the boxes go in (32 bytes a triangle), dropped
/// as soon as PLOC is done.
fn binary_tree(
    ploc: &mut PlocBuilder,
    bvh2: &mut Bvh2,
    ids: &[u32],
    bounds: &(impl Fn(u32) -> Aabb + Sync),
    quality: Quality,
) {
    let aabbs: Vec<Aabb> = ids.par_iter().map(|&i| bounds(i)).collect();
    ploc.build_with_bvh(
        bvh2,
        match quality {
            Quality::Frame => PlocSearchDistance::Medium,
            Quality::Quick => PlocSearchDistance::Minimum,
        },
        &aabbs,
        (0..ids.len() as u32).collect(),
        SortPrecision::U64,
        3,
    );
    drop(aabbs);
    if quality == Quality::Frame {
        ReinsertionOptimizer::default().run(bvh2, REINSERTION, None);
    }
}

/// The triangles `0..n` cut into [`WIDTH`] groups by three rounds of median splits of
/// their boxes' centres, each along the longest axis of the part being split.
fn median_groups(n: usize, bounds: &(impl Fn(u32) -> Aabb + Sync)) -> Vec<Vec<u32>> {
    let centres: Vec<Vec3A> = (0..n as u32)
        .into_par_iter()
        .map(|i| bounds(i).center())
        .collect();
    let mut parts = vec![(0..n as u32).collect::<Vec<u32>>()];
    while parts.len() < WIDTH {
        parts = parts
            .into_par_iter()
            .flat_map_iter(|mut part| {
                let (lo, hi) = part
                    .iter()
                    .fold((Vec3A::INFINITY, Vec3A::NEG_INFINITY), |(lo, hi), &i| {
                        (lo.min(centres[i as usize]), hi.max(centres[i as usize]))
                    });
                let axis = (hi - lo).max_position();
                let mid = part.len() / 2;
                part.select_nth_unstable_by(mid, |&a, &b| {
                    centres[a as usize][axis]
                        .total_cmp(&centres[b as usize][axis])
                        .then(a.cmp(&b))
                });
                let upper = part.split_off(mid);
                [part, upper]
            })
            .collect();
    }
    parts
}

/// The wide tree of binary tree `bvh2` over `triangles` (its primitive `k` is triangle `k`).
#[cfg(test)]
pub(crate) fn collapse(bvh2: &Bvh2, positions: &[Vec3], triangles: &[[u32; 3]]) -> WideTree {
    let ids: Vec<u32> = (0..triangles.len() as u32).collect();
    let mut tree = WideTree::default();
    tree.root = Collapse::new(bvh2, &ids, positions, triangles, &mut tree).run(1);
    tree.order_children();
    tree
}

/// Work for the collapse: a binary node, the wide node and lane that will point at it (none
/// for the root), and its depth.
type Pending = (u32, Option<(u32, usize)>, usize);

struct Collapse<'a> {
    bvh2: &'a Bvh2,
    /// The triangle of each of `bvh2`'s primitives.
    ids: &'a [u32],
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    /// Triangles under each binary node.
    count: Vec<u32>,
    tree: &'a mut WideTree,
}

impl<'a> Collapse<'a> {
    fn new(
        bvh2: &'a Bvh2,
        ids: &'a [u32],
        positions: &'a [Vec3],
        triangles: &'a [[u32; 3]],
        tree: &'a mut WideTree,
    ) -> Self {
        let mut count = vec![0u32; bvh2.nodes.len()];
        // Children come after their parent in a depth-first order: visit it backwards.
        let mut order = Vec::with_capacity(bvh2.nodes.len());
        let mut todo = vec![0u32];
        while let Some(n) = todo.pop() {
            order.push(n);
            let node = &bvh2.nodes[n as usize];
            if !node.is_leaf() {
                todo.extend([node.first_index, node.first_index + 1]);
            }
        }
        for &n in order.iter().rev() {
            let node = &bvh2.nodes[n as usize];
            count[n as usize] = if node.is_leaf() {
                node.prim_count
            } else {
                count[node.first_index as usize] + count[node.first_index as usize + 1]
            };
        }
        Self {
            bvh2,
            ids,
            positions,
            triangles,
            count,
            tree,
        }
    }

    /// Collapses the binary tree into `tree`, its root at `depth`; returns the root's
    /// reference.
    fn run(mut self, depth: usize) -> u32 {
        let mut root = 0;
        let mut todo: Vec<Pending> = vec![(0, None, depth)];
        while let Some((n, parent, depth)) = todo.pop() {
            let node = &self.bvh2.nodes[n as usize];
            let reference = if self.count[n as usize] as usize <= LANES {
                self.block_of(n)
            } else if node.is_leaf() {
                self.leaf_list(node.first_index, node.prim_count, depth)
            } else {
                let index = self.tree.nodes.len() as u32;
                self.tree.nodes.push(WideNode::default());
                self.tree.depth = self.tree.depth.max(depth);
                let (kids, count) = self.open(n);
                for (lane, &child) in kids[..count].iter().enumerate() {
                    todo.push((child, Some((index, lane)), depth + 1));
                }
                index
            };
            match parent {
                None => root = reference,
                Some((p, lane)) => {
                    let aabb = self.bvh2.nodes[n as usize].aabb();
                    self.tree.nodes[p as usize].set(
                        lane,
                        reference,
                        aabb.min.into(),
                        aabb.max.into(),
                    );
                }
            }
        }
        root
    }

    /// The binary nodes that become the wide node of inner node `n`: its children, the one
    /// with the largest surface area opened while there is room.
    fn open(&self, n: u32) -> ([u32; WIDTH], usize) {
        let first = self.bvh2.nodes[n as usize].first_index;
        let mut kids = [0u32; WIDTH];
        (kids[0], kids[1]) = (first, first + 1);
        let mut len = 2;
        while len < WIDTH {
            let mut best: Option<(usize, f32)> = None;
            for (i, &k) in kids[..len].iter().enumerate() {
                let node = &self.bvh2.nodes[k as usize];
                if node.is_leaf() || self.count[k as usize] as usize <= LANES {
                    continue;
                }
                let area = node.aabb().half_area();
                if best.is_none_or(|(_, a)| area > a) {
                    best = Some((i, area));
                }
            }
            let Some((i, _)) = best else { break };
            let f = self.bvh2.nodes[kids[i] as usize].first_index;
            kids[i] = f;
            kids[len] = f + 1;
            len += 1;
        }
        (kids, len)
    }

    /// One block of the (at most [`LANES`]) triangles under binary node `n`.
    fn block_of(&mut self, n: u32) -> u32 {
        let mut prims = [0u32; LANES];
        let mut len = 0;
        // A subtree of at most LANES primitives has at most 2·LANES − 1 nodes.
        let mut todo = [0u32; 2 * LANES];
        todo[0] = n;
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.bvh2.nodes[todo[top] as usize];
            if node.is_leaf() {
                let first = node.first_index as usize;
                for &p in &self.bvh2.primitive_indices[first..first + node.prim_count as usize] {
                    prims[len] = p;
                    len += 1;
                }
            } else {
                todo[top] = node.first_index + 1;
                todo[top + 1] = node.first_index;
                top += 2;
            }
        }
        self.push_block(&prims[..len])
    }

    /// A block of primitives `prims` of the binary tree.
    fn push_block(&mut self, prims: &[u32]) -> u32 {
        let mut tris = [([Vec3::ZERO; 3], 0u32); LANES];
        for (slot, &p) in tris.iter_mut().zip(prims) {
            let t = self.ids[p as usize];
            *slot = (
                self.triangles[t as usize].map(|k| self.positions[k as usize]),
                t,
            );
        }
        self.tree
            .blocks
            .push(TriangleBlock::new(&tris[..prims.len()]));
        LEAF | (self.tree.blocks.len() as u32 - 1)
    }

    /// A binary leaf of more than [`LANES`] triangles (obvhs's PLOC makes none, but a
    /// `Bvh2` may have them): wide nodes over its blocks, in order.
    fn leaf_list(&mut self, first: u32, count: u32, depth: usize) -> u32 {
        let bvh2 = self.bvh2;
        self.list(
            &bvh2.primitive_indices[first as usize..(first + count) as usize],
            depth,
        )
    }

    fn list(&mut self, prims: &[u32], depth: usize) -> u32 {
        if prims.len() <= LANES {
            return self.push_block(prims);
        }
        let index = self.tree.nodes.len() as u32;
        self.tree.nodes.push(WideNode::default());
        self.tree.depth = self.tree.depth.max(depth);
        let chunk = prims.len().div_ceil(WIDTH).max(LANES);
        for (lane, part) in prims.chunks(chunk).enumerate() {
            let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            for &p in part {
                for k in self.triangles[self.ids[p as usize] as usize] {
                    lo = lo.min(self.positions[k as usize]);
                    hi = hi.max(self.positions[k as usize]);
                }
            }
            let child = self.list(part, depth + 1);
            self.tree.nodes[index as usize].set(lane, child, lo, hi);
        }
        index
    }
}
