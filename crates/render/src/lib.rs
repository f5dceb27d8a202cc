//! subtrace-render: ray tracing of subtrace tessellations (and of plain triangle meshes):
//! cameras that drive adaptive refinement, a BVH with a watertight triangle test, smooth
//! shading with shadows and mirrors, film layers, PNG and EXR.
//!
//! Data flows [`World`] (meshes, materials, lights) → [`Scene`] (with its [`Bvh`]) →
//! [`Scene::render`] with a [`Camera`] → [`Film`] → PNG per [`Layer`] or one EXR.
//!
//! # The map
//!
//! | module | owns |
//! |---|---|
//! | [`triangle`] | the watertight ray/triangle test (Woop, Benthin, Wald 2013) |
//! | [`bvh`] | [`Bvh`]: closest-hit and any-hit queries over a triangle list |
//! | [`camera`] | [`Camera`]: pinhole and orthographic, pixel samples, the [`subtrace_subdiv::View`] it is |
//! | [`world`] | [`World`], [`RenderMesh`], [`Material`], [`Light`] |
//! | [`renderer`] | [`Scene`]: shading, shadows, reflection, parallel tiles, progress |
//! | [`film`] | [`Film`] and its [`Layer`]s; PNG and EXR output |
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
pub mod camera;
pub mod film;
pub mod renderer;
pub mod triangle;
pub mod world;

pub use bvh::{Bvh, Hit};
pub use camera::{Camera, CameraError, Projection};
pub use film::{Film, Layer};
pub use renderer::Scene;
pub use world::{Light, Material, RenderMesh, World};
