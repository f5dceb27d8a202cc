//! `cargo xtask`: the project's tasks. The render suite (render the scenes of
//! `data/suites/*.toml`, compare each with its reference image and with uniform
//! subdivision, write a report with plots), `bless` (rewrite reference images) and `bench`
//! (criterion benches plus the end-to-end comparison, one table).
//!
//! # The map
//!
//! | module | owns |
//! |---|---|
//! | [`suite`] | the suite file: scenes, overrides, thresholds, the resolution sweep |
//! | [`scene_run`] | one scene: adaptive render, uniform render, reference check |
//! | [`sweep`] | the resolution sweep |
//! | [`image_diff`] | image differences (mean, max, share over 1/255) and difference images |
//! | [`plots`] | the report's plots (plotters, bundled font) |
//! | [`report`] | `results.json`, `report.md`, self-contained `index.html` |
//! | [`render_suite`] | the `render-suite` and `bless` commands |
//! | [`bench`](mod@bench) | the `bench` command |
//! | [`peer`] | the `peer` command: our ray search against Embree on the same rays |
//! | [`cycles`] | the `cycles` command: our renders against Blender's Cycles on the same views |
//! | [`python_env`] | the Python virtual environments `peer` and `cycles` make under `target/` |
//! | [`workspace`] | the workspace and target folders; re-running a task from a release build |
//! | [`heap_peak`] | the counting allocator that measures each render's peak heap |
//!
//! # Example
//!
//! ```text
//! cargo xtask render-suite --suite quick        # target/render-suite/index.html
//! cargo xtask bless --suite quick               # rewrite data/scenes/*.quick.ref.png
//! cargo xtask bench                             # target/bench/report.md
//! cargo xtask peer                              # target/peer/report.md (Embree via Python)
//! cargo xtask cycles                            # target/cycles/report.md (Cycles via bpy)
//! ```

mod bench;
mod cycles;
mod fair;
mod heap_peak;
mod image_diff;
mod peer;
mod plots;
mod python_env;
mod render_suite;
mod report;
mod scene_run;
mod suite;
mod sweep;
mod workspace;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Counts live heap bytes so that each render's peak can be measured in-process.
#[global_allocator]
static ALLOCATOR: heap_peak::Counting = heap_peak::Counting;

/// Project tasks for subtrace.
#[derive(Debug, Parser)]
#[command(name = "xtask", bin_name = "cargo xtask", about, long_about = None)]
struct Cli {
    /// Worker threads (default: all cores).
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Task,
}

