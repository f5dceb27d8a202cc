//! `cargo xtask bench`: runs the criterion benches and the end-to-end comparison (the full
//! suite, release build) and writes one table, `target/bench/report.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Deserialize;

use crate::render_suite::render_suite;
use crate::report::SuiteResults;
use crate::workspace::{cargo, rerun_in_release, target_dir, workspace_root};

/// One criterion benchmark's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct CriterionResult {
    /// `group/function`.
    pub id: String,
    /// Median time per iteration in seconds.
    pub median_seconds: f64,
    /// Elements per iteration, if the bench declares a throughput.
    pub elements: Option<u64>,
}

#[derive(Deserialize)]
struct Benchmark {
    full_id: String,
    #[serde(default)]
    throughput: Option<serde_json::Value>,
}

#[derive(Deserialize)]
struct Estimate {
    point_estimate: f64,
}

#[derive(Deserialize)]
struct Estimates {
    median: Estimate,
}

/// Reads every `new/benchmark.json` + `new/estimates.json` under `criterion_dir`, only
/// those written at or after `since` when given (so benches removed since an earlier run
/// do not reappear).
///
/// # Errors
///
/// A file that exists but does not parse.
pub fn read_criterion(
    criterion_dir: &Path,
    since: Option<std::time::SystemTime>,
) -> anyhow::Result<Vec<CriterionResult>> {
    let mut out = Vec::new();
    let mut stack = vec![criterion_dir.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n == "new") {
                    let b = p.join("benchmark.json");
                    let s = p.join("estimates.json");
                    let fresh = since.is_none_or(|t| {
                        std::fs::metadata(&s)
                            .and_then(|m| m.modified())
                            .is_ok_and(|m| m >= t)
                    });
                    if b.is_file() && s.is_file() && fresh {
                        let bench: Benchmark = serde_json::from_str(&std::fs::read_to_string(&b)?)
                            .with_context(|| b.display().to_string())?;
                        let est: Estimates = serde_json::from_str(&std::fs::read_to_string(&s)?)
                            .with_context(|| s.display().to_string())?;
                        let elements = bench
                            .throughput
                            .as_ref()
                            .and_then(|t| t.get("Elements"))
                            .and_then(serde_json::Value::as_u64);
                        out.push(CriterionResult {
                            id: bench.full_id,
                            median_seconds: est.median.point_estimate * 1e-9,
                            elements,
                        });
                    }
                } else {
                    stack.push(p);
                }
            }
        }
    }
    out.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(out)
}

fn mib(b: Option<u64>) -> String {
    b.map_or("–".into(), |b| {
        format!("{:.0}", b as f64 / f64::from(1u32 << 20))
    })
}

/// The bench report: end-to-end table, then the criterion table.
pub fn markdown(suite: Option<&SuiteResults>, criterion: &[CriterionResult]) -> String {
    let mut m = String::from("# subtrace benchmarks\n\n");
    m.push_str(
        "Medians; these machines are shared and noisy, so compare ratios, not absolute times.\n\n",
    );
    if let Some(r) = suite {
        let _ = writeln!(
            m,
            "## End to end: adaptive against uniform (suite `{}`, {} build, {} threads)\n",
            r.suite, r.profile, r.threads
        );
        m.push_str("| scene | size | adaptive triangles | uniform level | uniform triangles | triangle ratio | adaptive s | uniform s | time ratio | adaptive peak heap MiB | uniform peak heap MiB | mean diff | share > 1/255 |\n");
        m.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
        for s in &r.scenes {
            let a = &s.adaptive;
            let at = a.times.render();
            let (ul, ut, us, up) = match (&s.uniform.stats, s.uniform.level) {
                (Some(u), Some(l)) => (
                    l.to_string(),
                    Some(u.triangles),
                    Some(u.times.render()),
                    s.uniform.heap_peak_bytes,
                ),
                _ => ("–".into(), None, None, None),
            };
            let _ = writeln!(
                m,
                "| {} | {}×{} | {} | {} | {} | {} | {:.3} | {} | {} | {} | {} | {} | {} |",
                s.name,
                a.width,
                a.height,
                a.triangles,
                ul,
                ut.map_or("–".into(), |t| t.to_string()),
                ut.map_or("–".into(), |t| format!(
                    "{:.2}",
                    a.triangles as f64 / t as f64
                )),
                at,
                us.map_or("–".into(), |t| format!("{t:.3}")),
                us.map_or("–".into(), |t| format!("{:.2}", at / t)),
                mib(Some(s.adaptive_heap_peak_bytes)),
                mib(up),
                s.uniform
                    .difference
                    .map_or("–".into(), |d| format!("{:.5}", d.mean)),
                s.uniform
                    .difference
                    .map_or("–".into(), |d| format!("{:.3} %", d.share * 100.0)),
            );
        }
        m.push_str("\nTimes are refine + tessellate + BVH + trace of one render each. The uniform level is the deepest the adaptive run reached or the deepest that fits the memory budget; `suite/report.md` beside this file says which, with images.\n");
        crate::report::fair_table(&mut m, r);
        m.push('\n');
    }
    m.push_str("## Criterion benches\n\n| bench | median | throughput |\n|---|---:|---:|\n");
    for c in criterion {
        let t = c.elements.map_or("–".into(), |n| {
            format!("{:.2} M elements/s", n as f64 / c.median_seconds / 1e6)
        });
        let _ = writeln!(m, "| {} | {:.2} ms | {} |", c.id, c.median_seconds * 1e3, t);
    }
    m.push_str("\nThroughput elements: rays for `rays/*`, output triangles for `uniform/*` and `adaptive/*` (vertices for the limit positions), input triangles for `build/*` and `ply/*`.\n");
    m
}

