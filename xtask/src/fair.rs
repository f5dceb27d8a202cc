//! The fair comparison of a scene (`docs/render-suite.md`, "Does adaptive pay?"): the
//! cheapest uniform level whose image is as close to the scene's converged image as the
//! adaptive image is, and what the adaptive render costs against that level.

use anyhow::Context;
use serde::Serialize;
use subtrace::scene::Scene;
use subtrace::stats::RenderStats;
use subtrace_render::Layer;

use crate::image_diff::{Difference, Rgb8, compare};
use crate::scene_run::{render, rgb8, uniform_scene};
use crate::suite::Entry;

/// One uniform level rendered for the comparison.
#[derive(Clone, Debug, Serialize)]
pub struct LevelTrial {
    /// The level.
    pub level: u32,
    /// Its triangles.
    pub triangles: usize,
    /// Its time to image (the sum of the phases), seconds.
    pub total_s: f64,
    /// Its peak heap, bytes.
    pub heap_peak_bytes: u64,
    /// Its image against the converged one.
    pub difference: Difference,
}

/// The adaptive render's cost over a uniform level's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Ratios {
    /// The uniform level.
    pub against: u32,
    /// Adaptive triangles over uniform triangles.
    pub triangles: f64,
    /// Adaptive time to image over uniform time to image.
    pub time: f64,
    /// Adaptive peak heap over uniform peak heap.
    pub heap: f64,
}

/// The fair comparison of one scene.
#[derive(Clone, Debug, Serialize)]
pub struct FairComparison {
    /// How the converged image was made.
    pub converged: String,
    /// The adaptive image against the converged one.
    pub adaptive: Difference,
    /// The uniform levels tried, coarsest first, up to the first that is as close.
    pub trials: Vec<LevelTrial>,
    /// The cheapest uniform level as close as the adaptive image, if one fits the budget.
    pub level: Option<u32>,
    /// The adaptive render against that level (or, when none is as close, against the
    /// closest level tried: the adaptive image is then better than every level that fits).
    pub ratios: Option<Ratios>,
}

/// Whether a uniform image with difference `uniform` from the converged image is as close
/// to it as the adaptive image, whose difference is `adaptive`: no more pixels over 1/255.
pub fn as_close(uniform: &Difference, adaptive: &Difference) -> bool {
    uniform.pixels_over <= adaptive.pixels_over
}

/// The adaptive render's cost over `trial`'s.
pub fn ratios(adaptive: &RenderStats, adaptive_heap: u64, trial: &LevelTrial) -> Ratios {
    let over = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    Ratios {
        against: trial.level,
        triangles: over(adaptive.triangles as f64, trial.triangles as f64),
        time: over(adaptive.times.total(), trial.total_s),
        heap: over(adaptive_heap as f64, trial.heap_peak_bytes as f64),
    }
}

/// The deepest uniform level the comparison had, its image and its figures.
pub struct DeepestUniform<'a> {
    /// The level.
    pub level: u32,
    /// Its image.
    pub image: &'a Rgb8,
    /// Its statistics.
    pub stats: &'a RenderStats,
    /// Its peak heap.
    pub heap: u64,
    /// Why this level (as the uniform comparison says).
    pub why: &'a str,
}

/// Runs the fair comparison of `entry`: renders the converged image (the entry's
/// `converged` overrides, or else `deepest` itself), then uniform levels from 0 up to
/// `deepest`'s until one is as close to it as `adaptive_image`.
///
/// # Errors
///
/// A bad scene or a failed render.
pub fn compare_fairly(
    entry: &Entry,
    scene: &Scene,
    adaptive_image: &Rgb8,
    adaptive: &RenderStats,
    adaptive_heap: u64,
    deepest: &DeepestUniform,
) -> anyhow::Result<FairComparison> {
    let rendered;
    let (converged, description) = if entry.converged.is_empty() {
        (deepest.image, format!("uniform {}", deepest.why))
    } else {
        let overrides: Vec<String> = entry
            .overrides
            .iter()
            .chain(&entry.converged)
            .cloned()
            .collect();
        let s = Scene::load(&entry.scene, &overrides)?;
        let (stats, film, _) = render(&s).with_context(|| format!("{} (converged)", entry.name))?;
        rendered = rgb8(&film, Layer::Beauty);
        (
            &rendered,
            format!(
                "the scene with --set {}: {} triangles, deepest level {}",
                entry.converged.join(" --set "),
                stats.triangles,
                stats.deepest_level
            ),
        )
    };
    let adaptive_difference = compare(adaptive_image, converged)?;
    let mut out = FairComparison {
        converged: description,
        adaptive: adaptive_difference,
        trials: Vec::new(),
        level: None,
        ratios: None,
    };
    for level in 0..=deepest.level {
        let trial = if level == deepest.level {
            LevelTrial {
                level,
                triangles: deepest.stats.triangles,
                total_s: deepest.stats.times.total(),
                heap_peak_bytes: deepest.heap,
                difference: compare(deepest.image, converged)?,
            }
        } else {
            let (stats, film, heap) = render(&uniform_scene(scene, level))
                .with_context(|| format!("{} (uniform level {level})", entry.name))?;
            LevelTrial {
                level,
                triangles: stats.triangles,
                total_s: stats.times.total(),
                heap_peak_bytes: heap,
                difference: compare(&rgb8(&film, Layer::Beauty), converged)?,
            }
        };
        let close = as_close(&trial.difference, &out.adaptive);
        out.ratios = Some(ratios(adaptive, adaptive_heap, &trial));
        out.trials.push(trial);
        if close {
            out.level = Some(level);
            break;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use subtrace::stats::PhaseTimes;

    fn diff(pixels_over: usize) -> Difference {
        Difference {
            pixels_over,
            share: pixels_over as f64 / 1000.0,
            ..Difference::default()
        }
    }

    #[test]
    fn a_level_is_as_close_with_no_more_pixels_off() {
        assert!(as_close(&diff(3), &diff(3)));
        assert!(as_close(&diff(0), &diff(3)));
        assert!(!as_close(&diff(4), &diff(3)));
    }

    #[test]
    fn ratios_divide_adaptive_by_uniform() {
        let adaptive = RenderStats {
            scene: String::new(),
            mode: "adaptive".into(),
            scheme: "loop".into(),
            width: 1,
            height: 1,
            objects: Vec::new(),
            triangles: 50,
            deepest_level: 0,
            covered_pixels: 0,
            triangles_per_covered_pixel: 0.0,
            times: PhaseTimes {
                refine: 1.0,
                trace: 1.0,
                ..PhaseTimes::default()
            },
            bvh_tree: "frame".into(),
            visibility: None,
            peak_memory_bytes: None,
            memory_budget_bytes: 0,
        };
        let trial = LevelTrial {
            level: 4,
            triangles: 200,
            total_s: 8.0,
            heap_peak_bytes: 400,
            difference: diff(0),
        };
        let r = ratios(&adaptive, 100, &trial);
        assert_eq!(
            r,
            Ratios {
                against: 4,
                triangles: 0.25,
                time: 0.25,
                heap: 0.25
            }
        );
    }
}
