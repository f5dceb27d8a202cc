//! subtrace-render: ray tracing of subtrace tessellations (and of plain triangle meshes).
//! This first part holds the ray search: a watertight ray/triangle test with barycentrics
//! and a BVH (obvhs's CWBVH) that runs it. Cameras, shading, film layers and image output
//! come next (see the ray tracer issue).
//!
//! # The map
//!
//! | module | owns |
//! |---|---|
//! | [`triangle`] | the watertight ray/triangle test (Woop, Benthin, Wald 2013) |
//! | [`bvh`] | [`Bvh`]: closest-hit and any-hit queries over a triangle list |
//!
//! # Example
//!
//! ```
//! use glam::Vec3;
//! use subtrace_render::Bvh;
//! let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
//! let bvh = Bvh::new(&p, &[[0, 1, 2], [1, 3, 2]]);
//! let hit = bvh.closest_hit(Vec3::new(0.8, 0.7, 1.0), -Vec3::Z, 0.0, f32::INFINITY).unwrap();
//! assert_eq!(hit.triangle, 1);
//! assert!((hit.at.t - 1.0).abs() < 1e-6);
//! ```
#![warn(missing_docs)]

pub mod bvh;
pub mod triangle;

pub use bvh::{Bvh, Hit};