/// Runs `cargo xtask bench`. From a dev build it re-runs itself from a release build
/// (timings of the end-to-end suite need one).
///
/// # Errors
///
/// A failed `cargo bench`, a failed suite or an unwritable report. A comparison with Embree
/// or Cycles that cannot run is reported in the table, not an error.
pub fn run(
    suite: &str,
    skip_criterion: bool,
    skip_suite: bool,
    skip_peer: bool,
    skip_cycles: bool,
) -> anyhow::Result<PathBuf> {
    let root = workspace_root();
    let out = target_dir().join("bench");
    let mut args = vec!["bench", "--suite", suite];
    for (skip, flag) in [
        (skip_criterion, "--skip-criterion"),
        (skip_suite, "--skip-suite"),
        (skip_peer, "--skip-peer"),
        (skip_cycles, "--skip-cycles"),
    ] {
        if skip {
            args.push(flag);
        }
    }
    if rerun_in_release(&args)? {
        return Ok(out.join("report.md"));
    }
    std::fs::create_dir_all(&out)?;
    // Only results this run writes (a second earlier, for coarse file times).
    let started = std::time::SystemTime::now() - std::time::Duration::from_secs(1);
    if !skip_criterion {
        eprintln!("bench: cargo bench --workspace --benches");
        let status = cargo()
            .args(["bench", "--workspace", "--benches"])
            .current_dir(&root)
            .status()
            .context("cannot run cargo bench")?;
        if !status.success() {
            bail!("cargo bench failed ({status})");
        }
    }
    let results = if skip_suite {
        None
    } else {
        Some(render_suite(suite, &out.join("suite"))?)
    };
    let criterion = read_criterion(
        &target_dir().join("criterion"),
        (!skip_criterion).then_some(started),
    )?;
    let mut report = markdown(results.as_ref(), &criterion);
    if !skip_peer {
        report.push_str("\n## Against Embree (`cargo xtask peer`)\n\n");
        match crate::peer::run(&[]) {
            Ok((_, peer)) => report.push_str(&crate::peer::markdown(&peer)),
            Err(e) => {
                let _ = writeln!(report, "Not run: {e:#}");
            }
        }
    }
    if !skip_cycles {
        report.push_str("\n## Against Cycles (`cargo xtask cycles`)\n\n");
        match crate::cycles::run() {
            Ok((_, c)) => report.push_str(&crate::cycles::markdown(&c)),
            Err(e) => {
                let _ = writeln!(report, "Not run: {e:#}");
            }
        }
    }
    let path = out.join("report.md");
    std::fs::write(&path, report).with_context(|| format!("{}: cannot write", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn criterion_estimates_are_read_with_their_throughput() {
        let dir = std::env::temp_dir().join(format!("xtask-criterion-{}", std::process::id()));
        let new = dir.join("rays/primary/new");
        std::fs::create_dir_all(&new).unwrap();
        std::fs::write(
            new.join("benchmark.json"),
            r#"{"group_id":"rays","function_id":"primary","value_str":null,"throughput":{"Elements":2000},"full_id":"rays/primary","directory_name":"rays/primary","title":"rays/primary"}"#,
        )
        .unwrap();
        std::fs::write(
            new.join("estimates.json"),
            r#"{"mean":{"confidence_interval":{"confidence_level":0.95,"lower_bound":1.0,"upper_bound":3.0},"point_estimate":2.0,"standard_error":0.1},"median":{"confidence_interval":{"confidence_level":0.95,"lower_bound":1.0,"upper_bound":3.0},"point_estimate":1000000.0,"standard_error":0.1}}"#,
        )
        .unwrap();
        let r = read_criterion(&dir, None).unwrap();
        let later = std::time::SystemTime::now() + std::time::Duration::from_secs(3600);
        assert!(
            read_criterion(&dir, Some(later)).unwrap().is_empty(),
            "stale results are left out"
        );
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(
            r,
            [CriterionResult {
                id: "rays/primary".into(),
                median_seconds: 1e-3,
                elements: Some(2000)
            }]
        );
        let md = markdown(None, &r);
        assert!(
            md.contains("| rays/primary | 1.00 ms | 2.00 M elements/s |"),
            "{md}"
        );
    }
}
