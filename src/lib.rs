//! subtrace: the command-line front end of the subtrace workspace, as a library so that
//! `xtask` and the end-to-end tests can drive it in-process.
//!
//! # The map
//!
//! | module | owns |
//! |---|---|
//! | [`cli`] | the `subtrace` command line (clap), one file per subcommand |
//! | [`mesh_input`] | reading a mesh file and building its half-edge mesh, with the report |
//! | [`exit`] | exit codes and the error type that carries one |
//! | [`scene`] | the scene file (TOML): types, defaults, validation, errors with file:line:column |
//! | [`job`] | one render job: load, plan (within the memory budget), subdivide, trace |
//! | [`stats`] | what a job reports: seconds per phase, figures per object, peak memory |
//! | [`progress`] | one line per phase on a terminal (refine, tessellate, BVH, trace) |
//! | [`output`] | safe output files: never an input, no surprise overwrite, atomic rename |
//! | [`memory`] | the memory budget and estimates that let a job refuse before it runs out |
//!
//! # Example
//!
//! ```
//! use subtrace::mesh_input::load_mesh;
//! let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/meshes/cube.obj");
//! let loaded = load_mesh(&path, &Default::default())?;
//! assert_eq!(loaded.mesh.num_faces(), 12);
//! # Ok::<(), subtrace::exit::CliError>(())
//! ```
#![warn(missing_docs)]

pub mod cli;
pub mod exit;
pub mod job;
pub mod memory;
pub mod mesh_input;
pub mod output;
pub mod progress;
pub mod scene;
pub mod stats;
