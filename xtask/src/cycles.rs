//! `cargo xtask cycles`: our adaptive render against Blender's Cycles with adaptive
//! subdivision on the same view. For each shipped scene of one subdivided mesh and one
//! directional light (`bunny`, `bunny-closeup`) at 1920×1080, it runs `subtrace render`
//! (the scene as shipped: the error criterion) and Cycles through the `bpy` package
//! (Subdivision Surface modifier, adaptive at a dicing rate of 1 px, CPU, one sample; the
//! script is `xtask/assets/cycles_render.py`), both in their own process with every core,
//! best of [`REPEATS`], and reports time to image and peak resident memory. Cycles'
//! surface is Catmull–Clark, not Loop, and it path traces: this compares the cost of
//! adaptive subdivision and rendering a view, not images.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};
use subtrace::scene::Scene;
use subtrace::stats::PhaseTimes;

use crate::workspace::{cargo, target_dir, workspace_root};

/// The bpy release measured here (Blender 5.0.1).
const BPY: &str = "bpy==5.0.1";
/// Runs per figure; the best is kept.
const REPEATS: usize = 2;
const WIDTH: u32 = 1920;
const HEIGHT: u32 = 1080;
/// The scenes compared.
const SCENES: [&str; 2] = ["bunny", "bunny-closeup"];

/// One scene's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct CyclesResult {
    /// The scene.
    pub scene: String,
    /// Our time to image (every phase, writing the PNG included, as in Cycles' time), best
    /// run, seconds.
    pub ours_s: f64,
    /// Our peak resident memory, bytes (of the best run).
    pub ours_peak: u64,
    /// Our triangles.
    pub ours_triangles: u64,
    /// Cycles' render call (scene sync, dicing, BVH, path tracing, writing), best run.
    pub cycles_s: f64,
    /// Cycles' process's peak resident memory, bytes (of the best run).
    pub cycles_peak: u64,
    /// The Blender version.
    pub blender: String,
}

