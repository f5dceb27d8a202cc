//! The scene file (TOML): typed serde fields with `deny_unknown_fields`, one default per
//! option (taken from the library types that own it), validation of what types cannot
//! say, and errors that name the file and line from toml's own spans. `docs/scene-format.md`
//! documents every key; a test checks its table of defaults against [`SceneConfig`].

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow, bail};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer};
use subtrace_render::{Layer, Material, World};
use subtrace_subdiv::{AdaptiveOptions, Scheme};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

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

/// A value that was not written: the default, with no place in the file.
fn unwritten<T>(value: T) -> Spanned<T> {
    Spanned::new(0..0, value)
}

/// A closed set of names, deserialized with a message that lists them.
trait Named: Sized + Copy + 'static {
    /// What the value is, for messages (`projection`, `scheme`, ...).
    const WHAT: &'static str;
    /// Every name with its value.
    const ALL: &'static [(&'static str, Self)];

    /// The value named `name`.
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }

    /// `'a' or 'b'`, or `one of a, b, c`.
    fn alternatives() -> String {
        match Self::ALL {
            [(a, _), (b, _)] => format!("'{a}' or '{b}'"),
            all => format!(
                "one of {}",
                all.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
            ),
        }
    }

    /// Deserializes a name.
    fn deserialize_name<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Self::from_name(&name).ok_or_else(|| {
            D::Error::custom(format!(
                "{} '{name}': expected {}",
                Self::WHAT,
                Self::alternatives()
            ))
        })
    }
}

/// Implements `Deserialize` for an own type through [`Named`].
macro_rules! deserialize_by_name {
    ($($t:ty),*) => {$(
        impl<'de> Deserialize<'de> for $t {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                <$t as Named>::deserialize_name(d)
            }
        }
    )*};
}

/// `camera.projection`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ProjectionKind {
    /// A pinhole camera (`fov_deg`).
    #[default]
    Pinhole,
    /// Parallel rays (`height`).
    Orthographic,
}

impl Named for ProjectionKind {
    const WHAT: &'static str = "camera.projection";
    const ALL: &'static [(&'static str, Self)] = &[
        ("pinhole", ProjectionKind::Pinhole),
        ("orthographic", ProjectionKind::Orthographic),
    ];
}

/// `subdivision.mode`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// Split only what the camera sees larger than a pixel.
    #[default]
    Adaptive,
    /// Every triangle `levels` times.
    Uniform,
}

impl Mode {
    /// The name in scene files and statistics.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Adaptive => "adaptive",
            Mode::Uniform => "uniform",
        }
    }
}

impl Named for Mode {
    const WHAT: &'static str = "subdivision.mode";
    const ALL: &'static [(&'static str, Self)] =
        &[("adaptive", Mode::Adaptive), ("uniform", Mode::Uniform)];
}

/// A light's `type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightKind {
    /// Parallel light along `direction`.
    Directional,
    /// A point light at `position`.
    Point,
}

impl Named for LightKind {
    const WHAT: &'static str = "light type";
    const ALL: &'static [(&'static str, Self)] = &[
        ("directional", LightKind::Directional),
        ("point", LightKind::Point),
    ];
}

impl Named for Scheme {
    const WHAT: &'static str = "scheme";
    const ALL: &'static [(&'static str, Self)] =
        &[("loop", Scheme::Loop), ("butterfly", Scheme::Butterfly)];
}

impl Named for Layer {
    const WHAT: &'static str = "layer";
    const ALL: &'static [(&'static str, Self)] = &[
        ("beauty", Layer::Beauty),
        ("level", Layer::Level),
        ("normal", Layer::Normal),
        ("depth", Layer::Depth),
        ("base", Layer::Base),
        ("wireframe", Layer::Wireframe),
    ];
}

deserialize_by_name!(ProjectionKind, Mode, LightKind);