#[derive(Debug, Subcommand)]
enum Task {
    /// Render a suite against its reference images and uniform subdivision; write a report.
    ///
    /// Writes index.html (self-contained), report.md, results.json and plots/ into --out.
    /// Exits 0 when every scene matches its reference, 1 if a scene fails to render, has
    /// no reference or differs from it beyond its threshold (the report is written either
    /// way), 2 on a bad suite file or output folder.
    #[command(
        after_help = "Suites: quick (small images, run by CI), full (1920×1080, for people and measurements), or a suite file.\n\
Reference images are NAME.ref.png beside each scene; only `cargo xtask bless` writes them.\n\
Timings from this (dev) build are indicative; `cargo xtask bench` measures from a release build."
    )]
    RenderSuite {
        /// quick, full, or a suite file (.toml).
        #[arg(long, default_value = "quick")]
        suite: String,
        /// The report folder (default: target/render-suite; created; an earlier report in
        /// it is replaced, other files never).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Rewrite a suite's reference images (the only command that writes them).
    ///
    /// Renders each scene and writes NAME.ref.png beside it. Look at the difference
    /// images of a render-suite run first, and say in the commit why the images changed.
    Bless {
        /// quick, full, or a suite file (.toml).
        #[arg(long, default_value = "quick")]
        suite: String,
        /// Only these scenes (names as in the report; repeatable).
        #[arg(long = "only", value_name = "NAME")]
        only: Vec<String>,
    },
    /// Run the criterion benches and the end-to-end comparison; write target/bench/report.md.
    ///
    /// Both run from a release build (a dev build re-runs itself with --release).
    Bench {
        /// The suite for the end-to-end comparison.
        #[arg(long, default_value = "full")]
        suite: String,
        /// Do not run `cargo bench` (report the criterion results already on disk).
        #[arg(long)]
        skip_criterion: bool,
        /// Do not run the suite.
        #[arg(long)]
        skip_suite: bool,
        /// Do not run the comparison with Embree (`cargo xtask peer`).
        #[arg(long)]
        skip_peer: bool,
        /// Do not run the comparison with Cycles (`cargo xtask cycles`).
        #[arg(long)]
        skip_cycles: bool,
    },
    /// Our ray search against Embree 4 on the same triangles and rays; write target/peer/report.md.
    ///
    /// Cases: the bunny uniformly subdivided to levels 3 and 5 at the limit, and the 1080p
    /// adaptive tessellations (paper criterion) of default.toml and bunny.toml; one frame of
    /// 1920×1080 primary rays through the pixel centres. Reports rays/s (one thread and two),
    /// build times, the pixels whose coverage the two tracers disagree on, and the share of
    /// covered pixels where both hit the same triangle. Embree runs from Python (the embreex
    /// package, with numpy, in a virtual environment made under target/peer/venv; it needs
    /// python3 with venv and PyPI). Runs from a release build (a dev build re-runs itself).
    Peer {
        /// Run only these cases: bunny-l3, bunny-l5, default, bunny (all when none given).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
    },
    /// Our adaptive renders against Blender's Cycles with adaptive subdivision, same views;
    /// write target/cycles/report.md.
    ///
    /// Scenes: bunny and bunny-closeup at 1920×1080. Ours: `subtrace render` as shipped;
    /// Cycles: the mesh with a Subdivision Surface modifier, adaptive at 1 px, CPU, one
    /// sample (from the bpy package, Blender 5.0.1, in a virtual environment made under
    /// target/cycles/venv; it needs python3 3.11 with venv and PyPI, and about 1 GB).
    /// Reports time to image and peak resident memory, best of two runs. Runs from a
    /// release build (a dev build re-runs itself).
    Cycles,
}

fn run(cli: Cli) -> anyhow::Result<bool> {
    if let Some(n) = cli.threads {
        anyhow::ensure!(n > 0, "--threads must be at least 1");
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .ok();
    }
    match cli.command {
        Task::RenderSuite { suite, out } => {
            let out = out.unwrap_or_else(|| workspace::target_dir().join("render-suite"));
            let r = render_suite::render_suite(&suite, &out)?;
            let failures = r.failures();
            eprintln!(
                "render-suite: {} scenes; report {}",
                r.scenes.len() + r.errors.len(),
                out.join("index.html").display()
            );
            for f in &failures {
                eprintln!("FAIL {f}");
            }
            Ok(failures.is_empty())
        }
        Task::Bless { suite, only } => {
            let w = render_suite::bless(&suite, &only)?;
            eprintln!("bless: {} reference images written", w.len());
            Ok(true)
        }
        Task::Bench {
            suite,
            skip_criterion,
            skip_suite,
            skip_peer,
            skip_cycles,
        } => {
            let p = bench::run(&suite, skip_criterion, skip_suite, skip_peer, skip_cycles)?;
            eprintln!("bench: {}", p.display());
            Ok(true)
        }
        Task::Cycles => {
            if workspace::rerun_in_release(&["cycles"])? {
                return Ok(true);
            }
            let (p, _) = cycles::run()?;
            print!("{}", std::fs::read_to_string(&p)?);
            eprintln!("cycles: {}", p.display());
            Ok(true)
        }
        Task::Peer { only } => {
            let joined = only.join(",");
            let mut args = vec!["peer"];
            if !only.is_empty() {
                args.extend(["--only", &joined]);
            }
            if workspace::rerun_in_release(&args)? {
                return Ok(true);
            }
            let (p, _) = peer::run(&only)?;
            print!("{}", std::fs::read_to_string(&p)?);
            eprintln!("peer: {}", p.display());
            Ok(true)
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
