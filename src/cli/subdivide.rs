//! `subtrace subdivide IN OUT`: uniform Loop or butterfly subdivision of a mesh file.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, anyhow};
use clap::{Args, ValueEnum};
use glam::DVec3;
use subtrace_mesh::{BuildOptions, io};
use subtrace_subdiv::{Creases, Scheme, refine_uniform};

use crate::exit::CliError;
use crate::memory::{budget_origin, default_budget_bytes, uniform_estimate_bytes};
use crate::mesh_input::load_mesh;
use crate::output::{check_output, write_atomically};

/// The schemes, as command-line values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SchemeArg {
    /// Loop (1987), approximating; smooth limit surface.
    Loop,
    /// Modified butterfly (Zorin, Schröder, Sweldens 1996), interpolating.
    Butterfly,
}

impl From<SchemeArg> for Scheme {
    fn from(s: SchemeArg) -> Self {
        match s {
            SchemeArg::Loop => Scheme::Loop,
            SchemeArg::Butterfly => Scheme::Butterfly,
        }
    }
}

/// Arguments of `subtrace subdivide`.
#[derive(Debug, Args)]
#[command(
    after_help = "Formats go by extension: .obj or .ply (PLY is written as binary little endian). \
Numbers are written in shortest round-trip form, so the output reads back bit-identical.\n\
Vertex numbering is canonical: old vertices first in input order, then one edge point per edge in (min, max) order.\n\
Exit codes: 0 done, 1 failure while running, 2 bad usage or bad input.\n\n\
Example: subtrace subdivide data/meshes/cube.obj /tmp/blob.obj --scheme loop --levels 4 --limit"
)]
pub struct SubdivideArgs {
    /// The input mesh (.obj or .ply).
    pub input: PathBuf,
    /// The output mesh (.obj or .ply); never the input, and not an existing file unless --force.
    pub output: PathBuf,
    /// The subdivision scheme.
    #[arg(long, value_enum, default_value_t = SchemeArg::Loop)]
    pub scheme: SchemeArg,
    /// How many times to split every triangle 1-to-4.
    #[arg(long, default_value_t = 1)]
    pub levels: u32,
    /// Move the output vertices onto the limit surface (Loop's limit masks; the butterfly
    /// interpolates, so its vertices already are on it).
    #[arg(long)]
    pub limit: bool,
    /// Tag interior edges whose dihedral angle exceeds DEG degrees as sharp creases.
    #[arg(long, value_name = "DEG")]
    pub crease_angle: Option<f64>,
    /// Replace OUT if it exists.
    #[arg(long, short = 'f')]
    pub force: bool,
}

/// Runs `subtrace subdivide`.
///
/// # Errors
///
/// Bad input (unreadable mesh, bad options, a level beyond the memory budget) or a failure
/// writing the output.
pub fn run(args: &SubdivideArgs) -> Result<(), CliError> {
    if io::MeshFormat::from_path(&args.output).is_none() {
        return Err(CliError::bad_input(anyhow!(
            "{}: unknown output format: expected a .obj or .ply file",
            args.output.display()
        )));
    }
    if let Some(a) = args.crease_angle
        && !(0.0..=180.0).contains(&a)
    {
        return Err(CliError::bad_input(anyhow!(
            "--crease-angle {a}: expected degrees between 0 and 180"
        )));
    }
    check_output(&args.output, &[&args.input], args.force).map_err(CliError::bad_input)?;
    let t0 = Instant::now();
    let loaded = load_mesh(&args.input, &BuildOptions::default())?;
    let faces = loaded.mesh.num_faces();
    let estimate = uniform_estimate_bytes(faces, args.levels);
    let budget = default_budget_bytes();
    let out_faces = (faces as u128) << (2 * args.levels.min(40));
    if estimate > budget || out_faces * 3 >= u128::from(u32::MAX) {
        return Err(CliError::bad_input(anyhow!(
            "--levels {}: {} triangles to level {} would make {} triangles and need about {:.1} GiB; \
             the budget is {:.1} GiB ({}) and 32-bit indices allow {}",
            args.levels,
            faces,
            args.levels,
            out_faces,
            estimate as f64 / f64::from(1u32 << 30),
            budget as f64 / f64::from(1u32 << 30),
            budget_origin(),
            u32::MAX / 3
        )));
    }
    let t_load = t0.elapsed();
    let creases = match args.crease_angle {
        Some(a) => Creases::by_dihedral_angle(&loaded.mesh, a),
        None => Creases::none(),
    };
    let t1 = Instant::now();
    let scheme = Scheme::from(args.scheme);
    let s = refine_uniform(&loaded.mesh, scheme, args.levels as usize, &creases);
    let positions: Vec<DVec3> = if args.limit {
        s.limit_positions()
    } else {
        s.finest().mesh.positions().to_vec()
    };
    let t_sub = t1.elapsed();
    let fine = &s.finest().mesh;
    let triangles: Vec<[u32; 3]> = fine.triangles().collect();
    let t2 = Instant::now();
    let comment = format!(
        "subtrace subdivide: {} {} levels{} from {}",
        scheme.name(),
        args.levels,
        if args.limit { ", limit positions" } else { "" },
        args.input.display()
    );
    write_atomically(&args.output, |tmp| {
        io::write_mesh(tmp, &positions, &triangles, &[], &comment)
            .with_context(|| format!("{}: cannot write", args.output.display()))
    })
    .map_err(CliError::failure)?;
    let t_write = t2.elapsed();
    eprintln!(
        "{}: {} vertices, {} faces -> {}: {} vertices, {} faces ({} creases tagged); load {:.3} s, subdivide {:.3} s, write {:.3} s",
        args.input.display(),
        loaded.mesh.num_vertices(),
        faces,
        args.output.display(),
        fine.num_vertices(),
        fine.num_faces(),
        creases.count(),
        t_load.as_secs_f64(),
        t_sub.as_secs_f64(),
        t_write.as_secs_f64()
    );
    Ok(())
}