/// The layer named `name`, or the message that lists the layers.
///
/// # Errors
///
/// `unknown layer 'NAME': expected one of ...`.
pub fn layer_by_name(name: &str) -> anyhow::Result<Layer> {
    <Layer as Named>::from_name(name).ok_or_else(|| {
        anyhow!(
            "unknown layer '{name}': expected {}",
            <Layer as Named>::alternatives()
        )
    })
}

fn scheme<'de, D: Deserializer<'de>>(d: D) -> Result<Scheme, D::Error> {
    <Scheme as Named>::deserialize_name(d)
}

fn optional_scheme<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Scheme>, D::Error> {
    scheme(d).map(Some)
}

fn layers<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Layer>, D::Error> {
    Vec::<String>::deserialize(d)?
        .iter()
        .map(|n| layer_by_name(n).map_err(|e| D::Error::custom(e.to_string())))
        .collect()
}

/// `[camera]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// `pinhole` or `orthographic`.
    #[serde(default)]
    pub projection: ProjectionKind,
    /// Eye position (its place names camera errors).
    pub eye: Spanned<[f64; 3]>,
    /// The point looked at.
    pub target: [f64; 3],
    /// Up direction.
    #[serde(default = "CameraConfig::default_up")]
    pub up: [f64; 3],
    /// Vertical field of view in degrees (pinhole).
    #[serde(default = "CameraConfig::default_fov")]
    pub fov_deg: Spanned<f64>,
    /// View height in scene units (orthographic).
    #[serde(default = "CameraConfig::default_height")]
    pub height: Spanned<f64>,
}

impl CameraConfig {
    /// `[0, 1, 0]`.
    pub const UP: [f64; 3] = [0.0, 1.0, 0.0];
    /// 40 degrees.
    pub const FOV_DEG: f64 = 40.0;
    /// 10 scene units.
    pub const HEIGHT: f64 = 10.0;

    fn default_up() -> [f64; 3] {
        Self::UP
    }
    fn default_fov() -> Spanned<f64> {
        unwritten(Self::FOV_DEG)
    }
    fn default_height() -> Spanned<f64> {
        unwritten(Self::HEIGHT)
    }
}

/// `[subdivision]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SubdivisionConfig {
    /// `loop` or `butterfly`.
    #[serde(
        default = "SubdivisionConfig::default_scheme",
        deserialize_with = "scheme"
    )]
    pub scheme: Scheme,
    /// `adaptive` or `uniform`.
    #[serde(default)]
    pub mode: Mode,
    /// Levels of uniform subdivision (mode `uniform`).
    #[serde(default = "SubdivisionConfig::default_levels")]
    pub levels: Spanned<u32>,
    /// `ε_d` in pixels (adaptive).
    #[serde(default = "SubdivisionConfig::default_tolerance")]
    pub pixel_tolerance: Spanned<f64>,
    /// Deepest adaptive level.
    #[serde(default = "SubdivisionConfig::default_max_level")]
    pub max_level: u8,
    /// Adaptive triangle budget.
    #[serde(default = "SubdivisionConfig::default_max_triangles")]
    pub max_triangles: usize,
    /// Tag edges sharper than this dihedral angle (degrees) as creases; none when absent.
    #[serde(default)]
    pub crease_angle_deg: Option<Spanned<f64>>,
    /// Skip refining patches of closed meshes facing away from the eye.
    #[serde(default = "SubdivisionConfig::default_cull")]
    pub cull_back_facing: bool,
}

impl SubdivisionConfig {
    /// Loop.
    pub const SCHEME: Scheme = Scheme::Loop;
    /// 3 levels.
    pub const LEVELS: u32 = 3;
    /// 1 pixel.
    pub const PIXEL_TOLERANCE: f64 = 1.0;

