//! The scene file's settings (TOML): typed serde fields with `deny_unknown_fields` and one
//! default per option, taken from the library type that owns it (`AdaptiveOptions`,
//! `Material`, `World`) or a named constant here. `docs/scene-format.md` documents every key;
//! `tests/scene_docs.rs` checks its table of defaults against these types.

use std::path::PathBuf;

use serde::Deserialize;
use subtrace_render::{Layer, Light, Material, World};
use subtrace_subdiv::{AdaptiveOptions, Criterion, ErrorCriterion, LightSource, Scheme};
use toml::Spanned;

use super::names::{
    CriterionKind, LightKind, Mode, ProjectionKind, layers, optional_scheme, scheme,
};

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
pub(crate) fn unwritten<T>(value: T) -> Spanned<T> {
    Spanned::new(0..0, value)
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
    /// Skip refining patches of closed meshes facing away from the eye; when absent, on
    /// with the error criterion and off with the paper's.
    #[serde(default)]
    pub cull_back_facing: Option<bool>,
    /// Split each selected triangle with its local area (the paper's eq. 8); when absent,
    /// on with the paper's criterion and off with the error criterion.
    #[serde(default)]
    pub local_areas: Option<bool>,
    /// Trace the frame against the first passes and skip refining what lies behind the
    /// first surface (error criterion only); when absent, on wherever back faces are culled.
    #[serde(default)]
    pub cull_occluded: Option<Spanned<bool>>,
    /// What adaptive refinement splits by: `paper` (angular size) or `error` (image error).
    #[serde(default)]
    pub criterion: CriterionKind,
    /// The error criterion's geometric tolerance in pixels.
    #[serde(default = "SubdivisionConfig::default_error_tolerance")]
    pub error_tolerance: Spanned<f64>,
    /// The error criterion's geometric tolerance in pixels on silhouettes.
    #[serde(default = "SubdivisionConfig::default_silhouette_tolerance")]
    pub silhouette_tolerance: Spanned<f64>,
    /// The error criterion's largest angle between a leaf's corner normals, in degrees.
    #[serde(default = "SubdivisionConfig::default_normal_tolerance")]
    pub normal_tolerance_deg: Spanned<f64>,
    /// The error criterion's largest angle between a shown normal and the limit normal, in
    /// degrees.
    #[serde(default = "SubdivisionConfig::default_shading_tolerance")]
    pub shading_tolerance_deg: Spanned<f64>,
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
    fn default_error_tolerance() -> Spanned<f64> {
        unwritten(ErrorCriterion::default().geometry_pixels)
    }
    fn default_silhouette_tolerance() -> Spanned<f64> {
        unwritten(ErrorCriterion::default().silhouette_pixels)
    }
    fn default_normal_tolerance() -> Spanned<f64> {
        unwritten(ErrorCriterion::default().normal_degrees)
    }
    fn default_shading_tolerance() -> Spanned<f64> {
        unwritten(ErrorCriterion::default().shading_degrees)
    }

    /// Whether selected triangles of an object subdivided by `scheme` are split with their
    /// local areas: as written, or else with the paper's criterion or the butterfly (whose
    /// bounds read the fans of a triangle's 1-ring: without its neighbours split, more
    /// leaves fall back on an ancestor's looser bounds, and the knot at 1920×1080 made 10 %
    /// more triangles with 4 times the pixels off).
    pub fn local_areas(&self, scheme: Scheme) -> bool {
        self.local_areas
            .unwrap_or(self.criterion == CriterionKind::Paper || scheme == Scheme::Butterfly)
    }

    /// Whether back-facing patches are culled: as written, or else with the error
    /// criterion in a scene without mirrors (the criterion refines what casts a shadow's
    /// edge there; a mirror could show the back; the paper's predicate stays the paper's).
    pub fn cull_back_facing(&self, mirrors: bool) -> bool {
        self.cull_back_facing
            .unwrap_or(self.criterion == CriterionKind::Error && !mirrors)
    }

    /// Whether adaptive refinement culls what lies behind the first surface: as written,
    /// or else with the error criterion wherever back faces are culled (no mirrors: a
    /// mirror could show what the camera does not).
    pub fn cull_occluded(&self, mirrors: bool) -> bool {
        self.cull_occluded.as_ref().map_or(
            self.criterion == CriterionKind::Error && self.cull_back_facing(mirrors),
            |c| *c.get_ref(),
        )
    }

    /// The adaptive refiner's options this section asks for, for an object subdivided by
    /// `scheme`; the error criterion refines the terminators of `lights`; `mirrors` says
    /// whether the scene has a mirror material.
    pub fn adaptive_options(
        &self,
        scheme: Scheme,
        lights: &[Light],
        mirrors: bool,
    ) -> AdaptiveOptions {
        let criterion = match self.criterion {
            CriterionKind::Paper => Criterion::Paper,
            CriterionKind::Error => Criterion::Error(ErrorCriterion {
                geometry_pixels: *self.error_tolerance.get_ref(),
                normal_degrees: *self.normal_tolerance_deg.get_ref(),
                shading_degrees: *self.shading_tolerance_deg.get_ref(),
                silhouette_pixels: *self.silhouette_tolerance.get_ref(),
                lights: lights
                    .iter()
                    .map(|l| match *l {
                        Light::Directional { direction, .. } => LightSource::Directional {
                            towards: -direction,
                        },
                        Light::Point { position, .. } => LightSource::Point { position },
                    })
                    .collect(),
                ..ErrorCriterion::default()
            }),
        };
        AdaptiveOptions {
            max_level: self.max_level,
            max_triangles: self.max_triangles,
            cull_back_facing: self.cull_back_facing(mirrors),
            criterion,
            local_areas: self.local_areas(scheme),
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
            cull_back_facing: None,
            local_areas: None,
            cull_occluded: None,
            criterion: CriterionKind::default(),
            error_tolerance: Self::default_error_tolerance(),
            silhouette_tolerance: Self::default_silhouette_tolerance(),
            normal_tolerance_deg: Self::default_normal_tolerance(),
            shading_tolerance_deg: Self::default_shading_tolerance(),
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
    pub(crate) fn light(&self) -> Option<subtrace_render::Light> {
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
