//! The scene file (TOML): serde types with `deny_unknown_fields`, defaults, validation, and
//! errors that name the file, line and column. `docs/scene-format.md` documents every key.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use serde::Deserialize;

/// A whole scene file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// The camera.
    pub camera: CameraConfig,
    /// How meshes are subdivided.
    #[serde(default)]
    pub subdivision: SubdivisionConfig,
    /// The objects.
    #[serde(default)]
    pub objects: Vec<ObjectConfig>,
    /// The lights.
    #[serde(default)]
    pub lights: Vec<LightConfig>,
    /// Ambient light, background, reflection depth.
    #[serde(default)]
    pub environment: EnvironmentConfig,
    /// The image.
    #[serde(default)]
    pub output: OutputConfig,
}

/// `[camera]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// `pinhole` or `orthographic`. Default `pinhole`.
    #[serde(default = "default_projection")]
    pub projection: String,
    /// Eye position.
    pub eye: [f64; 3],
    /// The point looked at.
    pub target: [f64; 3],
    /// Up direction. Default `[0, 1, 0]`.
    #[serde(default = "default_up")]
    pub up: [f64; 3],
    /// Vertical field of view in degrees (pinhole). Default 40.
    #[serde(default = "default_fov")]
    pub fov_deg: f64,
    /// View height in scene units (orthographic). Default 10.
    #[serde(default = "default_ortho_height")]
    pub height: f64,
}

/// `[subdivision]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SubdivisionConfig {
    /// `loop` or `butterfly`. Default `loop`.
    #[serde(default = "default_scheme")]
    pub scheme: String,
    /// `adaptive` or `uniform`. Default `adaptive`.
    #[serde(default = "default_mode")]
    pub mode: String,
    /// Levels of uniform subdivision (mode `uniform`). Default 3.
    #[serde(default = "default_levels")]
    pub levels: u32,
    /// `ε_d` in pixels (adaptive). Default 1.
    #[serde(default = "default_tolerance")]
    pub pixel_tolerance: f64,
    /// Deepest adaptive level. Default 12.
    #[serde(default = "default_max_level")]
    pub max_level: u8,
    /// Adaptive triangle budget. Default 20000000.
    #[serde(default = "default_max_triangles")]
    pub max_triangles: usize,
    /// Tag edges sharper than this dihedral angle (degrees) as creases. Default: none.
    #[serde(default)]
    pub crease_angle_deg: Option<f64>,
    /// Skip refining patches of closed meshes facing away from the eye. Default false.
    #[serde(default)]
    pub cull_back_facing: bool,
}

impl Default for SubdivisionConfig {
    fn default() -> Self {
        Self {
            scheme: default_scheme(),
            mode: default_mode(),
            levels: default_levels(),
            pixel_tolerance: default_tolerance(),
            max_level: default_max_level(),
            max_triangles: default_max_triangles(),
            crease_angle_deg: None,
            cull_back_facing: false,
        }
    }
}

/// `[[objects]]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectConfig {
    /// The mesh file, relative to the scene file.
    pub mesh: PathBuf,
    /// Whether to subdivide it (false: render the triangles as they are). Default true.
    #[serde(default = "yes")]
    pub subdivide: bool,
    /// This object's scheme, overriding `subdivision.scheme`. Default: none.
    #[serde(default)]
    pub scheme: Option<String>,
    /// Translation. Default `[0, 0, 0]`.
    #[serde(default)]
    pub translate: [f64; 3],
    /// Rotation in degrees about x, then y, then z. Default `[0, 0, 0]`.
    #[serde(default)]
    pub rotate_deg: [f64; 3],
    /// Scale per axis. Default `[1, 1, 1]`.
    #[serde(default = "ones")]
    pub scale: [f64; 3],
    /// The material.
    #[serde(default)]
    pub material: MaterialConfig,
}

/// `[objects.material]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialConfig {
    /// Diffuse albedo, linear RGB. Default `[0.7, 0.7, 0.7]`.
    #[serde(default = "grey")]
    pub diffuse: [f32; 3],
    /// Specular colour. Default `[0.04, 0.04, 0.04]`.
    #[serde(default = "dim")]
    pub specular: [f32; 3],
    /// Blinn-Phong exponent. Default 64.
    #[serde(default = "default_shininess")]
    pub shininess: f32,
    /// Mirror reflection fraction in `[0, 1]`. Default 0.
    #[serde(default)]
    pub mirror: f32,
}

