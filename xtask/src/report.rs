//! The suite report: `results.json` (everything measured), `report.md` (tables, linked
//! images) and a self-contained `index.html` (images and plots embedded), plus the plots as
//! PNG files in `plots/`.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use base64::Engine as _;
use serde::Serialize;

use crate::image_diff::Difference;
use crate::plots;
use crate::scene_run::{ReferenceStatus, SceneResult};
use crate::sweep::SweepPoint;

/// A scene that could not be rendered.
#[derive(Clone, Debug, Serialize)]
pub struct SceneError {
    /// Its name.
    pub name: String,
    /// What went wrong.
    pub error: String,
}

/// The resolution sweep's results.
#[derive(Clone, Debug, Serialize)]
pub struct SweepResults {
    /// The scene file.
    pub scene: String,
    /// One point per size.
    pub points: Vec<SweepPoint>,
}

/// Everything a suite run measured: `results.json`.
#[derive(Clone, Debug, Serialize)]
pub struct SuiteResults {
    /// The suite's name.
    pub suite: String,
    /// The suite file.
    pub suite_file: String,
    /// Its description.
    pub description: String,
    /// `release` or `dev` (timings from a dev build are not measurements).
    pub profile: String,
    /// Worker threads.
    pub threads: usize,
    /// Seconds since the Unix epoch when the run ended.
    pub finished_unix: u64,
    /// The scenes rendered.
    pub scenes: Vec<SceneResult>,
    /// The scenes that failed to render.
    pub errors: Vec<SceneError>,
    /// The sweep, if the suite has one.
    pub sweep: Option<SweepResults>,
}

impl SuiteResults {
    /// Lines saying what failed: render errors, reference mismatches, missing references.
    pub fn failures(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .errors
            .iter()
            .map(|e| format!("{}: {}", e.name, e.error))
            .collect();
        for s in &self.scenes {
            if s.reference.status != ReferenceStatus::Match {
                out.push(format!(
                    "{}: reference {:?}: {}",
                    s.name,
                    s.reference.status,
                    s.reference.message.as_deref().unwrap_or("")
                ));
            }
        }
        out
    }
}

fn mib(b: Option<u64>) -> String {
    b.map_or("–".into(), |b| {
        format!("{:.0}", b as f64 / f64::from(1u32 << 20))
    })
}

fn diff_cells(d: Option<&Difference>) -> String {
    d.map_or("– | – | –".into(), |d| {
        format!("{:.5} | {:.4} | {:.3} %", d.mean, d.max, d.share * 100.0)
    })
}

/// The plots, by file name.
fn make_plots(r: &SuiteResults) -> anyhow::Result<Vec<(&'static str, &'static str, Vec<u8>)>> {
    let mut p = vec![
        (
            "iterations.png",
            "Triangles per iteration against 4^k·n0",
            plots::iterations(&r.scenes)?,
        ),
        ("phases.png", "Time per phase", plots::phases(&r.scenes)?),
        (
            "memory.png",
            "Peak memory, adaptive against uniform",
            plots::memory(&r.scenes)?,
        ),
    ];
    if let Some(s) = &r.sweep
        && !s.points.is_empty()
    {
        p.push((
            "resolution.png",
            "Triangles and time against image resolution",
            plots::resolution(&s.scene, &s.points)?,
        ));
    }
    Ok(p)
}

