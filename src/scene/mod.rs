//! The scene file (TOML): its settings ([`config`]), its closed sets of names ([`names`]),
//! and reading one with overrides, validation and located errors ([`load`]).
//! `docs/scene-format.md` documents every key.

pub mod config;
pub mod load;
pub mod names;

pub use config::{
    CameraConfig, EnvironmentConfig, LightConfig, MaterialConfig, ObjectConfig, OutputConfig,
    SceneConfig, SubdivisionConfig,
};
pub use load::{Scene, describe_toml_error};
pub use names::{CriterionKind, LightKind, Mode, ProjectionKind, layer_by_name};
