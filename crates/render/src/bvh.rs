//! The BVH over a triangle list and its two queries, closest hit and any hit. Built by
//! obvhs (its binary PLOC tree, collapsed by [`crate::bvh_build`]) and traversed by our own
//! loop: [`WIDTH`]-wide nodes entered nearest first, leaves of four triangles tested at
//! once with the watertight test of [`crate::triangle`]. The loop is compiled once for each
//! of the eight ray octants, so each node's slab test reads its planes at fixed offsets.
//! The closest hit is the least `(t, triangle)`, so it does not depend on the order of the
//! tree.

use std::cell::RefCell;

use glam::Vec3;

use crate::bvh_build::{Quality, WideTree, build};
use crate::bvh_node::{EMPTY, LEAF, RayBoxes, WIDTH, within_reach};
use crate::triangle::{PreparedRay, TriangleHit};
use crate::triangle_block::{LaneRay, Nearest};

/// A closest hit: the triangle and where on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index of the triangle in the list the BVH was built from.
    pub triangle: u32,
    /// Ray parameter and barycentrics.
    pub at: TriangleHit,
}

/// A BVH over triangles (f32 vertex positions).
#[derive(Debug)]
pub struct Bvh {
    tree: Option<WideTree>,
    len: usize,
}

/// A traversal stack entry: a child reference and the distance at which the ray enters it.
type Entry = (u32, f32);

thread_local! {
    /// Each thread's traversal stack, kept between rays (no allocation per ray).
    static STACK: RefCell<Vec<Entry>> = const { RefCell::new(Vec::new()) };
}

impl Bvh {
    /// Builds the BVH of `triangles` over `positions`.
    ///
    /// # Panics
    ///
    /// If a corner index is out of range.
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> Self {
        Self::built(positions, triangles, Quality::Frame)
    }

    /// [`Bvh::new`] in about half the time, for a tree few rays cross: a shorter PLOC search
    /// and no reinsertion (the tree traces some 10–20 % slower).
    pub fn new_quick(positions: &[Vec3], triangles: &[[u32; 3]]) -> Self {
        Self::built(positions, triangles, Quality::Quick)
    }

    fn built(positions: &[Vec3], triangles: &[[u32; 3]], quality: Quality) -> Self {
        Self {
            tree: (!triangles.is_empty()).then(|| build(positions, triangles, quality)),
            len: triangles.len(),
        }
    }

    #[cfg(test)]
    fn of_tree(tree: WideTree, len: usize) -> Self {
        Self {
            tree: Some(tree),
            len,
        }
    }

    /// The number of triangles.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Runs `f` with a stack deep enough for this tree: every inner node on a path leaves
    /// at most `WIDTH − 1` entries, and the last writes `WIDTH` before it takes one.
    fn with_stack<R>(tree: &WideTree, f: impl FnOnce(&mut [Entry]) -> R) -> R {
        STACK.with(|s| {
            let mut s = s.borrow_mut();
            let need = tree.depth * (WIDTH - 1) + WIDTH + 1;
            if s.len() < need {
                s.resize(need, (EMPTY, 0.0));
            }
            f(&mut s)
        })
    }

    /// The closest hit of `origin + t·dir` with `t` in `(t_min, t_max)`; of triangles hit
    /// at the same `t`, the one with the smallest index.
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<Hit> {
        let tree = self.tree.as_ref()?;
        let ray = Ray::new(origin, dir, t_min);
        let mut nearest = Nearest::new(t_max);
        Self::with_stack(tree, |stack| match ray.boxes.octant {
            0 => closest::<0>(tree, &ray, stack, &mut nearest),
            1 => closest::<1>(tree, &ray, stack, &mut nearest),
            2 => closest::<2>(tree, &ray, stack, &mut nearest),
            3 => closest::<3>(tree, &ray, stack, &mut nearest),
            4 => closest::<4>(tree, &ray, stack, &mut nearest),
            5 => closest::<5>(tree, &ray, stack, &mut nearest),
            6 => closest::<6>(tree, &ray, stack, &mut nearest),
            _ => closest::<7>(tree, &ray, stack, &mut nearest),
        });
        nearest.hit.map(|at| Hit {
            triangle: nearest.triangle,
            at,
        })
    }

