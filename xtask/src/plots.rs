//! The report's plots, drawn with plotters into PNG bytes: triangles per iteration against
//! `4^k·n0`, time per phase, cost against resolution, memory adaptive against uniform. Text
//! uses the bundled DejaVu Sans (assets/), so no system font is needed.

use std::sync::Once;

use anyhow::anyhow;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use subtrace::stats::PhaseTimes;

use crate::image_diff::Rgb8;
use crate::scene_run::SceneResult;
use crate::sweep::SweepPoint;

const FONT: &str = "sans-serif";
const WIDTH: u32 = 900;

static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        )
        .unwrap_or_else(|_| panic!("the bundled font assets/DejaVuSans.ttf does not parse"));
    });
}

fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
    ];
    C[i % C.len()]
}

/// Draws with `f` on a white `WIDTH × height` bitmap and returns it as PNG bytes.
fn draw(
    height: u32,
    f: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> anyhow::Result<()>,
) -> anyhow::Result<Vec<u8>> {
    register_font();
    let mut buf = vec![255u8; (WIDTH * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, height)).into_drawing_area();
        f(&root)?;
        root.present().map_err(|e| anyhow!("plot: {e}"))?;
    }
    Rgb8 {
        width: WIDTH,
        height,
        data: buf,
    }
    .png_bytes()
}

fn e<T: std::fmt::Display>(x: T) -> anyhow::Error {
    anyhow!("plot: {x}")
}

/// The series legend, the same on every plot.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    at: SeriesLabelPosition,
) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(at)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(e)
}

/// Summed over the subdivided objects: leaves before each pass and `4^k·n0`.
fn iteration_series(r: &SceneResult) -> Vec<(f64, f64, f64)> {
    let objects: Vec<_> = r
        .adaptive
        .objects
        .iter()
        .filter(|o| o.stop.is_some())
        .collect();
    let passes = objects
        .iter()
        .map(|o| o.iterations.len())
        .max()
        .unwrap_or(0);
    let n0: usize = objects.iter().map(|o| o.base_triangles).sum();
    (0..passes)
        .map(|k| {
            let leaves: usize = objects
                .iter()
                .map(|o| {
                    o.iterations
                        .get(k)
                        .or(o.iterations.last())
                        .map_or(0, |i| i.leaves)
                })
                .sum();
            (k as f64, leaves as f64, n0 as f64 * 4f64.powi(k as i32))
        })
        .collect()
}

/// Triangles per iteration (solid) against full subdivision's `4^k·n0` (dashed), log scale.
///
/// # Errors
///
/// A drawing failure.
pub fn iterations(results: &[SceneResult]) -> anyhow::Result<Vec<u8>> {
    let series: Vec<_> = results
        .iter()
        .map(|r| (r.name.as_str(), iteration_series(r)))
        .filter(|(_, s)| !s.is_empty())
        .collect();
    let kmax = series.iter().map(|(_, s)| s.len()).max().unwrap_or(1) as f64;
    let ymax = series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.1.max(p.2)))
        .fold(10.0, f64::max);
    draw(520, |root| {
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Triangles per iteration (solid) against 4^k·n0 (dashed)",
                (FONT, 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..(kmax - 1.0).max(1.0), (1f64..ymax * 2.0).log_scale())
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("iteration k")
            .y_desc("triangles (leaves)")
            .label_style((FONT, 13))
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .draw()
            .map_err(e)?;
        for (i, (name, s)) in series.iter().enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(
                    s.iter().map(|p| (p.0, p.1)),
                    c.stroke_width(2),
                ))
                .map_err(e)?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(DashedLineSeries::new(
                    s.iter().map(|p| (p.0, p.2)),
                    6,
                    4,
                    c.stroke_width(1),
                ))
                .map_err(e)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}

/// Horizontal bars: one row per (scene, label) pair, each bar a stack of named parts.
fn stacked_bars(
    title: &str,
    x_desc: &str,
    rows: &[(String, Vec<f64>)],
    parts: &[&str],
) -> anyhow::Result<Vec<u8>> {
    let n = rows.len().max(1);
    let xmax = rows
        .iter()
        .map(|(_, v)| v.iter().sum::<f64>())
        .fold(1e-9, f64::max)
        * 1.08;
    let height = (90 + 26 * n as u32).max(220);
    draw(height + 40, |root| {
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(220)
            .build_cartesian_2d(0f64..xmax, -0.5f64..(n as f64 - 0.5))
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_labels(0)
            .disable_y_mesh()
            .label_style((FONT, 13))
            .draw()
            .map_err(e)?;
        for (j, part) in parts.iter().enumerate() {
            let c = colour(j);
            chart
                .draw_series(rows.iter().enumerate().filter_map(|(i, (_, v))| {
                    let x0: f64 = v[..j].iter().sum();
                    let w = *v.get(j)?;
                    let y = (n - 1 - i) as f64;
                    (w > 0.0)
                        .then(|| Rectangle::new([(x0, y - 0.38), (x0 + w, y + 0.38)], c.filled()))
                }))
                .map_err(e)?
                .label(*part)
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        }
        let style =
            TextStyle::from((FONT, 13).into_font()).pos(Pos::new(HPos::Right, VPos::Center));
        for (i, (label, _)) in rows.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(0.0, (n - 1 - i) as f64));
            root.draw(&Text::new(label.clone(), (px - 6, py), style.clone()))
                .map_err(e)?;
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        Ok(())
    })
}

