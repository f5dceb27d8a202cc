//! `cargo xtask peer`: our ray search against Embree 4 on the same triangles and the same
//! rays. For each case it writes a tessellation and one frame's primary rays (pinhole,
//! 1920×1080, pixel centres) under `target/peer/`, times our BVH build and our closest-hit
//! search (one thread and two), runs Embree through the `embreex` package in a Python
//! virtual environment it makes under `target/peer/venv` (numpy and embreex from PyPI), its
//! one-thread traces taking turns with ours so that both see the same load, and
//! reports the ratios, the pixels whose coverage the two disagree on, and the share of
//! covered pixels where both hit the same triangle.

use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::{Context, bail};
use glam::Vec3;
use rayon::prelude::*;
use subtrace::job;
use subtrace::progress::Progress;
use subtrace::scene::Scene;
use subtrace::stats::PhaseTimes;
use subtrace_render::{Bvh, Camera};
use subtrace_subdiv::{Creases, Tessellation, refine_uniform};

use crate::workspace::{target_dir, workspace_root};

/// The embreex release measured here.
const EMBREEX: &str = "embreex==4.4.0.post1";
/// Timed runs per figure; the best is kept (shared machines are noisy).
const REPEATS: usize = 3;
/// Our one-thread trace and Embree's, alternated this many times; the best of each is kept.
const ALTERNATIONS: usize = 5;
const WIDTH: u32 = 1920;
const HEIGHT: u32 = 1080;

/// One case's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct PeerResult {
    /// The case.
    pub name: String,
    /// Triangles.
    pub triangles: usize,
    /// Rays traced.
    pub rays: usize,
    /// Our build, best of [`REPEATS`], seconds.
    pub ours_build: f64,
    /// Our trace of every ray on one thread, seconds.
    pub ours_trace_1: f64,
    /// The same on two threads.
    pub ours_trace_2: f64,
    /// Embree's build and commit, seconds.
    pub embree_build: f64,
    /// Embree's trace of every ray (one thread, `rtcIntersect1` per ray), seconds.
    pub embree_trace: f64,
    /// Rays one tracer hits and the other misses.
    pub coverage_disagreement: usize,
    /// Of the rays both hit, the share hitting the same triangle.
    pub same_triangle: f64,
}

/// The triangles of a case, in world coordinates.
struct Case {
    name: String,
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    camera: Camera,
}

fn scene(name: &str, extra: &[&str]) -> anyhow::Result<Scene> {
    let mut sets = vec![
        format!("output.width={WIDTH}"),
        format!("output.height={HEIGHT}"),
    ];
    sets.extend(extra.iter().map(|s| s.to_string()));
    Scene::load(
        &workspace_root()
            .join("data/scenes")
            .join(format!("{name}.toml")),
        &sets,
    )
}

/// Every object of `scene` subdivided as the scene asks (adaptive: the paper's criterion
/// unless the scene says otherwise), merged.
fn tessellate(name: &str, scene: &Scene) -> anyhow::Result<Case> {
    let s = job::subdivide_scene(scene, &Progress::hidden()).map_err(|e| e.error)?;
    let (mut positions, mut triangles) = (Vec::new(), Vec::new());
    for t in &s.tessellations {
        append(&mut positions, &mut triangles, t);
    }
    Ok(Case {
        name: name.to_string(),
        positions,
        triangles,
        camera: s.camera,
    })
}

fn append(positions: &mut Vec<Vec3>, triangles: &mut Vec<[u32; 3]>, t: &Tessellation) {
    let base = positions.len() as u32;
    positions.extend(t.positions.iter().map(|p| p.as_vec3()));
    triangles.extend(t.triangles.iter().map(|tri| tri.map(|k| k + base)));
}

/// The bunny of `bunny.toml` uniformly subdivided to `levels`, at the limit.
fn uniform_bunny(levels: usize) -> anyhow::Result<Case> {
    let s = scene("bunny", &[])?;
    let camera = job::camera_of(&s).map_err(|e| e.error)?;
    let mut times = PhaseTimes::default();
    let meshes = job::load(&s, &mut times).map_err(|e| e.error)?;
    let u = refine_uniform(
        &meshes[0],
        s.config.subdivision.scheme,
        levels,
        &Creases::none(),
    );
    let (mut positions, mut triangles) = (Vec::new(), Vec::new());
    append(&mut positions, &mut triangles, &u.tessellation());
    Ok(Case {
        name: format!("bunny, uniform Loop L{levels} at the limit"),
        positions,
        triangles,
        camera,
    })
}

/// The cases the issue names, by key: the bunny at L3 and L5 (`bunny-l3`, `bunny-l5`), and
/// the 1080p adaptive tessellations of `default.toml` and `bunny.toml` with the paper's
/// criterion (`default`, `bunny`).
pub const CASES: [&str; 4] = ["bunny-l3", "bunny-l5", "default", "bunny"];

