//! One scene of a suite: the adaptive render and its level image, the uniform render it is
//! compared with (and the fair comparison, `crate::fair`), and the comparison with the
//! stored reference image.

use std::path::Path;

use anyhow::Context;
use serde::Serialize;
use subtrace::job;
use subtrace::memory::uniform_render_estimate_bytes;
use subtrace::scene::Scene;
use subtrace::stats::{self, RenderStats};
use subtrace_render::{Film, Layer};

use crate::fair::{DeepestUniform, FairComparison, compare_fairly};
use crate::image_diff::{Difference, Rgb8, compare, difference_image};
use crate::suite::{Entry, Threshold};

/// The uniform comparison of a scene.
#[derive(Clone, Debug, Serialize)]
pub struct UniformOutcome {
    /// The level rendered, if any.
    pub level: Option<u32>,
    /// Why this level (or why none).
    pub why: String,
    /// Its statistics.
    pub stats: Option<RenderStats>,
    /// Its peak heap in bytes.
    pub heap_peak_bytes: Option<u64>,
    /// Adaptive against uniform.
    pub difference: Option<Difference>,
}

/// What the reference check found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ReferenceStatus {
    /// Within the threshold.
    Match,
    /// Over the threshold (or of another size).
    Mismatch,
    /// No reference image: `cargo xtask bless` makes one.
    Missing,
}

/// The reference check of a scene.
#[derive(Clone, Debug, Serialize)]
pub struct ReferenceOutcome {
    /// The reference image.
    pub path: String,
    /// The verdict.
    pub status: ReferenceStatus,
    /// Adaptive image against the reference.
    pub difference: Option<Difference>,
    /// What was allowed.
    pub threshold: Threshold,
    /// Details of a mismatch.
    pub message: Option<String>,
}

/// Image files of a scene, relative to the output folder.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Images {
    /// The adaptive beauty image.
    pub adaptive: String,
    /// Its level image.
    pub level: String,
    /// The uniform beauty image.
    pub uniform: Option<String>,
    /// Adaptive against uniform.
    pub uniform_difference: Option<String>,
    /// Adaptive against the reference.
    pub reference_difference: Option<String>,
}

/// Everything about one scene of a suite run.
#[derive(Clone, Debug, Serialize)]
pub struct SceneResult {
    /// Report name.
    pub name: String,
    /// The scene file.
    pub scene: String,
    /// The adaptive render's statistics.
    pub adaptive: RenderStats,
    /// Its peak heap in bytes (see [`render`]).
    pub adaptive_heap_peak_bytes: u64,
    /// The uniform comparison.
    pub uniform: UniformOutcome,
    /// The fair comparison (with a uniform comparison).
    pub fair: Option<FairComparison>,
    /// The reference check.
    pub reference: ReferenceOutcome,
    /// The images written.
    pub images: Images,
}

/// Renders a scene once and returns its statistics, its film and its peak heap: the most
/// bytes it had allocated at once, above what was live before it (the statistics' resident
/// peak is reset first too, but the C allocator keeps freed memory mapped, so that figure
/// can include an earlier render's).
///
/// # Errors
///
/// A bad scene or a failed render.
pub fn render(scene: &Scene) -> anyhow::Result<(RenderStats, Film, u64)> {
    stats::reset_peak_memory();
    let mark = crate::heap_peak::mark();
    let r = job::run(scene, false).map_err(|e| e.error)?;
    Ok((r.stats, r.film, mark.peak_above()))
}

/// The 8-bit image of one of `film`'s layers.
pub fn rgb8(film: &Film, layer: Layer) -> Rgb8 {
    Rgb8 {
        width: film.width,
        height: film.height,
        data: film.rgb8(layer),
    }
}

/// `scene` rendered by uniform subdivision to `level`.
pub fn uniform_scene(scene: &Scene, level: u32) -> Scene {
    let mut s = scene.clone();
    s.config.subdivision.mode = subtrace::scene::Mode::Uniform;
    s.config.subdivision.levels = toml::Spanned::new(0..0, level);
    s
}