    fn default_scheme() -> Scheme {
        Self::SCHEME
    }
    fn default_levels() -> Spanned<u32> {
        unwritten(Self::LEVELS)
    }
    fn default_tolerance() -> Spanned<f64> {
        unwritten(Self::PIXEL_TOLERANCE)
    }
    fn default_max_level() -> u8 {
        AdaptiveOptions::default().max_level
    }
    fn default_max_triangles() -> usize {
        AdaptiveOptions::default().max_triangles
    }
    fn default_cull() -> bool {
        AdaptiveOptions::default().cull_back_facing
    }

    /// The adaptive refiner's options this section asks for.
    pub fn adaptive_options(&self) -> AdaptiveOptions {
        AdaptiveOptions {
            max_level: self.max_level,
            max_triangles: self.max_triangles,
            cull_back_facing: self.cull_back_facing,
        }
    }
}

impl Default for SubdivisionConfig {
    fn default() -> Self {
        Self {
            scheme: Self::default_scheme(),
            mode: Mode::default(),
            levels: Self::default_levels(),
            pixel_tolerance: Self::default_tolerance(),
            max_level: Self::default_max_level(),
            max_triangles: Self::default_max_triangles(),
            crease_angle_deg: None,
            cull_back_facing: Self::default_cull(),
        }
    }
}

/// `[[objects]]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectConfig {
    /// The mesh file, relative to the scene file (its place names the object's errors).
    pub mesh: Spanned<PathBuf>,
    /// Whether to subdivide it (false: render the triangles as they are).
    #[serde(default = "ObjectConfig::default_subdivide")]
    pub subdivide: bool,
    /// This object's scheme, overriding `subdivision.scheme`.
    #[serde(default, deserialize_with = "optional_scheme")]
    pub scheme: Option<Scheme>,
    /// Translation.
    #[serde(default)]
    pub translate: [f64; 3],
    /// Rotation in degrees about x, then y, then z.
    #[serde(default)]
    pub rotate_deg: [f64; 3],
    /// Scale per axis.
    #[serde(default = "ObjectConfig::default_scale")]
    pub scale: [f64; 3],
    /// The material.
    #[serde(default)]
    pub material: MaterialConfig,
}

impl ObjectConfig {
    fn default_subdivide() -> bool {
        true
    }
    fn default_scale() -> [f64; 3] {
        [1.0; 3]
    }
}

/// `[objects.material]`: the renderer's [`Material`], whose defaults are these keys'.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialConfig {
    /// Diffuse albedo, linear RGB.
    #[serde(default = "MaterialConfig::default_diffuse")]
    pub diffuse: [f32; 3],
    /// Specular colour.
    #[serde(default = "MaterialConfig::default_specular")]
    pub specular: [f32; 3],
    /// Blinn-Phong exponent.
    #[serde(default = "MaterialConfig::default_shininess")]
    pub shininess: f32,
    /// Mirror reflection fraction in `[0, 1]` (clamped).
    #[serde(default = "MaterialConfig::default_mirror")]
    pub mirror: f32,
}

impl MaterialConfig {
    fn default_diffuse() -> [f32; 3] {
        Material::default().diffuse
    }
    fn default_specular() -> [f32; 3] {
        Material::default().specular
    }
    fn default_shininess() -> f32 {
        Material::default().shininess
    }
    fn default_mirror() -> f32 {
        Material::default().mirror
    }

    /// The renderer's material.
    pub fn material(&self) -> Material {
        Material {
            diffuse: self.diffuse,
            specular: self.specular,
            shininess: self.shininess,
            mirror: self.mirror.clamp(0.0, 1.0),
        }
    }
}

impl Default for MaterialConfig {
    fn default() -> Self {
        let m = Material::default();
        Self {
            diffuse: m.diffuse,
            specular: m.specular,
            shininess: m.shininess,
            mirror: m.mirror,
        }
    }
}

/// `[[lights]]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LightConfig {
    /// `directional` or `point` (its place names the light's errors).
    #[serde(rename = "type")]
    pub kind: Spanned<LightKind>,
    /// Direction of travel (directional).
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// Position (point).
    #[serde(default)]
    pub position: Option<[f64; 3]>,
    /// Colour.
    #[serde(default = "LightConfig::default_color")]
    pub color: [f32; 3],
    /// Intensity.
    #[serde(default = "LightConfig::default_intensity")]
    pub intensity: f32,
}

