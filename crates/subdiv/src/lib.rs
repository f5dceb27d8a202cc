//! subtrace-subdiv: subdivision surfaces for subtrace: the Loop and modified butterfly
//! schemes as pure masks, uniform refinement with canonical numbering, and limit
//! evaluation.
//!
//! # The map
//!
//! Uniform refinement: mesh → [`refine_uniform`] → [`UniformSubdivision`] → limit positions
//! and normals, or a [`Tessellation`]. Adaptive refinement, one frame: mesh →
//! [`AdaptiveRefiner::new`] (the level-0 [`Hierarchy`]) → [`AdaptiveRefiner::refine`] with a
//! [`View`] (passes of `T^{k+1} = F(Q(T^k))`) → [`AdaptiveRefiner::tessellate`]. The method
//! and its notation are in `docs/algorithm.md`; every concept there has a module here.
//!
//! | module | owns |
//! |---|---|
//! | [`scheme`] | the schemes' rules as pure mask functions over neighbourhood descriptions ([`scheme::loop_scheme`], [`scheme::butterfly_scheme`]) |
//! | [`neighbourhood`] | the traits through which masks read a 1-ring, from a half-edge star or a hierarchy fan |
//! | [`stencil`] | the one stencil path: masks applied over those traits, for uniform and adaptive refinement alike |
//! | `star` (private) | a half-edge mesh's vertices and edges as neighbourhoods |
//! | `fan` (private) | the hierarchy's fans and patches as neighbourhoods |
//! | [`creases`] | tagged sharp edges; the dihedral-angle helper |
//! | [`attribute`] | the [`Attribute`] trait: positions, colours, UVs interpolated by masks |
//! | [`level`] | [`Level`]: one level's mesh and creases |
//! | [`uniform`] | [`refine_uniform`]: topology by index arithmetic, values by masks, canonical numbering |
//! | [`limit`] | limit positions and normals (of a level, of hierarchy vertices); Gouraud normals |
//! | [`view`] | the [`View`] trait a camera implements: eye, `ε_d`, the frame's rays as a set |
//! | [`bounds`] | bounding volumes `B(t)` and their rule per scheme |
//! | [`hierarchy`] | the adaptive hierarchy: triangles of mixed levels, level vertices, vertex identities, links, `validate()` |
//! | [`predicate`] | `P`: angular size, ray subsets, leaf volumes, back-face culling |
//! | `recent_rings` (private) | the rings a task of `P` read, recalled for the volumes of its later leaves |
//! | [`image_error`] | the error criterion of `P`: geometric, shading and terminator bounds |
//! | `local_area` (private) | `D(t)` and the existence rule's recursive closure |
//! | `split` (private) | the split of one leaf |
//! | `recent_points` (private) | the points a task of splits made ahead made, recalled for its later leaves |
//! | `split_run` (private) | the splits of a run of leaves prepared ahead, at once: ids in one serial pass, records in parallel |
//! | [`adaptive`] | [`AdaptiveRefiner`]: the passes, their options and statistics |
//! | [`enclosure`] | [`Enclosure`]: the leaves' tessellation and the volumes that hold whatever later passes make of them |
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
pub mod enclosure;
mod fan;
pub mod hierarchy;
pub mod image_error;
pub mod level;
pub mod limit;
mod local_area;
pub mod neighbourhood;
pub mod predicate;
mod recent_points;
mod recent_rings;
pub mod scheme;
mod split;
mod split_run;
mod star;
pub mod stencil;
pub mod tessellation;
pub mod uniform;
pub mod view;

pub use adaptive::{AdaptiveOptions, AdaptiveRefiner, IterationStats, RefineStats, StopReason};
pub use attribute::Attribute;
pub use creases::Creases;
pub use enclosure::Enclosure;
pub use hierarchy::Hierarchy;
pub use image_error::{Criterion, ErrorCriterion, LightSource};
pub use level::Level;
pub use scheme::Scheme;
pub use tessellation::Tessellation;
pub use uniform::{UniformSubdivision, refine_uniform};
pub use view::{AllRays, EverythingView, RaySet, View};