/// The uniform level to compare with: the deepest adaptive level, or the deepest whose
/// render estimate (`subtrace::memory::uniform_render_estimate_bytes`) fits `budget` (and
/// `cap`), with the reason.
pub fn uniform_level(
    adaptive: &RenderStats,
    budget: u64,
    cap: Option<u32>,
) -> (Option<u32>, String) {
    let base: usize = adaptive
        .objects
        .iter()
        .filter(|o| o.stop.is_some())
        .map(|o| o.base_triangles)
        .sum();
    if base == 0 {
        return (None, "no object is subdivided".into());
    }
    let target = u32::from(adaptive.deepest_level);
    let mut fit = None;
    for l in 0..=target.min(cap.unwrap_or(u32::MAX)) {
        if uniform_render_estimate_bytes(base, l) <= budget {
            fit = Some(l);
        }
    }
    let mib = budget >> 20;
    match fit {
        Some(l) if l == target => (
            Some(l),
            format!("level {l}: the deepest level the adaptive run reached"),
        ),
        Some(l)
            if cap.is_some_and(|c| {
                l == c && uniform_render_estimate_bytes(base, l + 1) <= budget
            }) =>
        {
            (
                Some(l),
                format!(
                    "level {l}: the suite's uniform_max_level (the adaptive run reached level {target})"
                ),
            )
        }
        Some(l) => (
            Some(l),
            format!(
                "level {l}: the deepest that fits the {mib} MiB budget (the adaptive run reached level {target}, which would need about {} MiB)",
                uniform_render_estimate_bytes(base, target) >> 20
            ),
        ),
        None => (None, format!("not even level 0 fits the {mib} MiB budget")),
    }
}