    /// Whether anything is hit with `t` in `(t_min, t_max)` (shadow rays).
    pub fn any_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> bool {
        let Some(tree) = self.tree.as_ref() else {
            return false;
        };
        let ray = Ray::new(origin, dir, t_min);
        Self::with_stack(tree, |stack| match ray.boxes.octant {
            0 => any::<0>(tree, &ray, stack, t_max),
            1 => any::<1>(tree, &ray, stack, t_max),
            2 => any::<2>(tree, &ray, stack, t_max),
            3 => any::<3>(tree, &ray, stack, t_max),
            4 => any::<4>(tree, &ray, stack, t_max),
            5 => any::<5>(tree, &ray, stack, t_max),
            6 => any::<6>(tree, &ray, stack, t_max),
            _ => any::<7>(tree, &ray, stack, t_max),
        })
    }
}

/// A ray made ready for the traversal: for the triangle test and for the slab test.
struct Ray {
    triangle: PreparedRay,
    lanes: LaneRay,
    boxes: RayBoxes,
    t_min: f32,
}

impl Ray {
    #[inline(always)]
    fn new(origin: Vec3, dir: Vec3, t_min: f32) -> Self {
        let triangle = PreparedRay::new(origin, dir);
        Self {
            lanes: LaneRay::new(&triangle),
            triangle,
            boxes: RayBoxes::new(origin, dir),
            t_min,
        }
    }
}

/// [`Bvh::closest_hit`]'s search, for rays of `OCTANT` ([`RayBoxes::octant`]): the
/// children entered, nearest first, and each leaf's triangles offered to `nearest`.
#[inline(always)]
fn closest<const OCTANT: usize>(
    tree: &WideTree,
    ray: &Ray,
    stack: &mut [Entry],
    nearest: &mut Nearest,
) {
    let mut top = 0;
    let mut at = tree.root;
    loop {
        if at & LEAF != 0 {
            tree.blocks[(at & !LEAF) as usize].nearest(
                &ray.triangle,
                &ray.lanes,
                ray.t_min,
                nearest,
            );
        } else {
            let node = &tree.nodes[at as usize];
            let (mask, entry) = node.enter::<OCTANT>(&ray.boxes, ray.t_min, nearest.t);
            if mask != 0 {
                if mask & (mask - 1) == 0 {
                    at = node.child[mask.trailing_zeros() as usize];
                    continue;
                }
                // Two or more: onto the stack farthest first (by the octant's order), without
                // branches; on with the nearest.
                for j in (0..WIDTH).rev() {
                    let i = node.nth(OCTANT, j);
                    stack[top] = (node.child[i], entry[i]);
                    top += ((mask >> i) & 1) as usize;
                }
                top -= 1;
                at = stack[top].0;
                continue;
            }
        }
        // Pop the nearest pending child the ray may still meet something in.
        loop {
            if top == 0 {
                return;
            }
            top -= 1;
            let (child, enter) = stack[top];
            if within_reach(enter, nearest.t) {
                at = child;
                break;
            }
        }
    }
}