impl Default for MaterialConfig {
    fn default() -> Self {
        Self {
            diffuse: grey(),
            specular: dim(),
            shininess: default_shininess(),
            mirror: 0.0,
        }
    }
}

/// `[[lights]]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LightConfig {
    /// `directional` or `point`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Direction of travel (directional).
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// Position (point).
    #[serde(default)]
    pub position: Option<[f64; 3]>,
    /// Colour. Default white.
    #[serde(default = "white")]
    pub color: [f32; 3],
    /// Intensity. Default 1.
    #[serde(default = "one")]
    pub intensity: f32,
}

/// `[environment]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentConfig {
    /// Ambient light. Default `[0.05, 0.05, 0.05]`.
    #[serde(default = "ambient")]
    pub ambient: [f32; 3],
    /// Background colour. Default `[0.1, 0.11, 0.13]`.
    #[serde(default = "background")]
    pub background: [f32; 3],
    /// Mirror bounces. Default 2.
    #[serde(default = "two")]
    pub max_depth: u32,
}

impl Default for EnvironmentConfig {
    fn default() -> Self {
        Self {
            ambient: ambient(),
            background: background(),
            max_depth: 2,
        }
    }
}

/// `[output]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// The image file, relative to the scene file (`.png` or `.exr`). Default `render.png`.
    #[serde(default = "default_output")]
    pub path: PathBuf,
    /// Width in pixels. Default 640.
    #[serde(default = "default_width")]
    pub width: i64,
    /// Height in pixels. Default 480.
    #[serde(default = "default_height")]
    pub height: i64,
    /// Samples per pixel along each axis (`n × n`). Default 1.
    #[serde(default = "one_i")]
    pub samples: i64,
    /// Extra PNG layers, written beside the image as `NAME.LAYER.png`. Default none.
    #[serde(default)]
    pub layers: Vec<String>,
    /// Sample jitter seed. Default 0.
    #[serde(default)]
    pub seed: u64,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            path: default_output(),
            width: 640,
            height: 480,
            samples: 1,
            layers: Vec::new(),
            seed: 0,
        }
    }
}

fn default_projection() -> String {
    "pinhole".into()
}
fn default_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f64 {
    40.0
}
fn default_ortho_height() -> f64 {
    10.0
}
fn default_scheme() -> String {
    "loop".into()
}
fn default_mode() -> String {
    "adaptive".into()
}
fn default_levels() -> u32 {
    3
}
fn default_tolerance() -> f64 {
    1.0
}
fn default_max_level() -> u8 {
    12
}
fn default_max_triangles() -> usize {
    20_000_000
}
fn yes() -> bool {
    true
}
fn ones() -> [f64; 3] {
    [1.0; 3]
}
fn grey() -> [f32; 3] {
    [0.7; 3]
}
fn dim() -> [f32; 3] {
    [0.04; 3]
}
fn white() -> [f32; 3] {
    [1.0; 3]
}
fn one() -> f32 {
    1.0
}
fn one_i() -> i64 {
    1
}
fn two() -> u32 {
    2
}
fn default_shininess() -> f32 {
    64.0
}
fn ambient() -> [f32; 3] {
    [0.05; 3]
}
fn background() -> [f32; 3] {
    [0.1, 0.11, 0.13]
}
fn default_output() -> PathBuf {
    PathBuf::from("render.png")
}
fn default_width() -> i64 {
    640
}
fn default_height() -> i64 {
    480
}

/// The layers a scene may name.
pub const LAYER_NAMES: [&str; 6] = ["beauty", "level", "normal", "depth", "base", "wireframe"];