fn markdown(r: &SuiteResults, plots: &[(&str, &str, Vec<u8>)]) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# Render suite `{}`\n", r.suite);
    if !r.description.is_empty() {
        let _ = writeln!(m, "{}\n", r.description);
    }
    let _ = writeln!(
        m,
        "Suite file `{}`; {} build, {} threads. {}\n",
        r.suite_file,
        r.profile,
        r.threads,
        if r.profile == "release" {
            "Timings are from a release build."
        } else {
            "Timings are from a dev build: for measurements run `cargo xtask bench` (release)."
        }
    );
    let failures = r.failures();
    if failures.is_empty() {
        let _ = writeln!(
            m,
            "**All {} scenes match their references.**\n",
            r.scenes.len()
        );
    } else {
        let _ = writeln!(m, "**Failures:**\n");
        for f in &failures {
            let _ = writeln!(m, "- {f}");
        }
        m.push('\n');
    }
    let _ = writeln!(m, "## Adaptive renders\n");
    let _ = writeln!(
        m,
        "| scene | size | triangles | deepest level | 4^k·n0 at it | per covered px | refine s | tessellate s | bvh + trace s | total s | peak heap MiB | reference | mean | max | share > 1/255 |"
    );
    let _ = writeln!(
        m,
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|"
    );
    for s in &r.scenes {
        let a = &s.adaptive;
        let uni: u128 = a
            .objects
            .iter()
            .map(|o| o.uniform_triangles_at_deepest)
            .sum();
        let _ = writeln!(
            m,
            "| {} | {}×{} | {} | {} | {} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {:?} | {} |",
            s.name,
            a.width,
            a.height,
            a.triangles,
            a.deepest_level,
            uni,
            a.triangles_per_covered_pixel,
            a.times.refine,
            a.times.tessellate,
            a.times.bvh + a.times.trace,
            a.times.total(),
            mib(Some(s.adaptive_heap_peak_bytes)),
            s.reference.status,
            diff_cells(s.reference.difference.as_ref())
        );
    }
    let _ = writeln!(m, "\n## Adaptive against uniform subdivision\n");
    let _ = writeln!(
        m,
        "| scene | uniform level (why) | uniform triangles | adaptive triangles | uniform total s | adaptive total s | uniform peak heap MiB | adaptive peak heap MiB | mean | max | share > 1/255 |"
    );
    let _ = writeln!(m, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for s in &r.scenes {
        let u = s.uniform.stats.as_ref();
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {:.3} | {} | {} | {} |",
            s.name,
            s.uniform.why,
            u.map_or("–".into(), |u| u.triangles.to_string()),
            s.adaptive.triangles,
            u.map_or("–".into(), |u| format!("{:.3}", u.times.total())),
            s.adaptive.times.total(),
            mib(s.uniform.heap_peak_bytes),
            mib(Some(s.adaptive_heap_peak_bytes)),
            diff_cells(s.uniform.difference.as_ref())
        );
    }
    fair_table(&mut m, r);
    let _ = writeln!(m, "\n## Images\n");
    for s in &r.scenes {
        let _ = write!(
            m,
            "### {}\n\n![adaptive]({}) ![level image]({})",
            s.name, s.images.adaptive, s.images.level
        );
        let uniform = s
            .uniform
            .level
            .map_or("uniform".to_string(), |l| format!("uniform level {l}"));
        for (alt, p) in [
            (uniform.as_str(), &s.images.uniform),
            ("adaptive against uniform", &s.images.uniform_difference),
            (
                "adaptive against the reference",
                &s.images.reference_difference,
            ),
        ] {
            if let Some(p) = p {
                let _ = write!(m, " ![{alt}]({p})");
            }
        }
        m.push_str("\n\n");
    }
    if let Some(sw) = &r.sweep {
        let _ = writeln!(m, "## Resolution sweep: `{}`\n", sw.scene);
        let _ = writeln!(
            m,
            "| size | pixels | triangles | deepest level | refine + tessellate s | bvh + trace s | peak heap MiB |"
        );
        let _ = writeln!(m, "|---|---:|---:|---:|---:|---:|---:|");
        for p in &sw.points {
            let _ = writeln!(
                m,
                "| {}×{} | {} | {} | {} | {:.3} | {:.3} | {} |",
                p.width,
                p.height,
                u64::from(p.width) * u64::from(p.height),
                p.triangles,
                p.deepest_level,
                p.subdivide_seconds,
                p.trace_seconds,
                mib(Some(p.heap_peak_bytes))
            );
        }
        m.push('\n');
    }
    let _ = writeln!(m, "## Plots\n");
    for (file, title, _) in plots {
        let _ = writeln!(m, "![{title}](plots/{file})\n");
    }
    for e in &r.errors {
        let _ = writeln!(m, "Error in {}: {}\n", e.name, e.error);
    }
    m
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn data_uri(bytes: &[u8]) -> String {
    format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    )
}

