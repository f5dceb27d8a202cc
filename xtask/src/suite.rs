//! The suite file (TOML in `data/suites/`): which scenes to render, at what size, with which
//! comparison threshold, and the resolution sweep.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use serde::{Deserialize, Serialize};

/// The thresholds every scene gets unless it says otherwise: at most 0.1 % of the pixels
/// may differ from the reference by more than 1/255, and the mean difference may be at most
/// 0.001 (on 0..1 channels). Renders are deterministic (the same pixels for any thread
/// count), so on the same code a reference matches exactly; these allow for nothing else.
pub const DEFAULT_THRESHOLD: Threshold = Threshold {
    share: 0.001,
    mean: 0.001,
    reason: None,
};

/// How far an image may be from its reference.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Threshold {
    /// Largest share (0..1) of pixels allowed to differ by more than 1/255 in a channel.
    #[serde(default = "default_share")]
    pub share: f64,
    /// Largest mean absolute difference over all channels (0..1).
    #[serde(default = "default_mean")]
    pub mean: f64,
    /// Why the threshold is looser than the default: required when it is.
    #[serde(default)]
    pub reason: Option<String>,
}

fn default_share() -> f64 {
    DEFAULT_THRESHOLD.share
}

fn default_mean() -> f64 {
    DEFAULT_THRESHOLD.mean
}

impl Default for Threshold {
    fn default() -> Self {
        DEFAULT_THRESHOLD
    }
}

impl Threshold {
    /// Whether this threshold allows more than the default.
    pub fn is_loosened(&self) -> bool {
        self.share > DEFAULT_THRESHOLD.share || self.mean > DEFAULT_THRESHOLD.mean
    }
}

/// One scene of a suite.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteScene {
    /// The scene file, relative to the suite file.
    pub scene: PathBuf,
    /// The name in the report and of the reference image (`NAME.ref.png` beside the scene);
    /// default: the scene's file stem and the suite's name, e.g. `default.quick`.
    #[serde(default)]
    pub name: Option<String>,
    /// Scene overrides for this scene (after the suite's), as `subtrace render --set`.
    #[serde(default)]
    pub set: Vec<String>,
    /// The comparison threshold against the reference.
    #[serde(default)]
    pub threshold: Threshold,
    /// Skip the comparison with uniform subdivision (say why in a comment).
    #[serde(default)]
    pub skip_uniform: bool,
    /// Overrides (after `set`) that render this scene's converged image, which the fair
    /// comparison measures the adaptive and uniform images against, e.g. the paper's
    /// criterion where uniform subdivision within the budget is not converged itself.
    /// Default: the uniform comparison image (the deepest level that fits).
    #[serde(default)]
    pub converged: Vec<String>,
}

/// The resolution sweep: one scene rendered adaptively at several sizes, for the plot of
/// triangles and time against image resolution.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// The scene file, relative to the suite file.
    pub scene: PathBuf,
    /// `[width, height]` pairs.
    pub sizes: Vec<[u32; 2]>,
}

/// The `[suite]` table.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteHeader {
    /// The suite's name (default: the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// What the suite is for.
    #[serde(default)]
    pub description: String,
    /// Scene overrides for every scene, as `subtrace render --set`.
    #[serde(default)]
    pub set: Vec<String>,
    /// Memory budget for the uniform comparison image, in MiB (default: a quarter of the
    /// machine's memory, the `subtrace` budget).
    #[serde(default)]
    pub uniform_budget_mib: Option<u64>,
    /// Deepest uniform level to try (default: no limit beyond the budget).
    #[serde(default)]
    pub uniform_max_level: Option<u32>,
}

/// A suite file.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    /// Settings for the whole suite.
    #[serde(default)]
    pub suite: SuiteHeader,
    /// The scenes.
    #[serde(default)]
    pub scenes: Vec<SuiteScene>,
    /// The resolution sweep, if any.
    #[serde(default)]
    pub sweep: Option<Sweep>,
}

/// A suite read from a file, with its paths resolved.
#[derive(Clone, Debug)]
pub struct Suite {
    /// The suite file.
    pub path: PathBuf,
    /// Its name.
    pub name: String,
    /// Its contents.
    pub file: SuiteFile,
}

/// One scene entry, resolved.
#[derive(Clone, Debug)]
pub struct Entry {
    /// Report name (unique in the suite).
    pub name: String,
    /// The scene file.
    pub scene: PathBuf,
    /// Every override: the suite's, then the scene's.
    pub overrides: Vec<String>,
    /// The threshold.
    pub threshold: Threshold,
    /// Whether to skip the uniform comparison.
    pub skip_uniform: bool,
    /// The overrides of the converged render (after `overrides`); empty: the uniform
    /// comparison image.
    pub converged: Vec<String>,
    /// Where the reference image lives: `NAME.ref.png` beside the scene.
    pub reference: PathBuf,
}

