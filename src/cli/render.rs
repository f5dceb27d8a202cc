//! `subtrace render SCENE.toml`: renders a scene to PNG or EXR, with layers, statistics and
//! the tessellation on request.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::anyhow;
use clap::Args;

use crate::exit::CliError;
use crate::job;
use crate::output::check_output;
use crate::scene::Scene;

/// Arguments of `subtrace render`.
#[derive(Debug, Args)]
#[command(
    after_help = "The scene format is documented in docs/scene-format.md. The output's extension picks the format: \
.png writes the beauty image (8-bit sRGB), .exr every layer as f32 channels. Extra PNG layers go beside the image as NAME.LAYER.png.\n\
Outputs are written to a temporary file and renamed; an existing output is replaced (renders are meant to be re-run), an input never.\n\
Memory: a render plans within a budget, a quarter of this machine's memory (SUBTRACE_MEMORY_BUDGET_MIB sets another). A film or a uniform level that would not fit is refused at once; adaptive refinement stops, with a warning, where its triangles would pass the budget.\n\
On a terminal each phase shows a progress line (refine with its pass and leaves, tessellate, BVH, trace with its bands of rows); the one-line summary follows.\n\
Exit codes: 0 done, 1 failure while running, 2 bad usage or a bad scene.\n\n\
Example: subtrace render data/scenes/default.toml -o /tmp/bunny.png --layer level --stats /tmp/stats.json"
)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// The image (.png or .exr); default: the scene's output.path.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Extra layers to write: beauty, level, normal, depth, base, wireframe (repeatable).
    #[arg(long = "layer", value_name = "NAME")]
    pub layers: Vec<String>,
    /// Write the statistics as JSON here.
    #[arg(long, value_name = "FILE.json")]
    pub stats: Option<PathBuf>,
    /// Write the tessellation of the (first) subdivided object here (.obj or .ply).
    #[arg(long, value_name = "FILE")]
    pub save_tessellation: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Override a scene key, e.g. --set output.width=320 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// Runs `subtrace render`.
///
/// # Errors
///
/// Bad usage or a bad scene (exit 2), or a failure while rendering or writing (exit 1).
pub fn run(args: &RenderArgs) -> Result<(), CliError> {
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(CliError::bad_input(anyhow!("--threads must be at least 1")));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .ok();
    }
    let scene = Scene::load(&args.scene, &args.sets).map_err(CliError::bad_input)?;
    let mut layers = Vec::new();
    for name in &args.layers {
        let layer = crate::scene::layer_by_name(name).map_err(CliError::bad_input)?;
        if !layers.contains(&layer) {
            layers.push(layer);
        }
    }
    for &layer in &scene.config.output.layers {
        if !layers.contains(&layer) {
            layers.push(layer);
        }
    }
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| scene.resolve(&scene.config.output.path));
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png" | "exr") => {}
        _ => {
            return Err(CliError::bad_input(anyhow!(
                "{}: the image must be .png or .exr",
                out.display()
            )));
        }
    }
    let mesh_paths: Vec<PathBuf> = scene
        .config
        .objects
        .iter()
        .map(|o| scene.resolve(o.mesh.get_ref()))
        .collect();
    let mut inputs: Vec<&std::path::Path> = mesh_paths.iter().map(PathBuf::as_path).collect();
    inputs.push(&args.scene);
    check_output(&out, &inputs, true).map_err(CliError::bad_input)?;
    for extra in [&args.stats, &args.save_tessellation].into_iter().flatten() {
        check_output(extra, &inputs, true).map_err(CliError::bad_input)?;
    }
    let mut rendered = job::run(&scene, args.save_tessellation.is_some())?;
    let t = Instant::now();
    job::write_outputs(&rendered.film, &out, &layers).map_err(CliError::failure)?;
    if let Some(p) = &args.save_tessellation {
        let tess = rendered.tessellations.first().ok_or_else(|| {
            CliError::bad_input(anyhow!("--save-tessellation: no object is subdivided"))
        })?;
        crate::output::write_atomically(p, |tmp| {
            subtrace_mesh::io::write_tessellation(
                tmp,
                &tess.positions,
                &tess.triangles,
                &tess.levels,
                &tess.base,
                "subtrace render tessellation",
            )
            .map_err(|e| anyhow!("{}: {e}", p.display()))
        })
        .map_err(CliError::failure)?;
    }
    rendered.stats.times.write = t.elapsed().as_secs_f64();
    if let Some(p) = &args.stats {
        let json = serde_json::to_string_pretty(&rendered.stats).map_err(CliError::failure)?;
        crate::output::write_bytes_atomically(p, json.as_bytes()).map_err(CliError::failure)?;
    }
    eprintln!("{}", rendered.stats.summary());
    Ok(())
}
