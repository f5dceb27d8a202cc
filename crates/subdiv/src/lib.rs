//! subtrace-subdiv: subdivision surfaces for subtrace: the Loop and modified butterfly
//! schemes as pure masks, uniform refinement with canonical numbering, and limit
//! evaluation.
//!
//! # The map
//!
//! | module | owns |
//! |---|---|
//! | [`scheme`] | the schemes' rules as pure mask functions over neighbourhood descriptions ([`scheme::loop_scheme`], [`scheme::butterfly_scheme`]) |
//! | [`star`] | gathering a vertex's ordered ring and crease flags from a mesh: where mesh meets mask |
//! | [`creases`] | tagged sharp edges; the dihedral-angle helper |
//! | [`attribute`] | the [`Attribute`] trait: positions, colours, UVs interpolated by masks |
//! | [`uniform`] | [`refine_uniform`]: topology by index arithmetic, values by masks, canonical numbering |
//! | [`limit`] | Loop limit positions and normals; Gouraud normals for the butterfly |
//! | [`view`] | the [`View`] trait the renderer implements: eye, `ε_d`, the frame's rays as a set |
//! | [`bounds`] | bounding volumes `B(t)` and their derivation per scheme |
//! | [`hierarchy`] | the adaptive hierarchy: triangles, level vertices, vertex identities, fans, the existence rule, `validate()` |
//! | [`patch`] | stencils on the hierarchy: new positions, limits, normals, `B(t)` from a triangle's corner fans |
//! | [`adaptive`] | [`AdaptiveRefiner`]: `T^{k+1} = F(Q(T^k))` with `P`, `D`, closure, budgets, statistics |
//! | [`tessellation`] | [`Tessellation`]: watertight triangles at limit positions with normals, levels, base ids |
//!
//! # Example
//!
//! ```
//! use subtrace_mesh::{BuildOptions, HalfEdgeMesh};
//! use subtrace_subdiv::{Creases, Scheme, refine_uniform};
//! // An octahedron, Loop-subdivided twice, then pushed to the limit surface.
//! let p = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]];
//! let t = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
//! let (mesh, _) = HalfEdgeMesh::build(&p, &t, &BuildOptions::default()).unwrap();
//! let s = refine_uniform(&mesh, Scheme::Loop, 2, &Creases::none());
//! assert_eq!(s.finest().mesh.num_faces(), 8 * 16);
//! let limit = s.limit_positions();
//! let normals = s.normals();
//! // The limit of a symmetric octahedron is symmetric: the vertex on +x has normal +x.
//! assert!((normals[0] - glam::DVec3::X).length() < 1e-12);
//! assert!(limit[0].x > 0.0 && limit[0].y.abs() < 1e-12);
//! ```
#![warn(missing_docs)]

pub mod adaptive;
pub mod attribute;
pub mod bounds;
pub mod creases;
pub mod hierarchy;
pub mod limit;
pub mod patch;
pub mod scheme;
pub mod star;
pub mod tessellation;
pub mod uniform;
pub mod view;

pub use adaptive::{AdaptiveOptions, AdaptiveRefiner, IterationStats, RefineStats, StopReason};
pub use attribute::Attribute;
pub use creases::Creases;
pub use scheme::Scheme;
pub use tessellation::Tessellation;
pub use uniform::{Level, UniformSubdivision, refine_uniform};
pub use view::{AllRays, EverythingView, PinholeView, RaySet, View};
