//! The `subtrace` command line: arguments (clap) and dispatch to one file per subcommand.

pub mod info;
pub mod render;
pub mod subdivide;

use clap::{Parser, Subcommand};

use crate::exit::CliError;

/// subtrace ray traces triangle meshes as the smooth subdivision surfaces they stand for.
#[derive(Debug, Parser)]
#[command(name = "subtrace", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Describe a mesh: counts, boundary loops, components, genus, valences, bounding box,
    /// and what was repaired while building its half-edge mesh.
    Info(info::InfoArgs),
    /// Render a scene (TOML) to PNG or EXR: subdivision for the camera, ray tracing, layers,
    /// statistics.
    Render(render::RenderArgs),
    /// Subdivide a mesh uniformly with Loop or the modified butterfly and write it.
    Subdivide(subdivide::SubdivideArgs),
}

/// Runs a parsed command line.
///
/// # Errors
///
/// The [`CliError`] of the subcommand, with its exit code.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Info(args) => info::run(&args),
        Command::Render(args) => render::run(&args),
        Command::Subdivide(args) => subdivide::run(&args),
    }
}