/// [`Bvh::any_hit`]'s search, for rays of `OCTANT`: whether a leaf has a triangle hit
/// before `t_max`.
#[inline(always)]
fn any<const OCTANT: usize>(tree: &WideTree, ray: &Ray, stack: &mut [Entry], t_max: f32) -> bool {
    let mut top = 0;
    stack[0] = (tree.root, 0.0);
    top += 1;
    while top > 0 {
        top -= 1;
        let at = stack[top].0;
        if at & LEAF != 0 {
            if tree.blocks[(at & !LEAF) as usize].any(&ray.triangle, &ray.lanes, ray.t_min, t_max) {
                return true;
            }
        } else {
            let node = &tree.nodes[at as usize];
            let mut m = node.enter::<OCTANT>(&ray.boxes, ray.t_min, t_max).0;
            while m != 0 {
                let i = m.trailing_zeros() as usize;
                m &= m - 1;
                stack[top] = (node.child[i], 0.0);
                top += 1;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use obvhs::aabb::Aabb;
    use obvhs::bvh2::Bvh2;
    use obvhs::bvh2::node::Bvh2Node;

    use super::*;
    use crate::bvh_build::{build_grouped_from, collapse};
    use crate::test_soup::soup;

    /// A row of `n` unit triangles along x, the k-th at x = k.
    fn row(n: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = (0..n)
            .flat_map(|k| {
                let x = k as f32;
                [
                    Vec3::new(x, 0.0, 0.0),
                    Vec3::new(x + 0.9, 0.0, 0.0),
                    Vec3::new(x, 0.9, 0.0),
                ]
            })
            .collect();
        (p, (0..n).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect())
    }

    #[test]
    fn a_binary_leaf_of_many_triangles_becomes_nodes_over_blocks() {
        // obvhs's PLOC makes one triangle per leaf; a `Bvh2` may hold more in one.
        for n in [5, 37, 200] {
            let (p, t) = row(n);
            let mut aabb = Aabb::empty();
            for q in &p {
                aabb.extend((*q).into());
            }
            let bvh2 = Bvh2 {
                nodes: vec![Bvh2Node::new(aabb, n, 0)],
                primitive_indices: (0..n).rev().collect(),
                ..Default::default()
            };
            let bvh = Bvh::of_tree(collapse(&bvh2, &p, &t), t.len());
            for k in 0..n {
                let o = Vec3::new(k as f32 + 0.2, 0.2, 1.0);
                let h = bvh
                    .closest_hit(o, -Vec3::Z, 0.0, f32::INFINITY)
                    .expect("hit");
                assert_eq!(h.triangle, k, "{n} triangles");
                assert!(bvh.any_hit(o, -Vec3::Z, 0.0, 2.0));
            }
            assert!(!bvh.any_hit(Vec3::new(0.95, 0.2, 1.0), -Vec3::Z, 0.0, 2.0));
        }
    }

    #[test]
    fn a_tree_built_in_groups_answers_as_a_brute_force_scan() {
        let (p, t, rays) = soup(3000);
        for grouped_from in [1, usize::MAX] {
            let bvh = Bvh::of_tree(
                build_grouped_from(&p, &t, grouped_from, Quality::Frame),
                t.len(),
            );
            let mut hits = 0;
            for &(o, d) in &rays {
                let r = PreparedRay::new(o, d);
                let mut want: Option<(u32, f32)> = None;
                for (i, tri) in t.iter().enumerate() {
                    let [a, b, c] = tri.map(|k| p[k as usize]);
                    let limit = want.map_or(f32::INFINITY, |w| w.1);
                    if let Some(h) = r.intersect(a, b, c, 0.0, limit) {
                        want = Some((i as u32, h.t));
                    }
                }
                let got = bvh.closest_hit(o, d, 0.0, f32::INFINITY);
                assert_eq!(
                    got.map(|h| (h.triangle, h.at.t)),
                    want,
                    "grouped from {grouped_from}"
                );
                assert_eq!(bvh.any_hit(o, d, 0.0, f32::INFINITY), want.is_some());
                hits += usize::from(want.is_some());
            }
            assert!(hits > 1000, "{hits} of 3000 rays hit");
        }
    }

    #[test]
    fn of_triangles_hit_at_the_same_distance_the_smallest_index_wins() {
        // The same triangle three times, among others, in every order of the list.
        let (mut p, t) = row(40);
        p.extend([
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(5.9, 0.0, 0.0),
            Vec3::new(5.0, 0.9, 0.0),
        ]);
        let copy = [120, 121, 122];
        for (at, want) in [(0, 0), (10, 5), (40, 5)] {
            let mut tt = t.clone();
            tt.insert(at, copy);
            let bvh = Bvh::new(&p, &tt);
            let h = bvh
                .closest_hit(Vec3::new(5.2, 0.2, 1.0), -Vec3::Z, 0.0, f32::INFINITY)
                .expect("hit");
            assert_eq!(h.triangle, want, "copy inserted at {at}");
        }
    }
}
