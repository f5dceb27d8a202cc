//! What a render job reports: seconds per phase, figures per object, and the whole render's
//! statistics (`--stats` JSON, the one-line summary), with the process's peak memory.

use serde::{Deserialize, Serialize};
use subtrace_subdiv::IterationStats;

/// Seconds spent in each phase (the `times` of `--stats`, which reads back into it).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// Reading mesh files.
    pub load: f64,
    /// Building half-edge meshes.
    pub half_edge_build: f64,
    /// Refinement (adaptive passes, or uniform subdivision).
    pub refine: f64,
    /// Tessellation.
    pub tessellate: f64,
    /// Building the BVH.
    pub bvh: f64,
    /// Tracing.
    pub trace: f64,
    /// Writing images (filled by the caller).
    pub write: f64,
}

impl PhaseTimes {
    /// The phases' short names, in the order of [`PhaseTimes::seconds`].
    pub const NAMES: [&'static str; 7] = [
        "load",
        "build",
        "refine",
        "tessellate",
        "bvh",
        "trace",
        "write",
    ];

    /// Seconds per phase, in the order of [`PhaseTimes::NAMES`].
    pub fn seconds(&self) -> [f64; 7] {
        [
            self.load,
            self.half_edge_build,
            self.refine,
            self.tessellate,
            self.bvh,
            self.trace,
            self.write,
        ]
    }

    /// All phases.
    pub fn total(&self) -> f64 {
        self.seconds().iter().sum()
    }

    /// The phases that make the image from a built mesh: refine, tessellate, BVH, trace.
    pub fn render(&self) -> f64 {
        self.refine + self.tessellate + self.bvh + self.trace
    }
}

/// Per object.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectStats {
    /// The mesh file.
    pub mesh: String,
    /// Base triangles.
    pub base_triangles: usize,
    /// The refiner's passes (adaptive).
    pub iterations: Vec<IterationStats>,
    /// Why adaptive refinement stopped.
    pub stop: Option<String>,
    /// Output triangles.
    pub triangles: usize,
    /// Deepest level.
    pub deepest_level: u8,
    /// `4^k · n0` at that level.
    pub uniform_triangles_at_deepest: u128,
    /// Bytes of the hierarchy (adaptive).
    pub hierarchy_bytes: usize,
    /// Seconds of refinement spent evaluating the predicate `P` (adaptive; within the
    /// render's `refine` time, with the visibility trace's setup counted apart).
    pub predicate_seconds: f64,
    /// Seconds of refinement spent splitting (adaptive: `Q` and the closure, with the new
    /// vertices' limits).
    pub split_seconds: f64,
}

/// What visibility culling did in an adaptive render (`docs/algorithm.md`, "Visibility").
#[derive(Clone, Debug, Default, Serialize)]
pub struct VisibilityStats {
    /// Passes every adaptive object ran before the frame was traced against them.
    pub after_passes: usize,
    /// Leaves of the objects still refining then.
    pub leaves: usize,
    /// Whether the frame was traced: not when those leaves outnumber a fifth of the
    /// frame's rays (most of the refinement is then done, and the trace would cost more
    /// than it saves).
    pub traced: bool,
    /// Pixels whose occlusion bound refinement asked for.
    pub pixels_bounded: usize,
    /// Of those, pixels with a finite bound.
    pub pixels_finite: usize,
    /// Seconds spent making the trace's structures (counted in `refine`).
    pub seconds: f64,
}

/// What `--stats` writes.
#[derive(Clone, Debug, Serialize)]
pub struct RenderStats {
    /// The scene file.
    pub scene: String,
    /// `adaptive` or `uniform`.
    pub mode: String,
    /// `loop` or `butterfly`.
    pub scheme: String,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// Per object.
    pub objects: Vec<ObjectStats>,
    /// Output triangles of all objects.
    pub triangles: usize,
    /// The deepest level of any object.
    pub deepest_level: u8,
    /// Pixels whose first sample hits a surface.
    pub covered_pixels: usize,
    /// Triangles per covered pixel.
    pub triangles_per_covered_pixel: f64,
    /// Seconds per phase.
    pub times: PhaseTimes,
    /// The BVH the frame was traced through: `quick` where the frame has fewer than two
    /// rays a triangle (built in 70–85 % of the time), else `frame`.
    pub bvh_tree: String,
    /// Visibility culling, where the render culls what lies behind the first surface.
    pub visibility: Option<VisibilityStats>,
    /// Peak resident memory of the process in bytes (Linux `VmHWM`), if known.
    pub peak_memory_bytes: Option<u64>,
    /// The memory budget the render was planned within, in bytes.
    pub memory_budget_bytes: u64,
}

impl RenderStats {
    /// The one-line summary printed after every render.
    pub fn summary(&self) -> String {
        let t = &self.times;
        format!(
            "{}: {} {} {}×{}: {} triangles (deepest level {}), {:.2} per covered pixel; load {:.2} s, build {:.2} s, refine {:.2} s, tessellate {:.2} s, bvh {:.2} s, trace {:.2} s, write {:.2} s; peak {:.0} MB (budget {:.0} MB)",
            self.scene,
            self.mode,
            self.scheme,
            self.width,
            self.height,
            self.triangles,
            self.deepest_level,
            self.triangles_per_covered_pixel,
            t.load,
            t.half_edge_build,
            t.refine,
            t.tessellate,
            t.bvh,
            t.trace,
            t.write,
            self.peak_memory_bytes.unwrap_or(0) as f64 / 1e6,
            self.memory_budget_bytes as f64 / 1e6
        )
    }
}

/// The peak resident set of this process, from `/proc/self/status`.
pub fn peak_memory_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace()
        .nth(1)?
        .parse::<u64>()
        .ok()
        .map(|kb| kb * 1024)
}

/// Resets the peak resident set ([`peak_memory_bytes`]) to the current one, so that the
/// next job's peak is its own when several run in one process (Linux: writing `5` to
/// `/proc/self/clear_refs`). Returns whether the kernel accepted it.
pub fn reset_peak_memory() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_sums_count_each_phase_once() {
        let t = PhaseTimes {
            load: 1.0,
            half_edge_build: 2.0,
            refine: 4.0,
            tessellate: 8.0,
            bvh: 16.0,
            trace: 32.0,
            write: 64.0,
        };
        assert_eq!(t.seconds(), [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0]);
        assert_eq!(t.total(), 127.0);
        assert_eq!(t.render(), 60.0);
        assert_eq!(PhaseTimes::NAMES[1], "build");
    }
}
