//! The BVH over a triangle list: obvhs's compressed-wide BVH (CWBVH), traversed with our
//! watertight triangle test inside obvhs's traversal closure (obvhs's own Möller–Trumbore
//! test lets rays through shared edges and gives no barycentrics).

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;

use crate::triangle::{PreparedRay, TriangleHit};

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
    bvh: Option<CwBvh>,
    /// Triangles in BVH order, so the closure reads them sequentially.
    tris: Vec<[Vec3; 3]>,
    /// For each triangle in BVH order, its index in the input.
    original: Vec<u32>,
}

impl Bvh {
    /// Builds the BVH of `triangles` over `positions`.
    ///
    /// # Panics
    ///
    /// If a corner index is out of range.
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> Self {
        if triangles.is_empty() {
            return Self {
                bvh: None,
                tris: Vec::new(),
                original: Vec::new(),
            };
        }
        let prims: Vec<Triangle> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| Vec3A::from(positions[i as usize]));
                Triangle {
                    v0: a,
                    v1: b,
                    v2: c,
                }
            })
            .collect();
        let bvh = obvhs::cwbvh::builder::build_cwbvh_from_tris(
            &prims,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        let original = bvh.primitive_indices.clone();
        let tris = original
            .iter()
            .map(|&i| triangles[i as usize].map(|k| positions[k as usize]))
            .collect();
        Self {
            bvh: Some(bvh),
            tris,
            original,
        }
    }

    /// The number of triangles.
    pub fn len(&self) -> usize {
        self.original.len()
    }

    /// Whether there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.original.is_empty()
    }

    fn ray(origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Ray {
        // obvhs takes the traversal octant from the sign bits: a `-0.0` component would
        // disagree with its (positive) safe inverse and miss axis-aligned geometry.
        let dir = dir + Vec3::ZERO;
        Ray::new(origin.into(), dir.into(), t_min, t_max)
    }

    /// The closest hit of `origin + t·dir` with `t` in `(t_min, t_max)`.
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let prepared = PreparedRay::new(origin, dir);
        let mut best: Option<(u32, TriangleHit)> = None;
        let mut hit = RayHit::none();
        bvh.ray_traverse(Self::ray(origin, dir, t_min, t_max), &mut hit, |ray, id| {
            let [a, b, c] = self.tris[id];
            match prepared.intersect(a, b, c, t_min, ray.tmax) {
                Some(h) => {
                    best = Some((id as u32, h));
                    h.t
                }
                None => f32::INFINITY,
            }
        });
        best.map(|(id, at)| Hit {
            triangle: self.original[id as usize],
            at,
        })
    }

    /// Whether anything is hit with `t` in `(t_min, t_max)` (shadow rays).
    pub fn any_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> bool {
        let Some(bvh) = self.bvh.as_ref() else {
            return false;
        };
        let prepared = PreparedRay::new(origin, dir);
        !bvh.ray_traverse_miss(Self::ray(origin, dir, t_min, t_max), |_, id| {
            let [a, b, c] = self.tris[id];
            prepared
                .intersect(a, b, c, t_min, t_max)
                .map_or(f32::INFINITY, |h| h.t)
        })
    }
}
