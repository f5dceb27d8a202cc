//! `cargo xtask render-suite` (render a suite, compare, report) and `cargo xtask bless`
//! (rewrite a suite's reference images: the only command that does).

use std::path::Path;

use anyhow::{Context, bail};
use subtrace::scene::Scene;
use subtrace_render::Layer;

use crate::image_diff::Rgb8;
use crate::report::{self, SceneError, SuiteResults, SweepResults};
use crate::scene_run::{self, render};
use crate::suite::Suite;
use crate::sweep;

/// The build profile this binary was compiled with.
pub fn profile() -> &'static str {
    if cfg!(debug_assertions) {
        "dev"
    } else {
        "release"
    }
}

/// Makes `out` ready for a report: creates it, or accepts an existing folder that is empty
/// or holds an earlier report (it has `results.json`). Anything else is refused rather than
/// written into.
fn prepare_out(out: &Path) -> anyhow::Result<()> {
    if out.exists() {
        if !out.is_dir() {
            bail!("{}: exists and is not a folder", out.display());
        }
        let empty = std::fs::read_dir(out)
            .with_context(|| format!("{}: cannot read", out.display()))?
            .next()
            .is_none();
        if !empty && !out.join("results.json").is_file() {
            bail!(
                "{}: the folder is not empty and holds no earlier report (results.json); choose another --out",
                out.display()
            );
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))
}

/// Renders the suite into `out` and writes the report. Returns the results; a scene that
/// fails to render is recorded, not fatal.
///
/// # Errors
///
/// A bad suite file or an unwritable output folder.
pub fn render_suite(which: &str, out: &Path) -> anyhow::Result<SuiteResults> {
    let suite = Suite::load(which)?;
    prepare_out(out)?;
    let budget = suite.uniform_budget_bytes();
    let mut results = SuiteResults {
        suite: suite.name.clone(),
        suite_file: suite.path.display().to_string(),
        description: suite.file.suite.description.clone(),
        profile: profile().into(),
        threads: rayon::current_num_threads(),
        finished_unix: 0,
        scenes: Vec::new(),
        errors: Vec::new(),
        sweep: None,
    };
    for entry in suite.entries() {
        eprintln!("render-suite: {}", entry.name);
        match scene_run::run_entry(&entry, out, budget, suite.file.suite.uniform_max_level) {
            Ok(r) => {
                eprintln!(
                    "  adaptive {} triangles (level {}), uniform {}; reference {:?}",
                    r.adaptive.triangles,
                    r.adaptive.deepest_level,
                    r.uniform.why,
                    r.reference.status
                );
                results.scenes.push(r);
            }
            Err(e) => {
                eprintln!("  error: {e:#}");
                results.errors.push(SceneError {
                    name: entry.name.clone(),
                    error: format!("{e:#}"),
                });
            }
        }
    }
    match sweep::run(&suite) {
        Ok(Some((scene, points))) => results.sweep = Some(SweepResults { scene, points }),
        Ok(None) => {}
        Err(e) => results.errors.push(SceneError {
            name: "sweep".into(),
            error: format!("{e:#}"),
        }),
    }
    results.finished_unix = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    report::write(&results, out)?;
    Ok(results)
}

/// Renders each scene of the suite (or only those named in `only`) and writes its
/// reference image. Returns the files written.
///
/// # Errors
///
/// A bad suite, an unknown name in `only`, a failed render or an unwritable file.
pub fn bless(which: &str, only: &[String]) -> anyhow::Result<Vec<std::path::PathBuf>> {
    let suite = Suite::load(which)?;
    let entries = suite.entries();
    for name in only {
        if !entries.iter().any(|e| &e.name == name) {
            bail!(
                "{}: no scene named '{name}' (the suite has: {})",
                suite.path.display(),
                entries
                    .iter()
                    .map(|e| e.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    let mut written = Vec::new();
    for entry in entries
        .iter()
        .filter(|e| only.is_empty() || only.contains(&e.name))
    {
        let scene = Scene::load(&entry.scene, &entry.overrides)?;
        let (_, film, _) = render(&scene).with_context(|| entry.name.clone())?;
        let img = Rgb8 {
            width: film.width,
            height: film.height,
            data: film.rgb8(Layer::Beauty),
        };
        subtrace::output::write_bytes_atomically(&entry.reference, &img.png_bytes()?)?;
        eprintln!("bless: wrote {}", entry.reference.display());
        written.push(entry.reference.clone());
    }
    Ok(written)
}
