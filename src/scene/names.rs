//! The scene's closed sets of names (projection, mode, light type, scheme, layer): each
//! deserialized from its name with a message that lists the others, so a wrong name is a
//! toml error at its line and column.

use anyhow::anyhow;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer};
use subtrace_render::Layer;
use subtrace_subdiv::Scheme;

/// A closed set of names, deserialized with a message that lists them.
pub(crate) trait Named: Sized + Copy + 'static {
    /// What the value is, for messages (`projection`, `scheme`, ...).
    const WHAT: &'static str;
    /// Every value.
    const VALUES: &'static [Self];

    /// The value's name in scene files.
    fn name(self) -> &'static str;

    /// The value named `name`.
    fn from_name(name: &str) -> Option<Self> {
        Self::VALUES.iter().copied().find(|v| v.name() == name)
    }

    /// `'a' or 'b'`, or `one of a, b, c`.
    fn alternatives() -> String {
        match Self::VALUES {
            [a, b] => format!("'{}' or '{}'", a.name(), b.name()),
            all => format!(
                "one of {}",
                all.iter().map(|v| v.name()).collect::<Vec<_>>().join(", ")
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
    const VALUES: &'static [Self] = &[ProjectionKind::Pinhole, ProjectionKind::Orthographic];
    fn name(self) -> &'static str {
        match self {
            ProjectionKind::Pinhole => "pinhole",
            ProjectionKind::Orthographic => "orthographic",
        }
    }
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
    const VALUES: &'static [Self] = &[Mode::Adaptive, Mode::Uniform];
    fn name(self) -> &'static str {
        Mode::name(self)
    }
}

/// `subdivision.criterion`: what adaptive refinement splits by.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CriterionKind {
    /// The paper's: a leaf looks larger than `pixel_tolerance` pixels.
    Paper,
    /// The default: the image would be wrong by more than `error_tolerance` pixels
    /// (`silhouette_tolerance` on silhouettes), or its normals or a light's terminator need
    /// it.
    #[default]
    Error,
}

impl Named for CriterionKind {
    const WHAT: &'static str = "subdivision.criterion";
    const VALUES: &'static [Self] = &[CriterionKind::Paper, CriterionKind::Error];
    fn name(self) -> &'static str {
        match self {
            CriterionKind::Paper => "paper",
            CriterionKind::Error => "error",
        }
    }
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
    const VALUES: &'static [Self] = &[LightKind::Directional, LightKind::Point];
    fn name(self) -> &'static str {
        match self {
            LightKind::Directional => "directional",
            LightKind::Point => "point",
        }
    }
}

impl Named for Scheme {
    const WHAT: &'static str = "scheme";
    const VALUES: &'static [Self] = &Scheme::ALL;
    fn name(self) -> &'static str {
        Scheme::name(self)
    }
}

impl Named for Layer {
    const WHAT: &'static str = "layer";
    const VALUES: &'static [Self] = &Layer::ALL;
    fn name(self) -> &'static str {
        Layer::name(self)
    }
}

deserialize_by_name!(ProjectionKind, Mode, LightKind, CriterionKind);

/// The layer named `name`, or the message that lists the layers.
///
/// # Errors
///
/// `unknown layer 'NAME': expected one of ...`.
pub fn layer_by_name(name: &str) -> anyhow::Result<Layer> {
    Layer::from_name(name).ok_or_else(|| {
        anyhow!(
            "unknown layer '{name}': expected {}",
            <Layer as Named>::alternatives()
        )
    })
}

pub(crate) fn scheme<'de, D: Deserializer<'de>>(d: D) -> Result<Scheme, D::Error> {
    <Scheme as Named>::deserialize_name(d)
}

pub(crate) fn optional_scheme<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Scheme>, D::Error> {
    scheme(d).map(Some)
}

pub(crate) fn layers<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Layer>, D::Error> {
    Vec::<String>::deserialize(d)?
        .iter()
        .map(|n| layer_by_name(n).map_err(|e| D::Error::custom(e.to_string())))
        .collect()
}