fn render_ours(scene: &str, dir: &Path) -> anyhow::Result<(f64, u64, u64)> {
    let exe = target_dir().join("release/subtrace");
    let mut best: Option<(f64, u64, u64)> = None;
    for run in 0..REPEATS {
        let png = dir.join(format!("{scene}.ours.{run}.png"));
        let stats = dir.join(format!("{scene}.ours.{run}.json"));
        for p in [&png, &stats] {
            let _ = std::fs::remove_file(p);
        }
        let out = Command::new(&exe)
            .arg("render")
            .arg(workspace_root().join(format!("data/scenes/{scene}.toml")))
            .args(["--set", &format!("output.width={WIDTH}")])
            .args(["--set", &format!("output.height={HEIGHT}")])
            .arg("--output")
            .arg(&png)
            .arg("--stats")
            .arg(&stats)
            .output()
            .with_context(|| format!("cannot run {}", exe.display()))?;
        if !out.status.success() {
            bail!(
                "subtrace render {scene} failed: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats)?)?;
        let times: PhaseTimes =
            serde_json::from_value(json["times"].clone()).context("the stats' phase times")?;
        let secs = times.total();
        let peak = json["peak_memory_bytes"].as_u64().unwrap_or(0);
        let triangles = json["triangles"].as_u64().unwrap_or(0);
        if best.is_none_or(|b| secs < b.0) {
            best = Some((secs, peak, triangles));
        }
    }
    best.context("no run")
}

#[derive(serde::Deserialize)]
struct CyclesRun {
    render_s: f64,
    peak_rss_bytes: u64,
    blender: String,
}

fn render_cycles(name: &str, dir: &Path, py: &Path) -> anyhow::Result<CyclesRun> {
    let scene = Scene::load(
        &workspace_root().join(format!("data/scenes/{name}.toml")),
        &[],
    )?;
    let cfg = &scene.config;
    let [object] = cfg.objects.as_slice() else {
        bail!("{name}: not one object");
    };
    let direction = match scene.lights().as_slice() {
        [subtrace_render::Light::Directional { direction, .. }] => *direction,
        _ => bail!("{name}: not one directional light"),
    };
    let xyz = |v: [f64; 3]| format!("{},{},{}", v[0], v[1], v[2]);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut best: Option<CyclesRun> = None;
    for run in 0..REPEATS {
        let png = dir.join(format!("{name}.cycles.{run}.png"));
        let out = Command::new(py)
            .arg(workspace_root().join("xtask/assets/cycles_render.py"))
            .arg(scene.resolve(object.mesh.get_ref()))
            .arg(xyz(*cfg.camera.eye.get_ref()))
            .arg(xyz(cfg.camera.target))
            .arg(xyz(cfg.camera.up))
            .arg(cfg.camera.fov_deg.get_ref().to_string())
            .arg(WIDTH.to_string())
            .arg(HEIGHT.to_string())
            .arg(xyz(direction.to_array()))
            .arg("1")
            .arg(threads.to_string())
            .arg(&png)
            .output()
            .context("cannot run the Cycles script")?;
        if !out.status.success() {
            bail!(
                "the Cycles script failed on {name}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let stdout = String::from_utf8_lossy(&out.stdout);
        let line = stdout
            .lines()
            .rev()
            .find(|l| l.starts_with('{'))
            .context("the Cycles script printed no figures")?;
        let r: CyclesRun = serde_json::from_str(line)?;
        if best.as_ref().is_none_or(|b| r.render_s < b.render_s) {
            best = Some(r);
        }
    }
    best.context("no run")
}

/// The table of `results`.
pub fn markdown(results: &[CyclesResult]) -> String {
    let mut s = String::from(
        "| scene | ours: time to image | Cycles: render | Cycles / ours, time | ours: peak memory | Cycles: peak memory | Cycles / ours, memory | our triangles |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in results {
        let _ = writeln!(
            s,
            "| {} | {:.2} s | {:.2} s | **{:.1}** | {:.0} MB | {:.0} MB | **{:.1}** | {:.2} M |",
            r.scene,
            r.ours_s,
            r.cycles_s,
            r.cycles_s / r.ours_s,
            r.ours_peak as f64 / 1e6,
            r.cycles_peak as f64 / 1e6,
            r.cycles_peak as f64 / r.ours_peak.max(1) as f64,
            r.ours_triangles as f64 / 1e6,
        );
    }
    let blender = results.first().map_or("?", |r| r.blender.as_str());
    let _ = writeln!(
        s,
        "\n{WIDTH}×{HEIGHT}, the scenes' cameras, every core, best of {REPEATS} runs each, each render in its own process. Ours: `subtrace render` with the scene as shipped (error criterion), time to image = every phase of its stats (writing the PNG included), peak = the process's peak resident set. Cycles: Blender {blender} from PyPI ({BPY}), the mesh with a Subdivision Surface modifier, adaptive subdivision at 1 px, CPU, 1 sample, no denoising, one sun; time = the render call (it includes writing the PNG), peak = the process's peak resident set (Blender itself included). Cycles subdivides Catmull–Clark and path traces: this compares cost, not images. Ratios above 1 favour us."
    );
    s
}

/// Runs the comparison; writes `target/cycles/report.md`.
///
/// # Errors
///
/// No Python, a failed install, a failed render on either side.
pub fn run() -> anyhow::Result<(PathBuf, Vec<CyclesResult>)> {
    let dir = target_dir().join("cycles");
    std::fs::create_dir_all(&dir)?;
    let built = cargo()
        .args(["build", "--release", "--bin", "subtrace"])
        .current_dir(workspace_root())
        .status()
        .context("cannot run cargo")?;
    if !built.success() {
        bail!("cargo build --release --bin subtrace failed");
    }
    let py = crate::python_env::python(&dir, "import bpy", &[BPY], "cycles")?;
    let mut results = Vec::new();
    for scene in SCENES {
        eprintln!("cycles: {scene}");
        let (ours_s, ours_peak, ours_triangles) = render_ours(scene, &dir)?;
        let c = render_cycles(scene, &dir, &py)?;
        results.push(CyclesResult {
            scene: scene.to_string(),
            ours_s,
            ours_peak,
            ours_triangles,
            cycles_s: c.render_s,
            cycles_peak: c.peak_rss_bytes,
            blender: c.blender,
        });
    }
    let path = dir.join("report.md");
    std::fs::write(&path, markdown(&results))?;
    Ok((path, results))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_gives_times_memory_and_ratios() {
        let t = markdown(&[CyclesResult {
            scene: "bunny".into(),
            ours_s: 1.5,
            ours_peak: 200_000_000,
            ours_triangles: 433_138,
            cycles_s: 6.0,
            cycles_peak: 1_800_000_000,
            blender: "5.0.1".into(),
        }]);
        assert!(
            t.contains(
                "| bunny | 1.50 s | 6.00 s | **4.0** | 200 MB | 1800 MB | **9.0** | 0.43 M |"
            ),
            "{t}"
        );
        assert!(t.contains("Blender 5.0.1"));
    }
}