/// The case `key` (one of [`CASES`]).
fn case(key: &str) -> anyhow::Result<Case> {
    let paper = ["subdivision.criterion=paper", "subdivision.mode=adaptive"];
    match key {
        "bunny-l3" => uniform_bunny(3),
        "bunny-l5" => uniform_bunny(5),
        "default" | "bunny" => tessellate(
            &format!("{key}.toml, adaptive (paper) at 1080p"),
            &scene(key, &paper)?,
        ),
        _ => unreachable!("peer::run checks the keys against CASES"),
    }
}

fn write_f32(path: &Path, rows: impl Iterator<Item = [f32; 3]>) -> anyhow::Result<()> {
    let bytes: Vec<u8> = rows.flatten().flat_map(f32::to_le_bytes).collect();
    std::fs::write(path, bytes).with_context(|| format!("{}: cannot write", path.display()))
}

fn best(mut f: impl FnMut()) -> f64 {
    (0..REPEATS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

#[derive(serde::Deserialize)]
struct EmbreeBuild {
    build_s: f64,
}

#[derive(serde::Deserialize)]
struct EmbreeTrace {
    trace_s: f64,
}

fn measure(case: &Case, dir: &Path, py: &Path) -> anyhow::Result<PeerResult> {
    let stem = case
        .name
        .split([',', '.'])
        .next()
        .unwrap_or("case")
        .to_string()
        + &format!("-{}", case.triangles.len());
    let base = dir.join(&stem);
    let file = |ext: &str| PathBuf::from(format!("{}.{ext}.bin", base.display()));
    let rays = case.camera.pixel_centre_rays();
    write_f32(
        &file("vertices"),
        case.positions.iter().map(|p| p.to_array()),
    )?;
    let faces: Vec<u8> = case
        .triangles
        .iter()
        .flatten()
        .flat_map(|&k| (k as i32).to_le_bytes())
        .collect();
    std::fs::write(file("faces"), faces)?;
    write_f32(&file("origins"), rays.iter().map(|r| r.0.to_array()))?;
    write_f32(&file("directions"), rays.iter().map(|r| r.1.to_array()))?;

    let mut bvh = None;
    let ours_build = best(|| bvh = Some(Bvh::new(&case.positions, &case.triangles)));
    let bvh = bvh.expect("built");
    let trace_once = |pool: &rayon::ThreadPool| -> (f64, Vec<i32>) {
        let t = Instant::now();
        let hits = pool.install(|| {
            rays.par_iter()
                .with_min_len(4096)
                .map(|&(o, d)| {
                    bvh.closest_hit(o, d, 0.0, f32::INFINITY)
                        .map_or(-1, |h| h.triangle as i32)
                })
                .collect()
        });
        (t.elapsed().as_secs_f64(), hits)
    };
    let pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool")
    };

    // Embree builds its scene, then traces on request, each of its traces right after one
    // of ours: the load of a shared machine drifts, and alternating keeps it alike for both.
    let mut embree = Command::new(py)
        .arg(workspace_root().join("xtask/assets/peer_embree.py"))
        .arg(dir)
        .arg(&stem)
        .arg(REPEATS.to_string())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .context("cannot run the Embree script")?;
    let mut ask = embree.stdin.take().expect("piped");
    let mut answers = BufReader::new(embree.stdout.take().expect("piped")).lines();
    let mut answer = |what: &str| -> anyhow::Result<String> {
        answers
            .next()
            .transpose()?
            .with_context(|| format!("the Embree script gave no {what}"))
    };
    let one = pool(1);
    let mut ours = Vec::new();
    let talk = (|| -> anyhow::Result<(f64, f64, f64)> {
        let build: EmbreeBuild =
            serde_json::from_str(&answer("build time")?).context("Embree's build time")?;
        let (mut ours_1, mut theirs) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..ALTERNATIONS {
            let (t, hits) = trace_once(&one);
            ours_1 = ours_1.min(t);
            ours = hits;
            writeln!(ask, "trace")?;
            ask.flush()?;
            let t: EmbreeTrace =
                serde_json::from_str(&answer("trace time")?).context("Embree's trace time")?;
            theirs = theirs.min(t.trace_s);
        }
        Ok((build.build_s, ours_1, theirs))
    })();
    // End of input: the script writes its hits and exits.
    drop(ask);
    let out = embree.wait_with_output()?;
    let (embree_build, ours_trace_1, embree_trace) = match talk {
        Ok(times) if out.status.success() => times,
        talk => bail!(
            "the Embree script failed{}: {}",
            talk.err().map_or(String::new(), |e| format!(" ({e:#})")),
            String::from_utf8_lossy(&out.stderr)
        ),
    };
    let two = pool(2);
    let ours_trace_2 = best(|| {
        trace_once(&two);
    });
    let theirs: Vec<i32> = std::fs::read(file("embree-hits"))?
        .chunks_exact(4)
        .map(|b| i32::from_le_bytes(b.try_into().expect("four bytes")))
        .collect();
    if theirs.len() != ours.len() {
        bail!("Embree answered {} rays of {}", theirs.len(), ours.len());
    }
    let disagree = ours
        .iter()
        .zip(&theirs)
        .filter(|(a, b)| (**a < 0) != (**b < 0))
        .count();
    let both: Vec<(i32, i32)> = ours
        .iter()
        .zip(&theirs)
        .filter(|(a, b)| **a >= 0 && **b >= 0)
        .map(|(a, b)| (*a, *b))
        .collect();
    let same = both.iter().filter(|(a, b)| a == b).count();
    for ext in ["vertices", "faces", "origins", "directions", "embree-hits"] {
        std::fs::remove_file(file(ext)).ok();
    }
    Ok(PeerResult {
        name: case.name.clone(),
        triangles: case.triangles.len(),
        rays: rays.len(),
        ours_build,
        ours_trace_1,
        ours_trace_2,
        embree_build,
        embree_trace,
        coverage_disagreement: disagree,
        same_triangle: if both.is_empty() {
            1.0
        } else {
            same as f64 / both.len() as f64
        },
    })
}

/// The table of `results`.
pub fn markdown(results: &[PeerResult]) -> String {
    let mut s = String::from(
        "| case | triangles | ours Mrays/s (1 thread) | ours, 2 threads (scaling) | Embree Mrays/s (1 thread) | ours / Embree | ours build | Embree build + commit | Embree / ours build time | coverage disagreement | same triangle |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in results {
        let mrays = |t: f64| r.rays as f64 / t / 1e6;
        let _ = writeln!(
            s,
            "| {} | {:.2} M | {:.2} | {:.2} ({:.2}×) | {:.2} | **{:.2}** | {:.2} s | {:.2} s | **{:.2}** | {} px | {:.4} % |",
            r.name,
            r.triangles as f64 / 1e6,
            mrays(r.ours_trace_1),
            mrays(r.ours_trace_2),
            r.ours_trace_1 / r.ours_trace_2,
            mrays(r.embree_trace),
            r.embree_trace / r.ours_trace_1,
            r.ours_build,
            r.embree_build,
            r.embree_build / r.ours_build,
            r.coverage_disagreement,
            100.0 * r.same_triangle
        );
    }
    s.push_str(&format!(
        "\nSame triangles and the same {WIDTH}×{HEIGHT} primary rays (pixel centres) for both; our one-thread trace and Embree's alternated {ALTERNATIONS} times (a shared machine's load drifts), builds and two-thread traces {REPEATS} times; the best of each. Ours: `subtrace_render::Bvh::new` and `closest_hit`; Embree: {EMBREEX} (`scene.run`, one `rtcIntersect1` per ray, one thread; its build and commit use its own threads). Ratios above 1 favour us.\n"
    ));
    s
}

/// Runs `cargo xtask peer`: measures every case and writes `target/peer/report.md`.
///
/// # Errors
///
/// An unknown case, no Python, a failed install, a failed Embree run, or a scene that does
/// not load.
pub fn run(only: &[String]) -> anyhow::Result<(PathBuf, Vec<PeerResult>)> {
    for key in only {
        if !CASES.contains(&key.as_str()) {
            bail!("no peer case {key:?}; the cases are {}", CASES.join(", "));
        }
    }
    let dir = target_dir().join("peer");
    std::fs::create_dir_all(&dir)?;
    let py = crate::python_env::python(&dir, "import numpy, embreex", &["numpy", EMBREEX], "peer")?;
    let mut results = Vec::new();
    for key in CASES
        .iter()
        .filter(|k| only.is_empty() || only.iter().any(|o| o == *k))
    {
        let case = case(key)?;
        eprintln!("peer: {} ({} triangles)", case.name, case.triangles.len());
        results.push(measure(&case, &dir, &py)?);
    }
    let path = dir.join("report.md");
    std::fs::write(&path, markdown(&results))?;
    Ok((path, results))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_gives_rates_and_ratios() {
        let r = PeerResult {
            name: "case".into(),
            triangles: 2_000_000,
            rays: 2_000_000,
            ours_build: 1.0,
            ours_trace_1: 0.5,
            ours_trace_2: 0.25,
            embree_build: 2.0,
            embree_trace: 0.25,
            coverage_disagreement: 3,
            same_triangle: 0.5,
        };
        let md = markdown(&[r]);
        assert!(
            md.contains("| case | 2.00 M | 4.00 | 8.00 (2.00×) | 8.00 | **0.50** | 1.00 s | 2.00 s | **2.00** | 3 px | 50.0000 % |"),
            "{md}"
        );
    }
}