/// The folder of the shipped suites.
pub fn suites_dir() -> PathBuf {
    normalize(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/suites"))
}

/// `p` with `.` and `dir/..` removed lexically (for readable paths in reports).
pub fn normalize(p: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

impl Suite {
    /// Reads `quick`, `full` (from `data/suites/`) or a suite file path.
    ///
    /// # Errors
    ///
    /// An unreadable file, TOML errors with file:line:column, a loosened threshold without
    /// a reason, duplicate names, an empty suite.
    pub fn load(which: &str) -> anyhow::Result<Self> {
        let path = if which.ends_with(".toml") || which.contains('/') {
            PathBuf::from(which)
        } else {
            suites_dir().join(format!("{which}.toml"))
        };
        let text = std::fs::read_to_string(&path).with_context(|| {
            format!(
                "{}: cannot read the suite (the shipped ones are quick and full)",
                path.display()
            )
        })?;
        Self::from_text(&path, &text)
    }

    /// As [`Suite::load`], from the text of `path`.
    ///
    /// # Errors
    ///
    /// As [`Suite::load`].
    pub fn from_text(path: &Path, text: &str) -> anyhow::Result<Self> {
        let file: SuiteFile = toml::from_str(text)
            .map_err(|e| anyhow!(subtrace::scene::describe_toml_error(path, text, &e)))?;
        let name = file.suite.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "suite".into())
        });
        if file.scenes.is_empty() {
            bail!("{}: the suite lists no [[scenes]]", path.display());
        }
        let suite = Self {
            path: path.to_path_buf(),
            name,
            file,
        };
        let entries = suite.entries();
        for (i, e) in entries.iter().enumerate() {
            if e.threshold.is_loosened() && e.threshold.reason.as_deref().unwrap_or("").is_empty() {
                bail!(
                    "{}: scene {} ({}): the threshold is looser than the default (share {}, mean {}); say why in threshold.reason",
                    path.display(),
                    i + 1,
                    e.name,
                    DEFAULT_THRESHOLD.share,
                    DEFAULT_THRESHOLD.mean
                );
            }
            if entries[..i].iter().any(|o| o.name == e.name) {
                bail!(
                    "{}: scene {}: the name '{}' is used twice",
                    path.display(),
                    i + 1,
                    e.name
                );
            }
        }
        if let Some(s) = &suite.file.sweep
            && s.sizes.iter().any(|&[w, h]| w == 0 || h == 0)
        {
            bail!("{}: [sweep]: sizes must be positive", path.display());
        }
        Ok(suite)
    }

    /// A path in the suite file resolved against its folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            normalize(p)
        } else {
            normalize(&self.path.parent().unwrap_or(Path::new(".")).join(p))
        }
    }

    /// The scene entries, resolved.
    pub fn entries(&self) -> Vec<Entry> {
        self.file
            .scenes
            .iter()
            .map(|s| {
                let scene = self.resolve(&s.scene);
                let stem = scene
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let name = s
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("{stem}.{}", self.name));
                let reference = scene.with_file_name(format!("{name}.ref.png"));
                Entry {
                    overrides: self.file.suite.set.iter().chain(&s.set).cloned().collect(),
                    name,
                    scene,
                    threshold: s.threshold.clone(),
                    skip_uniform: s.skip_uniform,
                    converged: s.converged.clone(),
                    reference,
                }
            })
            .collect()
    }

    /// The budget for the uniform comparison, in bytes.
    pub fn uniform_budget_bytes(&self) -> u64 {
        match self.file.suite.uniform_budget_mib {
            Some(m) => m << 20,
            None => subtrace::memory::default_budget_bytes(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> anyhow::Result<Suite> {
        Suite::from_text(Path::new("/s/x.toml"), text)
    }

    #[test]
    fn names_and_references_default_to_stem_and_suite() {
        let s = parse("[suite]\nset = [\"output.width=8\"]\n[[scenes]]\nscene = \"../scenes/a.toml\"\nset = [\"output.height=4\"]\n").unwrap();
        let e = &s.entries()[0];
        assert_eq!(e.name, "a.x");
        assert_eq!(e.reference, Path::new("/scenes/a.x.ref.png"));
        assert_eq!(normalize(Path::new("../a/./b/../c")), Path::new("../a/c"));
        assert_eq!(e.overrides, ["output.width=8", "output.height=4"]);
        assert_eq!(e.threshold, DEFAULT_THRESHOLD);
    }

    #[test]
    fn a_loosened_threshold_needs_a_reason() {
        let loose = "[[scenes]]\nscene = \"a.toml\"\nthreshold = { share = 0.01 }\n";
        let err = parse(loose).unwrap_err().to_string();
        assert!(err.contains("say why in threshold.reason"), "{err}");
        let why =
            "[[scenes]]\nscene = \"a.toml\"\nthreshold = { share = 0.01, reason = \"noise\" }\n";
        assert!(parse(why).is_ok());
        let tighter = "[[scenes]]\nscene = \"a.toml\"\nthreshold = { share = 0.0 }\n";
        assert!(parse(tighter).is_ok());
    }

    #[test]
    fn errors_name_the_file_line_and_column() {
        let err = parse("[[scenes]]\nscene = \"a.toml\"\nthreshhold = 1\n")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("/s/x.toml:3:1: "), "{err}");
        let err = parse("[suite]\n").unwrap_err().to_string();
        assert!(err.contains("lists no [[scenes]]"), "{err}");
        let err = parse("[[scenes]]\nscene = \"a.toml\"\n[[scenes]]\nscene = \"b/a.toml\"\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("'a.x' is used twice"), "{err}");
    }

    #[test]
    fn the_shipped_suites_parse_and_every_reference_belongs_to_a_scene() {
        let mut references = Vec::new();
        for name in ["quick", "full"] {
            let s = Suite::load(name).unwrap();
            for e in s.entries() {
                assert!(e.scene.is_file(), "{}: {}", name, e.scene.display());
                subtrace::scene::Scene::load(&e.scene, &e.overrides).unwrap();
                assert!(
                    e.reference.is_file(),
                    "{}: no reference image; run cargo xtask bless --suite {name} --only {}",
                    e.reference.display(),
                    e.name
                );
                references.push(e.reference);
            }
        }
        // No stale reference images: each one is some shipped suite scene's.
        let scenes = normalize(&suites_dir().join("../scenes"));
        for f in std::fs::read_dir(&scenes).unwrap() {
            let p = f.unwrap().path();
            if p.to_string_lossy().ends_with(".ref.png") {
                assert!(
                    references.contains(&p),
                    "{}: belongs to no suite scene",
                    p.display()
                );
            }
        }
    }
}
