//! The resolution sweep: one scene rendered adaptively at several image sizes, to show how
//! triangles and time grow with the resolution.

use serde::Serialize;
use subtrace::scene::Scene;

use crate::scene_run::render;
use crate::suite::Suite;

/// One size of the sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepPoint {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Output triangles.
    pub triangles: usize,
    /// The deepest level.
    pub deepest_level: u8,
    /// Seconds of refinement and tessellation.
    pub subdivide_seconds: f64,
    /// Seconds of BVH building and tracing.
    pub trace_seconds: f64,
    /// Peak heap in bytes.
    pub heap_peak_bytes: u64,
}

/// Runs the suite's sweep, if it has one.
///
/// # Errors
///
/// A bad scene or a failed render.
pub fn run(suite: &Suite) -> anyhow::Result<Option<(String, Vec<SweepPoint>)>> {
    let Some(sweep) = &suite.file.sweep else {
        return Ok(None);
    };
    let path = suite.resolve(&sweep.scene);
    let mut points = Vec::new();
    for &[w, h] in &sweep.sizes {
        let mut overrides = suite.file.suite.set.clone();
        overrides.push(format!("output.width={w}"));
        overrides.push(format!("output.height={h}"));
        let scene = Scene::load(&path, &overrides)?;
        let (s, _, heap) = render(&scene)?;
        eprintln!("  sweep {w}×{h}: {} triangles", s.triangles);
        points.push(SweepPoint {
            width: w,
            height: h,
            triangles: s.triangles,
            deepest_level: s.deepest_level,
            subdivide_seconds: s.times.refine + s.times.tessellate,
            trace_seconds: s.times.bvh + s.times.trace,
            heap_peak_bytes: heap,
        });
    }
    Ok(Some((path.display().to_string(), points)))
}