/// A scene read from a file: the configuration and the folder its relative paths are in.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file.
    pub path: PathBuf,
    /// Its settings.
    pub config: SceneConfig,
    /// Its text (for locating keys in messages).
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
        let text = text.to_string();
        let mut config: SceneConfig =
            toml::from_str(&text).map_err(|e| anyhow!(describe_toml_error(path, &text, &e)))?;
        if !overrides.is_empty() {
            let mut table: toml::Table =
                toml::from_str(&text).map_err(|e| anyhow!(describe_toml_error(path, &text, &e)))?;
            for o in overrides {
                apply_override(&mut table, o)?;
            }
            config = SceneConfig::deserialize(table)
                .map_err(|e| anyhow!("{}: after --set: {}", path.display(), e.message()))?;
        }
        validate(&config, path, &text)?;
        Ok(Self {
            path: path.to_path_buf(),
            config,
            text,
        })
    }

    /// `path:line` of the `n`-th (0-based) `key = ...` line, or `path` alone.
    pub fn locate(&self, key: &str, n: usize) -> String {
        match key_line(&self.text, key, n) {
            Some(l) => format!("{}:{l}", self.path.display()),
            None => self.path.display().to_string(),
        }
    }

    /// `p` resolved against the scene file's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            return p.to_path_buf();
        }
        self.path.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// `path:line:column: message` and the offending line, from a toml error (for any TOML
/// file of the project: scenes, and xtask's suites).
pub fn describe_toml_error(path: &Path, text: &str, e: &toml::de::Error) -> String {
    match e.span() {
        Some(span) => {
            let (line, col) = line_col(text, span.start);
            let src = text.lines().nth(line - 1).unwrap_or("");
            format!(
                "{}:{line}:{col}: {}\n    {src}",
                path.display(),
                e.message()
            )
        }
        None => format!("{}: {}", path.display(), e.message()),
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

/// `path:line` of `key` in the `n`-th (0-based) `[[table]]` entry, or of the entry's
/// header when the key is not written there, or `path` alone.
fn at_in(text: &str, path: &Path, table: &str, n: usize, key: &str) -> String {
    let header = format!("[[{table}]]");
    let mut seen = 0usize;
    let mut found: Option<usize> = None;
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t == header {
            if found.is_some() {
                break;
            }
            if seen == n {
                found = Some(i + 1);
            }
            seen += 1;
        } else if found.is_some() {
            if t.starts_with('[') && !t.starts_with(&format!("[{table}.")) {
                break;
            }
            if assigns(t, key) {
                found = Some(i + 1);
                break;
            }
        }
    }
    match found {
        Some(l) => format!("{}:{l}", path.display()),
        None => path.display().to_string(),
    }
}

/// Whether the (left-trimmed) line `t` is `key = ...`.
fn assigns(t: &str, key: &str) -> bool {
    t.strip_prefix(key)
        .is_some_and(|rest| rest.trim_start().starts_with('='))
}

/// The 1-based line of the `n`-th (0-based) `key = ...` line of `text`.
fn key_line(text: &str, key: &str, n: usize) -> Option<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| assigns(l.trim_start(), key))
        .nth(n)
        .map(|(i, _)| i + 1)
}

