//! What is rendered: triangle meshes with per-vertex normals and a material each, lights,
//! and the environment. A subtrace [`Tessellation`] becomes a [`RenderMesh`] directly; a
//! plain triangle mesh does too, without subdivision.

use glam::{DVec3, Vec3};
use subtrace_subdiv::Tessellation;

/// A linear-light RGB colour.
pub type Rgb = [f32; 3];

/// A surface material: diffuse, a Blinn-Phong specular lobe, and optional mirror reflection.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Diffuse albedo (linear RGB). Default: 0.7 grey.
    pub diffuse: Rgb,
    /// Specular colour. Default: 0.04 grey.
    pub specular: Rgb,
    /// Blinn-Phong exponent. Default: 64.
    pub shininess: f32,
    /// Fraction of mirror reflection. Default: 0.
    pub mirror: f32,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            diffuse: [0.7; 3],
            specular: [0.04; 3],
            shininess: 64.0,
            mirror: 0.0,
        }
    }
}

/// A light.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Parallel light travelling along `direction`, with irradiance `intensity × color`.
    Directional {
        /// The direction the light travels (from the light to the scene).
        direction: DVec3,
        /// Colour.
        color: Rgb,
        /// Intensity.
        intensity: f32,
    },
    /// A point light with intensity falling off with the squared distance.
    Point {
        /// Position.
        position: DVec3,
        /// Colour.
        color: Rgb,
        /// Intensity.
        intensity: f32,
    },
}

/// A triangle mesh ready to render.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderMesh {
    /// Positions.
    pub positions: Vec<Vec3>,
    /// Unit normals, one per vertex (empty: flat shading), then any that
    /// `normal_indices` names beyond them.
    pub normals: Vec<Vec3>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, the indices into `normals` of its corners' normals (empty: the
    /// vertices' own). Crease vertices have one normal per side
    /// ([`Tessellation::normal_indices`]).
    pub normal_indices: Vec<[u32; 3]>,
    /// Subdivision level per triangle (empty: level 0).
    pub levels: Vec<u8>,
    /// Base triangle per triangle (empty: the triangle's own index).
    pub base: Vec<u32>,
    /// Index into the world's materials.
    pub material: usize,
}

impl RenderMesh {
    /// The mesh of a tessellation.
    pub fn from_tessellation(t: &Tessellation, material: usize) -> Self {
        Self {
            positions: t.positions.iter().map(|p| p.as_vec3()).collect(),
            normals: t.normals.iter().map(|n| n.as_vec3()).collect(),
            triangles: t.triangles.clone(),
            normal_indices: t.normal_indices.clone(),
            levels: t.levels.clone(),
            base: t.base.clone(),
            material,
        }
    }

    /// A plain triangle mesh with flat shading.
    pub fn plain(positions: &[DVec3], triangles: &[[u32; 3]], material: usize) -> Self {
        Self {
            positions: positions.iter().map(|p| p.as_vec3()).collect(),
            triangles: triangles.to_vec(),
            material,
            ..Self::default()
        }
    }
}

/// Everything a frame shows.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// The meshes.
    pub meshes: Vec<RenderMesh>,
    /// Their materials.
    pub materials: Vec<Material>,
    /// The lights.
    pub lights: Vec<Light>,
    /// Ambient light (linear RGB), added to every surface's diffuse colour. Default: 0.05 grey.
    pub ambient: Rgb,
    /// The background colour (linear RGB). Default: `[0.1, 0.11, 0.13]`, a dark blue-grey.
    pub background: Rgb,
    /// How many mirror bounces at most. Default 2.
    pub max_depth: u32,
}

impl Default for World {
    fn default() -> Self {
        Self {
            meshes: Vec::new(),
            materials: vec![Material::default()],
            lights: Vec::new(),
            ambient: [0.05; 3],
            background: [0.1, 0.11, 0.13],
            max_depth: 2,
        }
    }
}