/// Markdown tables to HTML tables (the only Markdown `report.md` uses besides headings,
/// lists and images, which are handled here too), with images embedded from `out`.
fn html(r: &SuiteResults, md: &str, out: &Path) -> anyhow::Result<String> {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>subtrace render suite {}</title>\n<style>body{{font-family:sans-serif;margin:2em;max-width:1800px}}table{{border-collapse:collapse;font-size:13px;margin:1em 0}}td,th{{border:1px solid #bbb;padding:3px 6px;text-align:right}}td:first-child,th:first-child{{text-align:left}}img{{margin:4px;border:1px solid #ddd;vertical-align:top;max-width:100%}}img.shot{{width:400px;image-rendering:pixelated}}figure{{display:inline-block;margin:4px}}figcaption{{font-size:12px;color:#444}}.fail{{color:#b00}}</style></head><body>\n",
        escape(&r.suite)
    );
    let mut in_table = false;
    for line in md.lines() {
        if line.starts_with('|') {
            let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
            if cells.iter().all(|c| c.chars().all(|ch| "-:".contains(ch))) {
                continue;
            }
            if !in_table {
                h.push_str("<table>\n<tr>");
                for c in &cells {
                    let _ = write!(h, "<th>{}</th>", escape(c));
                }
                h.push_str("</tr>\n");
                in_table = true;
                continue;
            }
            h.push_str("<tr>");
            for c in &cells {
                let class = if c.contains("Mismatch") || c.contains("Missing") {
                    " class=\"fail\""
                } else {
                    ""
                };
                let _ = write!(h, "<td{class}>{}</td>", escape(c));
            }
            h.push_str("</tr>\n");
            continue;
        }
        if in_table {
            h.push_str("</table>\n");
            in_table = false;
        }
        if let Some(t) = line.strip_prefix("### ") {
            let _ = writeln!(h, "<h3>{}</h3>", escape(t));
        } else if let Some(t) = line.strip_prefix("## ") {
            let _ = writeln!(h, "<h2>{}</h2>", escape(t));
        } else if let Some(t) = line.strip_prefix("# ") {
            let _ = writeln!(h, "<h1>{}</h1>", escape(&t.replace('`', "")));
        } else if let Some(t) = line.strip_prefix("- ") {
            let _ = writeln!(h, "<p class=\"fail\">{}</p>", escape(t));
        } else if line.starts_with("![") {
            for img in line.split("![").filter(|s| !s.trim().is_empty()) {
                let (alt, rest) = img.split_once("](").context("image syntax")?;
                let file = rest.trim().trim_end_matches(')');
                let bytes = std::fs::read(out.join(file))
                    .with_context(|| format!("{}: cannot read", out.join(file).display()))?;
                let class = if file.starts_with("plots/") {
                    "plot"
                } else {
                    "shot"
                };
                let _ = writeln!(
                    h,
                    "<figure><img class=\"{class}\" src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
                    data_uri(&bytes),
                    escape(alt),
                    escape(alt)
                );
            }
        } else if !line.trim().is_empty() {
            let text = escape(&line.replace("**", "").replace('`', ""));
            let _ = writeln!(h, "<p>{text}</p>");
        }
    }
    if in_table {
        h.push_str("</table>\n");
    }
    h.push_str("</body></html>\n");
    Ok(h)
}

/// Writes `results.json`, `report.md`, `index.html` and `plots/*.png` into `out`.
///
/// # Errors
///
/// A plot that cannot be drawn or a file that cannot be written.
pub fn write(r: &SuiteResults, out: &Path) -> anyhow::Result<()> {
    let plots = make_plots(r)?;
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).with_context(|| format!("{}", dir.display()))?;
    for (file, _, bytes) in &plots {
        std::fs::write(dir.join(file), bytes)
            .with_context(|| format!("{}: cannot write", dir.join(file).display()))?;
    }
    let md = markdown(r, &plots);
    let json = serde_json::to_string_pretty(r)?;
    for (file, text) in [
        ("results.json", json),
        ("report.md", md.clone()),
        ("index.html", html(r, &md, out)?),
    ] {
        std::fs::write(out.join(file), text)
            .with_context(|| format!("{}: cannot write", out.join(file).display()))?;
    }
    Ok(())
}

/// The fair comparison's table: the cheapest uniform level as close to the converged image
/// as the adaptive image, and the adaptive render's cost over it.
pub fn fair_table(m: &mut String, r: &SuiteResults) {
    let _ = writeln!(m, "\n## Does adaptive pay? (the fair comparison)\n");
    let _ = writeln!(
        m,
        "Each image against the scene's converged image; the cheapest uniform level with no more pixels off by over 1/255 than the adaptive image; the adaptive render's triangles, time to image and peak heap over that level's (below 1: adaptive pays).\n"
    );
    let _ = writeln!(
        m,
        "| scene | converged image | adaptive px > 1/255 | cheapest uniform level as close | its px > 1/255 | triangles ratio | time ratio | heap ratio |"
    );
    let _ = writeln!(m, "|---|---|---:|---|---:|---:|---:|---:|");
    for s in &r.scenes {
        let Some(f) = &s.fair else {
            let _ = writeln!(
                m,
                "| {} | – | – | {} | – | – | – | – |",
                s.name, s.uniform.why
            );
            continue;
        };
        let last = f.trials.last();
        let level = match (f.level, last) {
            (Some(l), _) => l.to_string(),
            (None, Some(t)) => format!("none fits the budget (closest: level {})", t.level),
            (None, None) => "none".into(),
        };
        let ratio = |x: Option<f64>| x.map_or("–".to_string(), |x| format!("{x:.2}"));
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            s.name,
            f.converged,
            f.adaptive.pixels_over,
            level,
            last.map_or("–".into(), |t| t.difference.pixels_over.to_string()),
            ratio(f.ratios.map(|r| r.triangles)),
            ratio(f.ratios.map(|r| r.time)),
            ratio(f.ratios.map(|r| r.heap)),
        );
    }
}
