//! The BVH's build: obvhs's binary tree (PLOC with its "medium" search, then reinsertion),
//! collapsed into [`WideNode`]s over [`TriangleBlock`]s. The collapse chooses which binary
//! nodes become wide nodes by the surface area heuristic, bottom up (Ylitie, Karras and
//! Laine 2017); a subtree of at most [`LANES`] triangles becomes one block. Large lists are
//! built in [`WIDTH`] groups, cut by median splits, under one root: each group's tree is
//! collapsed while the next one's is built, so PLOC's buffers (about 200 bytes a triangle)
//! hold one group at a time.

use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::ploc::{PlocBuilder, PlocSearchDistance, SortPrecision};
use rayon::prelude::*;

use crate::bvh_node::{LEAF, WIDTH, WideNode};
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
        // The collapse makes one node per 15.3–15.4 triangles (bunny level 3, `default` at
        // 1080p): a sixteenth was just short, and the last push copied them all.
        nodes: Vec::with_capacity(triangles.len() / 12),
        blocks: Vec::with_capacity(triangles.len().div_ceil(LANES) * 4 / 3),
        root: 0,
        depth: 0,
    };
    let bounds = |i: u32| triangle_box(positions, triangles[i as usize]);
    let mut ploc = PlocBuilder::new();
    if triangles.len() < grouped_from.max(WIDTH) {
        let all: Vec<u32> = (0..triangles.len() as u32).collect();
        let mut bvh2 = Bvh2::default();
        binary_tree(
            &mut ploc,
            &mut bvh2,
            &all,
            &bounds,
            &mut Vec::new(),
            quality,
        );
        tree.root = Collapse::new(&bvh2, &all, positions, triangles, &mut tree).run(1);
    } else {
        // A pipeline: each group's binary tree is collapsed (one thread) while the next
        // one's is built (PLOC, on the others); one builder serves every group, and two
        // binary trees take turns (a tree's buffers are reused, not made afresh, which
        // spared the kernel zeroing new pages for each group).
        let groups = median_groups(triangles.len(), &bounds);
        let mut top = WideNode::default();
        let mut built: Option<(usize, Bvh2)> = None;
        let mut spare = Bvh2::default();
        // The groups' boxes, one list for all: each group's, made afresh, was 32 bytes a
        // triangle of fresh pages (the bunny at 1080p, paper criterion, two threads: the
        // render's minor faults 1 118 081 that way, 1 020 439 this way).
        let mut aabbs = Vec::new();
        for next in 0..=groups.len() {
            let (made, collapsed) = rayon::join(
                || {
                    groups.get(next).map(|part| {
                        let mut bvh2 = std::mem::take(&mut spare);
                        binary_tree(&mut ploc, &mut bvh2, part, &bounds, &mut aabbs, quality);
                        if next + 1 == groups.len() {
                            // Not kept through the last group's collapse.
                            aabbs = Vec::new();
                        }
                        (next, bvh2)
                    })
                },
                || {
                    // Straight into the tree's reserved space: a tree of its own per group
                    // grew by doubling and was then copied over.
                    built.take().map(|(lane, bvh2)| {
                        let root =
                            Collapse::new(&bvh2, &groups[lane], positions, triangles, &mut tree)
                                .run(2);
                        let b = bvh2.nodes[0].aabb();
                        (lane, root, Vec3::from(b.min), Vec3::from(b.max), bvh2)
                    })
                },
            );
            if let Some((lane, root, lo, hi, bvh2)) = collapsed {
                top.set(lane, root, lo, hi);
                spare = bvh2;
            }
            built = made;
        }
        drop(spare);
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
}

/// The box of the triangle with corners `corners` (indices into `positions`).
fn triangle_box(positions: &[Vec3], corners: [u32; 3]) -> Aabb {
    let [a, b, c] = corners.map(|k| Vec3A::from(positions[k as usize]));
    Aabb::new(a.min(b).min(c), a.max(b).max(c))
}