impl LightConfig {
    /// White.
    pub const COLOR: [f32; 3] = [1.0; 3];
    /// 1.
    pub const INTENSITY: f32 = 1.0;

    fn default_color() -> [f32; 3] {
        Self::COLOR
    }
    fn default_intensity() -> f32 {
        Self::INTENSITY
    }

    /// The renderer's light (validated: the key its type needs is there).
    fn light(&self) -> Option<subtrace_render::Light> {
        Some(match *self.kind.get_ref() {
            LightKind::Directional => subtrace_render::Light::Directional {
                direction: self.direction?.into(),
                color: self.color,
                intensity: self.intensity,
            },
            LightKind::Point => subtrace_render::Light::Point {
                position: self.position?.into(),
                color: self.color,
                intensity: self.intensity,
            },
        })
    }
}

/// `[environment]`: the renderer's [`World`] settings, whose defaults are these keys'.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentConfig {
    /// Ambient light.
    #[serde(default = "EnvironmentConfig::default_ambient")]
    pub ambient: [f32; 3],
    /// Background colour.
    #[serde(default = "EnvironmentConfig::default_background")]
    pub background: [f32; 3],
    /// Mirror bounces.
    #[serde(default = "EnvironmentConfig::default_max_depth")]
    pub max_depth: u32,
}

impl EnvironmentConfig {
    fn default_ambient() -> [f32; 3] {
        World::default().ambient
    }
    fn default_background() -> [f32; 3] {
        World::default().background
    }
    fn default_max_depth() -> u32 {
        World::default().max_depth
    }
}

impl Default for EnvironmentConfig {
    fn default() -> Self {
        Self {
            ambient: Self::default_ambient(),
            background: Self::default_background(),
            max_depth: Self::default_max_depth(),
        }
    }
}

/// `[output]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// The image file, relative to the scene file (`.png` or `.exr`).
    #[serde(default = "OutputConfig::default_path")]
    pub path: PathBuf,
    /// Width in pixels.
    #[serde(default = "OutputConfig::default_width")]
    pub width: Spanned<i64>,
    /// Height in pixels.
    #[serde(default = "OutputConfig::default_height")]
    pub height: Spanned<i64>,
    /// Samples per pixel along each axis (`n × n`).
    #[serde(default = "OutputConfig::default_samples")]
    pub samples: Spanned<i64>,
    /// Extra PNG layers, written beside the image as `NAME.LAYER.png`.
    #[serde(default, deserialize_with = "layers")]
    pub layers: Vec<Layer>,
    /// Sample jitter seed.
    #[serde(default)]
    pub seed: u64,
}

impl OutputConfig {
    /// `render.png`.
    pub const PATH: &'static str = "render.png";
    /// 640 pixels.
    pub const WIDTH: i64 = 640;
    /// 480 pixels.
    pub const HEIGHT: i64 = 480;
    /// One sample per pixel.
    pub const SAMPLES: i64 = 1;

    fn default_path() -> PathBuf {
        PathBuf::from(Self::PATH)
    }
    fn default_width() -> Spanned<i64> {
        unwritten(Self::WIDTH)
    }
    fn default_height() -> Spanned<i64> {
        unwritten(Self::HEIGHT)
    }
    fn default_samples() -> Spanned<i64> {
        unwritten(Self::SAMPLES)
    }

    /// The image size (validated positive).
    pub fn size(&self) -> (u32, u32) {
        (*self.width.get_ref() as u32, *self.height.get_ref() as u32)
    }
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            path: Self::default_path(),
            width: Self::default_width(),
            height: Self::default_height(),
            samples: Self::default_samples(),
            layers: Vec::new(),
            seed: 0,
        }
    }
}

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