/// Seconds per phase, adaptive and uniform, per scene.
///
/// # Errors
///
/// A drawing failure.
pub fn phases(results: &[SceneResult]) -> anyhow::Result<Vec<u8>> {
    let mut rows = Vec::new();
    for r in results {
        rows.push((
            format!("{} adaptive", r.name),
            r.adaptive.times.seconds().to_vec(),
        ));
        if let (Some(s), Some(l)) = (&r.uniform.stats, r.uniform.level) {
            rows.push((
                format!("{} uniform L{l}", r.name),
                s.times.seconds().to_vec(),
            ));
        }
    }
    stacked_bars("Time per phase", "seconds", &rows, &PhaseTimes::NAMES)
}

/// Peak memory, adaptive against uniform, per scene.
///
/// # Errors
///
/// A drawing failure.
pub fn memory(results: &[SceneResult]) -> anyhow::Result<Vec<u8>> {
    let mib = |b: Option<u64>| b.unwrap_or(0) as f64 / f64::from(1u32 << 20);
    let mut rows = Vec::new();
    for r in results {
        rows.push((
            format!("{} adaptive", r.name),
            vec![mib(Some(r.adaptive_heap_peak_bytes)), 0.0],
        ));
        if let (Some(h), Some(l)) = (r.uniform.heap_peak_bytes, r.uniform.level) {
            rows.push((format!("{} uniform L{l}", r.name), vec![0.0, mib(Some(h))]));
        }
    }
    stacked_bars(
        "Peak heap of each render",
        "MiB",
        &rows,
        &["adaptive", "uniform"],
    )
}

/// A panel: its y axis and its named series.
type Panel<'a> = (&'a str, Vec<(&'a str, &'a Vec<f64>)>);

/// Triangles and seconds against the number of pixels (log–log), from the sweep.
///
/// # Errors
///
/// A drawing failure.
pub fn resolution(scene: &str, points: &[SweepPoint]) -> anyhow::Result<Vec<u8>> {
    let px: Vec<f64> = points
        .iter()
        .map(|p| f64::from(p.width) * f64::from(p.height))
        .collect();
    let (x0, x1) = (
        px.iter().copied().fold(f64::MAX, f64::min) / 1.5,
        px.iter().copied().fold(1.0, f64::max) * 1.5,
    );
    let title = format!(
        "Cost against resolution: {}",
        std::path::Path::new(scene)
            .file_name()
            .map_or(scene.into(), |s| s.to_string_lossy())
    );
    draw(440, |root| {
        root.fill(&WHITE).map_err(e)?;
        let root = root.titled(&title, (FONT, 18)).map_err(e)?;
        let halves = root.split_evenly((1, 2));
        let tris: Vec<f64> = points.iter().map(|p| p.triangles.max(1) as f64).collect();
        let sub: Vec<f64> = points
            .iter()
            .map(|p| p.subdivide_seconds.max(1e-4))
            .collect();
        let trace: Vec<f64> = points.iter().map(|p| p.trace_seconds.max(1e-4)).collect();
        let panels: [Panel<'_>; 2] = [
            ("output triangles", vec![("triangles", &tris)]),
            (
                "seconds",
                vec![("refine + tessellate", &sub), ("bvh + trace", &trace)],
            ),
        ];
        for (area, (ydesc, series)) in halves.iter().zip(panels) {
            let lo = series
                .iter()
                .flat_map(|s| s.1.iter().copied())
                .fold(f64::MAX, f64::min)
                / 2.0;
            let hi = series
                .iter()
                .flat_map(|s| s.1.iter().copied())
                .fold(lo * 4.0, f64::max)
                * 2.0;
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d((x0..x1).log_scale(), (lo..hi).log_scale())
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc("pixels")
                .y_desc(ydesc)
                .x_labels(4)
                .y_labels(6)
                .label_style((FONT, 13))
                .x_label_formatter(&|x| format!("{x:.0e}"))
                .y_label_formatter(&|y| format!("{y:.1e}"))
                .draw()
                .map_err(e)?;
            for (i, (name, ys)) in series.iter().enumerate() {
                let c = colour(i);
                let pts: Vec<(f64, f64)> = px.iter().copied().zip(ys.iter().copied()).collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(e)?
                    .label(*name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                    .map_err(e)?;
            }
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        Ok(())
    })
}