/// Makes `bvh2` obvhs's binary tree over the triangles `ids` (its primitive `k` is
/// `ids[k]`), with `ploc`'s buffers. Only the boxes go in (32 bytes a triangle), made in
/// `aabbs`, whose room the next group's reuses.
fn binary_tree(
    ploc: &mut PlocBuilder,
    bvh2: &mut Bvh2,
    ids: &[u32],
    bounds: &(impl Fn(u32) -> Aabb + Sync),
    aabbs: &mut Vec<Aabb>,
    quality: Quality,
) {
    ids.par_iter().map(|&i| bounds(i)).collect_into_vec(aabbs);
    ploc.build_with_bvh(
        bvh2,
        match quality {
            Quality::Frame => PlocSearchDistance::Medium,
            Quality::Quick => PlocSearchDistance::Minimum,
        },
        aabbs,
        (0..ids.len() as u32).collect(),
        SortPrecision::U64,
        3,
    );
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

/// The surface area heuristic's cost of a ray's test of a wide node's boxes, and of a block's
/// triangles, per unit of the node's or block's area (the chance that a ray reaches it). A
/// block cost of a half gave the same tree as this one (bunny at level 3).
const NODE_COST: f32 = 1.0;
const BLOCK_COST: f32 = 1.0;

/// How the collapse makes the subtree of a binary node of more than [`LANES`] triangles
/// into children of a wide node, after Ylitie, Karras and Laine, "Efficient incoherent ray
/// traversal on GPUs through compressed wide BVHs" (HPG 2017, §4.1): for each number of
/// children, the least cost and how it is made. A subtree of at most `LANES` triangles is
/// always one block.
#[derive(Clone, Copy, Debug)]
struct Choice {
    /// `cost[i]`: the least cost of the subtree as at most `i + 1` children.
    cost: [f32; WIDTH],
    /// `via[i] = j`: `cost[i]` is the cost of exactly `j + 1` children (`j = 0`: the node
    /// itself, made a wide node).
    via: [u8; WIDTH],
    /// `split[j] = k`, for `j ≥ 1`: exactly `j + 1` children are at most `k` from the left
    /// child's subtree and at most `j + 1 − k` from the right child's (`j = WIDTH − 1`: the
    /// lanes of the node's own wide node).
    split: [u8; WIDTH],
}

struct Collapse<'a> {
    bvh2: &'a Bvh2,
    /// The triangle of each of `bvh2`'s primitives.
    ids: &'a [u32],
    positions: &'a [Vec3],
    triangles: &'a [[u32; 3]],
    /// Triangles under each binary node.
    count: Vec<u32>,
    /// Each binary node's index in `choices`, for those of more than [`LANES`] triangles.
    slot: Vec<u32>,
    choices: Vec<Choice>,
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
        // Children come after their parent in a depth-first order: visit it backwards, so
        // that each node's count and choice are made from its children's.
        let mut order = Vec::with_capacity(bvh2.nodes.len());
        let mut todo = vec![0u32];
        while let Some(n) = todo.pop() {
            order.push(n);
            let node = &bvh2.nodes[n as usize];
            if !node.is_leaf() {
                todo.extend([node.first_index, node.first_index + 1]);
            }
        }
        let mut c = Self {
            bvh2,
            ids,
            positions,
            triangles,
            count: vec![0; bvh2.nodes.len()],
            slot: vec![u32::MAX; bvh2.nodes.len()],
            // A choice for about a third of the primitives (0.32–0.33 in every group of
            // bunny and `default` at 1080p); a half is room enough not to grow by copying.
            choices: Vec::with_capacity(ids.len() / 2),
            tree,
        };
        for &n in order.iter().rev() {
            let node = &bvh2.nodes[n as usize];
            c.count[n as usize] = if node.is_leaf() {
                node.prim_count
            } else {
                c.count[node.first_index as usize] + c.count[node.first_index as usize + 1]
            };
            if !c.is_blocks(n) {
                let choice = c.choose(n);
                c.slot[n as usize] = c.choices.len() as u32;
                c.choices.push(choice);
            }
        }
        c
    }

    /// Whether binary node `n` becomes a block (or, for a binary leaf of more than
    /// [`LANES`] triangles, a list of them) rather than a wide node.
    fn is_blocks(&self, n: u32) -> bool {
        self.bvh2.nodes[n as usize].is_leaf() || self.count[n as usize] as usize <= LANES
    }

    /// The least costs of `n`'s subtree as at most 1, 2, … [`WIDTH`] children.
    fn costs(&self, n: u32) -> [f32; WIDTH] {
        if self.is_blocks(n) {
            let blocks = self.count[n as usize].div_ceil(LANES as u32) as f32;
            return [self.bvh2.nodes[n as usize].aabb().half_area() * BLOCK_COST * blocks; WIDTH];
        }
        self.choices[self.slot[n as usize] as usize].cost
    }

    /// The choice of inner node `n` (of more than [`LANES`] triangles), from its children's.
    fn choose(&self, n: u32) -> Choice {
        let node = &self.bvh2.nodes[n as usize];
        let (cl, cr) = (
            self.costs(node.first_index),
            self.costs(node.first_index + 1),
        );
        let mut c = Choice {
            cost: [f32::INFINITY; WIDTH],
            via: [0; WIDTH],
            split: [1; WIDTH],
        };
        // Exactly `j + 1` children (j ≥ 1): `k` at most from the left, the rest from the right.
        let mut exactly = [f32::INFINITY; WIDTH];
        for j in 1..WIDTH {
            for k in 1..=j {
                let cost = cl[k - 1] + cr[j - k];
                if cost < exactly[j] {
                    exactly[j] = cost;
                    c.split[j] = k as u8;
                }
            }
        }
        c.cost[0] = node.aabb().half_area() * NODE_COST + exactly[WIDTH - 1];
        for (i, &e) in exactly.iter().enumerate().skip(1) {
            (c.cost[i], c.via[i]) = if e < c.cost[i - 1] {
                (e, i as u8)
            } else {
                (c.cost[i - 1], c.via[i - 1])
            };
        }
        c
    }

    /// Collapses the binary tree into `tree`, its root at `depth`; returns the root's
    /// reference.
    fn run(mut self, depth: usize) -> u32 {
        let mut root = 0;
        let mut todo: Vec<Pending> = vec![(0, None, depth)];
        while let Some((n, parent, depth)) = todo.pop() {
            let node = &self.bvh2.nodes[n as usize];
            let reference = if node.is_leaf() && node.prim_count as usize > LANES {
                self.leaf_list(node.first_index, node.prim_count, depth)
            } else if self.is_blocks(n) {
                self.block_of(n)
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

    /// The binary nodes that become the children of the wide node of inner node `n`, as
    /// its choice says.
    fn open(&self, n: u32) -> ([u32; WIDTH], usize) {
        let mut kids = [0u32; WIDTH];
        let mut len = 0;
        // (binary node, the split to make: `j` for exactly `j + 1` children); the node's
        // own wide node fills every lane.
        let mut todo = [(0u32, 0usize); WIDTH];
        todo[0] = (n, WIDTH - 1);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (m, j) = todo[top];
            let k = usize::from(self.choices[self.slot[m as usize] as usize].split[j]);
            let first = self.bvh2.nodes[m as usize].first_index;
            // The right child's subtree as at most `j + 1 − k` children, then the left's
            // as at most `k`; each is one child unless its choice splits it further.
            for (child, at_most) in [(first + 1, j + 1 - k), (first, k)] {
                let exactly = if self.is_blocks(child) {
                    0
                } else {
                    usize::from(self.choices[self.slot[child as usize] as usize].via[at_most - 1])
                };
                if exactly == 0 {
                    kids[len] = child;
                    len += 1;
                } else {
                    todo[top] = (child, exactly);
                    top += 1;
                }
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh_node::EMPTY;
    use crate::test_soup::soup;

    fn half_area(lo: Vec3, hi: Vec3) -> f32 {
        Aabb::new(lo.into(), hi.into()).half_area()
    }

    /// The surface area heuristic's cost of the subtree `reference` whose box is `lo..hi`,
    /// as [`Choice`] counts it; and the triangles under it, into `seen`.
    fn cost(tree: &WideTree, reference: u32, lo: Vec3, hi: Vec3, seen: &mut Vec<u32>) -> f32 {
        if reference & LEAF != 0 {
            let block = &tree.blocks[(reference & !LEAF) as usize];
            let mut ids = block.ids().to_vec();
            ids.dedup();
            seen.extend(ids);
            return half_area(lo, hi) * BLOCK_COST;
        }
        let node = &tree.nodes[reference as usize];
        let mut c = half_area(lo, hi) * NODE_COST;
        for lane in 0..WIDTH {
            if node.child[lane] != EMPTY {
                let (l, h) = node.lane_box(lane);
                c += cost(tree, node.child[lane], l, h, seen);
            }
        }
        c
    }

    #[test]
    fn the_collapse_makes_the_tree_its_choices_cost_and_fills_its_nodes() {
        let (p, t, _) = soup(3000);
        let ids: Vec<u32> = (0..t.len() as u32).collect();
        let bounds = |i: u32| triangle_box(&p, t[i as usize]);
        let mut bvh2 = Bvh2::default();
        binary_tree(
            &mut PlocBuilder::new(),
            &mut bvh2,
            &ids,
            &bounds,
            &mut Vec::new(),
            Quality::Frame,
        );
        let mut tree = WideTree::default();
        let collapse = Collapse::new(&bvh2, &ids, &p, &t, &mut tree);
        let chosen = collapse.costs(0)[0];
        tree.root = collapse.run(1);
        let b = bvh2.nodes[0].aabb();
        let mut seen = Vec::new();
        let made = cost(&tree, tree.root, b.min.into(), b.max.into(), &mut seen);
        assert!(
            (made - chosen).abs() <= 1e-4 * chosen,
            "the tree costs {made}, its choices {chosen}"
        );
        seen.sort_unstable();
        assert_eq!(seen, ids, "every triangle in one block");
        let children: usize = tree
            .nodes
            .iter()
            .map(|n| n.child.iter().filter(|&&c| c != EMPTY).count())
            .sum();
        let per_node = children as f64 / tree.nodes.len() as f64;
        // Opening the largest child while there was room left 4.0 a node on average.
        assert!(per_node > 5.5, "{per_node:.2} children a node");
    }
}
