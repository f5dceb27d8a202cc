//! A scene read from a file: parsed with toml's spans, `--set` overrides applied in place
//! (their spans past the file's end, so errors in them say so), deserialized into
//! [`SceneConfig`], then checked for what types cannot say, every message naming the file and
//! line of the offending value.

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::config::{LightConfig, SceneConfig};
use super::names::{CriterionKind, LightKind, ProjectionKind};

/// A scene read from a file: the configuration and the folder its relative paths are in.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file.
    pub path: PathBuf,
    /// Its settings.
    pub config: SceneConfig,
    /// Its text (for locating spans in messages).
    pub text: String,
}

impl Scene {
    /// Reads and validates a scene file, applying `--set key=value` overrides (dotted keys,
    /// values in TOML syntax, bare words taken as strings).
    ///
    /// # Errors
    ///
    /// A message naming the file, line and column, and the offending text, or the override.
    pub fn load(path: &Path, overrides: &[String]) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read the scene", path.display()))?;
        Self::from_text(path, &text, overrides)
    }

    /// As [`Scene::load`], from the file's text (`path` names it in messages and anchors
    /// relative paths).
    ///
    /// # Errors
    ///
    /// As [`Scene::load`].
    pub fn from_text(path: &Path, text: &str, overrides: &[String]) -> anyhow::Result<Self> {
        // Override values are parsed after as much padding as the file is long, so their
        // spans lie past its end and errors in them say "after --set".
        let padded: Vec<(String, String)> = overrides
            .iter()
            .map(|o| {
                let (key, value) = o
                    .split_once('=')
                    .ok_or_else(|| anyhow!("--set {o}: expected key=value"))?;
                let doc = format!("{:w$}v = {}", "", value.trim(), w = text.len() + 1);
                Ok((key.trim().to_string(), doc))
            })
            .collect::<anyhow::Result<_>>()?;
        let mut doc =
            DeTable::parse(text).map_err(|e| anyhow!(describe_toml_error(path, text, &e)))?;
        for ((key, value), o) in padded.iter().zip(overrides) {
            apply_override(doc.get_mut(), key, value, text.len() + 1, o)?;
        }
        let config = SceneConfig::deserialize(toml::de::Deserializer::from(doc)).map_err(|e| {
            match e.span() {
                Some(s) if s.start > text.len() => {
                    anyhow!("{}: after --set: {}", path.display(), e.message())
                }
                _ => anyhow!(describe_toml_error(path, text, &e)),
            }
        })?;
        let scene = Self {
            path: path.to_path_buf(),
            config,
            text: text.to_string(),
        };
        scene.validate()?;
        Ok(scene)
    }

    /// `path:line` of a value's span; `path` alone for a default or an override.
    pub fn at(&self, span: Range<usize>) -> String {
        if span.is_empty() || span.start >= self.text.len() {
            return self.path.display().to_string();
        }
        let (line, _) = line_col(&self.text, span.start);
        format!("{}:{line}", self.path.display())
    }

    /// `p` resolved against the scene file's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            return p.to_path_buf();
        }
        self.path.parent().unwrap_or(Path::new(".")).join(p)
    }

    /// The renderer's lights.
    pub fn lights(&self) -> Vec<subtrace_render::Light> {
        self.config
            .lights
            .iter()
            .filter_map(LightConfig::light)
            .collect()
    }

    /// Checks what the types cannot say.
    fn validate(&self) -> anyhow::Result<()> {
        let c = &self.config;
        let o = &c.output;
        for (key, v) in [("width", &o.width), ("height", &o.height)] {
            if *v.get_ref() <= 0 {
                bail!(
                    "{}: output.{key} must be at least 1 pixel, got {}",
                    self.at(v.span()),
                    v.get_ref()
                );
            }
        }
        if *o.width.get_ref() > 65536 || *o.height.get_ref() > 65536 {
            let v = if *o.width.get_ref() > 65536 {
                &o.width
            } else {
                &o.height
            };
            bail!(
                "{}: output size {}×{} is larger than 65536 pixels on a side",
                self.at(v.span()),
                o.width.get_ref(),
                o.height.get_ref()
            );
        }
        if !(1..=64).contains(o.samples.get_ref()) {
            bail!(
                "{}: output.samples must be between 1 and 64 (per axis), got {}",
                self.at(o.samples.span()),
                o.samples.get_ref()
            );
        }
        let cam = &c.camera;
        match cam.projection {
            ProjectionKind::Pinhole => {
                let f = *cam.fov_deg.get_ref();
                if !(f > 0.0 && f < 180.0) {
                    bail!(
                        "{}: camera.fov_deg must be between 0 and 180 degrees (exclusive), got {f}",
                        self.at(cam.fov_deg.span())
                    );
                }
            }
            ProjectionKind::Orthographic => {
                let h = *cam.height.get_ref();
                if !(h > 0.0 && h.is_finite()) {
                    bail!(
                        "{}: camera.height must be positive, got {h}",
                        self.at(cam.height.span())
                    );
                }
            }
        }
        let s = &c.subdivision;
        let tol = *s.pixel_tolerance.get_ref();
        if !(tol > 0.0 && tol.is_finite()) {
            bail!(
                "{}: subdivision.pixel_tolerance must be positive, got {tol}",
                self.at(s.pixel_tolerance.span())
            );
        }
        for (key, v) in [
            ("error_tolerance", &s.error_tolerance),
            ("silhouette_tolerance", &s.silhouette_tolerance),
            ("normal_tolerance_deg", &s.normal_tolerance_deg),
            ("shading_tolerance_deg", &s.shading_tolerance_deg),
        ] {
            if !(*v.get_ref() > 0.0 && v.get_ref().is_finite()) {
                bail!(
                    "{}: subdivision.{key} must be positive, got {}",
                    self.at(v.span()),
                    v.get_ref()
                );
            }
        }
        if let Some(c) = &s.cull_occluded
            && *c.get_ref()
            && s.criterion == CriterionKind::Paper
        {
            bail!(
                "{}: subdivision.cull_occluded needs criterion = \"error\" (the paper's predicate stays the paper's)",
                self.at(c.span())
            );
        }
        if let Some(a) = &s.crease_angle_deg
            && !(0.0..=180.0).contains(a.get_ref())
        {
            bail!(
                "{}: subdivision.crease_angle_deg must be between 0 and 180, got {}",
                self.at(a.span()),
                a.get_ref()
            );
        }
        if c.objects.is_empty() {
            bail!("{}: the scene has no [[objects]]", self.path.display());
        }
        for (i, l) in c.lights.iter().enumerate() {
            if l.light().is_none() {
                let needs = match l.kind.get_ref() {
                    LightKind::Directional => "a directional light needs a direction",
                    LightKind::Point => "a point light needs a position",
                };
                bail!("{}: light {}: {needs}", self.at(l.kind.span()), i + 1);
            }
        }
        Ok(())
    }
}

