//! subtrace-render: ray tracing of subtrace tessellations (and of plain triangle meshes):
//! cameras that drive adaptive refinement, a BVH with a watertight triangle test, smooth
//! shading with shadows and mirrors, film layers, PNG and EXR.
//!
//! Data flows [`World`] (meshes, materials, lights) → [`TracedWorld`] (with its [`Bvh`], in
//! a local frame) → [`TracedWorld::render`] with a [`Camera`] (the integrator, shading every
//! hit) → [`Film`] → PNG per [`Layer`] or one EXR. The split is pbrt's: the traced world,
//! shading, the integrator.
//!
//! # The map
//!
//! | module | owns |
//! |---|---|
//! | [`triangle`] | the watertight ray/triangle test (Woop, Benthin, Wald 2013) |
//! | [`bvh`] | [`Bvh`]: closest-hit and any-hit queries over a triangle list, our traversal |
//! | `bvh_build` | the build: obvhs's binary tree collapsed into wide nodes over triangle blocks |
//! | `bvh_node` | the wide node and the conservative slab test on all its children at once |
//! | `triangle_block` | four triangles laid out for the watertight test on all four at once |
//! | `test_soup` | (tests only) a seeded soup of triangles and rays for the BVH's tests |
//! | [`camera`] | [`Camera`]: pinhole and orthographic, pixel samples, the [`subtrace_subdiv::View`] it is |
//! | [`occlusion`] | [`DepthBounds`]: per pixel, how far the final image's first surface can lie, for visibility culling |
//! | [`world`] | [`World`], [`RenderMesh`], [`Material`], [`Light`] |
//! | [`traced`] | [`TracedWorld`]: the world's meshes in one BVH, local frame, closest hits as [`SurfaceHit`]s |
//! | [`shading`] | materials and lights at a hit: Blinn-Phong, shadow rays, mirrors |
//! | [`integrator`] | a frame in parallel bands of rows, samples, layers; [`Progress`] reporting |
//! | [`film`] | [`Film`] and its [`Layer`]s; PNG and EXR output; [`FilmError`] |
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
mod bvh_build;
mod bvh_node;
pub mod camera;
pub mod film;
pub mod integrator;
pub mod occlusion;
pub mod shading;
#[cfg(test)]
mod test_soup;
pub mod traced;
pub mod triangle;
mod triangle_block;
pub mod world;

pub use bvh::{Bvh, Hit};
pub use camera::{Camera, CameraError, OccludedView, Projection};
pub use film::{Film, FilmError, Layer};
pub use integrator::{NoProgress, Progress};
pub use occlusion::{Change, DepthBounds, Occluder};
pub use traced::{SurfaceHit, TracedWorld};
pub use world::{Light, Material, RenderMesh, World};
