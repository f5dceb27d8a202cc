//! The BVH's build: obvhs's binary tree (PLOC, then reinsertion, its "medium" preset),
//! collapsed into [`WideNode`]s over [`TriangleBlock`]s. The collapse opens, in each node,
//! the child with the largest surface area until the node is full; a subtree of at most
//! [`LANES`] triangles becomes one block.

use glam::{Vec3, Vec3A};
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::ploc::{PlocBuilder, PlocSearchDistance, SortPrecision};
use obvhs::triangle::Triangle;

use crate::bvh_node::{LEAF, WIDTH, WideNode};
use crate::triangle_block::{LANES, TriangleBlock};

/// The collapsed tree.
#[derive(Debug)]
pub(crate) struct WideTree {
    /// Inner nodes, parents before children (depth first).
    pub(crate) nodes: Vec<WideNode>,
    /// Leaves.
    pub(crate) blocks: Vec<TriangleBlock>,
    /// The root: a node index, or `LEAF | block`.
    pub(crate) root: u32,
    /// Inner nodes on the longest path from the root to a leaf.
    pub(crate) depth: usize,
}

/// Builds the tree of `triangles` over `positions`; `triangles` must not be empty.
pub(crate) fn build(positions: &[Vec3], triangles: &[[u32; 3]]) -> WideTree {
    let prims: Vec<Triangle> = triangles
        .iter()
        .map(|t| {
            let [v0, v1, v2] = t.map(|i| Vec3A::from(positions[i as usize]));
            Triangle { v0, v1, v2 }
        })
        .collect();
    let mut bvh2 = PlocBuilder::with_capacity(prims.len()).build(
        PlocSearchDistance::Medium,
        &prims,
        (0..prims.len() as u32).collect(),
        SortPrecision::U64,
        3,
    );
    ReinsertionOptimizer::default().run(&mut bvh2, 0.05, None);
    drop(prims);
    collapse(&bvh2, positions, triangles)
}

/// The wide tree of binary tree `bvh2` over `triangles`.
pub(crate) fn collapse(bvh2: &Bvh2, positions: &[Vec3], triangles: &[[u32; 3]]) -> WideTree {
    Collapse::new(bvh2, positions, triangles).run()
}

/// Work for the collapse: a binary node, the wide node and lane that will point at it (none
/// for the root), and its depth.
type Pending = (u32, Option<(u32, usize)>, usize);

struct Collapse<'a> {
    bvh2: &'a Bvh2,
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    /// Triangles under each binary node.
    count: Vec<u32>,
    tree: WideTree,
}

impl<'a> Collapse<'a> {
    fn new(bvh2: &'a Bvh2, positions: &'a [Vec3], triangles: &'a [[u32; 3]]) -> Self {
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
            positions,
            triangles,
            count,
            tree: WideTree {
                nodes: Vec::with_capacity(bvh2.nodes.len() / (2 * WIDTH - 2).max(1)),
                blocks: Vec::with_capacity(bvh2.primitive_indices.len().div_ceil(LANES) * 3 / 2),
                root: 0,
                depth: 0,
            },
        }
    }

    fn run(mut self) -> WideTree {
        let mut todo: Vec<Pending> = vec![(0, None, 1)];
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
                for (lane, child) in self.open(n).into_iter().enumerate() {
                    todo.push((child, Some((index, lane)), depth + 1));
                }
                index
            };
            match parent {
                None => self.tree.root = reference,
                Some((p, lane)) => {
                    let aabb = &self.bvh2.nodes[n as usize].aabb;
                    self.tree.nodes[p as usize].set(
                        lane,
                        reference,
                        aabb.min.into(),
                        aabb.max.into(),
                    );
                }
            }
        }
        for node in &mut self.tree.nodes {
            node.order_children();
        }
        self.tree
    }

    /// The binary nodes that become the wide node of inner node `n`: its children, the one
    /// with the largest surface area opened while there is room.
    fn open(&self, n: u32) -> Vec<u32> {
        let first = self.bvh2.nodes[n as usize].first_index;
        let mut kids = vec![first, first + 1];
        while kids.len() < WIDTH {
            let best = kids
                .iter()
                .enumerate()
                .filter(|(_, k)| {
                    !self.bvh2.nodes[**k as usize].is_leaf()
                        && self.count[**k as usize] as usize > LANES
                })
                .max_by(|a, b| {
                    let area = |k: u32| self.bvh2.nodes[k as usize].aabb.half_area();
                    area(*a.1).total_cmp(&area(*b.1))
                });
            let Some((i, &k)) = best else { break };
            let f = self.bvh2.nodes[k as usize].first_index;
            kids[i] = f;
            kids.push(f + 1);
        }
        kids
    }

    /// One block of the (at most [`LANES`]) triangles under binary node `n`.
    fn block_of(&mut self, n: u32) -> u32 {
        let mut prims = Vec::with_capacity(LANES);
        let mut todo = vec![n];
        while let Some(k) = todo.pop() {
            let node = &self.bvh2.nodes[k as usize];
            if node.is_leaf() {
                let first = node.first_index as usize;
                prims.extend_from_slice(
                    &self.bvh2.primitive_indices[first..first + node.prim_count as usize],
                );
            } else {
                todo.extend([node.first_index + 1, node.first_index]);
            }
        }
        self.push_block(&prims)
    }

    fn push_block(&mut self, prims: &[u32]) -> u32 {
        let tris: Vec<([Vec3; 3], u32)> = prims
            .iter()
            .map(|&p| {
                (
                    self.triangles[p as usize].map(|k| self.positions[k as usize]),
                    p,
                )
            })
            .collect();
        self.tree.blocks.push(TriangleBlock::new(&tris));
        LEAF | (self.tree.blocks.len() as u32 - 1)
    }

    /// A binary leaf of more than [`LANES`] triangles (obvhs's PLOC makes none, but a
    /// `Bvh2` may have them): wide nodes over its blocks, in order.
    fn leaf_list(&mut self, first: u32, count: u32, depth: usize) -> u32 {
        let prims: Vec<u32> =
            self.bvh2.primitive_indices[first as usize..(first + count) as usize].to_vec();
        self.list(&prims, depth)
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
                for k in self.triangles[p as usize] {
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