/// Runs one entry, writing its images into `out`.
///
/// # Errors
///
/// A bad scene, a failed render or an unwritable image.
pub fn run_entry(
    entry: &Entry,
    out: &Path,
    uniform_budget: u64,
    uniform_cap: Option<u32>,
) -> anyhow::Result<SceneResult> {
    let scene = Scene::load(&entry.scene, &entry.overrides)?;
    let (mut adaptive, film, adaptive_heap) = render(&scene).with_context(|| entry.name.clone())?;
    let t = std::time::Instant::now();
    let beauty = rgb8(&film, Layer::Beauty);
    let write = |suffix: &str, img: &Rgb8| -> anyhow::Result<String> {
        let file = format!("{}.{suffix}.png", entry.name);
        std::fs::write(out.join(&file), img.png_bytes()?)
            .with_context(|| format!("{}: cannot write", out.join(&file).display()))?;
        Ok(file)
    };
    let mut images = Images {
        adaptive: write("adaptive", &beauty)?,
        level: write("level", &rgb8(&film, Layer::Level))?,
        ..Images::default()
    };
    adaptive.times.write = t.elapsed().as_secs_f64();
    drop(film);

    let (level, why) = if entry.skip_uniform {
        (None, "skipped by the suite (skip_uniform)".to_string())
    } else {
        uniform_level(&adaptive, uniform_budget, uniform_cap)
    };
    let mut uniform = UniformOutcome {
        level,
        why,
        stats: None,
        heap_peak_bytes: None,
        difference: None,
    };
    let mut fair = None;
    if let Some(l) = level {
        let (stats, ufilm, heap) = render(&uniform_scene(&scene, l))
            .with_context(|| format!("{} (uniform)", entry.name))?;
        uniform.heap_peak_bytes = Some(heap);
        let u = rgb8(&ufilm, Layer::Beauty);
        drop(ufilm);
        uniform.difference = Some(compare(&beauty, &u)?);
        images.uniform = Some(write("uniform", &u)?);
        images.uniform_difference = Some(write("diff-uniform", &difference_image(&beauty, &u))?);
        let deepest = DeepestUniform {
            level: l,
            image: &u,
            stats: &stats,
            heap,
            why: &uniform.why,
        };
        fair = Some(compare_fairly(
            entry,
            &scene,
            &beauty,
            &adaptive,
            adaptive_heap,
            &deepest,
        )?);
        uniform.stats = Some(stats);
    }

    let mut reference = ReferenceOutcome {
        path: entry.reference.display().to_string(),
        status: ReferenceStatus::Missing,
        difference: None,
        threshold: entry.threshold.clone(),
        message: None,
    };
    if entry.reference.is_file() {
        let r = Rgb8::read_png(&entry.reference)?;
        match compare(&beauty, &r) {
            Ok(d) => {
                let ok = d.share <= entry.threshold.share && d.mean <= entry.threshold.mean;
                reference.status = if ok {
                    ReferenceStatus::Match
                } else {
                    ReferenceStatus::Mismatch
                };
                if !ok {
                    reference.message = Some(format!(
                        "{:.4} % of pixels differ by more than 1/255 (allowed {:.4} %), mean difference {:.6} (allowed {:.6})",
                        d.share * 100.0,
                        entry.threshold.share * 100.0,
                        d.mean,
                        entry.threshold.mean
                    ));
                }
                reference.difference = Some(d);
                images.reference_difference =
                    Some(write("diff-reference", &difference_image(&beauty, &r))?);
            }
            Err(e) => {
                reference.status = ReferenceStatus::Mismatch;
                reference.message = Some(e.to_string());
            }
        }
    } else {
        reference.message = Some(format!(
            "no reference image {}: run `cargo xtask bless` to make it",
            entry.reference.display()
        ));
    }
    Ok(SceneResult {
        name: entry.name.clone(),
        scene: entry.scene.display().to_string(),
        adaptive,
        adaptive_heap_peak_bytes: adaptive_heap,
        uniform,
        fair,
        reference,
        images,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use subtrace::stats::{ObjectStats, PhaseTimes};

    fn stats(base: usize, deepest: u8) -> RenderStats {
        RenderStats {
            scene: String::new(),
            mode: "adaptive".into(),
            scheme: "loop".into(),
            width: 1,
            height: 1,
            objects: vec![ObjectStats {
                mesh: String::new(),
                base_triangles: base,
                iterations: Vec::new(),
                stop: Some("Converged".into()),
                triangles: 0,
                deepest_level: deepest,
                uniform_triangles_at_deepest: 0,
                hierarchy_bytes: 0,
                predicate_seconds: 0.0,
                split_seconds: 0.0,
            }],
            triangles: 0,
            deepest_level: deepest,
            covered_pixels: 0,
            triangles_per_covered_pixel: 0.0,
            times: PhaseTimes::default(),
            bvh_tree: "frame".into(),
            visibility: None,
            peak_memory_bytes: None,
            memory_budget_bytes: 0,
        }
    }

    #[test]
    fn the_uniform_level_is_the_adaptive_one_when_it_fits() {
        let (l, why) = uniform_level(&stats(100, 3), 1 << 30, None);
        assert_eq!(l, Some(3));
        assert!(
            why.contains("deepest level the adaptive run reached"),
            "{why}"
        );
    }

    #[test]
    fn the_budget_caps_the_uniform_level_and_says_so() {
        // 1000 triangles at level 5: 1000 · 1024 · 280 B ≈ 273 MiB; level 4 ≈ 68 MiB.
        let (l, why) = uniform_level(&stats(1000, 5), 200 << 20, None);
        assert_eq!(l, Some(4));
        assert!(why.contains("fits the 200 MiB budget"), "{why}");
        let (l, why) = uniform_level(&stats(1000, 5), 1 << 30, Some(2));
        assert_eq!(l, Some(2));
        assert!(why.contains("uniform_max_level"), "{why}");
        let (l, _) = uniform_level(&stats(1 << 20, 1), 1, None);
        assert_eq!(l, None);
        let mut plain = stats(10, 0);
        plain.objects[0].stop = None;
        assert_eq!(uniform_level(&plain, 1 << 30, None).0, None);
    }
}