/// `path:line:column: message` and the offending line, from a toml error (for any TOML
/// file of the project: scenes, and xtask's suites).
pub fn describe_toml_error(path: &Path, text: &str, e: &toml::de::Error) -> String {
    match e.span() {
        Some(span) if span.start <= text.len() => {
            let (line, col) = line_col(text, span.start);
            let src = text.lines().nth(line - 1).unwrap_or("");
            format!(
                "{}:{line}:{col}: {}\n    {src}",
                path.display(),
                e.message()
            )
        }
        _ => format!("{}: {}", path.display(), e.message()),
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, col)
}

/// Sets the dotted `key` of `doc` to the TOML value of `padded` (the document `v = VALUE`
/// after `offset` spaces; a bare word is a string), so that its spans lie at `offset` or
/// later. `o` names the override in messages.
fn apply_override<'i>(
    doc: &mut DeTable<'i>,
    key: &str,
    padded: &'i str,
    offset: usize,
    o: &str,
) -> anyhow::Result<()> {
    let here = || offset..padded.len();
    let value = DeTable::parse(padded)
        .ok()
        .and_then(|mut t| t.get_mut().remove("v"))
        .unwrap_or_else(|| {
            let bare = padded.trim_start().trim_start_matches("v = ");
            Spanned::new(here(), DeValue::String(bare.into()))
        });
    let parts: Vec<&str> = key.split('.').collect();
    let (last, tables) = parts.split_last().expect("split gives one part");
    let mut t = doc;
    for p in tables {
        let entry = t
            .entry(Spanned::new(here(), (*p).to_string().into()))
            .or_insert_with(|| Spanned::new(here(), DeValue::Table(DeTable::new())));
        t = match entry.get_mut() {
            DeValue::Table(t) => t,
            _ => bail!("--set {o}: '{p}' is not a table"),
        };
    }
    t.remove(*last);
    t.insert(Spanned::new(here(), (*last).to_string().into()), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use subtrace_subdiv::Scheme;

    fn parse(text: &str) -> anyhow::Result<Scene> {
        Scene::from_text(Path::new("dir/s.toml"), text, &[])
    }

    const MIN: &str =
        "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n\n[[objects]]\nmesh = \"m.obj\"\n";

    #[test]
    fn defaults_and_errors_with_lines() {
        let s = parse(MIN).unwrap();
        assert_eq!(s.config.output.size(), (640, 480));
        assert_eq!(s.config.subdivision.scheme, Scheme::Loop);
        let e = parse(&format!("{MIN}colour = 1\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.toml:") && e.contains("colour"), "{e}");
        let e = parse(&MIN.replace("eye = [0, 0, 5]", "eye = \"here\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.toml:2:"), "{e}");
        let e = parse(&format!("{MIN}[output]\nwidth = 0\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.toml:8: output.width"), "{e}");
        // The second object's scheme is named at its own line, whatever the first says.
        let two =
            format!("{MIN}scheme = \"loop\"\n\n[[objects]]\nmesh = \"n.obj\"\nscheme = \"x\"\n");
        let e = parse(&two).unwrap_err().to_string();
        assert!(e.contains("s.toml:11:10: scheme 'x'"), "{e}");
    }

    #[test]
    fn local_areas_default_to_the_papers_split_for_its_criterion_and_the_butterfly() {
        let options = |extra: &str, scheme| {
            let s = parse(&format!("{MIN}\n[subdivision]\n{extra}")).unwrap();
            let options = s.config.subdivision.adaptive_options(scheme, &[], false);
            options.local_areas
        };
        assert!(!options("", Scheme::Loop));
        assert!(options("", Scheme::Butterfly));
        assert!(options("criterion = \"paper\"\n", Scheme::Loop));
        assert!(options("local_areas = true\n", Scheme::Loop));
        assert!(!options("local_areas = false\n", Scheme::Butterfly));
        let s = parse(MIN).unwrap();
        let c = match s
            .config
            .subdivision
            .adaptive_options(Scheme::Loop, &[], false)
            .criterion
        {
            subtrace_subdiv::Criterion::Error(c) => c,
            other => panic!("{other:?}"),
        };
        assert_eq!(c.shading_degrees, 0.25);
    }

    #[test]
    fn occluded_leaves_are_culled_by_default_only_under_the_error_criterion_without_mirrors() {
        let culls = |extra: &str, mirrors| {
            let s = parse(&format!("{MIN}\n[subdivision]\n{extra}")).unwrap();
            s.config.subdivision.cull_occluded(mirrors)
        };
        assert!(culls("", false));
        assert!(!culls("", true));
        assert!(!culls("cull_back_facing = false\n", false));
        assert!(!culls("criterion = \"paper\"\n", false));
        assert!(!culls("cull_occluded = false\n", false));
        assert!(culls("cull_occluded = true\n", true));
        let e = parse(&format!(
            "{MIN}\n[subdivision]\ncriterion = \"paper\"\ncull_occluded = true\n"
        ))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("s.toml:10: subdivision.cull_occluded needs"),
            "{e}"
        );
    }

    #[test]
    fn overrides_apply_dotted_keys_and_errors_in_them_say_so() {
        let p = Path::new("s.toml");
        let s = Scene::from_text(
            p,
            MIN,
            &[
                "output.width=32".into(),
                "subdivision.scheme=butterfly".into(),
                "camera.eye = [1, 2, 3]".into(),
            ],
        )
        .unwrap();
        assert_eq!(s.config.output.size().0, 32);
        assert_eq!(s.config.subdivision.scheme, Scheme::Butterfly);
        assert_eq!(*s.config.camera.eye.get_ref(), [1.0, 2.0, 3.0]);
        // An overridden value has no line in the file.
        assert_eq!(s.at(s.config.output.width.span()), "s.toml");
        let e = Scene::from_text(p, MIN, &["output.widht=32".into()]).unwrap_err();
        assert!(
            e.to_string()
                .contains("s.toml: after --set: unknown field `widht`"),
            "{e}"
        );
        let e = Scene::from_text(p, MIN, &["output.width=big".into()]).unwrap_err();
        assert!(
            e.to_string()
                .contains("after --set: invalid type: string \"big\""),
            "{e}"
        );
        let e = Scene::from_text(p, MIN, &["output.width=0".into()]).unwrap_err();
        assert!(
            e.to_string().starts_with("s.toml: output.width must be"),
            "{e}"
        );
    }
}