fn apply_override(table: &mut toml::Table, o: &str) -> anyhow::Result<()> {
    let (key, value) = o
        .split_once('=')
        .ok_or_else(|| anyhow!("--set {o}: expected key=value"))?;
    let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {}", value.trim()))
        .map(|mut t| t.remove("v").expect("v"))
        .unwrap_or_else(|_| toml::Value::String(value.trim().to_string()));
    let parts: Vec<&str> = key.trim().split('.').collect();
    let mut t = table;
    for p in &parts[..parts.len() - 1] {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| anyhow!("--set {o}: '{p}' is not a table"))?;
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

fn validate(c: &SceneConfig, path: &Path, text: &str) -> anyhow::Result<()> {
    let at = |key: &str| match key_line(text, key, 0) {
        Some(l) => format!("{}:{l}", path.display()),
        None => path.display().to_string(),
    };
    let o = &c.output;
    if o.width <= 0 || o.height <= 0 {
        let key = if o.width <= 0 { "width" } else { "height" };
        bail!(
            "{}: output.{key} must be at least 1 pixel, got {}",
            at(key),
            if o.width <= 0 { o.width } else { o.height }
        );
    }
    if o.width > 65536 || o.height > 65536 {
        bail!(
            "{}: output size {}×{} is larger than 65536 pixels on a side",
            at("width"),
            o.width,
            o.height
        );
    }
    if o.samples <= 0 || o.samples > 64 {
        bail!(
            "{}: output.samples must be between 1 and 64 (per axis), got {}",
            at("samples"),
            o.samples
        );
    }
    for l in &o.layers {
        if !LAYER_NAMES.contains(&l.as_str()) {
            bail!(
                "{}: unknown layer '{l}': expected one of {}",
                at("layers"),
                LAYER_NAMES.join(", ")
            );
        }
    }
    let cam = &c.camera;
    match cam.projection.as_str() {
        "pinhole" if !(cam.fov_deg > 0.0 && cam.fov_deg < 180.0) => {
            bail!(
                "{}: camera.fov_deg must be between 0 and 180 degrees (exclusive), got {}",
                at("fov_deg"),
                cam.fov_deg
            )
        }
        "orthographic" if !(cam.height > 0.0 && cam.height.is_finite()) => {
            bail!(
                "{}: camera.height must be positive, got {}",
                at("height"),
                cam.height
            )
        }
        "pinhole" | "orthographic" => {}
        p => bail!(
            "{}: camera.projection '{p}': expected 'pinhole' or 'orthographic'",
            at("projection")
        ),
    }
    let s = &c.subdivision;
    if !matches!(s.scheme.as_str(), "loop" | "butterfly") {
        bail!(
            "{}: subdivision.scheme '{}': expected 'loop' or 'butterfly'",
            at("scheme"),
            s.scheme
        );
    }
    if !matches!(s.mode.as_str(), "adaptive" | "uniform") {
        bail!(
            "{}: subdivision.mode '{}': expected 'adaptive' or 'uniform'",
            at("mode"),
            s.mode
        );
    }
    if !(s.pixel_tolerance > 0.0 && s.pixel_tolerance.is_finite()) {
        bail!(
            "{}: subdivision.pixel_tolerance must be positive, got {}",
            at("pixel_tolerance"),
            s.pixel_tolerance
        );
    }
    if let Some(a) = s.crease_angle_deg
        && !(0.0..=180.0).contains(&a)
    {
        bail!(
            "{}: subdivision.crease_angle_deg must be between 0 and 180, got {a}",
            at("crease_angle_deg")
        );
    }
    for (i, o) in c.objects.iter().enumerate() {
        if let Some(sc) = &o.scheme
            && !matches!(sc.as_str(), "loop" | "butterfly")
        {
            bail!(
                "{}: object {} scheme '{sc}': expected 'loop' or 'butterfly'",
                at_in(text, path, "objects", i, "scheme"),
                i + 1
            );
        }
    }
    if c.objects.is_empty() {
        bail!("{}: the scene has no [[objects]]", path.display());
    }
    for (i, l) in c.lights.iter().enumerate() {
        let at = |key: &str| at_in(text, path, "lights", i, key);
        match (l.kind.as_str(), l.direction, l.position) {
            ("directional", Some(_), _) | ("point", _, Some(_)) => {}
            ("directional", None, _) => {
                bail!(
                    "{}: light {}: a directional light needs a direction",
                    at("type"),
                    i + 1
                )
            }
            ("point", _, None) => bail!(
                "{}: light {}: a point light needs a position",
                at("type"),
                i + 1
            ),
            (k, ..) => bail!(
                "{}: light {}: type '{k}': expected 'directional' or 'point'",
                at("type"),
                i + 1
            ),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> anyhow::Result<Scene> {
        let dir = std::env::temp_dir().join(format!(
            "subtrace-scene-{}-{}",
            std::process::id(),
            text.len()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("s.toml");
        std::fs::write(&p, text).unwrap();
        let r = Scene::load(&p, &[]);
        std::fs::remove_dir_all(&dir).ok();
        r
    }

    const MIN: &str =
        "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n\n[[objects]]\nmesh = \"m.obj\"\n";

    #[test]
    fn defaults_and_errors_with_lines() {
        let s = parse(MIN).unwrap();
        assert_eq!(s.config.output.width, 640);
        assert_eq!(s.config.subdivision.scheme, "loop");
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
    }

    #[test]
    fn overrides_apply_dotted_keys() {
        let dir = std::env::temp_dir().join(format!("subtrace-set-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("s.toml");
        std::fs::write(&p, MIN).unwrap();
        let s = Scene::load(
            &p,
            &[
                "output.width=32".into(),
                "subdivision.scheme=butterfly".into(),
            ],
        )
        .unwrap();
        assert_eq!(
            (s.config.output.width, s.config.subdivision.scheme.as_str()),
            (32, "butterfly")
        );
        assert!(Scene::load(&p, &["output.widht=32".into()]).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
